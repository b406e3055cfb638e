// Detector plugins: time per frame, recall against exact ground truth, and the cost of
// admission, on frames of the `marker_sizes` scenario rendered at a given resolution.
// Usage: detector_benchmark [--resolution 1920x1080] [--frames 24]
// Prints a markdown table for benchmarks/RESULTS.md.

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

#include "monotag/core/stopwatch.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/plugins/detector_registry.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace {


struct Setting {
  std::string label;
  std::string detector;
  nlohmann::json config;
};

}  // namespace

int main(int argc, char** argv) {
  int width = 640, height = 480, frames = 24;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--resolution")) std::sscanf(argv[i + 1], "%dx%d", &width, &height);
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
  }
  monotag::synth::Scene scene = monotag::synth::MakeScenario("marker_sizes", 1);
  scene.dictionary = "DICT_APRILTAG_36h11";  // both plugins read it
  scene.camera.width = width;
  scene.camera.height = height;
  const monotag::synth::Renderer renderer(scene, 2);
  const monotag::Camera& camera = renderer.camera();
  std::vector<monotag::Image> images;
  std::vector<std::map<int, std::array<Eigen::Vector2d, 4>>> visible;  // markers >= 15 px fully in view
  const int step = std::max(1, scene.frames / frames);
  for (int f = 0; f < scene.frames && static_cast<int>(images.size()) < frames; f += step) {
    images.push_back(renderer.Render(f));
    const monotag::Rigid3d camera_from_world = renderer.Truth(f).world_from_camera.Inverse();
    std::map<int, std::array<Eigen::Vector2d, 4>> ids;
    for (const auto& m : renderer.Markers(f)) {
      std::vector<Eigen::Vector2d> px;
      for (const auto& c : m.corners_world_m) {
        const auto p = camera.Project(camera_from_world * c);
        if (p && camera.IsInImage(*p, 3.0)) px.push_back(*p);
      }
      if (px.size() != 4) continue;
      double side = 1e9;
      for (int k = 0; k < 4; ++k) side = std::min(side, (px[k] - px[(k + 1) % 4]).norm());
      if (side >= 15.0) ids[m.id] = {px[0], px[1], px[2], px[3]};  // what a detector should find
    }
    visible.push_back(ids);
  }

  const std::vector<Setting> settings = {
      {"aruco default (edge_fit)", "aruco", {{"dictionary", "DICT_APRILTAG_36h11"}}},
      {"aruco fast (reduced-image quads, edge_fit)", "aruco", {{"dictionary", "DICT_APRILTAG_36h11"}, {"mode", "fast"}}},
      {"aruco ArUco3 (OpenCV, edge_fit)", "aruco", {{"dictionary", "DICT_APRILTAG_36h11"}, {"mode", "aruco3"}}},
      {"aruco ArUco3, downscaled (ratio 0.02, canonical 16 px)", "aruco", {{"dictionary", "DICT_APRILTAG_36h11"}, {"mode", "aruco3"}, {"min_marker_length_ratio_original_img", 0.02}, {"min_side_length_canonical_img", 16}}},
      {"aruco none", "aruco", {{"dictionary", "DICT_APRILTAG_36h11"}, {"corner_refinement", "none"}}},
      {"aruco one threshold window (7 px)", "aruco", {{"dictionary", "DICT_APRILTAG_36h11"}, {"adaptive_thresh_win_size_min", 7}, {"adaptive_thresh_win_size_max", 7}}},
      {"apriltag default (decimate 1, edge_fit)", "apriltag", {{"family", "tag36h11"}}},
      {"apriltag fast (decimate 2)", "apriltag", {{"family", "tag36h11"}, {"quad_decimate", 2.0}}},
  };
  std::printf("%dx%d, %zu frames of marker_sizes (tag36h11), markers >= 15 px fully in view: ", width, height,
              images.size());
  int total_visible = 0;
  for (const auto& v : visible) total_visible += static_cast<int>(v.size());
  std::printf("%d\n\n", total_visible);
  std::printf("| setting | detect ms/frame | recall | false ids | corner RMS px | admission ms/frame | admission / detection |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Setting& s : settings) {
    auto detector = monotag::CreateMarkerDetector(s.detector, s.config);
    int found = 0, false_ids = 0, corners = 0;
    double squared_error = 0.0;
    double detect_s = 0.0, admit_s = 0.0;
    for (int repeat = 0; repeat < 2; ++repeat) {  // first pass warms caches, second is timed
      found = false_ids = corners = 0;
      squared_error = 0.0;
      detect_s = admit_s = 0.0;
      for (size_t i = 0; i < images.size(); ++i) {
        monotag::Stopwatch watch;
        const auto detections = detector->Detect(images[i]);
        detect_s += watch.Seconds();
        watch = monotag::Stopwatch();
        for (const auto& d : detections) {
          const auto admitted = monotag::AdmitMarker(d, 0.048, camera, images[i], {});
          (void)admitted;
        }
        admit_s += watch.Seconds();
        for (const auto& d : detections) {
          if (visible[i].count(d.id)) {
            ++found;
            for (int k = 0; k < 4; ++k, ++corners) squared_error += (d.corners_px[k] - visible[i].at(d.id)[k]).squaredNorm();
          } else if (d.id > 5) ++false_ids;  // the scene holds ids 0..5 only
        }
      }
    }
    const double n = static_cast<double>(images.size());
    std::printf("| %s | %.2f | %.1f %% | %d | %.3f | %.3f | %.1f %% |\n", s.label.c_str(), 1000 * detect_s / n,
                100.0 * found / std::max(1, total_visible), false_ids, std::sqrt(squared_error / std::max(1, corners)),
                1000 * admit_s / n, 100.0 * admit_s / detect_s);
  }
  return 0;
}
