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
