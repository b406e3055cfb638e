#include "slam_run.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>

#include "frame_record.h"
#include "marker_front_end.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/logging.h"
#include "monotag/core/prefetch_queue.h"
#include "monotag/core/trajectory.h"
#include "monotag/tracker/monocular_tracker.h"
#include "progress.h"

namespace monotag::cli {
namespace fs = std::filesystem;
namespace {

struct TrackedRun {
  std::optional<Camera> camera;
  std::unique_ptr<MonocularTracker> tracker;
  std::vector<FrameRecord> records;  // marker blocks filled
  std::vector<std::vector<AdmittedMarker>> static_markers;
  int frames_with_admitted = 0;
  int64_t first_admitted_frame = -1;
  int cache_hits = 0;
  double reading_and_markers_s = 0.0;    // front end, before ORB extraction
  double tracking_s = 0.0;               // the tracker, extraction excluded
  double waiting_for_front_end_s = 0.0;  // the tracker idle, the next frame not ready
  double final_optimization_s = 0.0;
};

// One frame's front-end output: markers detected and admitted, ORB features extracted.
struct FrontEndFrame {
  RecordingFrame frame;
  std::optional<FrameMarkerResult> seen;
  PreparedFrame prepared;
  double reading_and_markers_s = 0.0;
};

TrackedRun Track(const RunArgs& args, const RunConfig& config, const MarkerSetup* setup, Recording* recording,
                 const std::string& staged_path) {
  TrackedRun run;
  std::optional<MarkerFrontEnd> front_end;
  if (setup) front_end.emplace(*setup, staged_path + "/observations.jsonl");
  MonocularTrackerOptions options = config.tracker;
  options.metric = config.metric;
  if (!setup) options.metric.enabled = false;
  const auto [first_frame, end_frame] = ParseFrameRange(args.frames);
  const int64_t count = recording->frames->frame_count();

  // The front end of the next frame: reading, markers, ORB. Only this function touches the
  // recording and the marker front end, always in frame order; the tracker is only read.
  const auto next_frame = [&]() -> std::optional<FrontEndFrame> {
    const auto start = Clock::now();
    FrontEndFrame f;
    do {
      if (!recording->frames->Next(&f.frame)) return std::nullopt;
    } while (f.frame.index < first_frame);
    if (end_frame >= 0 && f.frame.index >= end_frame) return std::nullopt;
    if (!run.camera) {
      run.camera = recording->camera->ScaledTo(f.frame.image.width, f.frame.image.height);
      run.tracker = std::make_unique<MonocularTracker>(*run.camera, options);
    }
    FrameMarkerInput input;
    if (front_end) {
      f.seen = front_end->Process(f.frame, *run.camera);
      input.anchors = StaticMarkerEvidence(f.seen->static_markers, config.metric);
      input.mask_regions = f.seen->quads;
    }
    f.reading_and_markers_s = Seconds(start);
    f.prepared = run.tracker->PrepareFrame(f.frame.index, f.frame.timestamp_ns, f.frame.image,
                                           front_end ? &input : nullptr);
    f.frame.image = Image();  // the features replace it; queued frames stay small
    return f;
  };

  // With two or more threads the front end runs up to kFramesAhead frames ahead of the
  // tracker on its own thread (docs/architecture.md: parallel front end, joined in frame order).
  // A keyframe's bundle adjustment takes as long as the front end needs for 5-6 frames: a
  // queue of 4 stalled the front end then and left the tracker waiting afterwards (desk_loop
  // orb 5.9 -> 5.5 s with 16; 64 gave no more). The first frame is prepared here: it
  // creates the camera and the tracker.
  constexpr int kFramesAhead = 16;
  Progress progress(config.mode);
  std::optional<FrontEndFrame> current = next_frame();
  std::optional<PrefetchQueue<FrontEndFrame>> ahead;
  if (current && config.threads >= 2) ahead.emplace(next_frame, kFramesAhead);
  while (current) {
    run.reading_and_markers_s += current->reading_and_markers_s;
    FrameRecord record;
    record.frame = current->frame.index;
    record.timestamp_ns = current->frame.timestamp_ns;
    std::vector<AdmittedMarker> statics;
    if (current->seen) {
      const std::vector<AdmittedMarker>& seen = current->seen->static_markers;
      const bool admitted =
          std::any_of(seen.begin(), seen.end(), [](const AdmittedMarker& m) { return m.accepted; });
      run.frames_with_admitted += admitted;
      if (admitted && run.first_admitted_frame < 0) run.first_admitted_frame = current->frame.index;
      record.markers = std::move(current->seen->records);
      statics = std::move(current->seen->static_markers);
    }
    const auto start = Clock::now();
    run.tracker->ProcessPrepared(std::move(current->prepared));
    run.tracking_s += Seconds(start);
    run.records.push_back(std::move(record));
    run.static_markers.push_back(std::move(statics));
    progress.Update(static_cast<int>(current->frame.index + 1), static_cast<int>(end_frame >= 0 ? end_frame : count));
    const auto wait_start = Clock::now();
    current = ahead ? ahead->Next() : next_frame();
    if (ahead) run.waiting_for_front_end_s += Seconds(wait_start);
  }
  ahead.reset();
  progress.Finish();
  if (!run.camera)
    throw IoError("recording '" + args.input + "' has no frames" + (args.frames.empty() ? "" : " in " + args.frames));
  const auto final_start = Clock::now();
  run.tracker->Finish();
  run.final_optimization_s = Seconds(final_start);
  if (front_end) run.cache_hits = front_end->cache_hits();
  return run;
}

nlohmann::json MarkerMapJson(const Atlas& atlas) {
  nlohmann::json json = {{"schema", "monotag.marker_map/1"}, {"maps", nlohmann::json::array()}};
  for (size_t m = 0; m < atlas.maps().size(); ++m) {
    const Map& map = *atlas.maps()[m];
    if (map.empty()) continue;  // merged into another map
    nlohmann::json markers = nlohmann::json::array();
    for (const auto& [id, marker] : map.markers()) {
      int observations = 0;
      for (const auto& [k, kf] : map.keyframes())
        for (const KeyFrameMarker& o : kf.markers) observations += o.id == id;
      // null for a candidate: its pose is not known yet
      const nlohmann::json corners =
          marker.registered ? CornersWorldJson(marker.world_from_marker, marker.side_m) : nlohmann::json();
      markers.push_back({{"id", id}, {"side_m", marker.side_m}, {"state", marker.registered ? "registered" : "candidate"},
                         {"world_from_marker", marker.registered ? PoseToJson(marker.world_from_marker) : nlohmann::json()},
                         {"corners_world_m", corners}, {"keyframe_observations", observations}});
    }
    json["maps"].push_back({{"map_id", MapName(static_cast<int>(m))}, {"metric", map.metric()}, {"markers", markers}});
  }
  return json;
}

void Export(const RunArgs& args, const RunConfig& config, const MarkerSetup* setup, const TrackedRun& run,
            Clock::time_point start, const std::string& out) {
  const auto export_start = Clock::now();
  const MonocularTracker& tracker = *run.tracker;
  const Atlas& atlas = tracker.atlas();
  const bool publish_arbitrary = config.mode == "orb" || config.publish_arbitrary_scale;
  const size_t num_maps = atlas.maps().size();
  std::vector<Trajectory> trajectories(num_maps);
  std::map<std::string, int> invalid_reasons, valid_by_source;
  std::vector<int> valid_per_map(num_maps, 0);
  int valid = 0, valid_after_first_marker = 0, recovered_later = 0;
  std::vector<std::map<int, std::pair<Rigid3d, double>>> anchors_of_map(num_maps);  // registered ones
  for (size_t m = 0; m < num_maps; ++m)
    for (const auto& [id, marker] : atlas.maps()[m]->markers())
      if (marker.registered) anchors_of_map[m][id] = {marker.world_from_marker, marker.side_m};
  std::string frames_jsonl;
  for (size_t i = 0; i < tracker.frames().size(); ++i) {
    const TrackedFrame& t = tracker.frames()[i];
    FrameRecord record = run.records[i];
    CameraRecord& c = record.camera;
    c.reason = t.reason;
    const auto camera_from_world = tracker.CameraFromWorld(t);
    const bool metric = t.map >= 0 && atlas.maps()[t.map]->metric();
    if (t.map >= 0) {
      c.map_id = MapName(t.map);
      c.map_revision = atlas.maps()[t.map]->revision();
      c.metric_state = metric ? "metric" : "arbitrary-scale";
    }
    const bool contradicted = metric && atlas.maps()[t.map]->FrameScaleContradicted(FrameId(t.frame));
    if (contradicted) c.metric_state = "arbitrary-scale";
    if (camera_from_world && contradicted) {
      c.reason = "scale_contradicted";  // an interval closure found this stretch's scale wrong
    } else if (camera_from_world && !metric && !publish_arbitrary) {
      c.reason = "map_not_metric";  // its scale is unknown: not published (output.arbitrary_scale)
    } else if (camera_from_world) {
      c.valid = true;
      c.world_from_camera = camera_from_world->Inverse();
      c.source = t.source;
      c.metric_recovered_later = metric && !t.metric_at_capture;
      c.inliers = t.inliers;
      c.rms_px = t.rms_px;
      c.confidence = t.confidence;
      if (metric) SetAnchorConsistency(*run.camera, run.static_markers[i], anchors_of_map[t.map], &c);
      trajectories[t.map].push_back({t.timestamp_ns, c.world_from_camera});
      ++valid_per_map[t.map];
      ++valid_by_source[t.source];
      recovered_later += c.metric_recovered_later;
      valid_after_first_marker += run.first_admitted_frame >= 0 && t.frame >= run.first_admitted_frame;
      ++valid;
    }
    if (!c.valid) ++invalid_reasons[c.reason];
    frames_jsonl += FrameRecordToJson(record).dump() + "\n";
  }
  WriteFileAtomically(out + "/frames.jsonl", frames_jsonl);
  fs::create_directories(out + "/maps");
  nlohmann::json maps = nlohmann::json::array();
  int live_maps = 0;
  for (size_t m = 0; m < num_maps; ++m) {
    const Map& map = *atlas.maps()[m];
    if (map.empty()) continue;  // merged into another map (map_merge event)
    ++live_maps;
    const bool published = map.metric() || publish_arbitrary;
    // Maps never aligned to metric are exported on their own, never in one frame with others.
    if (published) WriteTumTrajectory(out + "/maps/" + MapName(static_cast<int>(m)) + ".tum", trajectories[m]);
    int registered = 0;
    for (const auto& [id, marker] : map.markers()) registered += marker.registered;
    maps.push_back({{"map_id", MapName(static_cast<int>(m))}, {"metric", map.metric()}, {"published", published},
                    {"valid_frames", valid_per_map[m]}, {"keyframes", map.keyframes().size()},
                    {"map_points", map.map_points().size()}, {"registered_anchors", registered}});
  }
  if (setup) WriteFileAtomically(out + "/marker_map.json", Dump(MarkerMapJson(atlas)));
  std::string events;
  std::map<std::string, int> event_counts;
  for (const TrackerEvent& e : tracker.events()) {
    events += nlohmann::json({{"schema", "monotag.event/1"}, {"type", e.type}, {"committed", true}, {"frame", e.frame},
                              {"timestamp_s", NsToSeconds(e.timestamp_ns)}, {"map_id", MapName(e.map)},
                              {"detail", e.detail}})
                  .dump() +
              "\n";
    ++event_counts[e.type];
  }
  WriteFileAtomically(out + "/events.jsonl", events);
  const double n = static_cast<double>(std::max<size_t>(1, tracker.frames().size()));
  nlohmann::json by_source = {{"orb", 0.0}, {"marker", 0.0}, {"marker+orb", 0.0}};
  for (const auto& [source, count] : valid_by_source) by_source[source] = count / n;
  nlohmann::json summary = {{"schema", "monotag.summary/1"},
                            {"mode", config.mode},
                            {"input", args.input},
                            {"frames", tracker.frames().size()},
                            {"valid_frames", valid},
                            {"valid_fraction", valid / n},
                            {"valid_fraction_by_source", by_source},
                            {"metric_recovered_later", recovered_later},
                            {"invalid_reasons", invalid_reasons},
                            {"maps", maps},
                            {"num_maps", live_maps},
                            {"events", event_counts}};
  if (setup) {
    const int64_t after = run.first_admitted_frame < 0 ? 0 : static_cast<int64_t>(n) - run.first_admitted_frame;
    summary["frames_with_admitted_marker"] = run.frames_with_admitted;
    summary["first_admitted_marker_frame"] = run.first_admitted_frame;
    summary["valid_fraction_after_first_marker"] = after > 0 ? static_cast<double>(valid_after_first_marker) / after : 0.0;
    summary["observation_cache"] = {{"key", setup->cache_key}, {"reused_frames", run.cache_hits}};
  }
  const StageTimings& stages = tracker.timings();
  // With the front end running ahead, its stages overlap the tracker's: the stages add up
  // to more than the wall-clock total.
  summary["timings_s"] = {{"front_end_ahead", config.threads >= 2},
                          {"reading_and_markers", run.reading_and_markers_s},
                          {"tracker", run.tracking_s},
                          {"waiting_for_front_end", run.waiting_for_front_end_s},
                          {"tracker_stages",
                           {{"orb_extraction", stages.extraction_s},
                            {"tracking", stages.tracking_s},
                            {"initialization", stages.initialization_s},
                            {"triangulation", stages.triangulation_s},
                            {"local_bundle", stages.local_bundle_s},
                            {"metric", stages.metric_s},
                            {"loop_closure", stages.loop_closure_s}}},
                          {"final_optimization", run.final_optimization_s},
                          {"export", Seconds(export_start)},
                          {"total", Seconds(start)}};
  // Say why nothing was published, in words a user can act on.
  if (valid == 0)
    summary["no_pose_because"] =
        invalid_reasons.count("map_not_metric")
            ? "the visual map never became metric (no anchor observation strong enough to give its scale)"
        : invalid_reasons.count("initialization_low_parallax") || invalid_reasons.count("initialization_too_few_points")
            ? "the camera never moved enough for a monocular initialisation (no parallax)"
            : "the monocular initialisation never succeeded";
  WriteFileAtomically(out + "/summary.json", Dump(summary));
  Log()->info("run: {} of {} frames valid, {} map(s)", valid, tracker.frames().size(), live_maps);
}

}  // namespace

void RunSlamMode(const RunArgs& args, RunConfig config, Recording recording) {
  const auto start = Clock::now();
  std::optional<MarkerSetup> setup;
  if (config.mode == "full") {
    setup.emplace(PrepareMarkerSetup(args, std::move(config), recording));
    config = setup->config;
  }
  StagedDirectory staged(args.out, args.force);
  WriteFileAtomically(staged.path() + "/effective_config.json", Dump(config.ToJson()));
  const MarkerSetup* markers = setup ? &*setup : nullptr;
  const TrackedRun run = Track(args, config, markers, &recording, staged.path());
  Export(args, config, markers, run, start, staged.path());
  staged.Commit();
}

}  // namespace monotag::cli
