#include "monotag/tracker/wrist_poses.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "monotag/core/angles.h"

#include "marker_only/rigid_group_pose.h"

namespace monotag {

std::vector<WristMeasurement> MeasureWrists(const Camera& camera, const std::vector<AdmittedMarker>& markers,
                                            const std::vector<RigidMarkerGroup>& constellations,
                                            const WristOptions& options) {
  std::vector<WristMeasurement> result;
  for (const RigidMarkerGroup& group : constellations) {
    WristMeasurement wrist;
    wrist.name = group.name;
    std::map<int, Rigid3d> body_from_marker;
    for (const LayoutMarker& m : group.markers) body_from_marker[m.id] = m.group_from_marker;
    std::vector<const AdmittedMarker*> seen;
    bool any_accepted = false;
    for (const AdmittedMarker& m : markers)
      if (body_from_marker.count(m.detection.id)) {
        seen.push_back(&m);
        any_accepted = any_accepted || m.accepted;
      }
    if (!seen.empty()) {
      wrist.reason = "no_accepted_marker";
      if (any_accepted) {
        GroupPoseOptions group_options;
        group_options.max_rms_px = options.max_rms_px;
        const GroupPose pose = EstimateGroupPose(camera, seen, body_from_marker, group_options);
        wrist.valid = pose.valid;
        wrist.reason = pose.valid ? "ok" : pose.reason;
        if (pose.valid) {
          wrist.source = "measured";
          wrist.camera_from_body = pose.camera_from_group;
          wrist.marker_ids = pose.marker_ids;
          wrist.rms_px = pose.rms_px;
        }
      }
    }
    result.push_back(std::move(wrist));
  }
  return result;
}

int ReevaluateShortGaps(const RigidMarkerGroup& group, const WristSequence& sequence, const WristOptions& options) {
  std::map<int, Rigid3d> body_from_marker;
  for (const LayoutMarker& m : group.markers) body_from_marker[m.id] = m.group_from_marker;
  const size_t n = sequence.measurements.size();
  const TimestampNs window_ns = SecondsToNs(options.short_gap_s);
  int changed = 0;
  for (size_t i = 0; i < n; ++i) {
    WristMeasurement& wrist = *sequence.measurements[i];
    if (wrist.valid || wrist.reason != "single_unresolved") continue;
    const AdmittedMarker* single = nullptr;
    for (const AdmittedMarker* m : sequence.markers[i])
      if (m->accepted && body_from_marker.count(m->detection.id)) single = m;
    if (!single || single->hypotheses.size() < 2) continue;
    // The nearest measured pose on either side within the window.
    const WristMeasurement* reference = nullptr;
    TimestampNs nearest = window_ns + 1;
    const auto consider = [&](size_t j) {
      const WristMeasurement& other = *sequence.measurements[j];
      const TimestampNs gap = std::llabs(sequence.times[j] - sequence.times[i]);
      if (other.valid && other.source == "measured" && gap < nearest) nearest = gap, reference = &other;
      return gap <= window_ns;
    };
    for (size_t j = i + 1; j < n && consider(j);) ++j;
    for (size_t j = i; j-- > 0 && consider(j);) {
    }
    if (!reference) continue;
    std::vector<std::pair<double, size_t>> angles;
    for (size_t h = 0; h < single->hypotheses.size(); ++h) {
      const Rigid3d candidate =
          single->hypotheses[h].camera_from_marker * body_from_marker.at(single->detection.id).Inverse();
      angles.push_back({RotationAngleBetween(candidate.rotation, reference->camera_from_body.rotation) * kRadToDeg, h});
    }
    std::sort(angles.begin(), angles.end());
    if (angles[0].first > options.max_branch_angle_deg || angles[1].first < options.branch_margin * angles[0].first)
      continue;
    const MarkerPoseHypothesis& chosen = single->hypotheses[angles[0].second];
    if (chosen.rms_px > options.max_rms_px) continue;
    wrist.valid = true;
    wrist.reason = "ok";
    wrist.source = "short-gap-reevaluated";
    wrist.camera_from_body = chosen.camera_from_marker * body_from_marker.at(single->detection.id).Inverse();
    wrist.marker_ids = {single->detection.id};
    wrist.rms_px = chosen.rms_px;
    ++changed;
  }
  return changed;
}

}  // namespace monotag
