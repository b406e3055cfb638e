#include "monotag/backend/joint_bundle_adjustment.h"

#include <ceres/ceres.h>

#include <limits>
#include <memory>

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

  // Losses and the manifold outlive the problem that borrows them; one Huber loss serves
  // every point residual.
  ceres::EigenQuaternionManifold quaternion_manifold;
  ceres::HuberLoss point_loss(options.points.huber_chi);
  std::vector<std::unique_ptr<ceres::LossFunction>> marker_losses;
  marker_losses.reserve(4 * p->marker_observations.size());
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  std::vector<bool> camera_used(cameras.size(), false), point_used(points.size(), false),
      marker_used(markers.size(), false);
  // Constants are no parameter blocks: a fixed point leaves the 7 camera parameters to
  // differentiate, a fixed camera the 3 of the point; a residual between two constants
  // changes nothing and is left out (its error is still reported).
  for (const PointObservation& o : p->point_observations) {
    PoseBlock& c = cameras[o.camera];
    const bool point_fixed = p->point_fixed[o.point], camera_fixed = p->camera_fixed[o.camera];
    if (point_fixed && camera_fixed) continue;
    if (point_fixed) {
      problem.AddResidualBlock(internal::MakeFixedPointCost(camera, o.pixel, o.sigma_px, points[o.point]), &point_loss,
                               c.q, c.t);
    } else if (camera_fixed) {
      problem.AddResidualBlock(internal::MakeFixedCameraCost(camera, o.pixel, o.sigma_px, c.q, c.t), &point_loss,
                               points[o.point].data());
    } else {
      problem.AddResidualBlock(internal::MakePointCost(camera, o.pixel, o.sigma_px), &point_loss, c.q, c.t,
                               points[o.point].data());
    }
    if (!point_fixed && !point_used[o.point]) {
      ordering->AddElementToGroup(points[o.point].data(), 0);
      point_used[o.point] = true;
    }
    if (!camera_fixed) camera_used[o.camera] = true;
  }
  // Huber in pixels: corner residuals are in sigma units, so the threshold is huber / sigma.
  const double huber = options.markers.huber_px / options.markers.sigma_px;
  for (const MarkerCornerObservation& o : p->marker_observations) {
    const auto corners = ObservedCornersInSlot(o, p->side_m[o.marker]);
    for (int k = 0; k < 4; ++k) {
      marker_losses.push_back(
          std::make_unique<ceres::ScaledLoss>(new ceres::HuberLoss(huber), o.weight * o.weight, ceres::TAKE_OWNERSHIP));
      problem.AddResidualBlock(internal::MakeCornerCost(camera, o.corners_px[k], corners[k], options.markers.sigma_px),
                               marker_losses.back().get(), cameras[o.camera].q, cameras[o.camera].t,
                               markers[o.marker].q, markers[o.marker].t);
    }
    camera_used[o.camera] = true;
    marker_used[o.marker] = true;
  }
  internal::ConfigurePoseBlocks(&problem, &cameras, camera_used, p->camera_fixed, &quaternion_manifold);
  internal::ConfigurePoseBlocks(&problem, &markers, marker_used, p->marker_fixed, &quaternion_manifold);
  int free_poses = 0;
  for (size_t i = 0; i < cameras.size(); ++i) free_poses += camera_used[i] && !p->camera_fixed[i];
  for (size_t i = 0; i < markers.size(); ++i) free_poses += marker_used[i] && !p->marker_fixed[i];
  const bool free_points = ordering->NumElements() > 0;
  if (free_points) {
    // Points are eliminated first (Schur); every pose block, constant or not, comes after.
    // Ceres orders a group by address: one group per vector keeps that order the index
    // order, the same in every run (cameras and markers live in separate allocations).
    for (size_t i = 0; i < cameras.size(); ++i)
      if (camera_used[i]) {
        ordering->AddElementToGroup(cameras[i].q, 1);
        ordering->AddElementToGroup(cameras[i].t, 1);
      }
    for (size_t i = 0; i < markers.size(); ++i)
      if (marker_used[i]) {
        ordering->AddElementToGroup(markers[i].q, 2);
        ordering->AddElementToGroup(markers[i].t, 2);
      }
  }
  // Pose-only and small marker problems: a dense QR of a few dozen columns. Local windows:
  // the reduced camera system is small enough for dense Cholesky. Large maps: sparse.
  constexpr int kMaxDenseQrPoses = 10;
  constexpr int kMaxDenseSchurPoses = 60;
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;
  if (!free_points && free_poses <= kMaxDenseQrPoses) {
    linear_solver = ceres::DENSE_QR;
  } else if (free_poses <= kMaxDenseSchurPoses) {
    linear_solver = ceres::DENSE_SCHUR;
  }
  const internal::SolveReport report =
      internal::SolveSilently(&problem, linear_solver, options.points.max_iterations, options.points.num_threads,
                              free_points ? ordering : nullptr);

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
