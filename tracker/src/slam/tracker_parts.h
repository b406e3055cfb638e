#pragma once
// The parts the MonocularTracker's own sources (slam/monocular_tracker.cc,
// slam/tracker_*.cc, metric/tracker_anchors.cc) call: private to the tracker module.

#include "metric/marker_tracking.h"
#include "monotag/tracker/monocular_tracker.h"
#include "slam/frame_tracker.h"
#include "slam/local_mapping.h"
#include "slam/loop_closing.h"
#include "slam/loop_consistency.h"
#include "slam/map_merging.h"
#include "slam/point_fusion.h"
#include "slam/two_view_initializer.h"

#include <cstdint>
#include <cstdlib>
#include <limits>

namespace monotag {

// How many frames lie between a keyframe and `frame` of this recording; a keyframe loaded
// from a saved Atlas (no frame index) is never near in time.
inline int64_t FrameGap(const KeyFrame& keyframe, int64_t frame) {
  return keyframe.frame.valid() ? std::llabs(keyframe.frame.value() - frame) : std::numeric_limits<int64_t>::max();
}

}  // namespace monotag
