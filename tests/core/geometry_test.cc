#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "monotag/core/alignment.h"
#include "monotag/core/ids.h"
#include "monotag/core/sim3.h"
#include "monotag/core/time.h"

namespace monotag {
namespace {

Eigen::Quaterniond RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

Eigen::Vector3d RandomVector(std::mt19937& rng, double sigma) {
  std::normal_distribution<double> normal(0.0, sigma);
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
}

Eigen::Matrix4d Sim3Hat(const Vector7d& tangent) {
  Eigen::Matrix4d hat = Eigen::Matrix4d::Zero();
  hat.block<3, 3>(0, 0) =
      SkewSymmetric(tangent.segment<3>(3)) + tangent(6) * Eigen::Matrix3d::Identity();
  hat.block<3, 1>(0, 3) = tangent.head<3>();
  return hat;
}

TEST(Rigid3, ComposeInverseAndAct) {
  std::mt19937 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d a(RandomRotation(rng), RandomVector(rng, 2.0));
    const Rigid3d b(RandomRotation(rng), RandomVector(rng, 2.0));
    const Eigen::Vector3d p = RandomVector(rng, 1.0);
    EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-12);
    EXPECT_LT((a.Inverse() * (a * p) - p).norm(), 1e-12);
    EXPECT_LT(((a * b).ToMatrix() - a.ToMatrix() * b.ToMatrix()).norm(), 1e-12);
  }
}

TEST(Rigid3, ExpMatchesMatrixExponentialAndLogInverts) {
  std::mt19937 rng(2);
  for (int i = 0; i < 100; ++i) {
    Vector6d tangent;
    tangent.head<3>() = RandomVector(rng, 1.0);
    tangent.tail<3>() = RandomVector(rng, 0.8);
    Eigen::Matrix4d hat = Eigen::Matrix4d::Zero();
    hat.block<3, 3>(0, 0) = SkewSymmetric(tangent.tail<3>());
    hat.block<3, 1>(0, 3) = tangent.head<3>();
    const Eigen::Matrix4d expected = hat.exp();
    EXPECT_LT((Rigid3d::Exp(tangent).ToMatrix() - expected).norm(), 1e-10);
    EXPECT_LT((Rigid3d::Exp(tangent).Log() - tangent).norm(), 1e-10);
  }
  // Tiny rotations stay exact.
  Vector6d tiny = Vector6d::Zero();
  tiny(3) = 1e-12;
  EXPECT_LT((Rigid3d::Exp(tiny).Log() - tiny).norm(), 1e-20);
}

TEST(Sim3, ExpMatchesMatrixExponentialAndLogInverts) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    Vector7d tangent;
    tangent.head<3>() = RandomVector(rng, 1.0);
    tangent.segment<3>(3) = (i % 10 == 0) ? Eigen::Vector3d::Zero() : RandomVector(rng, 0.8);
    tangent(6) = (i % 7 == 0) ? 0.0 : std::normal_distribution<double>(0.0, 0.5)(rng);
    const Eigen::Matrix4d expected = Sim3Hat(tangent).exp();
    EXPECT_LT((Sim3d::Exp(tangent).ToMatrix() - expected).norm(), 1e-9) << "case " << i;
    EXPECT_LT((Sim3d::Exp(tangent).Log() - tangent).norm(), 1e-9) << "case " << i;
  }
}

TEST(Sim3, ComposeInverseAndTransformPose) {
  std::mt19937 rng(4);
  const Sim3d s(2.5, RandomRotation(rng), RandomVector(rng, 1.0));
  const Sim3d t(0.3, RandomRotation(rng), RandomVector(rng, 1.0));
  const Eigen::Vector3d p = RandomVector(rng, 1.0);
  EXPECT_LT(((s * t) * p - s * (t * p)).norm(), 1e-12);
  EXPECT_LT((s.Inverse() * (s * p) - p).norm(), 1e-12);
  EXPECT_NEAR((s * t).scale(), 0.75, 1e-12);
  const Rigid3d pose(RandomRotation(rng), RandomVector(rng, 1.0));
  const Rigid3d moved = s.TransformPose(pose);
  EXPECT_LT((moved.translation - s * pose.translation).norm(), 1e-12);
  EXPECT_LT(RotationAngleBetween(moved.rotation, s.rotation * pose.rotation), 1e-12);
}

TEST(Alignment, RecoversKnownSimilarityAndRigid) {
  std::mt19937 rng(5);
  const Sim3d truth(1.7, RandomRotation(rng), RandomVector(rng, 3.0));
  std::vector<Eigen::Vector3d> source, target;
  for (int i = 0; i < 50; ++i) {
    source.push_back(RandomVector(rng, 1.0));
    target.push_back(truth * source.back());
  }
  const auto sim = AlignUmeyama(source, target, /*estimate_scale=*/true);
  ASSERT_TRUE(sim.has_value());
  EXPECT_NEAR(sim->scale(), 1.7, 1e-10);
  EXPECT_LT((sim->translation - truth.translation).norm(), 1e-9);
  EXPECT_LT(RotationAngleBetween(sim->rotation, truth.rotation), 1e-10);

  const Rigid3d rigid_truth(RandomRotation(rng), RandomVector(rng, 1.0));
  for (size_t i = 0; i < source.size(); ++i) target[i] = rigid_truth * source[i];
  const auto rigid = AlignUmeyama(source, target, /*estimate_scale=*/false);
  ASSERT_TRUE(rigid.has_value());
  EXPECT_DOUBLE_EQ(rigid->scale(), 1.0);
  EXPECT_LT((rigid->translation - rigid_truth.translation).norm(), 1e-9);
}

