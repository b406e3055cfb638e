#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <memory>
#include <random>

#include "monotag/backend/point_bundle_adjustment.h"
#include "point_reprojection_cost.h"
#include "point_reprojection_error.h"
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

// The analytic residual is the autodiff one (the reference), value and Jacobians, for every
// camera model and block layout, and matches central differences.
template <typename Model>
void ExpectAnalyticMatchesAutodiff(const Camera& camera, double limit) {
  const std::vector<double>& params = camera.params();
  const Eigen::Vector2d observed(300, 260);
  const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, -1).normalized()));
  double camera_q[4] = {q.x(), q.y(), q.z(), q.w()}, camera_t[3] = {0.1, -0.2, 1.5}, point[3] = {0.3, 0.2, 0.8};
  const Eigen::Vector3d point_vector(point[0], point[1], point[2]);
  std::unique_ptr<ceres::CostFunction> reference(
      PointReprojectionError<Model>::Create(observed, params.data(), limit, 1.44));
  double residual[2], jq[8], jt[6], jp[6];
  double* jacobians[3] = {jq, jt, jp};
  const double* blocks[3] = {camera_q, camera_t, point};
  ASSERT_TRUE(reference->Evaluate(blocks, residual, jacobians));

  PointReprojectionCost<Model, PointCostBlocks::kPoseAndPoint> full(observed, params.data(), limit, 1.44);
  PointReprojectionCost<Model, PointCostBlocks::kFixedPoint> pose_only(observed, params.data(), limit, 1.44, nullptr,
                                                                        nullptr, point_vector);
  PointReprojectionCost<Model, PointCostBlocks::kFixedCamera> point_only(observed, params.data(), limit, 1.44,
                                                                          camera_q, camera_t);
  ExpectJacobiansMatchNumeric(full, {camera_q, camera_t, point});
  ExpectJacobiansMatchNumeric(pose_only, {camera_q, camera_t});
  ExpectJacobiansMatchNumeric(point_only, {point});
  double r[2], aq[8], at[6], ap[6];
  double* full_jacobians[3] = {aq, at, ap};
  ASSERT_TRUE(full.Evaluate(blocks, r, full_jacobians));
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(r[i], residual[i], 1e-12);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(aq[i], jq[i], 1e-9 * (1 + std::abs(jq[i])));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(at[i], jt[i], 1e-9 * (1 + std::abs(jt[i])));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(ap[i], jp[i], 1e-9 * (1 + std::abs(jp[i])));
  double* pose_jacobians[2] = {aq, at};
  ASSERT_TRUE(pose_only.Evaluate(blocks, r, pose_jacobians));
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(r[i], residual[i], 1e-12);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(aq[i], jq[i], 1e-9 * (1 + std::abs(jq[i])));
  const double* point_block[1] = {point};
  double* point_jacobians[1] = {ap};
  ASSERT_TRUE(point_only.Evaluate(point_block, r, point_jacobians));
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(r[i], residual[i], 1e-12);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(ap[i], jp[i], 1e-9 * (1 + std::abs(jp[i])));
  // Behind the camera the residual is undefined, as in the reference.
  double behind[3] = {0.0, 0.0, -5.0};
  const double* behind_blocks[3] = {camera_q, camera_t, behind};
  EXPECT_FALSE(full.Evaluate(behind_blocks, r, nullptr));
}

TEST(PointReprojectionCost, AnalyticJacobiansEqualTheAutodiffReference) {
  const Camera pinhole(CameraModelType::kPinhole, 640, 480, {450, 451, 320, 240});
  const Camera radtan(CameraModelType::kRadTan, 640, 480, {450, 451, 320, 240, -0.1, 0.01, 0.0003, -0.0002, 0.001});
  const Camera fisheye(CameraModelType::kFisheye, 640, 480, {300, 300, 320, 240, 0.02, -0.006, 0.001, -0.0002});
  ExpectAnalyticMatchesAutodiff<PinholeModel>(pinhole, 0.0);
  ExpectAnalyticMatchesAutodiff<RadTanModel>(radtan, radtan.max_radius2());
  ExpectAnalyticMatchesAutodiff<FisheyeModel>(fisheye, fisheye.max_theta());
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
