#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <memory>
#include <random>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "marker_corner_error.h"
#include "jacobian_check.h"

namespace monotag {
namespace {

// Autodiff Jacobians of the corner residual against central differences.
TEST(MarkerCornerError, JacobiansMatchNumericDifferences) {
  const std::vector<double> params = {420, 421, 319, 241, 0.02, -0.006, 0.001, -0.0002};
  const Camera camera(CameraModelType::kFisheye, 640, 480, params);
  std::unique_ptr<ceres::CostFunction> cost(MarkerCornerError<FisheyeModel>::Create(
      Eigen::Vector2d(300, 200), Eigen::Vector3d(-0.024, 0.024, 0), params.data(), camera.max_theta(), 0.5));
  const Eigen::Quaterniond cq = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Quaterniond mq = Eigen::Quaterniond(Eigen::AngleAxisd(-0.7, Eigen::Vector3d(0, 1, 1).normalized()));
  double camera_q[4] = {cq.x(), cq.y(), cq.z(), cq.w()}, camera_t[3] = {0.05, -0.02, 0.6};
  double marker_q[4] = {mq.x(), mq.y(), mq.z(), mq.w()}, marker_t[3] = {0.1, 0.05, 0.2};
  ExpectJacobiansMatchNumeric(*cost, {camera_q, camera_t, marker_q, marker_t});
}

// Markers on a plane, cameras around them: BA recovers the layout from noisy starts.
TEST(MarkerBundle, RecoversPerturbedLayoutFromExactCorners) {
  const Camera camera(CameraModelType::kRadTan, 640, 480, {450, 450, 320, 240, -0.1, 0.01, 0.0003, -0.0002, 0});
  std::vector<Rigid3d> world_from_marker_truth = {
      Rigid3d(), Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(0.3, 0.05, 0)),
      Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(0.1, 0.25, 0))};
  const std::vector<double> side = {0.048, 0.048, 0.03};
  std::vector<Rigid3d> camera_truth;
  for (int i = 0; i < 12; ++i) {
    const double a = i * 0.5;
    const Eigen::Vector3d eye(0.15 + 0.3 * std::cos(a), 0.1 + 0.3 * std::sin(a), 0.5);
    const Eigen::Vector3d z = (Eigen::Vector3d(0.15, 0.1, 0) - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
    Eigen::Matrix3d r;
    r << x, z.cross(x), z;
    camera_truth.push_back(Rigid3d(Eigen::Quaterniond(r), eye).Inverse());
  }
  std::vector<MarkerCornerObservation> observations;
  for (int c = 0; c < 12; ++c) {
    for (int m = 0; m < 3; ++m) {
      MarkerCornerObservation o;
      o.camera = c;
      o.marker = m;
      const double h = side[m] / 2;
      const Eigen::Vector3d corners[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
      for (int k = 0; k < 4; ++k) o.corners_px[k] = *camera.Project(camera_truth[c] * world_from_marker_truth[m] * corners[k]);
      observations.push_back(o);
    }
  }
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  auto perturb = [&](const Rigid3d& pose, double rot, double trans) {
    Vector6d d;
    for (int i = 0; i < 3; ++i) d(i) = trans * noise(rng);
    for (int i = 3; i < 6; ++i) d(i) = rot * noise(rng);
    return Rigid3d::Exp(d) * pose;
  };
  std::vector<Rigid3d> cameras, markers = world_from_marker_truth;
  for (const auto& c : camera_truth) cameras.push_back(perturb(c, 0.02, 0.01));
  markers[1] = perturb(markers[1], 0.03, 0.01);
  markers[2] = perturb(markers[2], 0.03, 0.01);
  const MarkerBundleSummary summary = SolveMarkerBundle(camera, &cameras, &markers, side, std::vector<bool>(12, false),
                                                        {true, false, false}, observations, {});
  ASSERT_TRUE(summary.usable) << summary.brief;
  EXPECT_GT(summary.initial_rms_px, 1.0);
  EXPECT_LT(summary.final_rms_px, 1e-6);
  for (int m = 1; m < 3; ++m) {
    EXPECT_LT((markers[m].translation - world_from_marker_truth[m].translation).norm(), 1e-7);
    EXPECT_LT(RotationAngleBetween(markers[m].rotation, world_from_marker_truth[m].rotation), 1e-7);
  }
}

}  // namespace
}  // namespace monotag
