// Plugins on real photos with reference detections (data/, see its README).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "monotag/core/errors.h"
#include "monotag/frontend/calibration_io.h"
#include "monotag/frontend/recording.h"
#include "monotag/plugins/detector_registry.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

const std::string kData = MONOTAG_DATA_DIR;

Image ReadGray(const std::string& path) {
  auto source = OpenFrameSource(path, {});
  RecordingFrame frame;
  EXPECT_TRUE(source->Next(&frame));
  return frame.image;
}

// Reference lines: `id, (x y), (x y), (x y), (x y)` in AprilTag's own order and convention.
std::vector<std::array<Eigen::Vector2d, 4>> ReadAprilTagReference(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::array<Eigen::Vector2d, 4>> result;
  std::string line;
  while (std::getline(in, line)) {
    for (char& c : line)
      if (c == ',' || c == '(' || c == ')') c = ' ';
    std::istringstream fields(line);
    int id;
    std::array<Eigen::Vector2d, 4> raw;
    if (!(fields >> id)) continue;
    for (auto& p : raw) fields >> p.x() >> p.y();
    // The documented conversion (plugins/src/apriltag_detector.cc): canonical corner k is
    // AprilTag corner {1, 0, 3, 2}[k], shifted by -0.5 px to OpenCV's pixel centres.
    constexpr int kOrder[4] = {1, 0, 3, 2};
    std::array<Eigen::Vector2d, 4> canonical;
    for (int k = 0; k < 4; ++k) canonical[k] = raw[kOrder[k]] - Eigen::Vector2d(0.5, 0.5);
    result.push_back(canonical);
  }
  return result;
}

TEST(AprilTagPlugin, ReproducesReferenceDetectionsOnRealPhotos) {
  const std::string dir = kData + "/apriltag_photos";
  auto detector = CreateMarkerDetector(
      "apriltag", {{"family", "tag36h11"}, {"quad_decimate", 1.0}, {"refine_edges", false}, {"edge_fit", false},
                   {"max_hamming", 2}});
  int references = 0, reproduced = 0;
  std::vector<double> corner_differences;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".jpg") continue;
    const auto reference = ReadAprilTagReference(fs::path(entry.path()).replace_extension(".txt").string());
    const std::vector<MarkerDetection> detections = detector->Detect(ReadGray(entry.path().string()));
    for (const auto& ref : reference) {
      ++references;
      double best = 1e9;
      const MarkerDetection* match = nullptr;
      for (const auto& d : detections) {
        const double distance = (d.corners_px[0] - ref[0]).norm() + (d.corners_px[2] - ref[2]).norm();
        if (distance < best) {
          best = distance;
          match = &d;
        }
      }
      if (!match || best > 2.0) continue;
      ++reproduced;
      for (int k = 0; k < 4; ++k) corner_differences.push_back((match->corners_px[k] - ref[k]).norm());
    }
  }
  ASSERT_GT(references, 10);
  std::sort(corner_differences.begin(), corner_differences.end());
  const double median = corner_differences.empty() ? 1e9 : corner_differences[corner_differences.size() / 2];
  std::printf("reference detections %d, reproduced %d, median corner difference %.5f px\n", references, reproduced,
              median);
  EXPECT_GE(reproduced, 0.95 * references);
  EXPECT_LE(median, 0.01);
}

struct ExpectedMarker {
  int id;
  std::array<Eigen::Vector2d, 4> corners;
  cv::Vec3d rvec, tvec;
};

std::vector<ExpectedMarker> ReadExpected(const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::READ);
  std::vector<ExpectedMarker> markers;
  for (const auto& node : fs["Markers"]) {
    ExpectedMarker m;
    m.id = static_cast<int>(node["id"]);
    std::vector<double> r, t;
    node["Rvec"] >> r;
    node["Tvec"] >> t;
    m.rvec = cv::Vec3d(r[0], r[1], r[2]);
    m.tvec = cv::Vec3d(t[0], t[1], t[2]);
    int k = 0;
    for (const auto& corner : node["corners"]) {
      m.corners[k++] = Eigen::Vector2d(static_cast<double>(corner[0]), static_cast<double>(corner[1]));
    }
    markers.push_back(m);
  }
  return markers;
}

