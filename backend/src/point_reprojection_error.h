#pragma once
// Residual 2 (pixels, whitened by the keypoint's octave sigma): a map point seen in a frame.
// Parameter blocks: [camera_from_world rotation (Eigen quaternion x y z w, 4),
//                    camera_from_world translation (3), world point (3)].
// Templated on the camera model (camera_models.h); intrinsics are constants.

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

namespace monotag {

template <typename CameraModel>
class PointReprojectionError {
 public:
  PointReprojectionError(const Eigen::Vector2d& observed_px, const double* camera_params, double model_limit,
                         double sigma_px)
      : observed_px_(observed_px), model_limit_(model_limit), sigma_px_(sigma_px) {
    for (int i = 0; i < CameraModel::kNumParams; ++i) camera_params_[i] = camera_params[i];
  }

  template <typename T>
  bool operator()(const T* camera_q, const T* camera_t, const T* point, T* residual) const {
    const T q_wxyz[4] = {camera_q[3], camera_q[0], camera_q[1], camera_q[2]};
    T camera[3];
    ceres::UnitQuaternionRotatePoint(q_wxyz, point, camera);
    for (int i = 0; i < 3; ++i) camera[i] += camera_t[i];
    T params[CameraModel::kNumParams];
    for (int i = 0; i < CameraModel::kNumParams; ++i) params[i] = T(camera_params_[i]);
    T pixel[2];
    bool ok;
    if constexpr (CameraModel::kNumParams == 4) {
      ok = CameraModel::Project(params, camera, pixel);
    } else {
      ok = CameraModel::Project(params, camera, pixel, model_limit_);
    }
    if (!ok) return false;
    residual[0] = (pixel[0] - T(observed_px_.x())) / T(sigma_px_);
    residual[1] = (pixel[1] - T(observed_px_.y())) / T(sigma_px_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_px, const double* camera_params,
                                     double model_limit, double sigma_px) {
    return new ceres::AutoDiffCostFunction<PointReprojectionError, 2, 4, 3, 3>(
        new PointReprojectionError(observed_px, camera_params, model_limit, sigma_px));
  }

 private:
  Eigen::Vector2d observed_px_;
  double camera_params_[CameraModel::kNumParams];
  double model_limit_;
  double sigma_px_;
};

}  // namespace monotag
