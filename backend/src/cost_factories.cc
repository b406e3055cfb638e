#include "cost_factories.h"

#include "monotag/backend/marker_corner_error.h"
#include "monotag/backend/point_reprojection_error.h"

namespace monotag::internal {

ceres::CostFunction* MakePointCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px) {
  const double* params = camera.params().data();
  switch (camera.model()) {
    case CameraModelType::kPinhole:
      return PointReprojectionError<PinholeModel>::Create(pixel, params, 0.0, sigma_px);
    case CameraModelType::kRadTan:
      return PointReprojectionError<RadTanModel>::Create(pixel, params, camera.max_radius2(), sigma_px);
    case CameraModelType::kFisheye:
      return PointReprojectionError<FisheyeModel>::Create(pixel, params, camera.max_theta(), sigma_px);
  }
  return nullptr;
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
