#include "monotag/output/run_output.h"

#include <sys/resource.h>

#include <cstdio>
#include <filesystem>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/trajectory.h"
#include "monotag/core/version.h"
#include "monotag/frontend/calibration_io.h"

namespace monotag {
namespace {

std::string Dump(const nlohmann::json& json) { return json.dump(2) + "\n"; }

// A marker's four corners in the world, [[x, y, z], ...], in the canonical corner order.
nlohmann::json CornersWorldJson(const Rigid3d& world_from_marker, double side_m) {
  nlohmann::json corners = nlohmann::json::array();
  for (const Eigen::Vector3d& c : MarkerCornersInMarker(side_m)) {
    const Eigen::Vector3d w = world_from_marker * c;
    corners.push_back({w.x(), w.y(), w.z()});
  }
  return corners;
}

}  // namespace

RunOutput::RunOutput(const std::string& out, bool force, const std::vector<std::string>& inputs)
    : staged_(out, force, inputs) {}

void RunOutput::WriteEffectiveConfig(const nlohmann::json& config) {
  nlohmann::json json = config;
  json["built_by"] = BuiltByJson();
  WriteFileAtomically(path() + "/effective_config.json", Dump(json));
}

void RunOutput::WriteFrames(const FrameLog& log) {
  std::string text;
  for (const FrameRecord& record : log.records()) text += FrameRecordToJson(record).dump() + "\n";
  WriteFileAtomically(path() + "/frames.jsonl", text);
}

void RunOutput::WriteTrajectories(const FrameLog& log, const std::vector<PublishedMap>& maps) {
  std::filesystem::create_directories(path() + "/maps");
  for (const PublishedMap& map : maps) {
    if (!map.published) continue;
    Trajectory trajectory;
    for (const FrameRecord& r : log.records())
      if (r.camera.valid && r.camera.map_id == map.map_id) trajectory.push_back({r.timestamp_ns, r.camera.world_from_camera});
    WriteTumTrajectory(path() + "/maps/" + map.map_id + ".tum", trajectory);
    // Each constellation in the same map's world: maps/<map>.<name>.tum.
    const size_t constellations = log.empty() ? 0 : log.records().front().wrists.size();
    for (size_t c = 0; c < constellations; ++c) {
      Trajectory body;
      for (const FrameRecord& r : log.records())
        if (r.camera.valid && r.camera.map_id == map.map_id && r.wrists[c].in_world)
          body.push_back({r.timestamp_ns, r.wrists[c].world_from_body});
      WriteTumTrajectory(path() + "/maps/" + map.map_id + "." + log.records().front().wrists[c].measured.name + ".tum",
                         body);
    }
  }
}

void RunOutput::WriteMarkerMap(const std::vector<PublishedMap>& maps) {
  WriteFileAtomically(path() + "/marker_map.json", Dump(MarkerMapJson(maps)));
}

void RunOutput::WriteEvents(const std::vector<MapEvent>& events) {
  std::string text;
  for (const MapEvent& e : events) text += EventToJson(e).dump() + "\n";
  WriteFileAtomically(path() + "/events.jsonl", text);
}

void RunOutput::WriteCamera(const Camera& camera) { WriteCalibrationYaml(path() + "/camera.yaml", camera); }

void RunOutput::WritePoseFeatures(const std::vector<TrackedFrame>& frames) {
  std::string text;
  char number[32];
  for (const TrackedFrame& t : frames) {
    if (t.pose_keypoints_px.empty()) continue;
    text += "{\"frame\":" + std::to_string(t.frame) + ",\"keypoints_px\":[";
    for (size_t i = 0; i < t.pose_keypoints_px.size(); ++i) {
      std::snprintf(number, sizeof(number), "%s[%.1f,%.1f]", i ? "," : "", t.pose_keypoints_px[i].x(),
                    t.pose_keypoints_px[i].y());
      text += number;
    }
    text += "]}\n";
  }
  WriteFileAtomically(path() + "/pose_features.jsonl", text);
}

void RunOutput::WriteSummary(const nlohmann::json& summary) {
  // The process's peak resident memory so far (the run is done but for these writes): like
  // the timings, measured, not part of the run's results.
  nlohmann::json with_memory = summary;
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0) with_memory["peak_rss_mb"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
  WriteFileAtomically(path() + "/summary.json", Dump(with_memory));
}

nlohmann::json BuiltByJson() { return {{"version", Version()}, {"revision", GitRevision()}}; }

nlohmann::json EventToJson(const MapEvent& e) {
  const bool at_frame = e.frame >= 0;
  return {{"schema", "monotag.event/1"},
          {"type", EventTypeName(e.type)},
          {"committed", true},
          {"frame", at_frame ? nlohmann::json(e.frame) : nlohmann::json()},
          {"timestamp_s", at_frame ? nlohmann::json(NsToSeconds(e.timestamp_ns)) : nlohmann::json()},
          {"map_id", e.map_id.empty() ? nlohmann::json() : nlohmann::json(e.map_id)},
          {"detail", e.detail}};
}

nlohmann::json MarkerMapJson(const std::vector<PublishedMap>& maps) {
  nlohmann::json json = {{"schema", "monotag.marker_map/1"}, {"maps", nlohmann::json::array()}};
  for (const PublishedMap& map : maps) {
    nlohmann::json markers = nlohmann::json::array();
    for (const PublishedMarker& m : map.markers) {
      // A candidate's pose is not known yet: null.
      nlohmann::json marker = {
          {"id", m.id},
          {"side_m", m.side_m},
          {"state", m.registered ? "registered" : m.side_contradicted ? "side_contradicted" : "candidate"},
          {"world_from_marker", m.registered ? PoseToJson(m.world_from_marker) : nlohmann::json()},
          {"corners_world_m", m.registered ? CornersWorldJson(m.world_from_marker, m.side_m) : nlohmann::json()},
          {"observations", m.observations}};
      if (m.side_contradicted) marker["measured_side_m"] = m.measured_side_m;
      markers.push_back(marker);
    }
    json["maps"].push_back({{"map_id", map.map_id},
                            {"metric", map.metric},
                            {"root_marker", map.root_marker < 0 ? nlohmann::json() : nlohmann::json(map.root_marker)},
                            {"observations_of", map.observations_of},
                            {"markers", markers}});
  }
  return json;
}

}  // namespace monotag