const MarkerDetection* FindId(const std::vector<MarkerDetection>& detections, int id) {
  const auto it = std::find_if(detections.begin(), detections.end(), [&](const auto& d) { return d.id == id; });
  return it == detections.end() ? nullptr : &*it;
}

// The reference comes from the ArUco library's contour-based corners. With the same method
// (OpenCV's contour refinement) the plugin must reproduce them: that proves the wrapper.
TEST(ArucoPlugin, ContourModeReproducesTheArucoLibraryCorners) {
  const std::string dir = kData + "/aruco_single";
  const std::vector<ExpectedMarker> expected = ReadExpected(dir + "/expected.yml");
  ASSERT_EQ(expected.size(), 6u);
  auto detector = CreateMarkerDetector("aruco", {{"dictionary", "DICT_ARUCO_ORIGINAL"}, {"corner_refinement", "contour"}});
  const std::vector<MarkerDetection> detections = detector->Detect(ReadGray(dir + "/image-test.png"));
  EXPECT_EQ(detections.size(), expected.size());
  for (const ExpectedMarker& m : expected) {
    const MarkerDetection* d = FindId(detections, m.id);
    ASSERT_NE(d, nullptr) << "marker " << m.id << " not found";
    for (int c = 0; c < 4; ++c) EXPECT_LE((d->corners_px[c] - m.corners[c]).norm(), 0.5) << "marker " << m.id;
  }
}

// The default refinement (edge-line fit) removes the ~0.7 px inward bias that contour
// corners show on exact renders (benchmarks/RESULTS.md): on this real image its corners sit
// uniformly outwards of the reference, agree along the edges, and give the same poses.
// The fast mode (reduced-image quads, lighter edge fit) must meet the same bar.
class ArucoModes : public ::testing::TestWithParam<std::string> {};

TEST_P(ArucoModes, EdgeFitRefinementIsConsistentWithTheReferencePoses) {
  const std::string dir = kData + "/aruco_single";
  const std::vector<ExpectedMarker> expected = ReadExpected(dir + "/expected.yml");
  const Camera camera = ReadCalibration(dir + "/intrinsics.yml");
  auto detector = CreateMarkerDetector("aruco", {{"dictionary", "DICT_ARUCO_ORIGINAL"}, {"mode", GetParam()}});
  const std::vector<MarkerDetection> detections = detector->Detect(ReadGray(dir + "/image-test.png"));
  EXPECT_EQ(detections.size(), expected.size());
  const cv::Matx33d k(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  const std::vector<double> dist = camera.distortion();
  // Marker-side units, as the reference's Tvec: the canonical object corners of side 1.
  const std::vector<cv::Point3d> object = {{-0.5, 0.5, 0}, {0.5, 0.5, 0}, {0.5, -0.5, 0}, {-0.5, -0.5, 0}};
  // The ArUco library's marker frame is ours turned by -90 degrees about z.
  cv::Matx33d library_from_ours;
  cv::Rodrigues(cv::Vec3d(0, 0, -CV_PI / 2), library_from_ours);
  for (const ExpectedMarker& m : expected) {
    const MarkerDetection* d = FindId(detections, m.id);
    ASSERT_NE(d, nullptr) << "marker " << m.id << " not found";
    const Eigen::Vector2d centre = 0.25 * (d->corners_px[0] + d->corners_px[1] + d->corners_px[2] + d->corners_px[3]);
    double outward = 0.0;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector2d radial = (d->corners_px[c] - centre).normalized();
      const Eigen::Vector2d error = d->corners_px[c] - m.corners[c];
      outward += 0.25 * error.dot(radial);
      EXPECT_LE(std::abs(error.dot(Eigen::Vector2d(-radial.y(), radial.x()))), 0.5) << "marker " << m.id;
    }
    EXPECT_GT(outward, 0.3) << "marker " << m.id;
    EXPECT_LT(outward, 1.2) << "marker " << m.id;

    std::vector<cv::Point2d> image;
    for (const auto& c : d->corners_px) image.emplace_back(c.x(), c.y());
    cv::Vec3d rvec, tvec;
    ASSERT_TRUE(cv::solvePnP(object, image, k, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE));
    EXPECT_LT(cv::norm(tvec - m.tvec) / cv::norm(m.tvec), 0.02) << "marker " << m.id;
    cv::Matx33d r_ours, r_ref;
    cv::Rodrigues(rvec, r_ours);
    cv::Rodrigues(m.rvec, r_ref);
    cv::Vec3d delta;
    cv::Rodrigues((r_ours * library_from_ours).t() * r_ref, delta);
    EXPECT_LT(cv::norm(delta) * 180.0 / CV_PI, 3.0) << "marker " << m.id << " delta " << delta;
  }
}

