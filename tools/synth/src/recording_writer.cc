#include "monotag/synth/recording_writer.h"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/staged_directory.h"
#include "monotag/core/stopwatch.h"
#include "monotag/core/trajectory.h"
#include "monotag/frontend/calibration_io.h"
#include "monotag/synth/motion.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scene_json.h"

namespace monotag::synth {
namespace fs = std::filesystem;
namespace {

using nlohmann::json;

json CornersJson(const std::vector<Eigen::Vector3d>& corners) {
  json j = json::array();
  for (const auto& c : corners) j.push_back({c.x(), c.y(), c.z()});
  return j;
}

std::string Dump(const json& j) { return j.dump(2) + "\n"; }

// The body's pose at `hz` over the scene's duration, stamped on the odometry clock.
void WriteOdometry(const Scene& scene, double hz, const fs::path& root) {
  const CameraMotion motion(scene.camera_path, scene.jitter);
  const Rigid3d camera_from_body = CameraFromOdometryBody();
  // Samples on the device's own clock (0, 1/hz, ...) until one past the last image, as a
  // device that runs before and after the camera gives them.
  const double last_s = (scene.frames - 1) / scene.fps + kOdometryClockOffsetS;
  Trajectory odometry;
  for (int64_t i = 0; (i - 1) / hz <= last_s + 1e-9; ++i) {
    const double clock_s = i / hz;
    odometry.push_back(
        {SecondsToNs(clock_s), motion.WorldFromCamera(clock_s - kOdometryClockOffsetS) * camera_from_body});
  }
  WriteTumTrajectory((root / "gt" / "odometry.tum").string(), odometry);
  const nlohmann::json description = {{"rate_hz", hz},
                                      {"camera_from_body", PoseToJson(camera_from_body)},
                                      {"time_offset_s", kOdometryClockOffsetS},
                                      {"about", "world_from_body of a device fixed to the camera; its clock runs "
                                                "time_offset_s ahead of the images'"}};
  WriteFileAtomically((root / "gt" / "odometry.json").string(), description.dump(2) + "\n");
}

}  // namespace

Rigid3d CameraFromOdometryBody() {
  Eigen::Matrix3d rotation;  // body x forward -> camera z, body y left -> camera -x, body z up -> camera -y
  rotation << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return Rigid3d(Eigen::Quaterniond(rotation), Eigen::Vector3d(0.0, -0.02, -0.04));
}

WriteStats WriteSyntheticRecording(const Scene& scene, const std::string& out_path,
                                   const WriteOptions& options) {
  ValidateScene(scene);
  const Stopwatch total;
  const Renderer renderer(scene, options.num_threads);
  StagedDirectory staged(out_path, options.force);
  const fs::path root(staged.path());
  fs::create_directories(root / "images");
  fs::create_directories(root / "gt");

  // Metadata first: a partial folder left by an interruption is still self-describing.
  WriteFileAtomically((root / "scene.json").string(), Dump(SceneToJson(scene)));
  WriteCalibrationYaml((root / "camera.yaml").string(), renderer.camera());
  json manifest = {{"schema", "monotag.recording/1"}, {"video", "images/"},
                   {"timestamps", "timestamps.txt"},  {"camera", "camera.yaml"},
                   {"markers", "markers.json"},       {"fps", scene.fps},
                   {"synthetic", {{"scene", "scene.json"}, {"name", scene.name}, {"seed", scene.seed}}}};
  WriteFileAtomically((root / "recording.json").string(), Dump(manifest));

  // Marker configuration as a user would write it, and the constellation layouts.
  json anchors = json::array();
  for (const MarkerSpec& m : scene.markers) anchors.push_back({{"ids", {m.id}}, {"side_m", m.side_m}});
  json constellations = json::array();
  if (!scene.constellations.empty()) fs::create_directories(root / "constellations");
  for (const ConstellationSpec& c : scene.constellations) {
    json ids = json::array();
    json layout = {{"schema", "monotag.constellation/1"}, {"name", c.name},
                   {"dictionary", scene.dictionary}, {"markers", json::array()}};
    for (const MarkerSpec& m : c.markers) {
      ids.push_back(m.id);
      std::vector<Eigen::Vector3d> corners;
      for (const auto& corner : MarkerCornersInMarkerFrame(m.side_m)) corners.push_back(m.parent_from_marker * corner);
      layout["markers"].push_back({{"id", m.id}, {"side_m", m.side_m},
                                   {"body_from_marker", PoseToJson(m.parent_from_marker)},
                                   {"corners_body_m", CornersJson(corners)}});
    }
    const std::string layout_file = "constellations/" + c.name + ".json";
    WriteFileAtomically((root / layout_file).string(), Dump(layout));
    constellations.push_back({{"name", c.name}, {"ids", ids}, {"layout", layout_file}});
  }
  WriteFileAtomically((root / "markers.json").string(),
                      Dump({{"schema", "monotag.markers/1"}, {"dictionary", scene.dictionary},
                            {"anchors", anchors}, {"constellations", constellations}}));

  json gt_markers = {{"dictionary", scene.dictionary}, {"markers", json::array()}};
  for (const MarkerTruth& m : renderer.Markers(0)) {
    if (m.constellation >= 0) continue;
    gt_markers["markers"].push_back({{"id", m.id}, {"side_m", m.side_m},
                                     {"world_from_marker", PoseToJson(m.world_from_marker)},
                                     {"corners_world_m", CornersJson(m.corners_world_m)}});
  }
  WriteFileAtomically((root / "gt" / "markers.json").string(), Dump(gt_markers));

  Trajectory camera_truth;
  std::vector<Trajectory> body_truth(scene.constellations.size());
  std::string timestamps;
  WriteStats stats;
  const std::vector<int> png_options = {cv::IMWRITE_PNG_COMPRESSION, 1};
  for (int frame = 0; frame < scene.frames; ++frame) {
    Image image;
    {
      ScopedTimer timer(&stats.render_seconds);
      image = renderer.Render(frame);
    }
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", frame);
    const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()));
    const std::string path = (root / "images" / name).string();
    if (!cv::imwrite(path, mat, png_options)) throw IoError("cannot write image '" + path + "'");

    const FrameTruth truth = renderer.Truth(frame);
    camera_truth.push_back({truth.timestamp_ns, truth.world_from_camera});
    for (size_t c = 0; c < body_truth.size(); ++c)
      body_truth[c].push_back({truth.timestamp_ns, truth.world_from_body[c]});
    char line[64];
    std::snprintf(line, sizeof(line), "%d %.9f\n", frame, NsToSeconds(truth.timestamp_ns));
    timestamps += line;
    if (options.progress) options.progress(frame + 1, scene.frames);
  }
  WriteFileAtomically((root / "timestamps.txt").string(), timestamps);
  WriteTumTrajectory((root / "gt" / "camera.tum").string(), camera_truth);
  for (size_t c = 0; c < body_truth.size(); ++c)
    WriteTumTrajectory((root / "gt" / (scene.constellations[c].name + ".tum")).string(), body_truth[c]);
  if (options.odometry_hz > 0.0) WriteOdometry(scene, options.odometry_hz, root);
  staged.Commit();
  stats.frames = scene.frames;
  stats.total_seconds = total.Seconds();
  return stats;
}

}  // namespace monotag::synth
