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

ceres::CostFunction* MakeFixedPointCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px,
                                        const Eigen::Vector3d& point) {
  const double* params = camera.params().data();
  switch (camera.model()) {
    case CameraModelType::kPinhole:
      return PointReprojectionError<PinholeModel>::CreateWithFixedPoint(pixel, params, 0.0, sigma_px, point);
    case CameraModelType::kRadTan:
      return PointReprojectionError<RadTanModel>::CreateWithFixedPoint(pixel, params, camera.max_radius2(), sigma_px,
                                                                       point);
    case CameraModelType::kFisheye:
      return PointReprojectionError<FisheyeModel>::CreateWithFixedPoint(pixel, params, camera.max_theta(), sigma_px,
                                                                        point);
  }
  return nullptr;
}

ceres::CostFunction* MakeFixedCameraCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px,
                                         const double* camera_q, const double* camera_t) {
  const double* params = camera.params().data();
  switch (camera.model()) {
    case CameraModelType::kPinhole:
      return PointReprojectionError<PinholeModel>::CreateWithFixedCamera(pixel, params, 0.0, sigma_px, camera_q, camera_t);
    case CameraModelType::kRadTan:
      return PointReprojectionError<RadTanModel>::CreateWithFixedCamera(pixel, params, camera.max_radius2(), sigma_px,
                                                                        camera_q, camera_t);
    case CameraModelType::kFisheye:
      return PointReprojectionError<FisheyeModel>::CreateWithFixedCamera(pixel, params, camera.max_theta(), sigma_px,
                                                                         camera_q, camera_t);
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
