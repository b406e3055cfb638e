#include "replay_drawing.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "monotag/core/json_geometry.h"

namespace monotag::cli {
namespace {

const cv::Scalar kAccepted(60, 200, 60), kAmbiguous(0, 215, 255), kAssist(230, 200, 0), kRejected(40, 40, 230),
    kWrist(200, 60, 220), kUndeclared(150, 150, 150), kFeature(255, 170, 60);

cv::Scalar MarkerColour(const nlohmann::json& m) {
  const std::string role = m.value("role", "");
  if (role == "wrist") return kWrist;
  if (role == "undeclared") return kUndeclared;
  const std::string ambiguity = m.value("ambiguity", "");
  if (ambiguity == "assist-only") return kAssist;
  if (!m.value("accepted", false)) return kRejected;
  return ambiguity == "unresolved" ? kAmbiguous : kAccepted;
}

cv::Point Fixed(const Eigen::Vector2d& p) { return cv::Point(cvRound(p.x() * 16), cvRound(p.y() * 16)); }

// x red, y green, z blue, `length` metres long, drawn where all four points project.
void DrawAxes(const Camera& camera, const Rigid3d& camera_from_object, double length, cv::Mat* canvas) {
  const auto origin = camera.Project(camera_from_object.translation);
  if (!origin) return;
  const cv::Scalar colours[3] = {cv::Scalar(40, 40, 230), cv::Scalar(60, 200, 60), cv::Scalar(230, 80, 40)};
  for (int axis = 0; axis < 3; ++axis) {
    const auto tip = camera.Project(camera_from_object * (length * Eigen::Vector3d::Unit(axis)));
    if (tip) cv::line(*canvas, Fixed(*origin), Fixed(*tip), colours[axis], 2, cv::LINE_AA, 4);
  }
}

void Banner(const nlohmann::json& record, cv::Mat* canvas) {
  const nlohmann::json& c = record["camera"];
  const bool valid = c.value("valid", false);
  char text[256];
  std::snprintf(text, sizeof(text), "frame %lld  %.3f s  %s  %s  %s  %s", static_cast<long long>(record.value("frame", 0)),
                record.value("timestamp_s", 0.0), valid ? "VALID" : "INVALID",
                valid ? c.value("source", "").c_str() : c.value("reason", "").c_str(),
                c["map_id"].is_string() ? c["map_id"].get<std::string>().c_str() : "no map",
                c.value("metric_state", "").c_str());
  cv::rectangle(*canvas, cv::Rect(0, 0, canvas->cols, 22), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(*canvas, text, cv::Point(6, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              valid ? cv::Scalar(120, 255, 120) : cv::Scalar(120, 120, 255), 1, cv::LINE_AA);
}

}  // namespace

void DrawReplayFrame(const nlohmann::json& record, const std::vector<Eigen::Vector2f>& keypoints,
                     const std::vector<ReplayAnchor>& anchors, const Camera& camera, cv::Mat* canvas) {
  for (const Eigen::Vector2f& k : keypoints) cv::circle(*canvas, Fixed(k.cast<double>()), 2 * 16, kFeature, 1, cv::LINE_AA, 4);
  for (const nlohmann::json& m : record["markers"]) {
    std::vector<cv::Point> polygon;
    for (const auto& c : m["corners_px"]) polygon.push_back(Fixed({c[0].get<double>(), c[1].get<double>()}));
    const cv::Scalar colour = MarkerColour(m);
    cv::polylines(*canvas, polygon, true, colour, 2, cv::LINE_AA, 4);
    std::string label = std::to_string(m.value("id", -1));
    if (!m.value("accepted", false) && m.value("role", "") != "wrist") label += " " + m.value("reason", "");
    cv::putText(*canvas, label, cv::Point(polygon[0].x / 16, polygon[0].y / 16 - 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                colour, 1, cv::LINE_AA);
  }
  const nlohmann::json& c = record["camera"];
  if (c.value("valid", false) && c["world_from_camera"].is_object()) {
    const Rigid3d camera_from_world = PoseFromJson(c["world_from_camera"], "replay").Inverse();
    for (const ReplayAnchor& a : anchors) DrawAxes(camera, camera_from_world * a.world_from_marker, a.side_m, canvas);
  }
  const nlohmann::json wrists = record.value("wrists", nlohmann::json::object());
  for (const auto& [name, wrist] : wrists.items()) {
    if (!wrist.value("valid", false) || !wrist["camera_from_body"].is_object()) continue;
    DrawAxes(camera, PoseFromJson(wrist["camera_from_body"], "replay"), 0.04, canvas);
  }
  Banner(record, canvas);
}

}  // namespace monotag::cli
