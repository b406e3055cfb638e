// How far OpenCV's aruco corners lie from ground truth, per corner-refinement mode and
// marker size in px, on the `marker_sizes` synthetic scenario (exact ground truth).
// Usage: opencv_corner_accuracy [--camera pinhole|fisheye] [--frames N]
// Prints a markdown table for benchmarks/RESULTS.md.

#include <opencv2/aruco.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "monotag/frontend/marker_dictionary.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace {

using monotag::synth::MarkerTruth;

struct Bin {
  std::vector<double> error_px;
  std::vector<double> outward_px;
  std::vector<double> dx_px, dy_px;
  int expected = 0;
  int detected = 0;
};

const double kBinEdges[] = {10, 20, 30, 45, 70, 110, 1e9};
constexpr int kBins = 6;

int BinOf(double side_px) {
  for (int b = 0; b < kBins; ++b)
    if (side_px < kBinEdges[b + 1]) return side_px >= kBinEdges[b] ? b : -1;
  return -1;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / v.size();
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  std::string camera_model = "pinhole";
  int frames = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--camera")) camera_model = argv[i + 1];
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
  }
  monotag::synth::Scene scene = monotag::synth::MakeScenario("marker_sizes", 1);
  scene.camera.model = camera_model;
  if (camera_model == "fisheye") scene.camera.hfov_deg = 117.0;
  if (frames > 0) scene.frames = frames;
  const monotag::synth::Renderer renderer(scene, 2);
  const monotag::Camera& camera = renderer.camera();

  const std::vector<std::pair<std::string, int>> modes = {
      {"none", cv::aruco::CORNER_REFINE_NONE},
      {"subpix", cv::aruco::CORNER_REFINE_SUBPIX},
      {"contour", cv::aruco::CORNER_REFINE_CONTOUR},
      {"apriltag", cv::aruco::CORNER_REFINE_APRILTAG}};
  auto dictionary = cv::aruco::getPredefinedDictionary(*monotag::OpenCvDictionaryId(scene.dictionary));
  std::map<std::string, std::vector<Bin>> results;
  for (const auto& mode : modes) results[mode.first].resize(kBins);

  for (int frame = 0; frame < scene.frames; ++frame) {
    const monotag::Image image = renderer.Render(frame);
    const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()));
    const monotag::Rigid3d camera_from_world = renderer.Truth(frame).world_from_camera.Inverse();
    std::map<int, std::vector<Eigen::Vector2d>> truth;
    std::map<int, double> side_px;
    for (const MarkerTruth& m : renderer.Markers(frame)) {
      std::vector<Eigen::Vector2d> corners;
      for (const auto& c : m.corners_world_m) {
        const auto p = camera.Project(camera_from_world * c);
        if (!p || !camera.IsInImage(*p, 3.0)) break;
        corners.push_back(*p);
      }
      if (corners.size() != 4) continue;
      double side = 1e9;
      for (int k = 0; k < 4; ++k) side = std::min(side, (corners[k] - corners[(k + 1) % 4]).norm());
      truth[m.id] = corners;
      side_px[m.id] = side;
    }
    for (const auto& mode : modes) {
      auto params = cv::aruco::DetectorParameters::create();
      params->cornerRefinementMethod = mode.second;
      params->perspectiveRemovePixelPerCell = 8;
      params->perspectiveRemoveIgnoredMarginPerCell = 0.25;
      std::vector<std::vector<cv::Point2f>> corners;
      std::vector<int> ids;
      cv::aruco::detectMarkers(mat, dictionary, corners, ids, params);
      for (const auto& [id, gt] : truth) {
        const int bin = BinOf(side_px[id]);
        if (bin < 0) continue;
        Bin& b = results[mode.first][bin];
        ++b.expected;
        const auto it = std::find(ids.begin(), ids.end(), id);
        if (it == ids.end()) continue;
        ++b.detected;
        const auto& det = corners[it - ids.begin()];
        const Eigen::Vector2d centre = 0.25 * (gt[0] + gt[1] + gt[2] + gt[3]);
        for (int k = 0; k < 4; ++k) {
          const Eigen::Vector2d error(det[k].x - gt[k].x(), det[k].y - gt[k].y());
          b.error_px.push_back(error.norm());
          b.outward_px.push_back(error.dot((gt[k] - centre).normalized()));
          b.dx_px.push_back(error.x());
          b.dy_px.push_back(error.y());
        }
      }
    }
  }

  std::printf("Camera %s %dx%d, %d frames of marker_sizes (DICT_4X4_50, 30 and 48 mm markers)\n\n",
              camera_model.c_str(), camera.width(), camera.height(), scene.frames);
  std::printf("| refinement | side px | markers | detected | mean err px | outward bias px | mean dx, dy px | p95 err px |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const auto& mode : modes) {
    for (int b = 0; b < kBins; ++b) {
      const Bin& bin = results[mode.first][b];
      if (bin.expected == 0) continue;
      char range[32];
      if (kBinEdges[b + 1] > 1e8)
        std::snprintf(range, sizeof(range), ">= %.0f", kBinEdges[b]);
      else
        std::snprintf(range, sizeof(range), "%.0f-%.0f", kBinEdges[b], kBinEdges[b + 1]);
      std::printf("| %s | %s | %d | %.1f %% | %.3f | %+.3f | %+.2f, %+.2f | %.3f |\n", mode.first.c_str(), range,
                  bin.expected, 100.0 * bin.detected / bin.expected, Mean(bin.error_px), Mean(bin.outward_px),
                  Mean(bin.dx_px), Mean(bin.dy_px), Percentile(bin.error_px, 0.95));
    }
  }
  return 0;
}
