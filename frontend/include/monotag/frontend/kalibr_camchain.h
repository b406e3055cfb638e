#pragma once
// Kalibr camera-chain YAML (camchain.yaml, camera.yaml of kalibr_calibrate_cameras): a map
// of cameras `cam0`, `cam1`, ... each with `camera_model`, `intrinsics` [fu, fv, pu, pv],
// `distortion_model`, `distortion_coeffs` and `resolution` [w, h]. MonoTag reads the
// pinhole camera model with distortion radtan (k1 k2 r1 r2), equidistant (OpenCV's fisheye
// k1..k4) or none; other models are refused by name.

#include <string>

#include "monotag/core/camera.h"

namespace monotag {

// True when `text` looks like a Kalibr camchain (a top-level key cam0, cam1, ...).
bool LooksLikeKalibrCamchain(const std::string& text);

// The first camera (cam0) of the file; a warning names the others when there are several.
// Throws ConfigError naming the file, the camera and the field.
Camera ReadKalibrCamchain(const std::string& path, const std::string& text);

// Writes `camera` as cam0 (atomically). Throws ConfigError when Kalibr cannot represent it
// (a radtan camera with k3 != 0).
void WriteKalibrCamchain(const std::string& path, const Camera& camera);

}  // namespace monotag
