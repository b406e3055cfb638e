#include "slam_run.h"

#include <memory>
#include <optional>

#include <spdlog/spdlog.h>

#include "frame_loop.h"
#include "marker_front_end.h"
#include "monotag/core/errors.h"
#include "monotag/core/logging.h"
#include "monotag/core/stopwatch.h"
#include "monotag/output/run_output.h"
#include "monotag/tracker/monocular_tracker.h"

namespace monotag {
namespace {

// One frame's front-end output: markers detected and admitted, ORB features extracted.
struct FrontEndFrame {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  std::vector<MarkerRecord> markers;
  std::vector<WristMeasurement> wrists;
  PreparedFrame prepared;
  double reading_and_markers_s = 0.0;
};

struct SlamTimings {
  double reading_and_markers_s = 0.0;    // front end, before ORB extraction
  double tracking_s = 0.0;               // the tracker, extraction excluded
  double waiting_for_front_end_s = 0.0;  // the tracker idle, the next frame not ready
  double final_optimization_s = 0.0;
};

nlohmann::json TimingsJson(const SlamTimings& t, const StageTimings& stages, int threads) {
  // With the front end running ahead, its stages overlap the tracker's: the stages add up
  // to more than the wall-clock total.
  return {{"front_end_ahead", threads >= 2},
          {"reading_and_markers", t.reading_and_markers_s},
          {"tracker", t.tracking_s},
          {"waiting_for_front_end", t.waiting_for_front_end_s},
          {"tracker_stages",
           {{"orb_extraction", stages.extraction_s},
            {"tracking", stages.tracking_s},
            {"initialization", stages.initialization_s},
            {"triangulation", stages.triangulation_s},
            {"local_bundle", stages.local_bundle_s},
            {"metric", stages.metric_s},
            {"loop_closure", stages.loop_closure_s}}},
          {"final_optimization", t.final_optimization_s}};
}

}  // namespace

void RunSlamMode(const RunArgs& args, RunConfig config, Recording recording) {
  const Stopwatch total;
  std::optional<MarkerSetup> setup;
  if (config.mode == "full") {
    setup.emplace(PrepareMarkerSetup(args, std::move(config), recording));
    config = setup->config;
  }
  RunOutput output(args.out, args.force, RunInputs(args, recording));
  output.WriteEffectiveConfig(config.ToJson());
  std::optional<MarkerFrontEnd> front_end;
  if (setup) front_end.emplace(*setup, output.path() + "/observations.jsonl");
  MonocularTrackerOptions options = config.tracker;
  if (!setup) options.metric.enabled = false;

  // Only the front end touches the recording and the marker front end, in frame order;
  // the tracker is only read (PrepareFrame is const).
  std::optional<Camera> camera;
  std::unique_ptr<MonocularTracker> tracker;
  FrameLog log;
  SlamTimings timings;
  const auto prepare = [&](RecordingFrame* frame) {
    const Stopwatch watch;
    if (!camera) {
      camera = recording.camera->ForImageSize(frame->image.width, frame->image.height, args.calib_scale);
      tracker = std::make_unique<MonocularTracker>(*camera, options);
    }
    FrontEndFrame f;
    f.frame = frame->index;
    f.timestamp_ns = frame->timestamp_ns;
    FrameMarkerInput input;
    if (front_end) {
      FrameMarkerResult seen = front_end->Process(*frame, *camera);
      input = MakeFrameMarkerInput(seen.static_markers, std::move(seen.quads), config.tracker.metric);
      f.markers = std::move(seen.records);
      f.wrists = std::move(seen.wrists);
    }
    f.reading_and_markers_s = watch.Seconds();
    f.prepared = tracker->PrepareFrame(frame->index, frame->timestamp_ns, frame->image, front_end ? &input : nullptr);
    return f;  // the image stays behind: queued frames keep features only
  };
  const auto consume = [&](FrontEndFrame* f) {
    timings.reading_and_markers_s += f->reading_and_markers_s;
    log.Add(f->frame, f->timestamp_ns, std::move(f->markers), std::move(f->wrists));
    ScopedTimer timer(&timings.tracking_s);
    tracker->ProcessPrepared(std::move(f->prepared));
  };
  timings.waiting_for_front_end_s = ForEachFrame<FrontEndFrame>(recording.frames.get(), FrameRangeOf(args.frames),
                                                                config.threads, config.mode, prepare, consume);
  if (!tracker)
    throw IoError("recording '" + args.input + "' has no frames" + (args.frames.empty() ? "" : " in " + args.frames));
  if (front_end) front_end->WarnIfNoDeclaredMarkerWasSeen();
  {
    ScopedTimer timer(&timings.final_optimization_s);
    tracker->Finish();
  }

  const Stopwatch export_watch;
  const Publication publication = PublishTrackedRun(*tracker, config.publish_arbitrary_scale);
  if (setup) log.ReevaluateWristShortGaps(setup->markers.constellations);
  log.AttachCameras(publication.cameras);
  output.WriteFrames(log);
  output.WriteTrajectories(log, publication.maps);
  if (setup) output.WriteMarkerMap(publication.maps);
  output.WriteEvents(publication.events);
  nlohmann::json summary = RunSummaryJson({config.mode, args.input, setup.has_value()}, log, publication);
  if (front_end) summary["observation_cache"] = {{"key", setup->cache_key}, {"reused_frames", front_end->cache_hits()}};
  summary["timings_s"] = TimingsJson(timings, tracker->timings(), config.threads);
  summary["timings_s"]["export"] = export_watch.Seconds();
  summary["timings_s"]["total"] = total.Seconds();
  output.WriteSummary(summary);
  output.Commit();
  Log()->info("run: {} of {} frames valid, {} map(s)", summary["valid_frames"].get<int>(), log.size(),
              publication.maps.size());
}

}  // namespace monotag