// AlignUmeyama is the algorithm of Eigen::umeyama, kept for its refusals of degenerate input
// (Eigen returns a transform for collinear points too): on noisy points both must agree.
TEST(Alignment, AgreesWithEigenUmeyamaOnNoisyPoints) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  const Sim3d truth(0.6, RandomRotation(rng), RandomVector(rng, 2.0));
  std::vector<Eigen::Vector3d> source, target;
  Eigen::Matrix<double, 3, Eigen::Dynamic> src(3, 40), dst(3, 40);
  for (int i = 0; i < 40; ++i) {
    source.push_back(RandomVector(rng, 1.0));
    target.push_back(truth * source.back() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    src.col(i) = source.back();
    dst.col(i) = target.back();
  }
  for (const bool with_scale : {true, false}) {
    const auto ours = AlignUmeyama(source, target, with_scale);
    ASSERT_TRUE(ours.has_value());
    const Eigen::Matrix4d eigen = Eigen::umeyama(src, dst, with_scale);
    const double eigen_scale = eigen.block<3, 1>(0, 0).norm();
    EXPECT_NEAR(ours->scale(), eigen_scale, 1e-9);
    EXPECT_LT((ours->translation - eigen.block<3, 1>(0, 3)).norm(), 1e-9);
    EXPECT_LT((ours->rotation.toRotationMatrix() - eigen.block<3, 3>(0, 0) / eigen_scale).norm(), 1e-9);
  }
}

TEST(Alignment, RefusesDegenerateInput) {
  std::vector<Eigen::Vector3d> two = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()};
  EXPECT_FALSE(AlignUmeyama(two, two, true).has_value());
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 5; ++i) line.push_back(Eigen::Vector3d(i, 0, 0));
  EXPECT_FALSE(AlignUmeyama(line, line, false).has_value());
}

TEST(Ids, AreDistinctTypesWithValidity) {
  const FrameId a(3);
  EXPECT_TRUE(a.valid());
  EXPECT_FALSE(FrameId().valid());
  EXPECT_EQ(a, FrameId(3));
  static_assert(!std::is_convertible_v<FrameId, KeyFrameId>, "ids must not convert");
}

TEST(Time, SecondsRoundTripToNanoseconds) {
  EXPECT_EQ(SecondsToNs(0.1), 100000000);
  EXPECT_NEAR(static_cast<double>(SecondsToNs(12.345678901)), 12345678901.0, 1.0);
  EXPECT_DOUBLE_EQ(NsToSeconds(1500000000), 1.5);
}

// Seconds whose nanoseconds overflow int64 are refused (1e12 s was written as 3875820019.68:
// undefined behaviour, issue 21 defect 6); the largest representable ones still parse.
TEST(Time, TimestampsBeyondTheRangeAreRefused) {
  TimestampNs t = 0;
  EXPECT_TRUE(ParseDecimalSecondsToNs("1403715274.312143104", &t));
  EXPECT_EQ(t, 1403715274312143104LL);
  EXPECT_TRUE(ParseDecimalSecondsToNs("9223372035.5", &t));
  EXPECT_EQ(t, 9223372035500000000LL);
  EXPECT_FALSE(ParseDecimalSecondsToNs("1000000000000", &t));
  EXPECT_FALSE(ParseDecimalSecondsToNs("9223372037", &t));
  EXPECT_FALSE(ParseDecimalSecondsToNs("-9223372037.1", &t));
  EXPECT_FALSE(ParseDecimalSecondsToNs("1403715274312143104", &t));  // nanoseconds in a seconds column
}

}  // namespace
}  // namespace monotag

#include "monotag/core/descriptor.h"

namespace monotag {
namespace {

TEST(Descriptor, HammingDistanceCountsDifferingBits) {
  OrbDescriptor a{}, b{};
  EXPECT_EQ(HammingDistance(a, b), 0);
  b[0] = 0xff;
  b[31] = 0x81;
  EXPECT_EQ(HammingDistance(a, b), 10);
  a.fill(0xff);
  b.fill(0x00);
  EXPECT_EQ(HammingDistance(a, b), 256);
  for (uint64_t x : {0ull, 1ull, 0x8000000000000000ull, 0x123456789abcdefull, ~0ull})
    EXPECT_EQ(PopCount64(x), __builtin_popcountll(x));
}

}  // namespace
}  // namespace monotag
