#pragma once
// A run as an HDF5 file for learning pipelines, laid out like robomimic's datasets
// (docs/exports.md): one demo per run, per-frame arrays under data/demo_0/obs/, and masks
// that say what is missing. An invalid pose is NaN and its mask 0: nothing is filled in.
//
//   data                      attrs: total (frames), format "monotag.hdf5/1"
//   data/demo_0               attrs: num_samples, source (the input), mode, maps (names)
//   data/demo_0/obs/timestamp_s          float64 [N]
//   data/demo_0/obs/frame_index          int64 [N]  (the frame of the input)
//   data/demo_0/obs/image_ref            string [N] (the input's image of the frame)
//   data/demo_0/obs/camera_pose          float64 [N,7] world_from_camera tx ty tz qw qx qy qz
//   data/demo_0/obs/camera_valid         uint8 [N]
//   data/demo_0/obs/camera_map           int32 [N]  (index into attrs maps, -1: none)
//   data/demo_0/obs/wrist_NAME_camera_pose / _camera_valid   camera_from_body
//   data/demo_0/obs/wrist_NAME_world_pose / _world_valid     world_from_body

#include <string>

#include "monotag/export/run_records.h"

namespace monotag {

// The same records give the same bytes (no object times are recorded). Throws IoError.
void WriteHdf5Export(const RunRecords& run, const std::string& path);

}  // namespace monotag
