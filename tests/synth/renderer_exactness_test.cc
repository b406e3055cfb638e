// The renderer's ground truth is exact: marker edges in the image lie where the true
// marker projects through the true pose and camera model, for pinhole and fisheye.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/aruco.hpp>

#include "monotag/frontend/marker_dictionary.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace monotag::synth {
namespace {

double Bilinear(const Image& image, const Eigen::Vector2d& p) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y()));
  const double ax = p.x() - x0, ay = p.y() - y0;
  auto at = [&](int x, int y) {
    x = std::clamp(x, 0, image.width - 1);
    y = std::clamp(y, 0, image.height - 1);
    return static_cast<double>(image.at(x, y));
  };
  return (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x0 + 1, y0)) +
         ay * ((1 - ax) * at(x0, y0 + 1) + ax * at(x0 + 1, y0 + 1));
}

struct VisibleMarker {
  int id;
  std::vector<Eigen::Vector2d> corners_px;
  double min_side_px;
};

struct ExactnessResult {
  std::vector<double> edge_errors_px;
  int markers_tested = 0;
  int markers_detected = 0;
};

ExactnessResult MeasureScene(const Scene& scene, int frame_step) {
  const Renderer renderer(scene, 2);
  const Camera& camera = renderer.camera();
  ExactnessResult result;
  auto dictionary = cv::aruco::getPredefinedDictionary(*OpenCvDictionaryId(scene.dictionary));
  auto params = cv::aruco::DetectorParameters::create();
  params->perspectiveRemovePixelPerCell = 8;
  params->perspectiveRemoveIgnoredMarginPerCell = 0.25;

  for (int frame = 0; frame < scene.frames; frame += frame_step) {
    const Image image = renderer.Render(frame);
    const Rigid3d camera_from_world = renderer.Truth(frame).world_from_camera.Inverse();
    std::vector<VisibleMarker> visible;
    for (const MarkerTruth& marker : renderer.Markers(frame)) {
      std::vector<Eigen::Vector2d> corners;
      for (const auto& c : marker.corners_world_m) {
        const auto pixel = camera.Project(camera_from_world * c);
        if (!pixel || !camera.IsInImage(*pixel, 4.0)) break;
        corners.push_back(*pixel);
      }
      if (corners.size() != 4) continue;
      double min_side = 1e9;
      for (int k = 0; k < 4; ++k) min_side = std::min(min_side, (corners[k] - corners[(k + 1) % 4]).norm());
      if (min_side < 20.0) continue;

      const Eigen::Vector2d centre = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
      bool unoccluded = true;
      std::vector<double> errors;
      for (int k = 0; k < 4 && unoccluded; ++k) {
        const Eigen::Vector3d a = camera_from_world * marker.corners_world_m[k];
        const Eigen::Vector3d b = camera_from_world * marker.corners_world_m[(k + 1) % 4];
        for (double s = 0.2; s <= 0.801; s += 0.05) {
          const Eigen::Vector2d p = *camera.Project(a + s * (b - a));
          const Eigen::Vector2d tangent =
              (*camera.Project(a + (s + 0.01) * (b - a)) - *camera.Project(a + (s - 0.01) * (b - a))).normalized();
          Eigen::Vector2d normal(-tangent.y(), tangent.x());
          if ((p - centre).dot(normal) < 0) normal = -normal;  // pointing out of the marker
          if (renderer.Probe(frame, p - 1.5 * normal).marker_id != marker.id ||
              renderer.Probe(frame, p + 1.5 * normal).marker_id != marker.id) {
            unoccluded = false;
            break;
          }
          auto mean = [&](double from, double to) {
            double sum = 0;
            int n = 0;
            for (double t = from; t <= to + 1e-9; t += 0.1, ++n) sum += Bilinear(image, p + t * normal);
            return sum / n;
          };
          const double level = 0.5 * (mean(-1.6, -1.2) + mean(1.2, 1.6));
          double previous = Bilinear(image, p - 1.2 * normal);
          for (double t = -1.15; t <= 1.2; t += 0.05) {
            const double current = Bilinear(image, p + t * normal);
            if ((previous - level) * (current - level) <= 0 && current != previous) {
              errors.push_back(t - 0.05 + 0.05 * (level - previous) / (current - previous));
              break;
            }
            previous = current;
          }
        }
      }
      if (!unoccluded) continue;
      visible.push_back({marker.id, corners, min_side});
      result.edge_errors_px.insert(result.edge_errors_px.end(), errors.begin(), errors.end());
    }

    const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()));
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(mat, dictionary, corners, ids, params);
    for (const VisibleMarker& m : visible) {
      ++result.markers_tested;
      if (std::find(ids.begin(), ids.end(), m.id) != ids.end()) ++result.markers_detected;
    }
  }
  return result;
}

double Rms(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x * x;
  return v.empty() ? 0.0 : std::sqrt(sum / v.size());
}

void ExpectExact(const Scene& scene, int frame_step) {
  const ExactnessResult result = MeasureScene(scene, frame_step);
  ASSERT_GE(result.markers_tested, 10) << "too few visible markers to test";
  const double rms = Rms(result.edge_errors_px);
  std::printf("[%s %s] markers %d, edge samples %zu, edge RMS %.4f px, detected %d/%d\n", scene.name.c_str(),
              scene.camera.model.c_str(), result.markers_tested, result.edge_errors_px.size(), rms,
              result.markers_detected, result.markers_tested);
  EXPECT_LE(rms, 0.2);
  EXPECT_GE(result.markers_detected, 0.95 * result.markers_tested);
}

TEST(RendererExactness, PinholeMarkerEdgesAreWhereTheyProject) {
  ExpectExact(MakeScenario("marker_sizes", 1), 16);
}

TEST(RendererExactness, FisheyeMarkerEdgesAreWhereTheyProject) {
  Scene scene = MakeScenario("marker_sizes", 2);
  scene.camera.model = "fisheye";
  scene.camera.hfov_deg = 117.0;
  ExpectExact(scene, 5);  // markers look smaller through the wide lens: sample more frames
}

TEST(RendererExactness, RadTanDeskLoopMarkerEdges) {
  Scene scene = MakeScenario("desk_loop", 3);
  scene.camera.model = "radtan";
  ExpectExact(scene, 30);
}

}  // namespace
}  // namespace monotag::synth
