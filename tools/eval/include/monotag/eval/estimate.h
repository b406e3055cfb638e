#pragma once
// What an evaluation reads from a MonoTag output (frames.jsonl, or maps/*.tum) or from a
// single TUM file of another system.

#include <string>
#include <vector>

#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"

namespace monotag::eval {

struct EstimatedPose {
  int64_t frame = -1;  // input frame index; -1 when the source has none (TUM)
  TimestampNs timestamp_ns = 0;
  std::string map_id;
  bool metric = true;  // false for arbitrary-scale maps: evaluated with Sim(3) "shape"
  // How the pose came to be (MonoTag outputs only, empty otherwise): "live" (posed as it came
  // in a metric map), "metric-later" (posed as it came in a map made metric afterwards, by
  // metricisation or a merge), or the offline pass that posed it ("prefix-pnp", ...).
  std::string provenance;
  Rigid3d world_from_camera;
};

struct Estimate {
  std::vector<EstimatedPose> poses;  // valid poses only, in frame order
  int64_t total_frames = 0;          // ALL input frames, valid or not; 0 when unknown
};

// Accepts an output folder (frames.jsonl, else maps/*.tum), a frames.jsonl file, or a
// TUM file. Throws IoError naming the file and line on malformed content.
Estimate ReadEstimate(const std::string& path);

}  // namespace monotag::eval
