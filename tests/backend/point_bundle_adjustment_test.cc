#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <memory>
#include <random>

#include "monotag/backend/point_bundle_adjustment.h"
#include "monotag/backend/point_reprojection_error.h"
#include "jacobian_check.h"

namespace monotag {
namespace {

TEST(PointReprojectionError, JacobiansMatchNumericDifferences) {
  const std::vector<double> params = {450, 451, 320, 240, -0.1, 0.01, 0.0003, -0.0002, 0.001};
  const Camera camera(CameraModelType::kRadTan, 640, 480, params);
  std::unique_ptr<ceres::CostFunction> cost(
      PointReprojectionError<RadTanModel>::Create(Eigen::Vector2d(330, 250), params.data(), camera.max_radius2(), 1.2));
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -1, 2).normalized()));
  double camera_q[4] = {q.x(), q.y(), q.z(), q.w()}, camera_t[3] = {0.1, -0.2, 1.5}, point[3] = {0.3, 0.2, 0.8};
  ExpectJacobiansMatchNumeric(*cost, {camera_q, camera_t, point});
}

// The fixed-point form is the same residual with the same camera Jacobians.
TEST(PointReprojectionError, FixedPointFormIsTheSameResidual) {
  const std::vector<double> params = {300, 300, 320, 240, 0.02, -0.006, 0.001, -0.0002};
  const Camera camera(CameraModelType::kFisheye, 640, 480, params);
  const Eigen::Vector2d observed(300, 260);
  const Eigen::Vector3d point(0.3, 0.2, 0.8);
  std::unique_ptr<ceres::CostFunction> full(
      PointReprojectionError<FisheyeModel>::Create(observed, params.data(), camera.max_theta(), 1.44));
  std::unique_ptr<ceres::CostFunction> fixed(PointReprojectionError<FisheyeModel>::CreateWithFixedPoint(
      observed, params.data(), camera.max_theta(), 1.44, point));
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, -1).normalized()));
  double camera_q[4] = {q.x(), q.y(), q.z(), q.w()}, camera_t[3] = {0.1, -0.2, 1.5};
  double point_block[3] = {point.x(), point.y(), point.z()};
  ExpectJacobiansMatchNumeric(*fixed, {camera_q, camera_t});
  double full_residual[2], fixed_residual[2], full_q[8], full_t[6], full_p[6], fixed_q[8], fixed_t[6];
  double* full_jacobians[3] = {full_q, full_t, full_p};
  double* fixed_jacobians[2] = {fixed_q, fixed_t};
  const double* full_blocks[3] = {camera_q, camera_t, point_block};
  const double* fixed_blocks[2] = {camera_q, camera_t};
  ASSERT_TRUE(full->Evaluate(full_blocks, full_residual, full_jacobians));
  ASSERT_TRUE(fixed->Evaluate(fixed_blocks, fixed_residual, fixed_jacobians));
  for (int r = 0; r < 2; ++r) EXPECT_DOUBLE_EQ(full_residual[r], fixed_residual[r]);
  for (int i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(full_q[i], fixed_q[i]);
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(full_t[i], fixed_t[i]);
}

// Pose-only: every point fixed (the tracker's case); a perturbed camera returns to the
// truth and the fixed points do not move.
TEST(PointBundle, PoseOnlyWithFixedPointsRecoversThePose) {
  const Camera camera(CameraModelType::kPinhole, 640, 480, {450, 450, 320, 240});
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 80; ++i) points.emplace_back(uniform(rng), uniform(rng) * 0.7, 3.0 + uniform(rng));
  const Rigid3d truth(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY())), Eigen::Vector3d(0.1, 0, 0.2));
  std::vector<PointObservation> observations;
  for (int p = 0; p < 80; ++p) observations.push_back({0, p, *camera.Project(truth * points[p]), 1.0});
  observations[5].pixel += Eigen::Vector2d(-30, 35);  // one gross outlier
  Vector6d d;
  d << 0.01, -0.02, 0.015, 0.03, -0.02, 0.04;
  std::vector<Rigid3d> cameras = {Rigid3d::Exp(d) * truth};
  const std::vector<Eigen::Vector3d> before = points;
  const PointBundleSummary summary =
      SolvePointBundle(camera, &cameras, &points, {false}, std::vector<bool>(80, true), observations, {});
  ASSERT_TRUE(summary.usable) << summary.brief;
  EXPECT_GT(summary.chi2[5], 5.991);
  EXPECT_LT(summary.chi2[6], 0.1);
  EXPECT_LT((cameras[0].translation - truth.translation).norm(), 2e-3);
  EXPECT_LT(cameras[0].rotation.angularDistance(truth.rotation), 1e-3);
  for (int p = 0; p < 80; ++p) EXPECT_EQ(points[p], before[p]);
}

// Five cameras around a cloud: the first two fixed (the gauge), the rest and all points
// perturbed; BA returns to the truth and flags the one corrupted observation.
TEST(PointBundle, RecoversPosesAndPointsAndReportsOutliers) {
  const Camera camera(CameraModelType::kFisheye, 640, 480, {300, 300, 320, 240, 0.02, -0.006, 0.001, -0.0002});
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Vector3d> truth_points;
  for (int i = 0; i < 120; ++i) truth_points.emplace_back(uniform(rng), uniform(rng) * 0.7, 3.0 + uniform(rng));
  std::vector<Rigid3d> truth_cameras;
  for (int c = 0; c < 5; ++c) {
    const Eigen::Quaterniond r(Eigen::AngleAxisd(0.05 * c, Eigen::Vector3d::UnitY()));
    truth_cameras.push_back(Rigid3d(r, Eigen::Vector3d(-0.2 * c, 0.02 * c, 0.0)));
  }
  std::vector<PointObservation> observations;
  for (int c = 0; c < 5; ++c) {
    for (int p = 0; p < 120; ++p) {
      const auto pixel = camera.Project(truth_cameras[c] * truth_points[p]);
      if (!pixel) continue;
      observations.push_back({c, p, *pixel, 1.0});
    }
  }
  observations[17].pixel += Eigen::Vector2d(40, -25);  // one gross outlier
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Rigid3d> cameras = truth_cameras;
  std::vector<Eigen::Vector3d> points = truth_points;
  for (int c = 2; c < 5; ++c) {
    Vector6d d;
    for (int i = 0; i < 6; ++i) d(i) = 0.01 * noise(rng);
    cameras[c] = Rigid3d::Exp(d) * cameras[c];
  }
  for (auto& p : points) p += 0.02 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  const PointBundleSummary summary =
      SolvePointBundle(camera, &cameras, &points, {true, true, false, false, false}, std::vector<bool>(120, false),
                       observations, {});
  ASSERT_TRUE(summary.usable) << summary.brief;
  // The solver flags the corrupted observation; the caller drops it and solves again, as
  // the tracker does, and lands on the truth.
  EXPECT_GT(summary.chi2[17], 5.991);
  std::vector<PointObservation> inliers;
  for (size_t i = 0; i < observations.size(); ++i)
    if (summary.chi2[i] <= 5.991) inliers.push_back(observations[i]);
  EXPECT_GE(inliers.size(), observations.size() - 3);
  const PointBundleSummary again =
      SolvePointBundle(camera, &cameras, &points, {true, true, false, false, false}, std::vector<bool>(120, false),
                       inliers, {});
  ASSERT_TRUE(again.usable) << again.brief;
  for (int c = 2; c < 5; ++c)
    EXPECT_LT((cameras[c].translation - truth_cameras[c].translation).norm(), 1e-4) << "camera " << c;
}

}  // namespace
}  // namespace monotag
