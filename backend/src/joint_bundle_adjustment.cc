#include "monotag/backend/joint_bundle_adjustment.h"

#include <ceres/ceres.h>

#include <limits>

#include "cost_factories.h"
#include "pose_block.h"
#include "silent_solve.h"

namespace monotag {
namespace {

using internal::PoseBlock;

double PointChi2(const Camera& camera, const Rigid3d& camera_from_world, const Eigen::Vector3d& point,
                 const PointObservation& o) {
  const auto pixel = camera.Project(camera_from_world * point);
  if (!pixel) return std::numeric_limits<double>::infinity();
  return (*pixel - o.pixel).squaredNorm() / (o.sigma_px * o.sigma_px);
}

}  // namespace

JointBundleSummary SolveJointBundle(const Camera& camera, JointBundleProblem* p, const JointBundleOptions& options) {
  std::vector<PoseBlock> cameras, markers;
  cameras.reserve(p->camera_from_world.size());
  markers.reserve(p->world_from_marker.size());
  for (const Rigid3d& pose : p->camera_from_world) cameras.emplace_back(pose);
  for (const Rigid3d& pose : p->world_from_marker) markers.emplace_back(pose);
  std::vector<Eigen::Vector3d> points = p->points;  // stable addresses for Ceres

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::vector<bool> camera_used(cameras.size(), false), point_used(points.size(), false),
      marker_used(markers.size(), false);
  for (const PointObservation& o : p->point_observations) {
    problem.AddResidualBlock(internal::MakePointCost(camera, o.pixel, o.sigma_px),
                             new ceres::HuberLoss(options.points.huber_chi), cameras[o.camera].q, cameras[o.camera].t,
                             points[o.point].data());
    camera_used[o.camera] = true;
    point_used[o.point] = true;
  }
  // Huber in pixels: corner residuals are in sigma units, so the threshold is huber / sigma.
  const double huber = options.markers.huber_px / options.markers.sigma_px;
  for (const MarkerCornerObservation& o : p->marker_observations) {
    const auto corners = ObservedCornersInSlot(o, p->side_m[o.marker]);
    for (int k = 0; k < 4; ++k) {
      ceres::LossFunction* loss =
          new ceres::ScaledLoss(new ceres::HuberLoss(huber), o.weight * o.weight, ceres::TAKE_OWNERSHIP);
      problem.AddResidualBlock(internal::MakeCornerCost(camera, o.corners_px[k], corners[k], options.markers.sigma_px),
                               loss, cameras[o.camera].q, cameras[o.camera].t, markers[o.marker].q, markers[o.marker].t);
    }
    camera_used[o.camera] = true;
    marker_used[o.marker] = true;
  }
  internal::ConfigurePoseBlocks(&problem, &cameras, camera_used, p->camera_fixed, &quaternion_manifold);
  internal::ConfigurePoseBlocks(&problem, &markers, marker_used, p->marker_fixed, &quaternion_manifold);
  for (size_t i = 0; i < points.size(); ++i)
    if (point_used[i] && p->point_fixed[i]) problem.SetParameterBlockConstant(points[i].data());

  const internal::SolveReport report = internal::SolveSilently(
      &problem, ceres::SPARSE_SCHUR, options.points.max_iterations, options.points.num_threads);

  JointBundleSummary summary;
  summary.usable = report.usable;
  summary.iterations = report.iterations;
  summary.initial_cost = report.initial_cost;
  summary.final_cost = report.final_cost;
  summary.brief = report.brief;
  if (summary.usable) {
    for (size_t i = 0; i < cameras.size(); ++i) p->camera_from_world[i] = cameras[i].ToRigid();
    for (size_t i = 0; i < markers.size(); ++i) p->world_from_marker[i] = markers[i].ToRigid();
    p->points = points;
  }
  for (const PointObservation& o : p->point_observations)
    summary.point_chi2.push_back(PointChi2(camera, p->camera_from_world[o.camera], p->points[o.point], o));
  for (const MarkerCornerObservation& o : p->marker_observations) {
    const double side = o.member_side_m > 0 ? o.member_side_m : p->side_m[o.marker];
    summary.marker_rms_px.push_back(MarkerObservationRms(camera, p->camera_from_world[o.camera],
                                                         p->world_from_marker[o.marker] * o.slot_from_marker, side,
                                                         o.corners_px));
  }
  return summary;
}

}  // namespace monotag
