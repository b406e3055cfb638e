#pragma once
// Residual 2 (pixels, whitened by sigma): one marker corner.
// Parameter blocks: [camera_from_world rotation (Eigen quaternion x y z w, 4),
//                    camera_from_world translation (3),
//                    world_from_marker rotation (4), world_from_marker translation (3)].
// The corner is fixed in the marker frame (side length known), so the marker's size sets
// the metric scale of everything the residual touches. Templated on the camera model
// (camera_models.h); intrinsics are constants.

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

namespace monotag {

template <typename CameraModel>
class MarkerCornerError {
 public:
  MarkerCornerError(const Eigen::Vector2d& observed_px, const Eigen::Vector3d& corner_in_marker, const double* camera_params,
                    double model_limit, double sigma_px)
      : observed_px_(observed_px), corner_in_marker_(corner_in_marker), model_limit_(model_limit), sigma_px_(sigma_px) {
    for (int i = 0; i < CameraModel::kNumParams; ++i) camera_params_[i] = camera_params[i];
  }

  template <typename T>
  bool operator()(const T* camera_q, const T* camera_t, const T* marker_q, const T* marker_t, T* residual) const {
    const T corner[3] = {T(corner_in_marker_.x()), T(corner_in_marker_.y()), T(corner_in_marker_.z())};
    T world[3], camera[3];
    QuaternionRotate(marker_q, corner, world);
    for (int i = 0; i < 3; ++i) world[i] += marker_t[i];
    QuaternionRotate(camera_q, world, camera);
    for (int i = 0; i < 3; ++i) camera[i] += camera_t[i];
    T params[CameraModel::kNumParams];
    for (int i = 0; i < CameraModel::kNumParams; ++i) params[i] = T(camera_params_[i]);
    T pixel[2];
    if (!Project(params, camera, pixel)) return false;
    residual[0] = (pixel[0] - T(observed_px_.x())) / T(sigma_px_);
    residual[1] = (pixel[1] - T(observed_px_.y())) / T(sigma_px_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_px, const Eigen::Vector3d& corner_in_marker,
                                     const double* camera_params, double model_limit, double sigma_px) {
    return new ceres::AutoDiffCostFunction<MarkerCornerError, 2, 4, 3, 4, 3>(
        new MarkerCornerError(observed_px, corner_in_marker, camera_params, model_limit, sigma_px));
  }

 private:
  // Eigen stores quaternions x y z w; Ceres' rotation helpers want w x y z.
  template <typename T>
  static void QuaternionRotate(const T* q_xyzw, const T* point, T* out) {
    const T q_wxyz[4] = {q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]};
    ceres::UnitQuaternionRotatePoint(q_wxyz, point, out);
  }

  template <typename T>
  bool Project(const T* params, const T* point, T* pixel) const {
    if constexpr (CameraModel::kNumParams == 4) {
      return CameraModel::Project(params, point, pixel);
    } else {
      return CameraModel::Project(params, point, pixel, model_limit_);
    }
  }

  Eigen::Vector2d observed_px_;
  Eigen::Vector3d corner_in_marker_;
  double camera_params_[CameraModel::kNumParams];
  double model_limit_;
  double sigma_px_;
};

}  // namespace monotag
