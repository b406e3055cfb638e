#pragma once
// Per-map camera trajectories of a run in common formats, valid frames only (an invalid
// frame is left out, never filled):
//   tum    MAP.tum: timestamp_s tx ty tz qx qy qz qw
//   euroc  MAP.csv: #timestamp [ns], p_RS_R_x [m], ... q_RS_w [], q_RS_x [] ... (EuRoC
//          ground-truth columns, world_from_camera)
//   kitti  MAP.txt: the 3x4 world_from_camera row-major per line, and MAP.times.txt with
//          "frame timestamp_s" of each line (KITTI poses carry no time of their own)

#include <string>

#include "monotag/export/run_records.h"

namespace monotag {

// Writes one file (two for kitti) per map into `folder`; returns how many poses it wrote.
int WriteTrajectoryExport(const RunRecords& run, const std::string& format, const std::string& folder);

}  // namespace monotag
