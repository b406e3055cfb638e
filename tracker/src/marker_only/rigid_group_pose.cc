#include "marker_only/rigid_group_pose.h"

#include <algorithm>

#include "monotag/backend/marker_bundle_adjustment.h"

namespace monotag {
namespace {

bool HasPose(const AdmittedMarker& m) { return !m.hypotheses.empty(); }
bool Resolved(const AdmittedMarker& m) { return m.accepted && m.ambiguity == MarkerAmbiguity::kResolved; }

double Rms(const Camera& camera, const Rigid3d& camera_from_group, const Rigid3d& group_from_marker,
           const AdmittedMarker& m) {
  return MarkerObservationRms(camera, camera_from_group, group_from_marker, m.side_m, m.detection.corners_px);
}

}  // namespace

GroupPose EstimateGroupPose(const Camera& camera, const std::vector<const AdmittedMarker*>& markers,
                            const std::map<int, Rigid3d>& group_from_marker, const GroupPoseOptions& options) {
  GroupPose out;
  std::vector<const AdmittedMarker*> members, assists;
  for (const AdmittedMarker* m : markers) {
    if (!group_from_marker.count(m->detection.id) || !HasPose(*m)) continue;
    (m->accepted ? members : assists).push_back(m);
  }
  if (members.empty()) {
    out.reason = assists.empty() ? "no_markers" : "no_admitted_marker";
    return out;
  }

  // Candidates from every branch of every admitted member; score = members agreeing, plus
  // assist-only votes at their small weight, ties broken by the summed RMS.
  double best_score = 0.0, best_sum = 0.0;
  bool best_from_resolved = false;
  Rigid3d best;
  for (const AdmittedMarker* seed : members) {
    const size_t branches = Resolved(*seed) ? 1 : seed->hypotheses.size();
    for (size_t h = 0; h < branches; ++h) {
      const Rigid3d candidate =
          seed->hypotheses[h].camera_from_marker * group_from_marker.at(seed->detection.id).Inverse();
      double score = 0.0, sum = 0.0;
      for (const AdmittedMarker* m : members) {
        const double rms = Rms(camera, candidate, group_from_marker.at(m->detection.id), *m);
        if (rms <= options.inlier_rms_px) {
          score += 1.0;
          sum += rms;
        }
      }
      for (const AdmittedMarker* m : assists) {
        if (Rms(camera, candidate, group_from_marker.at(m->detection.id), *m) <= options.inlier_rms_px)
          score += options.assist_weight;
      }
      if (score > best_score || (score == best_score && score > 0.0 && sum < best_sum)) {
        best_score = score;
        best_sum = sum;
        best = candidate;
        best_from_resolved = Resolved(*seed);
      }
    }
  }
  if (best_score < 1.0) {
    out.reason = "no_consistent_marker";
    return out;
  }
  std::vector<const AdmittedMarker*> support, assist_support;
  for (const AdmittedMarker* m : members)
    if (Rms(camera, best, group_from_marker.at(m->detection.id), *m) <= options.inlier_rms_px) support.push_back(m);
  for (const AdmittedMarker* m : assists)
    if (Rms(camera, best, group_from_marker.at(m->detection.id), *m) <= options.inlier_rms_px)
      assist_support.push_back(m);
  // One marker alone gives a pose only when its own branch is resolved; assist votes do not
  // change that (they may only choose between branches when full-weight evidence exists).
  if (support.size() == 1 && !best_from_resolved) {
    out.reason = "single_unresolved";
    return out;
  }

  std::vector<Rigid3d> cameras = {best};
  std::vector<Rigid3d> poses;
  std::vector<double> sides;
  std::vector<MarkerCornerObservation> observations;
  auto add = [&](const AdmittedMarker* m, double weight) {
    MarkerCornerObservation o;
    o.camera = 0;
    o.marker = static_cast<int>(poses.size());
    o.corners_px = m->detection.corners_px;
    o.weight = weight;
    observations.push_back(o);
    poses.push_back(group_from_marker.at(m->detection.id));
    sides.push_back(m->side_m);
  };
  for (const AdmittedMarker* m : support) add(m, 1.0);
  for (const AdmittedMarker* m : assist_support) add(m, options.assist_weight);
  MarkerBundleOptions pose_only;
  pose_only.num_threads = 1;
  const MarkerBundleSummary summary =
      SolveMarkerBundle(camera, &cameras, &poses, sides, {false}, std::vector<bool>(poses.size(), true), observations,
                        pose_only);
  out.camera_from_group = cameras[0];
  double sum = 0.0;
  for (size_t i = 0; i < support.size(); ++i) {
    const double rms = summary.observation_rms_px[i];
    sum += rms * rms;
    out.max_marker_rms_px = std::max(out.max_marker_rms_px, rms);
    out.marker_ids.push_back(support[i]->detection.id);
  }
  for (const AdmittedMarker* m : assist_support) out.assist_ids.push_back(m->detection.id);
  out.rms_px = std::sqrt(sum / support.size());
  if (!summary.usable || !(out.rms_px <= options.max_rms_px)) {
    out.reason = "pose_rms";
    return out;
  }
  out.valid = true;
  out.reason = "ok";
  return out;
}

}  // namespace monotag
