#include "monotag/eval/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "monotag/core/alignment.h"
#include "monotag/core/angles.h"
#include "monotag/core/errors.h"
#include "monotag/core/json_geometry.h"

namespace monotag::eval {
namespace {

struct Pair {
  const EstimatedPose* estimate;
  const StampedPose* reference;
};

const StampedPose* Associate(const Trajectory& reference, TimestampNs t, TimestampNs tolerance) {
  auto it = std::lower_bound(reference.begin(), reference.end(), t,
                             [](const StampedPose& p, TimestampNs value) { return p.timestamp_ns < value; });
  const StampedPose* best = nullptr;
  TimestampNs best_gap = tolerance + 1;
  for (auto candidate : {it, it == reference.begin() ? it : it - 1}) {
    if (candidate == reference.end()) continue;
    const TimestampNs gap = std::llabs(candidate->timestamp_ns - t);
    if (gap < best_gap) {
      best_gap = gap;
      best = &*candidate;
    }
  }
  return best_gap <= tolerance ? best : nullptr;
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = q * (values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(position));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  return values[lo] + (position - lo) * (values[hi] - values[lo]);
}

double Rms(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / values.size());
}

// Splits the pairs (in time order) into uninterrupted intervals.
std::vector<std::vector<Pair>> Intervals(const std::vector<Pair>& pairs, const EvalOptions& options) {
  std::vector<std::vector<Pair>> intervals;
  std::vector<double> gaps;
  for (size_t i = 1; i < pairs.size(); ++i)
    gaps.push_back(NsToSeconds(pairs[i].estimate->timestamp_ns - pairs[i - 1].estimate->timestamp_ns));
  const double median_gap = Percentile(gaps, 0.5);
  for (size_t i = 0; i < pairs.size(); ++i) {
    bool continues = false;
    if (i > 0) {
      const EstimatedPose& a = *pairs[i - 1].estimate;
      const EstimatedPose& b = *pairs[i].estimate;
      continues = (a.frame >= 0 && b.frame >= 0)
                      ? b.frame == a.frame + 1
                      : gaps[i - 1] <= options.max_gap_factor * median_gap;
    }
    if (!continues) intervals.emplace_back();
    intervals.back().push_back(pairs[i]);
  }
  return intervals;
}

// Position errors (in pair order) split by how each pose came to be.
std::vector<ProvenanceReport> ByProvenance(const std::vector<Pair>& pairs, const std::vector<double>& errors) {
  std::map<std::string, std::vector<double>> split;
  for (size_t i = 0; i < pairs.size(); ++i)
    if (!pairs[i].estimate->provenance.empty()) split[pairs[i].estimate->provenance].push_back(errors[i]);
  const auto rank = [](const std::string& provenance) { return provenance == "live" ? 0 : provenance == "metric-later" ? 1 : 2; };
  std::vector<ProvenanceReport> out;
  for (const auto& [provenance, values] : split)
    out.push_back({provenance, static_cast<int>(values.size()), Rms(values), *std::max_element(values.begin(), values.end())});
  std::stable_sort(out.begin(), out.end(), [&](const auto& a, const auto& b) { return rank(a.provenance) < rank(b.provenance); });
  return out;
}

MapReport EvaluateMap(const std::string& map_id, const std::vector<Pair>& pairs, int64_t total_frames,
                      const EvalOptions& options) {
  MapReport report;
  report.map_id = map_id;
  report.frames = static_cast<int>(pairs.size());
  report.coverage = total_frames > 0 ? static_cast<double>(pairs.size()) / total_frames : 0.0;
  const bool metric = std::all_of(pairs.begin(), pairs.end(), [](const Pair& p) { return p.estimate->metric; });
  report.align = metric ? "se3" : "sim3";

  std::vector<Eigen::Vector3d> est, ref;
  for (const Pair& p : pairs) {
    est.push_back(p.estimate->world_from_camera.translation);
    ref.push_back(p.reference->world_from_body.translation);
  }
  const auto sim3 = AlignUmeyama(est, ref, /*estimate_scale=*/true);
  const auto se3 = AlignUmeyama(est, ref, /*estimate_scale=*/false);
  if (!sim3 || !se3) {
    // Too few or collinear samples: align by the first pose (rotation and position).
    const Rigid3d ref_from_est = pairs.front().reference->world_from_body *
                                 pairs.front().estimate->world_from_camera.Inverse();
    report.ref_from_est = Sim3d(ref_from_est);
    report.sim3_scale = 1.0;
    report.align = "first-pose";
  } else {
    report.ref_from_est = metric ? *se3 : *sim3;
    report.sim3_scale = sim3->scale();
  }
  if (options.given_ref_from_est) {
    report.ref_from_est = *options.given_ref_from_est;
    report.align = "given";
  }

  std::vector<double> position_errors, rotation_errors, sim3_errors;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Rigid3d aligned = report.ref_from_est.TransformPose(pairs[i].estimate->world_from_camera);
    report.aligned_positions.push_back(aligned.translation);
    report.reference_positions.push_back(ref[i]);
    position_errors.push_back((aligned.translation - ref[i]).norm());
    rotation_errors.push_back(
        RotationAngleBetween(aligned.rotation, pairs[i].reference->world_from_body.rotation) * kRadToDeg);
    if (sim3) sim3_errors.push_back(((*sim3) * est[i] - ref[i]).norm());
  }
  report.by_provenance = ByProvenance(pairs, position_errors);
  report.ate_rmse_m = Rms(position_errors);
  report.ate_median_m = Percentile(position_errors, 0.5);
  report.ate_p95_m = Percentile(position_errors, 0.95);
  report.ate_max_m = *std::max_element(position_errors.begin(), position_errors.end());
  report.rot_rmse_deg = Rms(rotation_errors);
  report.sim3_ate_rmse_m = Rms(sim3_errors.empty() ? position_errors : sim3_errors);

