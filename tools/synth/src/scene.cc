#include "monotag/synth/scene.h"

#include <cmath>

#include "monotag/core/errors.h"

namespace monotag::synth {

Camera MakeCamera(const CameraSpec& spec) {
  const auto model = ParseCameraModel(spec.model);
  if (!model) throw ConfigError("scene camera.model: unknown model '" + spec.model + "'");
  if (!(spec.hfov_deg > 1.0 && spec.hfov_deg < 200.0))
    throw ConfigError("scene camera.hfov_deg must be in (1, 200)");
  const double half_fov = spec.hfov_deg * 3.14159265358979323846 / 360.0;
  const double half_width = spec.width / 2.0;
  std::vector<double> params = {0.0, 0.0, (spec.width - 1) / 2.0, (spec.height - 1) / 2.0};
  std::vector<double> distortion = spec.distortion;
  switch (*model) {
    case CameraModelType::kPinhole:
      if (!distortion.empty()) throw ConfigError("scene camera: pinhole takes no distortion");
      params[0] = half_width / std::tan(half_fov);
      break;
    case CameraModelType::kRadTan:
      if (distortion.empty()) distortion = {-0.09, 0.015, 3e-4, -2e-4, 0.0};
      if (distortion.size() != 5) throw ConfigError("scene camera: radtan takes 5 coefficients");
      // Barrel distortion pulls the edge inwards: the focal length that puts the ray at
      // half_fov on the image edge.
      {
        const double r = std::tan(half_fov);
        const double r2 = r * r;
        const double radial = 1 + r2 * (distortion[0] + r2 * (distortion[1] + r2 * distortion[4]));
        params[0] = half_width / (r * radial);
      }
      break;
    case CameraModelType::kFisheye:
      if (distortion.empty()) distortion = {0.02, -0.006, 0.001, -0.0002};
      if (distortion.size() != 4) throw ConfigError("scene camera: fisheye takes 4 coefficients");
      {
        const double t2 = half_fov * half_fov;
        const double theta_d =
            half_fov *
            (1 + t2 * (distortion[0] + t2 * (distortion[1] + t2 * (distortion[2] + t2 * distortion[3]))));
        params[0] = half_width / theta_d;
      }
      break;
  }
  params[1] = params[0];
  params.insert(params.end(), distortion.begin(), distortion.end());
  return Camera(*model, spec.width, spec.height, params);
}

std::vector<Eigen::Vector3d> MarkerCornersInMarkerFrame(double side_m) {
  const double h = side_m / 2.0;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
          Eigen::Vector3d(-h, -h, 0)};
}

}  // namespace monotag::synth
