#include "monotag/backend/marker_bundle_adjustment.h"

#include <ceres/ceres.h>

#include <cmath>
#include <limits>

#include "cost_factories.h"
#include "pose_block.h"
#include "silent_solve.h"

namespace monotag {
namespace {

// A pose as Ceres parameter blocks at a stable address: quaternion x y z w, translation.
using internal::PoseBlock;


double Rms(const Camera& camera, const std::vector<PoseBlock>& cameras, const std::vector<PoseBlock>& markers,
           const std::vector<double>& side_m, const std::vector<MarkerCornerObservation>& observations,
           std::vector<double>* per_observation) {
  double sum = 0.0;
  int n = 0;
  for (const auto& o : observations) {
    const double side = o.member_side_m > 0 ? o.member_side_m : side_m[o.marker];
    const double rms = MarkerObservationRms(camera, cameras[o.camera].ToRigid(), markers[o.marker].ToRigid() * o.slot_from_marker,
                                            side, o.corners_px);
    if (per_observation) per_observation->push_back(rms);
    if (std::isfinite(rms)) {
      sum += rms * rms;
      ++n;
    }
  }
  return n ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity();
}

}  // namespace

std::array<Eigen::Vector3d, 4> MarkerCornersInMarker(double side_m) {
  const double h = side_m / 2.0;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)};
}

double MarkerObservationRms(const Camera& camera, const Rigid3d& camera_from_world, const Rigid3d& world_from_marker,
                            double side_m, const std::array<Eigen::Vector2d, 4>& corners_px) {
  const Rigid3d camera_from_marker = camera_from_world * world_from_marker;
  const auto corners = MarkerCornersInMarker(side_m);
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) {
    const auto pixel = camera.Project(camera_from_marker * corners[k]);
    if (!pixel) return std::numeric_limits<double>::infinity();
    sum += (*pixel - corners_px[k]).squaredNorm();
  }
  return std::sqrt(sum / 4.0);
}

std::array<Eigen::Vector3d, 4> ObservedCornersInSlot(const MarkerCornerObservation& observation, double slot_side_m) {
  auto corners = MarkerCornersInMarker(observation.member_side_m > 0 ? observation.member_side_m : slot_side_m);
  for (auto& c : corners) c = observation.slot_from_marker * c;
  return corners;
}

MarkerBundleSummary SolveMarkerBundle(const Camera& camera, std::vector<Rigid3d>* camera_from_world,
                                      std::vector<Rigid3d>* world_from_marker, const std::vector<double>& side_m,
                                      const std::vector<bool>& camera_fixed, const std::vector<bool>& marker_fixed,
                                      const std::vector<MarkerCornerObservation>& observations,
                                      const MarkerBundleOptions& options) {
  std::vector<PoseBlock> cameras, markers;
  cameras.reserve(camera_from_world->size());
  markers.reserve(world_from_marker->size());
  for (const Rigid3d& pose : *camera_from_world) cameras.emplace_back(pose);
  for (const Rigid3d& pose : *world_from_marker) markers.emplace_back(pose);

  MarkerBundleSummary summary;
  summary.initial_rms_px = Rms(camera, cameras, markers, side_m, observations, nullptr);

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::vector<bool> camera_used(cameras.size(), false), marker_used(markers.size(), false);
  // Huber in pixels: residuals are in sigma units, so the threshold is huber / sigma.
  const double huber = options.huber_px / options.sigma_px;
  for (const MarkerCornerObservation& o : observations) {
    const auto corners = ObservedCornersInSlot(o, side_m[o.marker]);
    for (int k = 0; k < 4; ++k) {
      ceres::LossFunction* loss = new ceres::ScaledLoss(new ceres::HuberLoss(huber), o.weight * o.weight,
                                                        ceres::TAKE_OWNERSHIP);
      problem.AddResidualBlock(internal::MakeCornerCost(camera, o.corners_px[k], corners[k], options.sigma_px), loss,
                               cameras[o.camera].q, cameras[o.camera].t, markers[o.marker].q, markers[o.marker].t);
    }
    camera_used[o.camera] = true;
    marker_used[o.marker] = true;
  }
  internal::ConfigurePoseBlocks(&problem, &cameras, camera_used, camera_fixed, &quaternion_manifold);
  internal::ConfigurePoseBlocks(&problem, &markers, marker_used, marker_fixed, &quaternion_manifold);

  const internal::SolveReport report =
      internal::SolveSilently(&problem, ceres::SPARSE_SCHUR, options.max_iterations, options.num_threads);
  summary.usable = report.usable;
  summary.iterations = report.iterations;
  summary.brief = report.brief;
  if (summary.usable) {
    for (size_t i = 0; i < cameras.size(); ++i) (*camera_from_world)[i] = cameras[i].ToRigid();
    for (size_t i = 0; i < markers.size(); ++i) (*world_from_marker)[i] = markers[i].ToRigid();
  }
  std::vector<PoseBlock> final_cameras, final_markers;
  for (const Rigid3d& pose : *camera_from_world) final_cameras.emplace_back(pose);
  for (const Rigid3d& pose : *world_from_marker) final_markers.emplace_back(pose);
  summary.final_rms_px = Rms(camera, final_cameras, final_markers, side_m, observations, &summary.observation_rms_px);
  return summary;
}

}  // namespace monotag