  // RPE over delta seconds, only inside uninterrupted intervals; the estimate's relative
  // translation is scaled by the alignment scale (1 for metric maps).
  const double scale = report.ref_from_est.scale();
  std::vector<double> trans_errors, rot_errors;
  const TimestampNs delta = SecondsToNs(options.rpe_delta_s);
  const TimestampNs slack = SecondsToNs(options.association_tolerance_s);
  for (const auto& interval : Intervals(pairs, options)) {
    size_t j = 0;
    for (size_t i = 0; i < interval.size(); ++i) {
      const TimestampNs target = interval[i].estimate->timestamp_ns + delta;
      j = std::max(j, i + 1);
      while (j < interval.size() && interval[j].estimate->timestamp_ns < target - slack) ++j;
      if (j >= interval.size()) break;
      if (std::llabs(interval[j].estimate->timestamp_ns - target) > slack) continue;
      const Rigid3d est_rel = interval[i].estimate->world_from_camera.Inverse() * interval[j].estimate->world_from_camera;
      const Rigid3d ref_rel = interval[i].reference->world_from_body.Inverse() * interval[j].reference->world_from_body;
      const Rigid3d scaled_est(est_rel.rotation, est_rel.translation * scale);
      const Rigid3d error = ref_rel.Inverse() * scaled_est;
      trans_errors.push_back(error.translation.norm() * 1000.0);
      rot_errors.push_back(RotationVectorFromQuaternion(error.rotation).norm() * kRadToDeg);
    }
  }
  report.rpe_pairs = static_cast<int>(trans_errors.size());
  report.rpe_1s_trans_mm = Rms(trans_errors);
  report.rpe_1s_rot_deg = Rms(rot_errors);
  return report;
}

nlohmann::json MapJson(const MapReport& m) {
  return {{"map_id", m.map_id},
          {"align", m.align},
          {"frames", m.frames},
          {"coverage", m.coverage},
          {"ate_rmse_m", m.ate_rmse_m},
          {"ate_median_m", m.ate_median_m},
          {"ate_p95_m", m.ate_p95_m},
          {"ate_max_m", m.ate_max_m},
          {"rot_rmse_deg", m.rot_rmse_deg},
          {"rpe_1s_trans_mm", m.rpe_1s_trans_mm},
          {"rpe_1s_rot_deg", m.rpe_1s_rot_deg},
          {"rpe_pairs", m.rpe_pairs},
          {"sim3_scale", m.sim3_scale},
          {"sim3_ate_rmse_m", m.sim3_ate_rmse_m},
          {"by_provenance", [&] {
             nlohmann::json kinds = nlohmann::json::array();
             for (const ProvenanceReport& p : m.by_provenance)
               kinds.push_back({{"provenance", p.provenance}, {"frames", p.frames}, {"ate_rmse_m", p.ate_rmse_m},
                                {"ate_max_m", p.ate_max_m}});
             return kinds;
           }()},
          {"ref_from_est", [&] {
             nlohmann::json a = PoseToJson(m.ref_from_est.ToRigid());
             a["scale"] = m.ref_from_est.scale();
             return a;
           }()}};
}

