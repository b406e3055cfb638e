#pragma once
// Camera calibration files. Read: OpenCV YAML (camera_matrix, distortion_coefficients,
// image_width, image_height, optional distortion_model), the JSON form
// {image_size:[w,h], camera_matrix, dist_coeffs, model}, EuRoC sensor.yaml, and Kalibr
// camchain YAML (kalibr_camchain.h: its cam0).
// Write: OpenCV YAML, readable by cv::FileStorage and by ReadCalibration.

#include <string>

#include "monotag/core/camera.h"

namespace monotag {

// Throws IoError when the file cannot be read, ConfigError naming the file and field when
// a field is missing or malformed.
Camera ReadCalibration(const std::string& path);

void WriteCalibrationYaml(const std::string& path, const Camera& camera);

}  // namespace monotag
