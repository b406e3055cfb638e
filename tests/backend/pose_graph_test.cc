#include <gtest/gtest.h>

#include <memory>

#include "jacobian_check.h"
#include "monotag/backend/pose_graph.h"
#include "sim3_edge_error.h"

namespace monotag {
namespace {

Sim3d Node(int k) {
  return Sim3d(std::exp(0.05 * k), Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * k, Eigen::Vector3d(0.2, 1, 0.1).normalized())),
               Eigen::Vector3d(0.5 * k, -0.1 * k, 0.05 * k * k));
}

TEST(Sim3EdgeError, JacobiansMatchNumericDifferences) {
  const Sim3d a = Node(1), b = Node(3);
  std::unique_ptr<ceres::CostFunction> cost(Sim3EdgeError::Create(Node(2), 0.5, 0.1, 0.2));
  double qa[4] = {a.rotation.x(), a.rotation.y(), a.rotation.z(), a.rotation.w()};
  double ta[3] = {a.translation.x(), a.translation.y(), a.translation.z()}, sa[1] = {a.log_scale};
  double qb[4] = {b.rotation.x(), b.rotation.y(), b.rotation.z(), b.rotation.w()};
  double tb[3] = {b.translation.x(), b.translation.y(), b.translation.z()}, sb[1] = {b.log_scale};
  ExpectJacobiansMatchNumeric(*cost, {qa, ta, sa, qb, tb, sb});
}

// A loop of six keyframes whose estimates drifted (growing error); the edges are the true
// relative similarities: with node 0 fixed the graph returns every node to the truth.
TEST(PoseGraph, RemovesDriftAroundALoop) {
  std::vector<Sim3d> truth, estimate;
  for (int k = 0; k < 6; ++k) truth.push_back(Node(k));
  for (int k = 0; k < 6; ++k) {
    Vector7d drift;
    drift << 0.02 * k, -0.01 * k, 0.015 * k, 0.01 * k, 0.005 * k, -0.01 * k, 0.03 * k;
    estimate.push_back(Sim3d::Exp(drift) * truth[k]);
  }
  std::vector<PoseGraphEdge> edges;
  for (int k = 0; k < 6; ++k) {
    const int j = (k + 1) % 6;
    edges.push_back({k, j, truth[k] * truth[j].Inverse(), 1.0});
  }
  std::vector<bool> fixed(6, false);
  fixed[0] = true;
  const PoseGraphSummary summary = SolvePoseGraph(&estimate, fixed, edges, {});
  ASSERT_TRUE(summary.usable) << summary.brief;
  for (int k = 0; k < 6; ++k) {
    EXPECT_LT((estimate[k].translation - truth[k].translation).norm(), 1e-6) << k;
    EXPECT_LT(estimate[k].rotation.angularDistance(truth[k].rotation), 1e-6) << k;
    EXPECT_NEAR(estimate[k].log_scale, truth[k].log_scale, 1e-6) << k;
  }
  // Holding the scales (a metric map) leaves each node's scale where it was.
  std::vector<Sim3d> metric = truth;
  metric[3].translation += Eigen::Vector3d(0.1, 0, 0);
  PoseGraphOptions options;
  options.fix_scale = true;
  ASSERT_TRUE(SolvePoseGraph(&metric, fixed, edges, options).usable);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(metric[k].log_scale, truth[k].log_scale);
  EXPECT_LT((metric[3].translation - truth[3].translation).norm(), 1e-6);
}

// Re-anchoring: a chain whose last nodes (region B) are held at a measured scale while the
// first (region A) stay fixed; the nodes between take up the change and B keeps its scale.
TEST(PoseGraph, HeldScalesSpreadOverTheInterval) {
  std::vector<Sim3d> nodes;
  for (int k = 0; k < 8; ++k) nodes.push_back(Sim3d(Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.1 * k, 0, 0))));
  std::vector<PoseGraphEdge> edges;
  for (int k = 0; k + 1 < 8; ++k) edges.push_back({k, k + 1, nodes[k] * nodes[k + 1].Inverse(), 1.0});
  std::vector<bool> fixed(8, false), held(8, false);
  fixed[0] = fixed[1] = true;
  for (int k = 6; k < 8; ++k) {
    held[k] = true;
    nodes[k].log_scale = std::log(0.5);
  }
  ASSERT_TRUE(SolvePoseGraph(&nodes, fixed, edges, {}, &held).usable);
  EXPECT_DOUBLE_EQ(nodes[6].log_scale, std::log(0.5));
  EXPECT_DOUBLE_EQ(nodes[1].log_scale, 0.0);
  for (int k = 2; k < 6; ++k) {
    EXPECT_LT(nodes[k].log_scale, nodes[k - 1].log_scale + 1e-9) << k;  // a monotone ramp
    EXPECT_GT(nodes[k].log_scale, std::log(0.5) - 1e-9) << k;
  }
}

}  // namespace
}  // namespace monotag
