#pragma once
// The output folder of `monotag run` (docs/outputs.md), one writer per file kind, shared by
// every mode: frames.jsonl, maps/<map_id>.tum, marker_map.json, events.jsonl, summary.json,
// effective_config.json, camera.yaml and (SLAM modes) pose_features.jsonl. The folder is assembled in OUT.partial and moved into place by
// Commit(); an interrupted run leaves OUT untouched and OUT.partial with what it had written.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/core/staged_directory.h"
#include "monotag/output/frame_log.h"
#include "monotag/tracker/monocular_tracker.h"
#include "monotag/tracker/map_events.h"
#include "monotag/tracker/publication.h"

namespace monotag {

// What summary.json says about the run itself.
struct RunDescription {
  std::string mode;            // full, markers, orb
  std::string input;           // the recording as given
  bool uses_markers = false;   // marker evidence was read (modes full and markers)
};

class RunOutput {
 public:
  // Throws IoError when `out` exists and `force` is not given, when another run writes it,
  // or when it is, contains or lies inside one of the run's `inputs` (staged_directory.h).
  RunOutput(const std::string& out, bool force, const std::vector<std::string>& inputs);
  // The staging folder: files written there appear in OUT at Commit().
  const std::string& path() const { return staged_.path(); }

  void WriteEffectiveConfig(const nlohmann::json& config);
  void WriteFrames(const FrameLog& log);
  // maps/<map_id>.tum for every published map, its valid frames in order.
  void WriteTrajectories(const FrameLog& log, const std::vector<PublishedMap>& maps);
  void WriteMarkerMap(const std::vector<PublishedMap>& maps);
  void WriteEvents(const std::vector<MapEvent>& events);
  // camera.yaml: the calibration the run used (scaled when --calib-scale asked for it).
  void WriteCamera(const Camera& camera);
  // pose_features.jsonl: per posed frame, the ORB keypoints that carry its pose (SLAM modes).
  void WritePoseFeatures(const std::vector<TrackedFrame>& frames);
  void WriteSummary(const nlohmann::json& summary);
  void Commit() { staged_.Commit(); }

 private:
  StagedDirectory staged_;
};

// The part of summary.json every mode shares: yields per source and per map, invalid
// reasons, event counts, and (runs with markers) the marker-frame coverage. Modes add their
// own keys (timings, caches, bundle statistics) to the result.
nlohmann::json RunSummaryJson(const RunDescription& run, const FrameLog& log, const Publication& publication);

// The version and revision of the build, written into summary.json and effective_config.json.
nlohmann::json BuiltByJson();

nlohmann::json EventToJson(const MapEvent& event);
nlohmann::json MarkerMapJson(const std::vector<PublishedMap>& maps);

}  // namespace monotag
