#include "monotag/backend/point_bundle_adjustment.h"

#include "monotag/backend/joint_bundle_adjustment.h"

namespace monotag {

// The joint solver without markers.
PointBundleSummary SolvePointBundle(const Camera& camera, std::vector<Rigid3d>* camera_from_world,
                                    std::vector<Eigen::Vector3d>* points, const std::vector<bool>& camera_fixed,
                                    const std::vector<bool>& point_fixed, const std::vector<PointObservation>& observations,
                                    const PointBundleOptions& options) {
  JointBundleProblem problem;
  problem.camera_from_world = std::move(*camera_from_world);
  problem.camera_fixed = camera_fixed;
  problem.points = std::move(*points);
  problem.point_fixed = point_fixed;
  problem.point_observations = observations;
  JointBundleOptions joint;
  joint.points = options;
  JointBundleSummary solved = SolveJointBundle(camera, &problem, joint);
  *camera_from_world = std::move(problem.camera_from_world);
  *points = std::move(problem.points);
  PointBundleSummary summary;
  summary.usable = solved.usable;
  summary.iterations = solved.iterations;
  summary.initial_cost = solved.initial_cost;
  summary.final_cost = solved.final_cost;
  summary.chi2 = std::move(solved.point_chi2);
  summary.brief = std::move(solved.brief);
  return summary;
}

}  // namespace monotag
