// Every detector plugin returns the same canonical corners: ArUco order, OpenCV pixel
// convention. Checked against the renderer's exact ground truth on tag36h11 markers.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>

#include "monotag/plugins/detector_registry.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace monotag {
namespace {

struct ContractStats {
  std::vector<double> aruco_vs_truth, apriltag_vs_truth, aruco_vs_apriltag;
  int truth_markers = 0, aruco_found = 0, apriltag_found = 0, id_mismatches = 0;
};

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 1e9 : std::sqrt(s / v.size());
}

// Exact corners of the markers fully in view (8 px from the border) whose shortest side
// is at least `min_side_px`.
std::map<int, std::array<Eigen::Vector2d, 4>> TruthCorners(const synth::Renderer& renderer, int frame,
                                                           double min_side_px) {
  const Rigid3d camera_from_world = renderer.Truth(frame).world_from_camera.Inverse();
  std::map<int, std::array<Eigen::Vector2d, 4>> truth;
  for (const auto& m : renderer.Markers(frame)) {
    std::array<Eigen::Vector2d, 4> corners;
    bool ok = true;
    for (int k = 0; k < 4 && ok; ++k) {
      const auto p = renderer.camera().Project(camera_from_world * m.corners_world_m[k]);
      ok = p && renderer.camera().IsInImage(*p, 8.0);
      if (ok) corners[k] = *p;
    }
    double min_side = 1e9;
    for (int k = 0; k < 4 && ok; ++k) min_side = std::min(min_side, (corners[k] - corners[(k + 1) % 4]).norm());
    if (ok && min_side >= min_side_px) truth[m.id] = corners;
  }
  return truth;
}

TEST(CornerContract, ArucoAndAprilTagAgreeWithTruthAndEachOther) {
  synth::Scene scene = synth::MakeScenario("marker_sizes", 1);
  scene.dictionary = "DICT_APRILTAG_36h11";
  const synth::Renderer renderer(scene, 2);
  auto aruco = CreateMarkerDetector("aruco", {{"dictionary", "DICT_APRILTAG_36h11"}});
  auto apriltag = CreateMarkerDetector("apriltag", {{"family", "tag36h11"}});
  EXPECT_EQ(aruco->dictionary(), apriltag->dictionary());

  ContractStats stats;
  for (int frame = 0; frame < scene.frames; frame += 6) {
    const Image image = renderer.Render(frame);
    const auto truth = TruthCorners(renderer, frame, 30.0);  // 8 cells: >= ~4 px per cell
    const auto by_id = [](const std::vector<MarkerDetection>& detections) {
      std::map<int, std::array<Eigen::Vector2d, 4>> out;
      for (const auto& d : detections) out[d.id] = d.corners_px;
      return out;
    };
    const auto a = by_id(aruco->Detect(image));
    const auto b = by_id(apriltag->Detect(image));
    for (const auto& [id, gt] : truth) {
      ++stats.truth_markers;
      const bool in_a = a.count(id), in_b = b.count(id);
      stats.aruco_found += in_a;
      stats.apriltag_found += in_b;
      if (in_a != in_b) ++stats.id_mismatches;
      for (int k = 0; k < 4; ++k) {
        if (in_a) stats.aruco_vs_truth.push_back((a.at(id)[k] - gt[k]).norm());
        if (in_b) stats.apriltag_vs_truth.push_back((b.at(id)[k] - gt[k]).norm());
        if (in_a && in_b) stats.aruco_vs_apriltag.push_back((a.at(id)[k] - b.at(id)[k]).norm());
      }
    }
  }
  std::printf("truth %d, aruco %d, apriltag %d; RMS px: aruco-truth %.4f, apriltag-truth %.4f, aruco-apriltag %.4f\n",
              stats.truth_markers, stats.aruco_found, stats.apriltag_found, Rms(stats.aruco_vs_truth),
              Rms(stats.apriltag_vs_truth), Rms(stats.aruco_vs_apriltag));
  ASSERT_GE(stats.truth_markers, 10);
  EXPECT_EQ(stats.id_mismatches, 0);
  EXPECT_GE(stats.aruco_found, 0.95 * stats.truth_markers);
  EXPECT_LE(Rms(stats.aruco_vs_truth), 0.1);
  EXPECT_LE(Rms(stats.apriltag_vs_truth), 0.1);
  EXPECT_LE(Rms(stats.aruco_vs_apriltag), 0.1);
}

