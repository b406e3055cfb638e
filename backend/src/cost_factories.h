#pragma once
// Cost functions for the camera model of a Camera: the one place that instantiates the
// autodiff residuals, so that solvers stay light to compile. Private to the backend.

#include <ceres/cost_function.h>

#include "monotag/core/camera.h"

namespace monotag::internal {

// ORB point residual (analytic Jacobians): blocks [camera q (4), camera t (3), point (3)].
ceres::CostFunction* MakePointCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px);
// The same residual with a constant point: blocks [camera q (4), camera t (3)].
ceres::CostFunction* MakeFixedPointCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px,
                                        const Eigen::Vector3d& point);
// The same residual from a constant camera (q x y z w, t): blocks [point (3)].
ceres::CostFunction* MakeFixedCameraCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px,
                                         const double* camera_q, const double* camera_t);
// Marker corner residual: blocks [camera q, camera t, marker q, marker t].
ceres::CostFunction* MakeCornerCost(const Camera& camera, const Eigen::Vector2d& observed, const Eigen::Vector3d& corner,
                                    double sigma_px);

}  // namespace monotag::internal
