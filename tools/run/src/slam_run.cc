#include "slam_run.h"

#include <filesystem>
#include <memory>
#include <optional>

#include <spdlog/spdlog.h>

#include "frame_loop.h"
#include "marker_front_end.h"
#include "monotag/core/atlas_file.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/core/output_guard.h"
#include "monotag/core/stopwatch.h"
#include "monotag/core/version.h"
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
  // Between the marker stage and ORB extraction (then released): the image and what the
  // markers give the extractor.
  Image image;
  FrameMarkerInput marker_input;
  bool has_markers = false;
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

// --atlas-out is a file of the user's: never replaced without --force, never one of the run's
// inputs (the Atlas read by --atlas-in may be extended in place with --force), never inside
// the output folder (which a later --force run replaces).
void CheckAtlasOutPath(const RunArgs& args, const std::vector<std::string>& inputs) {
  if (args.atlas_out.empty()) return;
  RefuseToOverwrite(args.atlas_out, args.force);
  if (std::filesystem::is_directory(args.atlas_out))
    throw IoError("--atlas-out '" + args.atlas_out + "' is a folder: give a file name");
  for (const std::string& input : inputs)
    if (!input.empty() && input != args.atlas_in && PathIsWithin(args.atlas_out, input))
      throw IoError("--atlas-out '" + args.atlas_out + "' is or lies inside the input '" + input +
                    "': save the Atlas apart from what the run reads");
  if (PathIsWithin(args.atlas_out, args.out))
    throw IoError("--atlas-out '" + args.atlas_out + "' lies inside the output folder '" + args.out +
                  "': save it apart (the folder is replaced as a whole)");
}

// The octaves a keypoint of this camera can have: skipped levels and the pyramid's.
int OrbOctaves(const OrbOptions& orb, int width) { return orb.FirstLevelFor(width) + orb.num_levels; }

nlohmann::json AtlasJson(const Atlas& atlas, int first_map) {
  int64_t keyframes = 0, points = 0, anchors = 0, maps = 0;
  for (size_t m = first_map; m < atlas.maps().size(); ++m) {
    const Map& map = *atlas.maps()[m];
    if (map.empty()) continue;
    ++maps;
    keyframes += static_cast<int64_t>(map.keyframes().size());
    points += static_cast<int64_t>(map.map_points().size());
    for (const auto& [id, marker] : map.markers()) anchors += marker.registered;
  }
  return {{"maps", maps}, {"keyframes", keyframes}, {"points", points}, {"registered_anchors", anchors}};
}

}  // namespace

