#include "monotag/backend/point_bundle_adjustment.h"

#include <ceres/ceres.h>

#include <limits>

#include "monotag/backend/point_reprojection_error.h"

#include "pose_block.h"

namespace monotag {
namespace {

using internal::PoseBlock;

ceres::CostFunction* MakeCost(const Camera& camera, const Eigen::Vector2d& pixel, double sigma_px) {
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

double Chi2(const Camera& camera, const Rigid3d& camera_from_world, const Eigen::Vector3d& point,
            const PointObservation& o) {
  const auto pixel = camera.Project(camera_from_world * point);
  if (!pixel) return std::numeric_limits<double>::infinity();
  return (*pixel - o.pixel).squaredNorm() / (o.sigma_px * o.sigma_px);
}

}  // namespace

PointBundleSummary SolvePointBundle(const Camera& camera, std::vector<Rigid3d>* camera_from_world,
                                    std::vector<Eigen::Vector3d>* points, const std::vector<bool>& camera_fixed,
                                    const std::vector<bool>& point_fixed, const std::vector<PointObservation>& observations,
                                    const PointBundleOptions& options) {
  std::vector<PoseBlock> cameras;
  cameras.reserve(camera_from_world->size());
  for (const Rigid3d& pose : *camera_from_world) cameras.emplace_back(pose);
  std::vector<Eigen::Vector3d> point_blocks = *points;  // stable addresses for Ceres

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::vector<bool> camera_used(cameras.size(), false), point_used(point_blocks.size(), false);
  for (const PointObservation& o : observations) {
    problem.AddResidualBlock(MakeCost(camera, o.pixel, o.sigma_px), new ceres::HuberLoss(options.huber_chi),
                             cameras[o.camera].q, cameras[o.camera].t, point_blocks[o.point].data());
    camera_used[o.camera] = true;
    point_used[o.point] = true;
  }
  internal::ConfigurePoseBlocks(&problem, &cameras, camera_used, camera_fixed, &quaternion_manifold);
  for (size_t i = 0; i < point_blocks.size(); ++i)
    if (point_used[i] && point_fixed[i]) problem.SetParameterBlockConstant(point_blocks[i].data());

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_SCHUR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &problem, &ceres_summary);

  PointBundleSummary summary;
  summary.usable = ceres_summary.IsSolutionUsable();
  summary.iterations = static_cast<int>(ceres_summary.iterations.size());
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.brief = ceres_summary.BriefReport();
  if (summary.usable) {
    for (size_t i = 0; i < cameras.size(); ++i) (*camera_from_world)[i] = cameras[i].ToRigid();
    *points = point_blocks;
  }
  for (const PointObservation& o : observations)
    summary.chi2.push_back(Chi2(camera, (*camera_from_world)[o.camera], (*points)[o.point], o));
  return summary;
}

}  // namespace monotag
