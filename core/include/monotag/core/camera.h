#pragma once
// A calibrated camera: model, image size and parameters, with the runtime entry points
// for projection and unprojection. Templated projection lives in camera_models.h.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "monotag/core/camera_models.h"

namespace monotag {

const char* CameraModelName(CameraModelType type);
// Accepts our names and the common aliases (plumb_bob, radial-tangential, equidistant, ...).
std::optional<CameraModelType> ParseCameraModel(const std::string& name);
int CameraModelNumParams(CameraModelType type);

class Camera {
 public:
  // Throws ConfigError when the parameter count does not match the model or values are
  // not finite / focal lengths not positive.
  Camera(CameraModelType model, int width, int height, std::vector<double> params);

  CameraModelType model() const { return model_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const std::vector<double>& params() const { return params_; }
  double fx() const { return params_[0]; }
  double fy() const { return params_[1]; }
  double cx() const { return params_[2]; }
  double cy() const { return params_[3]; }
  // Distortion coefficients in OpenCV's order for the model (empty for pinhole).
  std::vector<double> distortion() const;

  // nullopt when the point is outside the model's valid domain (not projectable).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_cam) const;
  // Unit bearing vector of a pixel; nullopt when the pixel lies outside the image of the
  // valid domain or the inversion does not converge.
  std::optional<Eigen::Vector3d> Unproject(const Eigen::Vector2d& pixel) const;

  bool IsInImage(const Eigen::Vector2d& pixel, double margin_px = 0.0) const;

  // The same camera for another image size with the same aspect ratio (relative
  // difference < 1e-3); throws ConfigError otherwise. Pixel centres stay pixel centres:
  // c' = (c + 0.5) * s - 0.5.
  Camera ScaledTo(int width, int height) const;
  // The calibration for images of width x height: itself when the sizes agree; scaled
  // (with a warning naming both sizes) only when `allow_scaling`, since a calibration made
  // at another resolution is more often a wrong file than a resized video. Throws ConfigError.
  Camera ForImageSize(int width, int height, bool allow_scaling) const;

  // Validity limits (squared normalised radius for radtan, incidence angle for fisheye).
  double max_radius2() const { return max_radius2_; }
  double max_theta() const { return max_theta_; }

 private:
  CameraModelType model_;
  int width_;
  int height_;
  std::vector<double> params_;
  double max_radius2_ = 1e12;
  double max_theta_ = 3.0;
};

}  // namespace monotag