void RunSlamMode(const RunArgs& args, RunConfig config, Recording recording) {
  const Stopwatch total;
  std::optional<MarkerSetup> setup;
  if (config.mode == "full") {
    setup.emplace(PrepareMarkerSetup(args, std::move(config), recording));
    config = setup->config;
  }
  // A saved Atlas is read and checked before anything is written.
  std::optional<LoadedAtlas> loaded;
  nlohmann::json atlas_summary = nlohmann::json::object();
  double atlas_load_s = 0.0;
  const std::string dictionary = setup ? setup->markers.dictionary : "";
  if (!args.atlas_in.empty()) {
    const Stopwatch load_watch;
    loaded.emplace(ReadAtlasFile(args.atlas_in));
    const Camera& saved = *loaded->provenance.camera;
    if (saved.width() == recording.camera->width() && saved.height() == recording.camera->height())
      CheckAtlasMatchesRun(*loaded, args.atlas_in, *recording.camera, dictionary,
                           OrbOctaves(config.tracker.orb, recording.camera->width()), config.tracker.orb.scale_factor);
    atlas_summary["loaded"] = AtlasJson(loaded->atlas, 0);
    atlas_summary["loaded"].update({{"path", args.atlas_in},
                                    {"bytes", loaded->file_bytes},
                                    {"checksum", loaded->checksum},
                                    {"made_from", loaded->provenance.made_from},
                                    {"made_by", loaded->provenance.monotag_version}});
    atlas_load_s = load_watch.Seconds();
    Log()->info("atlas: {} map(s), {} keyframes from {}", atlas_summary["loaded"]["maps"].get<int>(),
                atlas_summary["loaded"]["keyframes"].get<int64_t>(), args.atlas_in);
  }
  CheckAtlasOutPath(args, RunInputs(args, recording));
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
      if (loaded) {
        CheckAtlasMatchesRun(*loaded, args.atlas_in, *camera, dictionary, OrbOctaves(options.orb, camera->width()),
                             options.orb.scale_factor);
        const std::string description = std::to_string(atlas_summary["loaded"]["maps"].get<int>()) + " map(s), " +
                                        std::to_string(atlas_summary["loaded"]["keyframes"].get<int64_t>()) +
                                        " keyframes from " + args.atlas_in + " (made from " +
                                        loaded->provenance.made_from + ")";
        tracker = std::make_unique<MonocularTracker>(*camera, options, std::move(loaded->atlas), description);
      } else {
        tracker = std::make_unique<MonocularTracker>(*camera, options);
      }
    }
    FrontEndFrame f;
    f.frame = frame->index;
    f.timestamp_ns = frame->timestamp_ns;
    if (front_end) {
      FrameMarkerResult seen = front_end->Process(*frame, *camera);
      f.marker_input = MakeFrameMarkerInput(seen.static_markers, std::move(seen.quads), config.tracker.metric);
      f.markers = std::move(seen.records);
      f.wrists = std::move(seen.wrists);
      f.has_markers = true;
    }
    f.reading_and_markers_s = watch.Seconds();
    f.image = std::move(frame->image);
    return f;
  };
  // ORB extraction, on its own thread: PrepareFrame reads nothing the tracker changes.
  const auto extract = [&](FrontEndFrame* f) {
    f->prepared = tracker->PrepareFrame(f->frame, f->timestamp_ns, f->image, f->has_markers ? &f->marker_input : nullptr);
    f->image = Image();  // queued frames keep features only
    f->marker_input = FrameMarkerInput();
  };
  const auto consume = [&](FrontEndFrame* f) {
    timings.reading_and_markers_s += f->reading_and_markers_s;
    log.Add(f->frame, f->timestamp_ns, std::move(f->markers), std::move(f->wrists));
    ScopedTimer timer(&timings.tracking_s);
    tracker->ProcessPrepared(std::move(f->prepared));
  };
  timings.waiting_for_front_end_s = ForEachFrame<FrontEndFrame>(recording.frames.get(), FrameRangeOf(args.frames),
                                                                config.threads, config.mode, prepare, consume, extract);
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
  output.WriteCamera(*camera);
  output.WritePoseFeatures(tracker->frames());
  nlohmann::json summary = RunSummaryJson({config.mode, args.input, setup.has_value()}, log, publication);
  if (front_end) summary["observation_cache"] = {{"key", setup->cache_key}, {"reused_frames", front_end->cache_hits()}};
  summary["timings_s"] = TimingsJson(timings, tracker->timings(), config.threads);
  if (!args.atlas_out.empty()) {
    const Stopwatch save_watch;
    AtlasProvenance provenance{*camera, dictionary, OrbOctaves(options.orb, camera->width()), options.orb.scale_factor,
                               args.input, Version()};
    const std::string bytes = EncodeAtlas(tracker->atlas(), provenance);
    WriteFileAtomically(args.atlas_out, bytes);
    atlas_summary["saved"] = AtlasJson(tracker->atlas(), 0);
    atlas_summary["saved"].update({{"path", args.atlas_out}, {"bytes", bytes.size()}});
    summary["timings_s"]["atlas_save"] = save_watch.Seconds();
  }
  if (!atlas_summary.empty()) {
    atlas_summary["loaded_maps"] = tracker->loaded_maps();
    if (loaded) summary["timings_s"]["atlas_load"] = atlas_load_s;
    summary["atlas"] = atlas_summary;
  }
  summary["timings_s"]["export"] = export_watch.Seconds();
  summary["timings_s"]["total"] = total.Seconds();
  output.WriteSummary(summary);
  output.Commit();
  Log()->info("run: {} of {} frames valid, {} map(s)", summary["valid_frames"].get<int>(), log.size(),
              publication.maps.size());
}

}  // namespace monotag
