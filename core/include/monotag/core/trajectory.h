#pragma once
// Timestamped poses and the TUM trajectory format (`t tx ty tz qx qy qz qw`, seconds).

#include <string>
#include <vector>

#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"

namespace monotag {

struct StampedPose {
  TimestampNs timestamp_ns = 0;
  Rigid3d world_from_body;  // body = camera for camera trajectories
};

using Trajectory = std::vector<StampedPose>;

// Throws IoError naming the file and line on malformed content.
Trajectory ReadTumTrajectory(const std::string& path);
// EuRoC ground-truth csv (`#timestamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, q_z, ...`).
Trajectory ReadEurocTrajectory(const std::string& path);
// Chooses by content: a line with commas is EuRoC csv, else TUM.
Trajectory ReadTrajectory(const std::string& path);

std::string FormatTumTrajectory(const Trajectory& trajectory);
void WriteTumTrajectory(const std::string& path, const Trajectory& trajectory);

}  // namespace monotag
