#include "orb_run.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>

#include "frame_record.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/core/trajectory.h"
#include "monotag/tracker/monocular_tracker.h"
#include "progress.h"

namespace monotag::cli {
namespace fs = std::filesystem;
namespace {

void RunOrb(const RunArgs& args, Recording recording, StagedDirectory* staged) {
  const auto start = Clock::now();
  const auto [first_frame, end_frame] = ParseFrameRange(args.frames);
  std::optional<Camera> camera;
  std::unique_ptr<MonocularTracker> tracker;
  Progress progress("orb");
  RecordingFrame frame;
  const int64_t count = recording.frames->frame_count();
  while (recording.frames->Next(&frame)) {
    if (frame.index < first_frame) continue;
    if (end_frame >= 0 && frame.index >= end_frame) break;
    if (!camera) {
      camera = recording.camera->ScaledTo(frame.image.width, frame.image.height);
      tracker = std::make_unique<MonocularTracker>(*camera, MonocularTrackerOptions());
    }
    tracker->ProcessFrame(frame.index, frame.timestamp_ns, frame.image);
    progress.Update(static_cast<int>(frame.index + 1), static_cast<int>(end_frame >= 0 ? end_frame : count));
  }
  progress.Finish();
  if (!camera) throw IoError("recording '" + args.input + "' has no frames");

  const std::string out = staged->path();
  std::string frames_jsonl;
  const size_t num_maps = tracker->atlas().maps().size();
  std::vector<Trajectory> trajectories(num_maps);
  std::map<std::string, int> invalid_reasons;
  int valid = 0;
  for (const TrackedFrame& t : tracker->frames()) {
    FrameRecord record;
    record.frame = t.frame;
    record.timestamp_ns = t.timestamp_ns;
    CameraRecord& c = record.camera;
    c.reason = t.reason;
    const auto camera_from_world = tracker->CameraFromWorld(t);
    if (camera_from_world) {
      c.valid = true;
      c.world_from_camera = camera_from_world->Inverse();
      c.source = "orb";
      c.metric_state = "arbitrary-scale";
      c.map_id = "map_" + std::to_string(t.map);
      c.map_revision = tracker->atlas().maps()[t.map]->revision();
      c.inliers = t.inliers;
      trajectories[t.map].push_back({t.timestamp_ns, c.world_from_camera});
      ++valid;
    } else {
      ++invalid_reasons[t.reason];
    }
    frames_jsonl += FrameRecordToJson(record).dump() + "\n";
  }
  WriteFileAtomically(out + "/frames.jsonl", frames_jsonl);
  fs::create_directories(out + "/maps");
  nlohmann::json maps = nlohmann::json::array();
  for (size_t m = 0; m < num_maps; ++m) {
    const std::string map_id = "map_" + std::to_string(m);
    WriteTumTrajectory(out + "/maps/" + map_id + ".tum", trajectories[m]);
    maps.push_back({{"map_id", map_id}, {"valid_frames", trajectories[m].size()},
                    {"keyframes", tracker->atlas().maps()[m]->keyframes().size()},
                    {"map_points", tracker->atlas().maps()[m]->map_points().size()}});
  }
  std::string events;
  std::map<std::string, int> event_counts;
  for (const TrackerEvent& e : tracker->events()) {
    events += nlohmann::json({{"schema", "monotag.event/1"}, {"type", e.type}, {"committed", true}, {"frame", e.frame},
                              {"timestamp_s", NsToSeconds(e.timestamp_ns)}, {"map_id", "map_" + std::to_string(e.map)},
                              {"detail", e.detail}})
                  .dump() +
              "\n";
    ++event_counts[e.type];
  }
  WriteFileAtomically(out + "/events.jsonl", events);
  const double n = static_cast<double>(std::max<size_t>(1, tracker->frames().size()));
  nlohmann::json summary = {{"schema", "monotag.summary/1"},
                            {"mode", "orb"},
                            {"input", args.input},
                            {"frames", tracker->frames().size()},
                            {"valid_frames", valid},
                            {"valid_fraction", valid / n},
                            {"valid_fraction_by_source", {{"orb", valid / n}, {"marker", 0.0}, {"marker+orb", 0.0}}},
                            {"invalid_reasons", invalid_reasons},
                            {"maps", maps},
                            {"num_maps", num_maps},
                            {"events", event_counts},
                            {"timings_s", {{"total", Seconds(start)}}}};
  // Say why nothing was published, in words a user can act on.
  if (valid == 0)
    summary["no_pose_because"] = invalid_reasons.count("initialization_low_parallax") ||
                                         invalid_reasons.count("initialization_too_few_points")
                                     ? "the camera never moved enough for a monocular initialisation (no parallax)"
                                     : "the monocular initialisation never succeeded";
  WriteFileAtomically(out + "/summary.json", Dump(summary));
  Log()->info("run: {} of {} frames tracked, {} map(s)", valid, tracker->frames().size(), num_maps);
}

}  // namespace

void RunOrbMode(const RunArgs& args, const RunConfig& config, Recording recording) {
  StagedDirectory staged(args.out, args.force);
  WriteFileAtomically(staged.path() + "/effective_config.json", Dump(config.ToJson()));
  RunOrb(args, std::move(recording), &staged);
  staged.Commit();
}

}  // namespace monotag::cli
