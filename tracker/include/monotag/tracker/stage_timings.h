#pragma once
// Wall-clock time spent per stage of the tracker, accumulated over a run and reported in
// summary.json (never part of the deterministic outputs).

#include <chrono>

namespace monotag {

struct StageTimings {
  double extraction_s = 0.0;     // ORB features and marker masks
  double tracking_s = 0.0;       // pose per frame: matching, pose-only and joint refinement
  double initialization_s = 0.0; // two-view and marker-seeded starts
  double triangulation_s = 0.0;
  double local_bundle_s = 0.0;
  double metric_s = 0.0;         // metricisation and anchor registration
  double loop_closure_s = 0.0;   // place recognition, verification and correction
  double final_bundle_s = 0.0;
};

// Adds the lifetime of the scope to one stage.
class StageTimer {
 public:
  explicit StageTimer(double* seconds) : seconds_(seconds), start_(std::chrono::steady_clock::now()) {}
  ~StageTimer() { *seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double* seconds_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace monotag
