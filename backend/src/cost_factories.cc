#include "cost_factories.h"

#include "marker_corner_error.h"
#include "point_reprojection_cost.h"

namespace monotag::internal {

namespace {

// The analytic ORB point residual for the camera's model.
template <PointCostBlocks kBlocks>
ceres::CostFunction* MakeAnalyticPointCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px,
                                           const double* camera_q, const double* camera_t,
                                           const Eigen::Vector3d& point) {
  const double* params = camera.params().data();
  switch (camera.model()) {
    case CameraModelType::kPinhole:
      return new PointReprojectionCost<PinholeModel, kBlocks>(pixel, params, 0.0, sigma_px, camera_q, camera_t, point);
    case CameraModelType::kRadTan:
      return new PointReprojectionCost<RadTanModel, kBlocks>(pixel, params, camera.max_radius2(), sigma_px, camera_q,
                                                             camera_t, point);
    case CameraModelType::kFisheye:
      return new PointReprojectionCost<FisheyeModel, kBlocks>(pixel, params, camera.max_theta(), sigma_px, camera_q,
                                                              camera_t, point);
  }
  return nullptr;
}

}  // namespace

ceres::CostFunction* MakePointCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px) {
  return MakeAnalyticPointCost<PointCostBlocks::kPoseAndPoint>(camera, pixel, sigma_px, nullptr, nullptr,
                                                               Eigen::Vector3d::Zero());
}

ceres::CostFunction* MakeFixedPointCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px,
                                        const Eigen::Vector3d& point) {
  return MakeAnalyticPointCost<PointCostBlocks::kFixedPoint>(camera, pixel, sigma_px, nullptr, nullptr, point);
}

ceres::CostFunction* MakeFixedCameraCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px,
                                         const double* camera_q, const double* camera_t) {
  return MakeAnalyticPointCost<PointCostBlocks::kFixedCamera>(camera, pixel, sigma_px, camera_q, camera_t,
                                                              Eigen::Vector3d::Zero());
}

ceres::CostFunction* MakeCornerCost(const Camera& camera, const Eigen::Vector2d& observed, const Eigen::Vector3d& corner,
                                    double sigma_px) {
  const double* params = camera.params().data();
  switch (camera.model()) {
    case CameraModelType::kPinhole:
      return MarkerCornerError<PinholeModel>::Create(observed, corner, params, 0.0, sigma_px);
    case CameraModelType::kRadTan:
      return MarkerCornerError<RadTanModel>::Create(observed, corner, params, camera.max_radius2(), sigma_px);
    case CameraModelType::kFisheye:
      return MarkerCornerError<FisheyeModel>::Create(observed, corner, params, camera.max_theta(), sigma_px);
  }
  return nullptr;
}

}  // namespace monotag::internal
