#pragma once
// One record per input frame (frames.jsonl, schema monotag.frame/1, docs/outputs.md).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"
#include "monotag/frontend/marker_admission.h"

namespace monotag::cli {

struct MarkerRecord {
  AdmittedMarker admission;
  std::string role;  // anchor, board, wrist, undeclared
};

struct CameraRecord {
  bool valid = false;
  Rigid3d world_from_camera;
  std::string source = "invalid";    // marker, marker+orb, orb, invalid
  std::string metric_state = "lost";  // metric, metric-pending, arbitrary-scale, lost
  std::string map_id;
  int map_revision = 0;
  bool metric_recovered_later = false;  // tracked while arbitrary-scale, metric in the final map
  int inliers = 0;  // corner (or point) correspondences supporting the pose
  double rms_px = 0.0;
  double confidence = 0.0;
  std::string consistency = "unobserved";  // consistent, residual-warning, conflict, unobserved
  std::vector<int> consistency_marker_ids;
  double consistency_max_rms_px = 0.0;
  std::string reason = "no_markers";  // why a frame is invalid ("ok" when valid)
};

struct FrameRecord {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  CameraRecord camera;
  std::vector<MarkerRecord> markers;
};

nlohmann::json FrameRecordToJson(const FrameRecord& record);

}  // namespace monotag::cli