INSTANTIATE_TEST_SUITE_P(DefaultAndFast, ArucoModes, ::testing::Values("default", "fast"));

TEST(ExternalPlugin, LoadsThroughTheCEntryPointAndMatchesTheBuiltIn) {
  auto external = CreateMarkerDetector(MONOTAG_EXAMPLE_PLUGIN, nlohmann::json::object());
  EXPECT_EQ(external->name(), "example_aruco");
  EXPECT_EQ(external->dictionary(), "DICT_4X4_50");
  auto builtin = CreateMarkerDetector("aruco", {{"corner_refinement", "none"}});
  const std::string still = std::string(MONOTAG_SOURCE_DIR) + "/data/fixtures/desk_loop_000000.png";
  const Image image = ReadGray(still);
  const auto a = external->Detect(image);
  const auto b = builtin->Detect(image);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 2u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    for (int k = 0; k < 4; ++k) EXPECT_LT((a[i].corners_px[k] - b[i].corners_px[k]).norm(), 1e-6);
  }
  EXPECT_THROW(CreateMarkerDetector(MONOTAG_EXAMPLE_PLUGIN, {{"bogus", 1}}), ConfigError);
}

TEST(ExternalPlugin, ClearErrorsForMissingFileSymbolAndVersion) {
  auto message = [](const std::string& path) {
    try {
      CreateMarkerDetector(path, nlohmann::json::object());
    } catch (const ConfigError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("/nonexistent/libnothing.so").find("does not exist"), std::string::npos);
  const std::string libm = "/lib/x86_64-linux-gnu/libm.so.6";
  if (fs::exists(libm)) {
    EXPECT_NE(message(libm).find("no entry point"), std::string::npos) << message(libm);
  }
  EXPECT_NE(message(MONOTAG_WRONG_ABI_PLUGIN).find("ABI version 2"), std::string::npos)
      << message(MONOTAG_WRONG_ABI_PLUGIN);
  EXPECT_THROW(CreateMarkerDetector("ouija", nlohmann::json::object()), ConfigError);
  EXPECT_THROW(CreateMarkerDetector("aruco", {{"dictionary", "DICT_9X9_1"}}), ConfigError);
  EXPECT_THROW(CreateMarkerDetector("aruco", {{"corner_refinment", "none"}}), ConfigError);
  EXPECT_THROW(CreateMarkerDetector("aruco", {{"mode", "turbo"}}), ConfigError);
  EXPECT_THROW(CreateMarkerDetector("aruco", {{"mode", "fast"}, {"corner_refinement", "subpix"}}), ConfigError);
  EXPECT_THROW(CreateMarkerDetector("aruco", {{"mode", "fast"}, {"fast_threshold_window", 4}}), ConfigError);
  EXPECT_THROW(CreateMarkerDetector("aruco", {{"mode", "fast"}, {"fast_segmentation_width", 10}}), ConfigError);
  EXPECT_THROW(CreateMarkerDetector("apriltag", {{"family", "tag99h1"}}), ConfigError);
}

}  // namespace
}  // namespace monotag
