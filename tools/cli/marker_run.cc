#include "marker_run.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "frame_record.h"
#include "marker_front_end.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/logging.h"
#include "monotag/core/trajectory.h"
#include "monotag/tracker/marker_reconstruction.h"
#include "progress.h"

namespace monotag::cli {
namespace fs = std::filesystem;
namespace {

void RunMarkers(const RunArgs& args, const MarkerSetup& setup, Recording recording, StagedDirectory* staged) {
  const auto start = Clock::now();
  const RunConfig& config = setup.config;
  MarkerFrontEnd front_end(setup, staged->path() + "/observations.jsonl");
  std::vector<FrameMarkers> frames;
  std::vector<FrameRecord> records;
  std::optional<Camera> camera;
  Progress progress("markers");
  RecordingFrame frame;
  const int64_t count = recording.frames->frame_count();
  const auto [first_frame, end_frame] = ParseFrameRange(args.frames);
  while (recording.frames->Next(&frame)) {
    if (frame.index < first_frame) continue;
    if (end_frame >= 0 && frame.index >= end_frame) break;
    if (!camera) camera = recording.camera->ScaledTo(frame.image.width, frame.image.height);
    FrameMarkerResult markers_seen = front_end.Process(frame, *camera);
    FrameMarkers markers;
    markers.frame = frame.index;
    markers.timestamp_ns = frame.timestamp_ns;
    markers.markers = std::move(markers_seen.static_markers);
    FrameRecord record;
    record.frame = frame.index;
    record.timestamp_ns = frame.timestamp_ns;
    record.markers = std::move(markers_seen.records);
    frames.push_back(std::move(markers));
    records.push_back(std::move(record));
    progress.Update(static_cast<int>(frame.index + 1), static_cast<int>(end_frame >= 0 ? end_frame : count));
  }
  progress.Finish();
  if (!camera)
    throw IoError("recording '" + args.input + "' has no frames" + (args.frames.empty() ? "" : " in " + args.frames));
  const int cache_hits = front_end.cache_hits();
  if (cache_hits > 0) Log()->info("run: {} of {} frames reused from the observation cache", cache_hits, records.size());
  const double detection_s = Seconds(start);

  const auto reconstruction_start = Clock::now();
  const MarkerReconstruction result =
      ReconstructFromMarkers(*camera, frames, config.reconstruction, setup.markers.boards);
  const double reconstruction_s = Seconds(reconstruction_start);

  const auto export_start = Clock::now();
  std::string frames_jsonl;
  std::vector<Trajectory> map_trajectories(result.maps.size());
  std::map<std::string, int> invalid_reasons;
  std::vector<int> valid_per_map(result.maps.size(), 0);
  int frames_with_admitted = 0, valid = 0;
  for (size_t i = 0; i < records.size(); ++i) {
    const FramePoseResult& pose = result.frames[i];
    CameraRecord& c = records[i].camera;
    const bool admitted = std::any_of(frames[i].markers.begin(), frames[i].markers.end(),
                                      [](const AdmittedMarker& m) { return m.accepted; });
    frames_with_admitted += admitted;
    c.reason = pose.reason;
    c.map_revision = result.map_revision;
    if (pose.valid) {
      const ReconstructedMap& map = result.maps[pose.map];
      c.valid = true;
      c.world_from_camera = pose.world_from_camera;
      c.source = "marker";
      c.metric_state = "metric";
      c.map_id = map.map_id;
      c.inliers = 4 * static_cast<int>(pose.marker_ids.size());
      c.rms_px = pose.rms_px;
      int usable = 0;
      for (const AdmittedMarker& m : frames[i].markers) usable += m.accepted && map.world_from_marker.count(m.detection.id);
      // Share of the map's admitted markers that support the pose, discounted by its residual.
      c.confidence = static_cast<double>(pose.marker_ids.size()) / std::max(1, usable) *
                     std::max(0.0, 1.0 - pose.rms_px / config.reconstruction.max_frame_rms_px);
      std::map<int, std::pair<Rigid3d, double>> anchors;
      for (const auto& [id, pose] : map.world_from_marker) anchors[id] = {pose, map.side_m.at(id)};
      SetAnchorConsistency(*camera, frames[i].markers, anchors, &c);
      map_trajectories[pose.map].push_back({records[i].timestamp_ns, pose.world_from_camera});
      ++valid_per_map[pose.map];
      ++valid;
    } else {
      ++invalid_reasons[pose.reason];
    }
    frames_jsonl += FrameRecordToJson(records[i]).dump() + "\n";
  }
  const std::string out = staged->path();
  WriteFileAtomically(out + "/frames.jsonl", frames_jsonl);
  fs::create_directories(out + "/maps");
  nlohmann::json marker_map = {{"schema", "monotag.marker_map/1"}, {"maps", nlohmann::json::array()}};
  nlohmann::json summary_maps = nlohmann::json::array();
  for (size_t m = 0; m < result.maps.size(); ++m) {
    const ReconstructedMap& map = result.maps[m];
    WriteTumTrajectory(out + "/maps/" + map.map_id + ".tum", map_trajectories[m]);
    nlohmann::json markers = nlohmann::json::array();
    for (const auto& [id, pose] : map.world_from_marker) {
      const nlohmann::json corners = CornersWorldJson(pose, map.side_m.at(id));
      const auto it = map.observations.find(id);
      markers.push_back({{"id", id}, {"side_m", map.side_m.at(id)}, {"state", "registered"},
                         {"world_from_marker", PoseToJson(pose)}, {"corners_world_m", corners},
                         {"observations", it == map.observations.end() ? 0 : it->second}});
    }
    marker_map["maps"].push_back({{"map_id", map.map_id}, {"root_marker", map.root_marker}, {"markers", markers}});
    summary_maps.push_back({{"map_id", map.map_id}, {"markers", map.world_from_marker.size()},
                            {"valid_frames", valid_per_map[m]},
                            {"valid_fraction", static_cast<double>(valid_per_map[m]) / std::max<size_t>(1, records.size())}});
  }
  WriteFileAtomically(out + "/marker_map.json", Dump(marker_map));
  std::string events;
  std::map<std::string, int> event_counts;
  for (const ReconstructionEvent& e : result.events) {
    events += nlohmann::json({{"schema", "monotag.event/1"}, {"type", e.type}, {"committed", true},
                              {"frame", e.frame < 0 ? nlohmann::json() : nlohmann::json(e.frame)},
                              {"timestamp_s", e.frame < 0 ? nlohmann::json() : nlohmann::json(NsToSeconds(e.timestamp_ns))},
                              {"map_id", e.map_id.empty() ? nlohmann::json() : nlohmann::json(e.map_id)},
                              {"detail", e.detail}})
                  .dump() +
              "\n";
    ++event_counts[e.type];
  }
  WriteFileAtomically(out + "/events.jsonl", events);
  const double n = static_cast<double>(std::max<size_t>(1, records.size()));
  const nlohmann::json summary = {
      {"schema", "monotag.summary/1"},
      {"mode", "markers"},
      {"input", args.input},
      {"frames", records.size()},
      {"valid_frames", valid},
      {"valid_fraction", valid / n},
      {"valid_fraction_by_source", {{"marker", valid / n}, {"marker+orb", 0.0}, {"orb", 0.0}}},
      {"frames_with_admitted_marker", frames_with_admitted},
      {"coverage_of_marker_frames", frames_with_admitted ? static_cast<double>(valid) / frames_with_admitted : 0.0},
      {"vetoed_frames", invalid_reasons.count("subset_switch_veto") ? invalid_reasons.at("subset_switch_veto") : 0},
      {"invalid_reasons", invalid_reasons},
      {"maps", summary_maps},
      {"num_maps", result.maps.size()},
      {"observation_cache", {{"key", setup.cache_key}, {"reused_frames", cache_hits}}},
      {"events", event_counts},
      {"bundle", {{"initial_rms_px", result.bundle.initial_rms_px}, {"final_rms_px", result.bundle.final_rms_px},
                  {"iterations", result.bundle.iterations}}},
      {"timings_s", {{"detection_admission", detection_s}, {"reconstruction", reconstruction_s},
                     {"export", Seconds(export_start)}, {"total", Seconds(start)}}}};
  WriteFileAtomically(out + "/summary.json", Dump(summary));
  Log()->info("run: {} of {} frames valid ({} with an admitted marker), {} map(s), BA {:.3f} -> {:.3f} px", valid,
              records.size(), frames_with_admitted, result.maps.size(), result.bundle.initial_rms_px,
              result.bundle.final_rms_px);
}

}  // namespace

void RunMarkerMode(const RunArgs& args, RunConfig config, Recording recording) {
  const MarkerSetup setup = PrepareMarkerSetup(args, std::move(config), recording);
  StagedDirectory staged(args.out, args.force);
  WriteFileAtomically(staged.path() + "/effective_config.json", Dump(setup.config.ToJson()));
  RunMarkers(args, setup, std::move(recording), &staged);
  staged.Commit();
}

}  // namespace monotag::cli
