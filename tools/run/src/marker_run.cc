#include "marker_run.h"

#include <spdlog/spdlog.h>

#include "frame_loop.h"
#include "marker_front_end.h"
#include "monotag/core/errors.h"
#include "monotag/core/logging.h"
#include "monotag/core/stopwatch.h"
#include "monotag/output/run_output.h"
#include "monotag/tracker/marker_reconstruction.h"

namespace monotag {
namespace {

struct MarkerFrame {
  FrameMarkers statics;  // the reconstruction's input
  std::vector<MarkerRecord> records;
  std::vector<WristMeasurement> wrists;
};

}  // namespace

void RunMarkerMode(const RunArgs& args, RunConfig config, Recording recording) {
  const Stopwatch total;
  const MarkerSetup setup = PrepareMarkerSetup(args, std::move(config), recording);
  RunOutput output(args.out, args.force, RunInputs(args, recording));
  output.WriteEffectiveConfig(setup.config.ToJson());
  MarkerFrontEnd front_end(setup, output.path() + "/observations.jsonl");
  std::optional<Camera> camera;
  std::vector<FrameMarkers> frames;
  FrameLog log;
  const auto prepare = [&](RecordingFrame* frame) {
    if (!camera) camera = recording.camera->ForImageSize(frame->image.width, frame->image.height, args.calib_scale);
    FrameMarkerResult seen = front_end.Process(*frame, *camera);
    return MarkerFrame{{frame->index, frame->timestamp_ns, std::move(seen.static_markers)}, std::move(seen.records),
                       std::move(seen.wrists)};
  };
  const auto consume = [&](MarkerFrame* f) {
    log.Add(f->statics.frame, f->statics.timestamp_ns, std::move(f->records), std::move(f->wrists));
    frames.push_back(std::move(f->statics));
  };
  ForEachFrame<MarkerFrame>(recording.frames.get(), FrameRangeOf(args.frames), setup.config.threads, "markers",
                            prepare, consume);
  if (!camera)
    throw IoError("recording '" + args.input + "' has no frames" + (args.frames.empty() ? "" : " in " + args.frames));
  front_end.WarnIfNoDeclaredMarkerWasSeen();
  if (front_end.cache_hits() > 0)
    Log()->info("run: {} of {} frames reused from the observation cache", front_end.cache_hits(), log.size());
  const double detection_s = total.Seconds();

  const Stopwatch reconstruction_watch;
  const MarkerReconstruction result =
      ReconstructFromMarkers(*camera, frames, setup.config.reconstruction, setup.markers.boards);
  const double reconstruction_s = reconstruction_watch.Seconds();

  const Stopwatch export_watch;
  const Publication publication =
      PublishMarkerRun(*camera, frames, result, setup.config.reconstruction.max_frame_rms_px);
  log.ReevaluateWristShortGaps(setup.markers.constellations);
  log.AttachCameras(publication.cameras);
  output.WriteFrames(log);
  output.WriteTrajectories(log, publication.maps);
  output.WriteMarkerMap(publication.maps);
  output.WriteEvents(publication.events);
  output.WriteCamera(*camera);
  nlohmann::json summary = RunSummaryJson({"markers", args.input, true}, log, publication);
  summary["observation_cache"] = {{"key", setup.cache_key}, {"reused_frames", front_end.cache_hits()}};
  summary["bundle"] = {{"initial_rms_px", result.bundle.initial_rms_px},
                       {"final_rms_px", result.bundle.final_rms_px},
                       {"iterations", result.bundle.iterations}};
  summary["timings_s"] = {{"detection_admission", detection_s},
                          {"reconstruction", reconstruction_s},
                          {"export", export_watch.Seconds()},
                          {"total", total.Seconds()}};
  output.WriteSummary(summary);
  output.Commit();
  Log()->info("run: {} of {} frames valid ({} with an admitted marker), {} map(s), BA {:.3f} -> {:.3f} px",
              summary["valid_frames"].get<int>(), log.size(), summary["frames_with_admitted_marker"].get<int>(),
              result.maps.size(), result.bundle.initial_rms_px, result.bundle.final_rms_px);
}

}  // namespace monotag
