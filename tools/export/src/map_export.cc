#include "monotag/export/map_export.h"

#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <map>
#include <vector>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"

namespace monotag {
namespace {

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof(buffer), format, args);
  va_end(args);
  return buffer;
}

// "MODEL p0 p1 ..." in COLMAP's order, principal point moved to COLMAP's pixel convention.
std::string ColmapCamera(const Camera& camera) {
  std::vector<double> p = camera.params();
  p[2] += 0.5;
  p[3] += 0.5;
  std::string model;
  switch (camera.model()) {
    case CameraModelType::kPinhole: model = "PINHOLE"; break;
    case CameraModelType::kFisheye: model = "OPENCV_FISHEYE"; break;
    case CameraModelType::kRadTan:
      // fx fy cx cy k1 k2 p1 p2 k3: OPENCV has no k3, FULL_OPENCV adds k3..k6.
      if (p.size() > 8 && p[8] != 0.0) {
        model = "FULL_OPENCV";
        p.resize(12, 0.0);
      } else {
        model = "OPENCV";
        p.resize(8);
      }
      break;
  }
  std::string line = model + " " + std::to_string(camera.width()) + " " + std::to_string(camera.height());
  for (const double v : p) line += Format(" %.17g", v);
  return line;
}

// COLMAP's ERROR column: the point's mean reprojection error over its observations (px).
double MeanReprojectionError(const Map& map, const Camera& camera, const MapPoint& point) {
  double sum = 0.0;
  int count = 0;
  for (const auto& [k, index] : point.observations) {
    const KeyFrame& kf = map.keyframe(k);
    const auto pixel = camera.Project(kf.camera_from_world * point.position_world);
    if (!pixel) continue;
    sum += (*pixel - kf.keypoints[index].pixel).norm();
    ++count;
  }
  return count > 0 ? sum / count : 0.0;
}

}  // namespace

void WriteColmapModel(const Map& map, const Camera& camera, const std::string& folder) {
  std::filesystem::create_directories(folder);
  WriteFileAtomically(folder + "/cameras.txt",
                      "# Camera list with one line of data per camera:\n"
                      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n1 " + ColmapCamera(camera) + "\n");
  // COLMAP ids start at 1; a point's track names each image's position in its POINTS2D list.
  std::map<MapPointId, std::string> tracks;
  std::string images =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  for (const auto& [id, kf] : map.keyframes()) {
    const long long image_id = id.value() + 1;
    const Eigen::Quaterniond& q = kf.camera_from_world.rotation;
    const Eigen::Vector3d& t = kf.camera_from_world.translation;
    const long long frame = kf.frame.valid() ? kf.frame.value() : id.value();
    images += Format("%lld %.17g %.17g %.17g %.17g %.17g %.17g %.17g 1 %06lld.png\n", image_id, q.w(), q.x(), q.y(),
                     q.z(), t.x(), t.y(), t.z(), frame);
    std::string points;
    int index = 0;
    for (size_t i = 0; i < kf.keypoints.size(); ++i) {
      const MapPointId p = kf.point_of_keypoint[i];
      if (!p.valid() || !map.HasMapPoint(p)) continue;
      const Eigen::Vector2d& px = kf.keypoints[i].pixel;
      points += Format("%s%.6f %.6f %lld", index ? " " : "", px.x() + 0.5, px.y() + 0.5,
                       static_cast<long long>(p.value() + 1));
      tracks[p] += Format(" %lld %d", image_id, index);
      ++index;
    }
    images += points + "\n";
  }
  WriteFileAtomically(folder + "/images.txt", images);
  std::string points =
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  for (const auto& [id, point] : map.map_points()) {
    const auto track = tracks.find(id);
    if (track == tracks.end()) continue;
    const Eigen::Vector3d& x = point.position_world;
    points += Format("%lld %.17g %.17g %.17g 128 128 128 %.6f", static_cast<long long>(id.value() + 1), x.x(), x.y(),
                     x.z(), MeanReprojectionError(map, camera, point)) +
              track->second + "\n";
  }
  WriteFileAtomically(folder + "/points3D.txt", points);
}

void WriteMapPly(const Map& map, const std::string& path) {
  std::string body;
  size_t vertices = 0;
  for (const auto& [id, point] : map.map_points()) {
    const Eigen::Vector3d& x = point.position_world;
    body += Format("%.9g %.9g %.9g 160 160 160\n", x.x(), x.y(), x.z());
    ++vertices;
  }
  for (const auto& [id, marker] : map.markers()) {
    if (!marker.registered) continue;
    const double h = marker.side_m / 2;
    // Corners in the marker's frame: OpenCV's order (top-left, top-right, bottom-right, bottom-left).
    for (const Eigen::Vector3d& corner : {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
                                         Eigen::Vector3d(-h, -h, 0)}) {
      const Eigen::Vector3d x = marker.world_from_marker * corner;
      body += Format("%.9g %.9g %.9g 230 40 40\n", x.x(), x.y(), x.z());
      ++vertices;
    }
  }
  const std::string header = "ply\nformat ascii 1.0\ncomment MonoTag map points (grey) and registered anchor corners (red)\n"
                             "element vertex " + std::to_string(vertices) +
                             "\nproperty float x\nproperty float y\nproperty float z\n"
                             "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  WriteFileAtomically(path, header + body);
}

}  // namespace monotag
