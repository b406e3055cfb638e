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
