#pragma once
// Wall-clock time spent per stage of the tracker, accumulated over a run and reported in
// summary.json (never part of the deterministic outputs). Stages are timed with ScopedTimer.

#include "monotag/core/stopwatch.h"

namespace monotag {

struct StageTimings {
  double extraction_s = 0.0;     // ORB features and marker masks
  double tracking_s = 0.0;       // pose per frame: matching, pose-only and joint refinement
  double initialization_s = 0.0; // two-view and marker-seeded starts
  double triangulation_s = 0.0;
  double local_bundle_s = 0.0;
  double metric_s = 0.0;         // metricisation and anchor registration
  double loop_closure_s = 0.0;   // place recognition, verification and correction
};

}  // namespace monotag
