#include <gtest/gtest.h>

#include <random>

#include "monotag/backend/joint_bundle_adjustment.h"

namespace monotag {
namespace {

// A monocular reconstruction at the wrong scale (cameras and points scaled by 1.3, only the
// first camera fixed) observes a fixed marker of known side: the marker-corner factors pull
// the whole graph back to metric, which ORB residuals alone cannot.
TEST(JointBundle, MarkerCornersRestoreMetricScale) {
  const Camera camera(CameraModelType::kPinhole, 640, 480, {450, 450, 320, 240});
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  JointBundleProblem problem;
  std::vector<Eigen::Vector3d> truth_points;
  for (int i = 0; i < 80; ++i) truth_points.emplace_back(uniform(rng), uniform(rng) * 0.6, 2.0 + 0.5 * uniform(rng));
  std::vector<Rigid3d> truth_cameras;
  for (int c = 0; c < 4; ++c)
    truth_cameras.push_back(Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.04 * c, Eigen::Vector3d::UnitY())),
                                    Eigen::Vector3d(-0.1 * c, 0.01 * c, 0.0)));
  // The marker lies in the scene at 1.5 m, facing the cameras; the first camera is the gauge.
  const Rigid3d world_from_marker(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1, 0.05, 1.5));
  problem.world_from_marker = {world_from_marker};
  problem.side_m = {0.15};
  problem.marker_fixed = {false};
  for (int c = 0; c < 4; ++c) {
    for (int p = 0; p < 80; ++p)
      if (const auto pixel = camera.Project(truth_cameras[c] * truth_points[p]))
        problem.point_observations.push_back({c, p, *pixel, 1.0});
    MarkerCornerObservation o;
    o.camera = c;
    const double h = 0.075;
    const Eigen::Vector3d corners[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    for (int k = 0; k < 4; ++k) o.corners_px[k] = *camera.Project(truth_cameras[c] * (world_from_marker * corners[k]));
    problem.marker_observations.push_back(o);
  }
  for (int c = 0; c < 4; ++c) {
    Rigid3d scaled = truth_cameras[c];
    scaled.translation *= 1.3;
    problem.camera_from_world.push_back(scaled);
  }
  problem.camera_fixed = {true, false, false, false};
  for (const auto& p : truth_points) problem.points.push_back(1.3 * p);
  problem.point_fixed.assign(80, false);
  problem.world_from_marker[0].translation *= 1.3;
  JointBundleOptions options;
  options.points.max_iterations = 100;
  const JointBundleSummary summary = SolveJointBundle(camera, &problem, options);
  ASSERT_TRUE(summary.usable) << summary.brief;
  for (int c = 1; c < 4; ++c)
    EXPECT_LT((problem.camera_from_world[c].translation - truth_cameras[c].translation).norm(), 1e-5) << c;
  for (int p = 0; p < 80; ++p) EXPECT_LT((problem.points[p] - truth_points[p]).norm(), 1e-4) << p;
  EXPECT_LT((problem.world_from_marker[0].translation - world_from_marker.translation).norm(), 1e-5);
  ASSERT_EQ(summary.marker_rms_px.size(), 4u);
  for (const double rms : summary.marker_rms_px) EXPECT_LT(rms, 1e-4);
}

}  // namespace
}  // namespace monotag