// Why an estimate and a reference hardly meet in time: their spans, and the unit ratio when
// the spans differ by a power of 1000 (nanoseconds read as seconds, or milliseconds).
std::string TimeSpanHint(const Estimate& estimate, const Trajectory& reference) {
  if (estimate.poses.empty() || reference.empty()) return "";
  const auto [first, last] = std::minmax_element(
      estimate.poses.begin(), estimate.poses.end(),
      [](const EstimatedPose& a, const EstimatedPose& b) { return a.timestamp_ns < b.timestamp_ns; });
  const double e0 = NsToSeconds(first->timestamp_ns);
  const double e1 = NsToSeconds(last->timestamp_ns);
  const double r0 = NsToSeconds(reference.front().timestamp_ns);
  const double r1 = NsToSeconds(reference.back().timestamp_ns);
  char spans[256];
  std::snprintf(spans, sizeof(spans), "; the estimate spans %.6g to %.6g s, the reference %.6g to %.6g s", e0, e1, r0,
                r1);
  std::string hint = spans;
  const double ratio = (e1 - e0) / std::max(r1 - r0, 1e-12);
  for (const double unit : {1e3, 1e6, 1e9}) {
    if (std::abs(ratio / unit - 1.0) < 0.1 || std::abs(ratio * unit - 1.0) < 0.1) {
      std::snprintf(spans, sizeof(spans), ": their durations differ by a factor of %.0e, so their time units differ",
                    ratio > 1.0 ? unit : 1.0 / unit);
      return hint + spans;
    }
  }
  if (e1 < r0 || r1 < e0) hint += ": they do not overlap";
  return hint;
}

}  // namespace

EvalReport Evaluate(const Estimate& estimate, const Trajectory& reference_in, const EvalOptions& options) {
  if (!(options.association_tolerance_s > 0.0))
    throw ConfigError("the association tolerance must be positive, got " + std::to_string(options.association_tolerance_s) + " s");
  if (!(options.rpe_delta_s > 0.0))
    throw ConfigError("the RPE interval must be positive, got " + std::to_string(options.rpe_delta_s) + " s");
  Trajectory reference = reference_in;
  std::sort(reference.begin(), reference.end(),
            [](const StampedPose& a, const StampedPose& b) { return a.timestamp_ns < b.timestamp_ns; });
  const TimestampNs tolerance = SecondsToNs(options.association_tolerance_s);
  std::map<std::string, std::vector<Pair>> by_map;
  int64_t associated = 0;
  for (const EstimatedPose& pose : estimate.poses) {
    if (const StampedPose* ref = Associate(reference, pose.timestamp_ns, tolerance)) {
      by_map[pose.map_id].push_back({&pose, ref});
      ++associated;
    }
  }
  if (associated < options.min_associated_poses)
    throw RunError("only " + std::to_string(associated) + " of " + std::to_string(estimate.poses.size()) +
                   " estimated poses could be associated with the " + std::to_string(reference.size()) +
                   " reference poses within " + std::to_string(options.association_tolerance_s) + " s (at least " +
                   std::to_string(options.min_associated_poses) + " are needed for a score)" +
                   TimeSpanHint(estimate, reference));
  EvalReport report;
  report.associated_poses = associated;
  report.valid_frames = static_cast<int64_t>(estimate.poses.size());
  report.total_frames = estimate.total_frames > 0 ? estimate.total_frames
                                                  : static_cast<int64_t>(reference.size());
  for (auto& [map_id, pairs] : by_map) {
    std::sort(pairs.begin(), pairs.end(),
              [](const Pair& a, const Pair& b) { return a.estimate->timestamp_ns < b.estimate->timestamp_ns; });
    report.maps.push_back(EvaluateMap(map_id, pairs, report.total_frames, options));
  }
  // Primary = most evaluated frames, never chosen by error; ties broken by map id.
  std::stable_sort(report.maps.begin(), report.maps.end(),
                   [](const MapReport& a, const MapReport& b) { return a.frames > b.frames; });
  return report;
}

