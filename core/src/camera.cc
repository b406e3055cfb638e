#include "monotag/core/camera.h"

#include <algorithm>
#include <cmath>

#include "monotag/core/angles.h"
#include "monotag/core/errors.h"
#include "monotag/core/logging.h"

#include <spdlog/spdlog.h>

namespace monotag {
namespace {


// Smallest positive root (by scanning) of the derivative of an odd distortion polynomial
// c0 x + c1 x^3 + c2 x^5 + ...: beyond it the mapping folds and cannot be inverted.
double FirstNonMonotonicPoint(const std::vector<double>& odd_coefficients, double limit) {
  constexpr int kSteps = 20000;
  for (int i = 1; i <= kSteps; ++i) {
    const double x = limit * i / kSteps;
    const double x2 = x * x;
    double derivative = 0.0;
    double power = 1.0;
    for (size_t k = 0; k < odd_coefficients.size(); ++k) {
      derivative += static_cast<double>(2 * k + 1) * odd_coefficients[k] * power;
      power *= x2;
    }
    if (derivative <= 0.0) return limit * (i - 1) / kSteps;
  }
  return limit;
}

}  // namespace

const char* CameraModelName(CameraModelType type) {
  switch (type) {
    case CameraModelType::kPinhole:
      return PinholeModel::kName;
    case CameraModelType::kRadTan:
      return RadTanModel::kName;
    case CameraModelType::kFisheye:
      return FisheyeModel::kName;
  }
  return "unknown";
}

std::optional<CameraModelType> ParseCameraModel(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  if (lower == "pinhole" || lower == "none") return CameraModelType::kPinhole;
  if (lower == "radtan" || lower == "radial-tangential" || lower == "radial_tangential" ||
      lower == "plumb_bob" || lower == "opencv")
    return CameraModelType::kRadTan;
  if (lower == "fisheye" || lower == "equidistant" || lower == "kannala_brandt" ||
      lower == "kannala-brandt" || lower == "kb4")
    return CameraModelType::kFisheye;
  return std::nullopt;
}

int CameraModelNumParams(CameraModelType type) {
  switch (type) {
    case CameraModelType::kPinhole:
      return PinholeModel::kNumParams;
    case CameraModelType::kRadTan:
      return RadTanModel::kNumParams;
    case CameraModelType::kFisheye:
      return FisheyeModel::kNumParams;
  }
  return 0;
}

Camera::Camera(CameraModelType model, int width, int height, std::vector<double> params)
    : model_(model), width_(width), height_(height), params_(std::move(params)) {
  if (static_cast<int>(params_.size()) != CameraModelNumParams(model_)) {
    throw ConfigError(std::string("camera model '") + CameraModelName(model_) + "' needs " +
                      std::to_string(CameraModelNumParams(model_)) + " parameters, got " +
                      std::to_string(params_.size()));
  }
  if (width_ <= 0 || height_ <= 0) {
    throw ConfigError("camera image size must be positive, got " + std::to_string(width_) + "x" +
                      std::to_string(height_));
  }
  for (double p : params_) {
    if (!std::isfinite(p)) throw ConfigError("camera parameters must be finite");
  }
  if (!(fx() > 0.0) || !(fy() > 0.0)) throw ConfigError("camera focal lengths must be positive");

  if (model_ == CameraModelType::kRadTan) {
    const double r_max = FirstNonMonotonicPoint({1.0, params_[4], params_[5], params_[8]}, 20.0);
    max_radius2_ = r_max * r_max;
  } else if (model_ == CameraModelType::kFisheye) {
    max_theta_ = FirstNonMonotonicPoint({1.0, params_[4], params_[5], params_[6], params_[7]},
                                        kPi - 1e-6);
  }
}

std::vector<double> Camera::distortion() const {
  return std::vector<double>(params_.begin() + 4, params_.end());
}

std::optional<Eigen::Vector2d> Camera::Project(const Eigen::Vector3d& point_cam) const {
  Eigen::Vector2d pixel;
  bool ok = false;
  switch (model_) {
    case CameraModelType::kPinhole:
      ok = PinholeModel::Project(params_.data(), point_cam.data(), pixel.data());
      break;
    case CameraModelType::kRadTan:
      ok = RadTanModel::Project(params_.data(), point_cam.data(), pixel.data(), max_radius2_);
      break;
    case CameraModelType::kFisheye:
      ok = FisheyeModel::Project(params_.data(), point_cam.data(), pixel.data(), max_theta_);
      break;
  }
  if (!ok || !pixel.allFinite()) return std::nullopt;
  return pixel;
}

std::optional<Eigen::Vector3d> Camera::Unproject(const Eigen::Vector2d& pixel) const {
  const double xd = (pixel.x() - cx()) / fx();
  const double yd = (pixel.y() - cy()) / fy();
  if (!std::isfinite(xd) || !std::isfinite(yd)) return std::nullopt;

  switch (model_) {
    case CameraModelType::kPinhole:
      return Eigen::Vector3d(xd, yd, 1.0).normalized();

    case CameraModelType::kRadTan: {
      // Newton's method on distort(x) = xd; converges where the fixed-point iteration of
      // cv::undistortPoints stalls (strong barrel distortion near the image corners).
      const double k1 = params_[4], k2 = params_[5], p1 = params_[6], p2 = params_[7],
                   k3 = params_[8];
      double x = xd, y = yd;
      for (int iteration = 0; iteration < 50; ++iteration) {
        const double r2 = x * x + y * y;
        const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        const double dradial = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
        double fx_val, fy_val;
        RadTanModel::Distort(params_.data(), x, y, &fx_val, &fy_val);
        const double ex = fx_val - xd;
        const double ey = fy_val - yd;
        if (ex * ex + ey * ey < 1e-26) break;
        const double j00 = radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
        const double j01 = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
        const double j10 = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
        const double j11 = radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
        const double det = j00 * j11 - j01 * j10;
        if (std::abs(det) < 1e-14) return std::nullopt;
        x -= (j11 * ex - j01 * ey) / det;
        y -= (-j10 * ex + j00 * ey) / det;
        if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
      }
      if (x * x + y * y > max_radius2_) return std::nullopt;
      double check_x, check_y;
      RadTanModel::Distort(params_.data(), x, y, &check_x, &check_y);
      if (std::hypot(check_x - xd, check_y - yd) > 1e-9) return std::nullopt;
      return Eigen::Vector3d(x, y, 1.0).normalized();
    }

    case CameraModelType::kFisheye: {
      const double theta_d = std::hypot(xd, yd);
      if (theta_d < 1e-15) return Eigen::Vector3d(0.0, 0.0, 1.0);
      if (theta_d > FisheyeModel::DistortAngle(params_.data(), max_theta_)) return std::nullopt;
      double theta = std::min(theta_d, max_theta_);
      for (int iteration = 0; iteration < 50; ++iteration) {
        const double t2 = theta * theta;
        const double f = FisheyeModel::DistortAngle(params_.data(), theta) - theta_d;
        const double df =
            1.0 + t2 * (3.0 * params_[4] +
                        t2 * (5.0 * params_[5] + t2 * (7.0 * params_[6] + t2 * 9.0 * params_[7])));
        if (std::abs(f) < 1e-14) break;
        theta = std::clamp(theta - f / df, 0.0, max_theta_);
      }
      if (std::abs(FisheyeModel::DistortAngle(params_.data(), theta) - theta_d) > 1e-9)
        return std::nullopt;
      const double sin_theta = std::sin(theta);
      return Eigen::Vector3d(sin_theta * xd / theta_d, sin_theta * yd / theta_d, std::cos(theta));
    }
  }
  return std::nullopt;
}

bool Camera::IsInImage(const Eigen::Vector2d& pixel, double margin_px) const {
  // Pixel centres run from 0 to size-1; the image area extends half a pixel beyond them.
  return pixel.x() >= -0.5 + margin_px && pixel.y() >= -0.5 + margin_px &&
         pixel.x() <= width_ - 0.5 - margin_px && pixel.y() <= height_ - 0.5 - margin_px;
}

Camera Camera::ScaledTo(int width, int height) const {
  if (width == width_ && height == height_) return *this;
  const double aspect_self = static_cast<double>(width_) / height_;
  const double aspect_other = static_cast<double>(width) / height;
  if (std::abs(aspect_self / aspect_other - 1.0) > 1e-3) {
    throw ConfigError("calibration is for " + std::to_string(width_) + "x" +
                      std::to_string(height_) + " but the images are " + std::to_string(width) +
                      "x" + std::to_string(height) +
                      ": aspect ratios differ, the calibration cannot be scaled");
  }
  const double sx = static_cast<double>(width) / width_;
  const double sy = static_cast<double>(height) / height_;
  std::vector<double> scaled = params_;
  scaled[0] *= sx;
  scaled[1] *= sy;
  scaled[2] = (scaled[2] + 0.5) * sx - 0.5;
  scaled[3] = (scaled[3] + 0.5) * sy - 0.5;
  return Camera(model_, width, height, scaled);
}

Camera Camera::ForImageSize(int width, int height, bool allow_scaling) const {
  if (width == width_ && height == height_) return *this;
  const std::string sizes = "the calibration is for " + std::to_string(width_) + "x" + std::to_string(height_) +
                            " images but the recording's are " + std::to_string(width) + "x" + std::to_string(height);
  Camera scaled = ScaledTo(width, height);  // throws when the aspect ratios differ
  if (!allow_scaling)
    throw ConfigError(sizes + ": use the calibration made for this resolution, or pass --calib-scale to scale it");
  Log()->warn("{}: scaled by {:.4f} as --calib-scale asks", sizes, static_cast<double>(width) / width_);
  return scaled;
}

}  // namespace monotag
