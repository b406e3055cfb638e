#pragma once
// The marker half of `monotag run` (modes markers and full): the marker configuration,
// detection, admission, IPPE branch history and the observation cache, frame by frame.

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "monotag/output/frame_log.h"
#include "monotag/frontend/marker_config.h"
#include "monotag/frontend/marker_detector.h"
#include "monotag/frontend/recording.h"
#include "observation_cache.h"
#include "monotag/run/run_common.h"
#include "monotag/run/run_config.h"

namespace monotag {

// Everything read before the output is staged: the cache must be read before staging
// replaces OUT.partial, and before --force replaces OUT.
struct MarkerSetup {
  MarkerConfig markers;
  RunConfig config;  // with the detector's dictionary taken from the marker configuration
  std::string cache_key;
  ObservationCache cache;
};
MarkerSetup PrepareMarkerSetup(const RunArgs& args, RunConfig config, const Recording& recording);

struct FrameMarkerResult {
  std::vector<AdmittedMarker> static_markers;  // anchors and board members, branch history applied
  std::vector<MarkerRecord> records;           // every detection, for frames.jsonl
  std::vector<std::array<Eigen::Vector2d, 4>> quads;  // every detection: kept out of ORB
  std::vector<WristMeasurement> wrists;               // one per declared constellation
};

class MarkerFrontEnd {
 public:
  // Observations are appended to `observations_path` as the run goes.
  MarkerFrontEnd(const MarkerSetup& setup, const std::string& observations_path);
  FrameMarkerResult Process(const RecordingFrame& frame, const Camera& camera);
  int cache_hits() const { return cache_hits_; }
  // After the last frame: warns when no declared marker was ever detected (a wrong
  // dictionary or wrong ids in markers.json), naming what was decoded instead.
  void WarnIfNoDeclaredMarkerWasSeen() const;

 private:
  const MarkerSetup& setup_;
  std::unique_ptr<MarkerDetector> detector_;
  AdmissionOptions admission_;
  ObservationWriter observations_;
  MarkerBranchHistory history_;
  int cache_hits_ = 0;
  int64_t frames_ = 0;
  int64_t declared_detections_ = 0;
  std::map<int, int64_t> undeclared_ids_;  // id -> detections
};

}  // namespace monotag
