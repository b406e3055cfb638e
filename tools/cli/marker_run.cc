#include "marker_run.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "frame_record.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/hash.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/logging.h"
#include "monotag/core/trajectory.h"
#include "monotag/frontend/marker_config.h"
#include "monotag/frontend/marker_dictionary.h"
#include "monotag/plugins/detector_registry.h"
#include "monotag/tracker/marker_reconstruction.h"
#include "observation_cache.h"
#include "progress.h"

namespace monotag::cli {
namespace fs = std::filesystem;
namespace {

const char* RoleName(MarkerRole role) {
  switch (role) {
    case MarkerRole::kAnchor:
      return "anchor";
    case MarkerRole::kBoard:
      return "board";
    case MarkerRole::kConstellation:
      return "wrist";
    case MarkerRole::kUndeclared:
      return "undeclared";
  }
  return "undeclared";
}

// Anchor consistency of a published pose: how well it explains every admitted static
// marker of its map in the frame, including those it did not use.
void SetAnchorConsistency(const Camera& camera, const FrameMarkers& frame, const ReconstructedMap& map,
                          CameraRecord* record) {
  const Rigid3d camera_from_world = record->world_from_camera.Inverse();
  bool conflict = false;
  for (const AdmittedMarker& m : frame.markers) {
    if (!m.accepted || !map.world_from_marker.count(m.detection.id)) continue;
    const Rigid3d camera_from_marker = camera_from_world * map.world_from_marker.at(m.detection.id);
    const double rms = MarkerObservationRms(camera, camera_from_world, map.world_from_marker.at(m.detection.id), m.side_m,
                                            m.detection.corners_px);
    record->consistency_marker_ids.push_back(m.detection.id);
    if (!std::isfinite(rms) || camera_from_marker.translation.z() <= 0 || rms > 100.0) {
      conflict = true;
      continue;
    }
    record->consistency_max_rms_px = std::max(record->consistency_max_rms_px, rms);
  }
  record->consistency = record->consistency_marker_ids.empty() ? "unobserved"
                        : conflict                              ? "conflict"
                        : record->consistency_max_rms_px > 2.5  ? "residual-warning"
                                                                : "consistent";
}

// What admission results depend on besides the pixels: detector, admission settings,
// camera and the declared markers (roles and sides).
std::string ObservationKey(const RunConfig& config, const Camera& camera, const MarkerConfig& markers) {
  nlohmann::json json = config.ToJson();
  nlohmann::json key = {{"detector", json["detector"]}, {"detector_config", json[json["detector"].get<std::string>()]},
                        {"admission", json["admission"]}, {"camera_model", CameraModelName(camera.model())},
                        {"camera", camera.params()}, {"size", {camera.width(), camera.height()}},
                        {"dictionary", markers.dictionary}, {"anchors", nlohmann::json::array()}};
  for (const auto& [id, side] : markers.anchor_side_m) key["anchors"].push_back({id, side});
  for (const auto* groups : {&markers.boards, &markers.constellations})
    for (const auto& g : *groups)
      for (const auto& m : g.markers) key["anchors"].push_back({m.id, m.side_m, g.name});
  Fnv1aHash hash;
  hash.Add(key.dump());
  return hash.hex();
}

void RunMarkers(const RunArgs& args, const RunConfig& config, Recording recording, const MarkerConfig& marker_config,
                const ObservationCache& cache, const std::string& cache_key, StagedDirectory* staged) {
  const auto start = Clock::now();
  auto detector = CreateMarkerDetector(config.detector, config.detector_config);
  if (detector->dictionary() != marker_config.dictionary)
    throw ConfigError("detector dictionary " + detector->dictionary() + " differs from " + marker_config.dictionary +
                      " of the marker configuration");
  AdmissionOptions admission = config.admission;
  admission.cells = MakeMarkerPattern(marker_config.dictionary, 0).cells;

  ObservationWriter observations(staged->path() + "/observations.jsonl", cache_key);
  std::vector<FrameMarkers> frames;
  std::vector<FrameRecord> records;
  std::optional<Camera> camera;
  MarkerBranchHistory history;
  Progress progress("markers");
  RecordingFrame frame;
  int cache_hits = 0;
  const int64_t count = recording.frames->frame_count();
  const auto [first_frame, end_frame] = ParseFrameRange(args.frames);
  while (recording.frames->Next(&frame)) {
    if (frame.index < first_frame) continue;
    if (end_frame >= 0 && frame.index >= end_frame) break;
    if (!camera) camera = recording.camera->ScaledTo(frame.image.width, frame.image.height);
    const std::string image_hash = ImageHash(frame.image);
    std::vector<AdmittedMarker> admitted;
    if (const std::vector<AdmittedMarker>* cached = cache.Find(frame.index, image_hash)) {
      admitted = *cached;
      ++cache_hits;
    } else {
      for (const MarkerDetection& d : detector->Detect(frame.image)) {
        if (marker_config.RoleOf(d.id) == MarkerRole::kUndeclared) {
          // Textures decode as valid ids of small dictionaries: only declared ids count.
          AdmittedMarker m;
          m.detection = d;
          m.reason = "undeclared_id";
          m.ambiguity = MarkerAmbiguity::kAssistOnly;
          admitted.push_back(m);
        } else {
          admitted.push_back(AdmitMarker(d, *marker_config.SideOf(d.id), *camera, frame.image, admission));
        }
      }
    }
    // Kept as the run goes: an interrupted run leaves its detections in OUT.partial.
    observations.Append(frame.index, image_hash, admitted);

    FrameMarkers markers;
    markers.frame = frame.index;
    markers.timestamp_ns = frame.timestamp_ns;
    FrameRecord record;
    record.frame = frame.index;
    record.timestamp_ns = frame.timestamp_ns;
    for (AdmittedMarker& m : admitted) {
      const MarkerRole role = marker_config.RoleOf(m.detection.id);
      if (role == MarkerRole::kAnchor || role == MarkerRole::kBoard) {
        history.Apply(frame.timestamp_ns, *camera, admission.corner_sigma_px, &m);
        markers.markers.push_back(m);
      }
      record.markers.push_back({m, RoleName(role)});
    }
    frames.push_back(std::move(markers));
    records.push_back(std::move(record));
    progress.Update(static_cast<int>(frame.index + 1), static_cast<int>(end_frame >= 0 ? end_frame : count));
  }
  progress.Finish();
  if (!camera)
    throw IoError("recording '" + args.input + "' has no frames" + (args.frames.empty() ? "" : " in " + args.frames));
  if (cache_hits > 0) Log()->info("run: {} of {} frames reused from the observation cache", cache_hits, records.size());
  const double detection_s = Seconds(start);

  const auto reconstruction_start = Clock::now();
  const MarkerReconstruction result =
      ReconstructFromMarkers(*camera, frames, config.reconstruction, marker_config.boards);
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
      SetAnchorConsistency(*camera, frames[i], map, &c);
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
      nlohmann::json corners = nlohmann::json::array();
      const double h = map.side_m.at(id) / 2;
      for (const Eigen::Vector3d& c : {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
                                       Eigen::Vector3d(-h, -h, 0)}) {
        const Eigen::Vector3d w = pose * c;
        corners.push_back({w.x(), w.y(), w.z()});
      }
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
      {"invalid_reasons", invalid_reasons},
      {"maps", summary_maps},
      {"num_maps", result.maps.size()},
      {"observation_cache", {{"key", cache_key}, {"reused_frames", cache_hits}}},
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
  const std::string markers_path = !args.markers.empty() ? args.markers : recording.markers_path;
  if (markers_path.empty())
    throw ConfigError("no marker configuration for '" + args.input + "': give --markers markers.json");
  const MarkerConfig marker_config = ReadMarkerConfig(markers_path);
  // The built-in detectors read the markers' dictionary unless the config names one.
  if (config.detector == "aruco" && !config.detector_config.contains("dictionary"))
    config.detector_config["dictionary"] = marker_config.dictionary;
  if (config.detector == "apriltag" && !config.detector_config.contains("family"))
    config.detector_config["family"] = marker_config.dictionary;
  // The cache is read before staging replaces OUT.partial, and before --force replaces OUT.
  const std::string cache_key = ObservationKey(config, *recording.camera, marker_config);
  const ObservationCache cache(args.out, cache_key);
  StagedDirectory staged(args.out, args.force);
  WriteFileAtomically(staged.path() + "/effective_config.json", Dump(config.ToJson()));
  RunMarkers(args, config, std::move(recording), marker_config, cache, cache_key, &staged);
  staged.Commit();
}

}  // namespace monotag::cli