// The fast aruco mode searches quads on a half-resolution image at 1920x1080: it must find
// what the default detector finds (markers >= 15 px) with corners as close to the truth.
TEST(CornerContract, FastArucoAtFullHdFindsWhatTheDefaultFinds) {
  synth::Scene scene = synth::MakeScenario("marker_sizes", 1);
  scene.dictionary = "DICT_APRILTAG_36h11";
  scene.camera.width = 1920;
  scene.camera.height = 1080;
  const synth::Renderer renderer(scene, 2);
  auto standard = CreateMarkerDetector("aruco", {{"dictionary", "DICT_APRILTAG_36h11"}});
  auto fast = CreateMarkerDetector("aruco", {{"dictionary", "DICT_APRILTAG_36h11"}, {"mode", "fast"}});
  int truth_markers = 0, standard_found = 0, fast_found = 0, fast_false = 0;
  std::vector<double> fast_vs_truth;
  for (int frame = 0; frame < scene.frames; frame += 24) {
    const Image image = renderer.Render(frame);
    const auto truth = TruthCorners(renderer, frame, 15.0);
    truth_markers += static_cast<int>(truth.size());
    for (const auto& d : standard->Detect(image)) standard_found += truth.count(d.id);
    for (const auto& d : fast->Detect(image)) {
      if (!truth.count(d.id)) {
        fast_false += d.id > 5;  // the scene holds ids 0..5; others are misreadings
        continue;
      }
      ++fast_found;
      for (int k = 0; k < 4; ++k) fast_vs_truth.push_back((d.corners_px[k] - truth.at(d.id)[k]).norm());
    }
  }
  std::printf("truth %d, default %d, fast %d (false ids %d); fast-truth RMS %.4f px\n", truth_markers, standard_found,
              fast_found, fast_false, Rms(fast_vs_truth));
  ASSERT_GE(truth_markers, 30);
  EXPECT_GE(fast_found, 0.98 * standard_found);
  EXPECT_EQ(fast_false, 0);
  EXPECT_LE(Rms(fast_vs_truth), 0.1);
}

// Images without markers, at the limits of size (fast mode; the default on a tiny one):
// nothing found, nothing thrown.
TEST(CornerContract, ArucoFindsNothingInBlankNoisyOrTinyImages) {
  auto fast = CreateMarkerDetector("aruco", {{"dictionary", "DICT_APRILTAG_36h11"}, {"mode", "fast"}});
  Image noise(1920, 1080, 1);
  uint32_t state = 12345;
  for (auto& p : noise.pixels) {
    state = state * 1664525u + 1013904223u;  // a fixed linear congruential sequence
    p = static_cast<uint8_t>(state >> 24);
  }
  EXPECT_TRUE(fast->Detect(Image(1920, 1080, 1, 0)).empty());
  EXPECT_TRUE(fast->Detect(Image(1920, 1080, 1, 255)).empty());
  EXPECT_TRUE(fast->Detect(noise).empty());
  EXPECT_TRUE(fast->Detect(Image(7, 5, 1, 128)).empty());
  EXPECT_TRUE(fast->Detect(Image(1, 1, 1, 0)).empty());
  auto standard = CreateMarkerDetector("aruco", {{"dictionary", "DICT_APRILTAG_36h11"}});
  EXPECT_TRUE(standard->Detect(Image(7, 5, 1, 128)).empty());
}

}  // namespace
}  // namespace monotag