nlohmann::json ReportToJson(const EvalReport& report) {
  nlohmann::json j;
  j["schema"] = "monotag.eval/1";
  j["primary"] = report.maps.empty() ? nlohmann::json() : MapJson(report.maps.front());
  j["maps"] = nlohmann::json::array();
  for (const MapReport& m : report.maps) j["maps"].push_back(MapJson(m));
  j["total_frames"] = report.total_frames;
  j["valid_frames"] = report.valid_frames;
  j["associated_poses"] = report.associated_poses;
  j["num_maps"] = report.maps.size();
  return j;
}

Sim3d PrimaryAlignmentFromJson(const nlohmann::json& report, const std::string& name) {
  const auto& primary = report.is_object() && report.contains("primary") ? report["primary"] : nlohmann::json();
  if (!primary.is_object() || !primary.contains("ref_from_est"))
    throw ConfigError("'" + name + "' holds no primary map alignment (an eval report's primary.ref_from_est)");
  const auto& a = primary["ref_from_est"];
  const bool numbers = a.is_object() && a.contains("q_wxyz") && a["q_wxyz"].is_array() && a.contains("scale") &&
                       a["scale"].is_number() &&
                       std::all_of(a["q_wxyz"].begin(), a["q_wxyz"].end(), [](const auto& v) { return v.is_number(); });
  if (!numbers) throw ConfigError("'" + name + "': primary.ref_from_est needs numbers q_wxyz, t_m and scale");
  const double scale = a["scale"].get<double>();
  if (!(scale > 0.0) || !std::isfinite(scale))
    throw ConfigError("'" + name + "': primary.ref_from_est.scale must be positive, got " + std::to_string(scale));
  const Rigid3d rigid = PoseFromJson(a, name + ": primary.ref_from_est");
  return Sim3d(scale, rigid.rotation, rigid.translation);
}

std::string FormatReportTable(const EvalReport& report) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof(line), "%-10s %-5s %7s %8s %10s %10s %10s %9s %10s %9s %8s\n", "map", "align",
                "frames", "coverage", "ate_rmse_m", "ate_med_m", "ate_max_m", "rot_deg", "rpe1s_mm",
                "rpe1s_deg", "scale");
  out += line;
  for (const MapReport& m : report.maps) {
    std::snprintf(line, sizeof(line), "%-10s %-5s %7d %8.3f %10.4f %10.4f %10.4f %9.3f %10.2f %9.3f %8.4f\n",
                  m.map_id.c_str(), m.align.c_str(), m.frames, m.coverage, m.ate_rmse_m, m.ate_median_m,
                  m.ate_max_m, m.rot_rmse_deg, m.rpe_1s_trans_mm, m.rpe_1s_rot_deg, m.sim3_scale);
    out += line;
  }
  std::snprintf(line, sizeof(line), "total frames %lld, valid %lld, associated %lld, maps %zu\n",
                static_cast<long long>(report.total_frames), static_cast<long long>(report.valid_frames),
                static_cast<long long>(report.associated_poses), report.maps.size());
  out += line;
  // Where a map's error comes from, when its poses came to be in more than one way.
  for (const MapReport& m : report.maps) {
    if (m.by_provenance.size() < 2) continue;
    out += m.map_id + " by provenance:";
    for (const ProvenanceReport& p : m.by_provenance) {
      std::snprintf(line, sizeof(line), " %s %d frames ATE %.4f m (max %.4f)", p.provenance.c_str(), p.frames,
                    p.ate_rmse_m, p.ate_max_m);
      out += line + std::string(&p == &m.by_provenance.back() ? "\n" : ",");
    }
  }
  return out;
}

}  // namespace monotag::eval
