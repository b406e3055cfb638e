#pragma once
// Camera calibration from board views: OpenCV's calibration for the model asked for
// (pinhole: no distortion; radtan: k1 k2 p1 p2 [k3]; fisheye: Kannala-Brandt k1..k4), per-view
// reprojection errors, outlier views dropped and the rest calibrated again, and the
// coverage of the image by the corners used.

#include <string>
#include <vector>

#include "monotag/calib/calibration_board.h"
#include "monotag/core/camera.h"

namespace monotag::calib {

struct CameraCalibrationOptions {
  std::string model = "radtan";  // pinhole | radtan | fisheye
  bool fix_k3 = false;           // radtan with 4 coefficients (as Kalibr's radtan)
  // A view whose RMS exceeds max(outlier_factor x the median view RMS, outlier_floor_px)
  // is dropped (once) and the others are calibrated again.
  double outlier_factor = 3.0;
  double outlier_floor_px = 1.0;
  int min_views = 3;
  int coverage_cells_x = 8;  // coverage grid over the image
  int coverage_cells_y = 6;
};

struct CalibrationViewReport {
  std::string name;
  int corners = 0;
  double rms_px = 0.0;  // against the final calibration; 0 when not detected
  bool used = false;
  std::string reason;  // why not used: "board_not_found", "outlier", "wrong_size"
};

struct CameraCalibrationResult {
  explicit CameraCalibrationResult(Camera solved) : camera(std::move(solved)) {}
  Camera camera;
  double rms_px = 0.0;  // over every corner of the views used
  std::vector<CalibrationViewReport> views;
  // Corners used per coverage cell, row-major, and the share of cells holding any.
  std::vector<int> coverage_counts;
  double coverage = 0.0;
};

struct NamedView {
  std::string name;
  int width = 0;
  int height = 0;
  BoardView view;  // empty when the board was not found
};

// Throws ConfigError (unknown model, views of different sizes) and Error (fewer than
// min_views usable views, naming how many were found).
CameraCalibrationResult CalibrateCamera(const std::vector<NamedView>& views, const CameraCalibrationOptions& options);

}  // namespace monotag::calib
