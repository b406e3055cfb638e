#pragma once
// Reference camera poses at the estimate's timestamps (docs/evaluation.md): the reference
// is only ever interpolated, never the estimate. A reference of body poses (a LiDAR-visual-
// inertial device's odometry, a motion-capture body) becomes camera poses through the fixed
// camera_from_body extrinsic: world_from_camera(t) = world_from_body(t + offset) ·
// camera_from_body⁻¹, SE(3)-interpolated (slerp and linear) between the two reference
// samples around t + offset, and refused where they are more than max_gap_s apart.

#include <vector>

#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"
#include "monotag/core/trajectory.h"

namespace monotag::eval {

struct ReferenceModel {
  Rigid3d camera_from_body;    // identity for a reference of camera poses
  double time_offset_s = 0.0;  // reference time = estimate time + offset
  double max_gap_s = 0.1;      // bracketing samples further apart give no reference
};

struct ReferenceAtTimes {
  Trajectory poses;      // world_from_camera at the times that have one, in time order
  int unreferenced = 0;  // times outside the reference or inside a gap: counted, not scored
};

// `reference`: world_from_body samples (any order). Throws ConfigError for a negative gap.
ReferenceAtTimes ReferenceAt(const Trajectory& reference, const std::vector<TimestampNs>& times,
                             const ReferenceModel& model);

}  // namespace monotag::eval
