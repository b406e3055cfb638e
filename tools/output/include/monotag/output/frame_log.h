#pragma once
// The run's one record per input frame (frames.jsonl, schema monotag.frame/1,
// docs/outputs.md): the frame log owns every record. The front end adds a frame's marker
// block as the frame passes; the publication (publication.h) attaches the camera blocks at
// the end, matched by frame number.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/core/time.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/tracker/publication.h"
#include "monotag/tracker/wrist_poses.h"

namespace monotag {

struct MarkerRecord {
  AdmittedMarker admission;
  std::string role;  // anchor, board, wrist, undeclared
};

// A wrist constellation in one frame: measured in the camera, and in the world when the
// frame has a valid metric camera pose.
struct WristRecord {
  WristMeasurement measured;
  bool in_world = false;
  Rigid3d world_from_body;
};

struct FrameRecord {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  CameraRecord camera;
  std::vector<MarkerRecord> markers;
  std::vector<WristRecord> wrists;  // one per declared constellation
};

class FrameLog {
 public:
  // Frames in input order.
  void Add(int64_t frame, TimestampNs timestamp_ns, std::vector<MarkerRecord> markers = {},
           std::vector<WristMeasurement> wrists = {});
  // One camera block per record, in the same frames; a mismatch is a broken invariant.
  // Wrists measured in a frame with a valid metric camera pose get their world pose.
  void AttachCameras(const std::vector<CameraRecord>& cameras);
  // The offline wrist pass (wrist_poses.h), before AttachCameras: returns the frames
  // re-evaluated per constellation.
  std::vector<int> ReevaluateWristShortGaps(const std::vector<RigidMarkerGroup>& constellations,
                                            const WristOptions& options = {});

  const std::vector<FrameRecord>& records() const { return records_; }
  size_t size() const { return records_.size(); }
  bool empty() const { return records_.empty(); }

 private:
  std::vector<FrameRecord> records_;
};

nlohmann::json FrameRecordToJson(const FrameRecord& record);

}  // namespace monotag
