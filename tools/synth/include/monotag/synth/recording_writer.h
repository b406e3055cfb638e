#pragma once
// Writes a rendered scene as a recording folder (docs/recording_format.md) with its ground truth.
// The folder is built as `OUT.partial` and moved into place when complete, so an
// interrupted run never leaves a half recording under the final name.

#include <functional>
#include <string>

#include "monotag/core/rigid3.h"
#include "monotag/synth/scene.h"

namespace monotag::synth {

struct WriteOptions {
  bool force = false;
  int num_threads = 2;
  // > 0: also gt/odometry.tum, the pose of a device body rigidly fixed to the camera
  // (kCameraFromOdometryBody) sampled at this rate on a clock kOdometryClockOffsetS ahead
  // of the images', as a LiDAR-visual-inertial unit's odometry comes; gt/odometry.json
  // says both (docs/synthetic.md).
  double odometry_hz = 0.0;
  std::function<void(int done, int total)> progress;  // may be empty
};

struct WriteStats {
  int frames = 0;
  double render_seconds = 0.0;  // rendering only
  double total_seconds = 0.0;   // rendering + encoding + writing
};

// The odometry body: x forward, y left, z up, 4 cm behind and 2 cm above the camera.
Rigid3d CameraFromOdometryBody();
inline constexpr double kOdometryClockOffsetS = 0.007;  // the odometry clock minus the images'

WriteStats WriteSyntheticRecording(const Scene& scene, const std::string& out_path,
                                   const WriteOptions& options);

}  // namespace monotag::synth
