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

namespace monotag {

struct MarkerRecord {
  AdmittedMarker admission;
  std::string role;  // anchor, board, wrist, undeclared
};

struct FrameRecord {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  CameraRecord camera;
  std::vector<MarkerRecord> markers;
};

class FrameLog {
 public:
  // Frames in input order.
  void Add(int64_t frame, TimestampNs timestamp_ns, std::vector<MarkerRecord> markers = {});
  // One camera block per record, in the same frames; a mismatch is a broken invariant.
  void AttachCameras(const std::vector<CameraRecord>& cameras);

  const std::vector<FrameRecord>& records() const { return records_; }
  size_t size() const { return records_.size(); }
  bool empty() const { return records_.empty(); }

 private:
  std::vector<FrameRecord> records_;
};

nlohmann::json FrameRecordToJson(const FrameRecord& record);

}  // namespace monotag
