#include "monotag/eval/reference.h"

#include <algorithm>

#include "monotag/core/errors.h"

namespace monotag::eval {

ReferenceAtTimes ReferenceAt(const Trajectory& reference, const std::vector<TimestampNs>& times,
                             const ReferenceModel& model) {
  if (!(model.max_gap_s >= 0.0)) throw ConfigError("reference: the largest interpolation gap must be >= 0");
  Trajectory sorted = reference;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.timestamp_ns < b.timestamp_ns; });
  const Rigid3d body_from_camera = model.camera_from_body.Inverse();
  const TimestampNs offset = SecondsToNs(model.time_offset_s), gap = SecondsToNs(model.max_gap_s);
  ReferenceAtTimes result;
  for (const TimestampNs t : times) {
    const TimestampNs at = t + offset;
    const auto after = std::lower_bound(sorted.begin(), sorted.end(), at,
                                        [](const StampedPose& p, TimestampNs time) { return p.timestamp_ns < time; });
    Rigid3d world_from_body;
    if (after != sorted.end() && after->timestamp_ns == at) {
      world_from_body = after->world_from_body;
    } else if (after == sorted.begin() || after == sorted.end() || after->timestamp_ns - (after - 1)->timestamp_ns > gap) {
      ++result.unreferenced;
      continue;
    } else {
      const StampedPose& a = *(after - 1);
      const StampedPose& b = *after;
      const double s = static_cast<double>(at - a.timestamp_ns) / static_cast<double>(b.timestamp_ns - a.timestamp_ns);
      world_from_body = Rigid3d(a.world_from_body.rotation.slerp(s, b.world_from_body.rotation),
                                (1.0 - s) * a.world_from_body.translation + s * b.world_from_body.translation);
    }
    result.poses.push_back({t, world_from_body * body_from_camera});
  }
  return result;
}

}  // namespace monotag::eval
