#pragma once
// Residual 7: a relative-similarity edge of the essential graph between two keyframes.
// Parameter blocks: [node i camera_from_world rotation (Eigen quaternion x y z w, 4),
//                    translation (3), log scale (1), node j: the same three blocks].
// The prediction is S_i * S_j^-1 (i_from_j); the residual is its difference from the
// measured i_from_j: rotation (twice the vector part of the error quaternion), translation
// and log scale, each divided by its sigma. With both log scales held constant it is the
// SE(3) edge of a metric map.

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include "monotag/core/sim3.h"

namespace monotag {

class Sim3EdgeError {
 public:
  Sim3EdgeError(const Sim3d& i_from_j, double sigma_rotation, double sigma_translation, double sigma_log_scale)
      : measured_(i_from_j),
        sigma_rotation_(sigma_rotation),
        sigma_translation_(sigma_translation),
        sigma_log_scale_(sigma_log_scale) {}

  template <typename T>
  bool operator()(const T* qi, const T* ti, const T* si, const T* qj, const T* tj, const T* sj, T* residual) const {
    // Rotation of the prediction: R_i R_j^T, as w x y z quaternions for Ceres.
    const T qi_wxyz[4] = {qi[3], qi[0], qi[1], qi[2]};
    const T qj_inverse[4] = {qj[3], -qj[0], -qj[1], -qj[2]};
    T q_pred[4];
    ceres::QuaternionProduct(qi_wxyz, qj_inverse, q_pred);
    // Translation: t_i - (s_i / s_j) R_i R_j^T t_j.
    const T scale = ceres::exp(si[0] - sj[0]);
    T rotated[3];
    ceres::UnitQuaternionRotatePoint(q_pred, tj, rotated);
    const Eigen::Quaterniond& m = measured_.rotation;
    const T measured_inverse[4] = {T(m.w()), T(-m.x()), T(-m.y()), T(-m.z())};
    T q_error[4];
    ceres::QuaternionProduct(measured_inverse, q_pred, q_error);
    // Same hemisphere: q and -q are the same rotation.
    const T sign = q_error[0] < T(0) ? T(-1) : T(1);
    for (int k = 0; k < 3; ++k) residual[k] = sign * T(2) * q_error[k + 1] / T(sigma_rotation_);
    for (int k = 0; k < 3; ++k)
      residual[3 + k] = (ti[k] - scale * rotated[k] - T(measured_.translation[k])) / T(sigma_translation_);
    residual[6] = (si[0] - sj[0] - T(measured_.log_scale)) / T(sigma_log_scale_);
    return true;
  }

  static ceres::CostFunction* Create(const Sim3d& i_from_j, double sigma_rotation, double sigma_translation,
                                     double sigma_log_scale) {
    return new ceres::AutoDiffCostFunction<Sim3EdgeError, 7, 4, 3, 1, 4, 3, 1>(
        new Sim3EdgeError(i_from_j, sigma_rotation, sigma_translation, sigma_log_scale));
  }

 private:
  Sim3d measured_;
  double sigma_rotation_, sigma_translation_, sigma_log_scale_;
};

}  // namespace monotag
