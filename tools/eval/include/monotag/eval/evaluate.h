#pragma once
// Trajectory evaluation (docs/evaluation.md): per-map alignment to the reference (SE(3) for
// metric maps, Sim(3) "shape" for arbitrary-scale ones), ATE, 1 s RPE over uninterrupted
// valid intervals, coverage over all input frames, and a primary map chosen by sample count.

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "monotag/core/sim3.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/estimate.h"

namespace monotag::eval {

struct EvalOptions {
  double association_tolerance_s = 0.02;
  double rpe_delta_s = 1.0;
  // Two poses are in one uninterrupted interval when their frame indices are consecutive,
  // or (sources without frame indices) when their time gap is at most this factor times
  // the median gap.
  double max_gap_factor = 1.5;
  // Fewer associated poses than this make no score: one pose aligns onto its reference
  // exactly and would report an ATE of 0.
  int min_associated_poses = 10;
  // Applied to every map instead of fitting one (align "given"): another run's alignment,
  // so a run in a saved Atlas is scored in the world of the run that made it.
  std::optional<Sim3d> given_ref_from_est;
};

// The error of one kind of pose within a map, under the map's alignment.
struct ProvenanceReport {
  std::string provenance;  // as EstimatedPose::provenance
  int frames = 0;
  double ate_rmse_m = 0.0, ate_max_m = 0.0;
};

struct MapReport {
  std::string map_id;
  std::string align;  // "se3", "sim3", "given", or "first-pose" when fewer than 3 non-collinear samples
  int frames = 0;     // associated (evaluated) frames
  double coverage = 0.0;
  double ate_rmse_m = 0.0, ate_median_m = 0.0, ate_p95_m = 0.0, ate_max_m = 0.0;
  double rot_rmse_deg = 0.0;
  double rpe_1s_trans_mm = 0.0, rpe_1s_rot_deg = 0.0;
  int rpe_pairs = 0;
  double sim3_scale = 1.0;     // the scale a Sim(3) alignment would apply (diagnostic)
  double sim3_ate_rmse_m = 0.0;
  Sim3d ref_from_est;          // the alignment used
  // Live poses first, then those made metric later, then each offline pass; empty when the
  // estimate does not say how its poses came to be (a TUM file).
  std::vector<ProvenanceReport> by_provenance;
  std::vector<Eigen::Vector3d> aligned_positions, reference_positions;  // for plots
};

struct EvalReport {
  std::vector<MapReport> maps;  // sorted by frames, most first; maps[0] is primary
  int64_t total_frames = 0;
  int64_t valid_frames = 0;
  int64_t associated_poses = 0;  // valid poses with a reference within the tolerance
  bool has_primary() const { return !maps.empty(); }
};

// Throws RunError when fewer than options.min_associated_poses poses are associated (the
// message names the time spans when the estimate's and the reference's units differ), and
// ConfigError for non-positive tolerance or RPE interval.
EvalReport Evaluate(const Estimate& estimate, const Trajectory& reference, const EvalOptions& options);

nlohmann::json ReportToJson(const EvalReport& report);
// The primary map's alignment of a report written by ReportToJson (its "ref_from_est").
// Throws ConfigError naming what is missing.
Sim3d PrimaryAlignmentFromJson(const nlohmann::json& report, const std::string& name);
// A fixed-width table for terminals and RESULTS.md.
std::string FormatReportTable(const EvalReport& report);

}  // namespace monotag::eval
