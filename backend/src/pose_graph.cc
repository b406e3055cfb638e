#include "monotag/backend/pose_graph.h"

#include <cmath>

#include <ceres/ceres.h>

#include "sim3_edge_error.h"
#include "silent_solve.h"

namespace monotag {

PoseGraphSummary SolvePoseGraph(std::vector<Sim3d>* camera_from_world, const std::vector<bool>& fixed,
                                const std::vector<PoseGraphEdge>& edges, const PoseGraphOptions& options,
                                const std::vector<bool>* scale_held) {
  struct Block {
    double q[4], t[3], s[1];
  };
  std::vector<Block> blocks(camera_from_world->size());
  for (size_t k = 0; k < blocks.size(); ++k) {
    const Sim3d& node = (*camera_from_world)[k];
    const Eigen::Quaterniond q = node.rotation.normalized();
    blocks[k] = {{q.x(), q.y(), q.z(), q.w()}, {node.translation.x(), node.translation.y(), node.translation.z()},
                 {node.log_scale}};
  }
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::vector<bool> used(blocks.size(), false);
  for (const PoseGraphEdge& e : edges) {
    ceres::LossFunction* loss = e.weight == 1.0 ? nullptr : new ceres::ScaledLoss(nullptr, e.weight, ceres::TAKE_OWNERSHIP);
    problem.AddResidualBlock(Sim3EdgeError::Create(e.i_from_j, options.sigma_rotation, options.sigma_translation,
                                                   options.sigma_log_scale / std::sqrt(e.log_scale_weight)),
                             loss, blocks[e.i].q, blocks[e.i].t, blocks[e.i].s, blocks[e.j].q, blocks[e.j].t,
                             blocks[e.j].s);
    used[e.i] = used[e.j] = true;
  }
  for (size_t k = 0; k < blocks.size(); ++k) {
    if (!used[k]) continue;
    problem.SetManifold(blocks[k].q, &quaternion_manifold);
    if (options.fix_scale || fixed[k] || (scale_held && (*scale_held)[k])) problem.SetParameterBlockConstant(blocks[k].s);
    if (fixed[k]) {
      problem.SetParameterBlockConstant(blocks[k].q);
      problem.SetParameterBlockConstant(blocks[k].t);
    }
  }
  const internal::SolveReport report =
      internal::SolveSilently(&problem, ceres::SPARSE_NORMAL_CHOLESKY, options.max_iterations, 1);
  PoseGraphSummary summary;
  summary.usable = report.usable;
  summary.iterations = report.iterations;
  summary.initial_cost = report.initial_cost;
  summary.final_cost = report.final_cost;
  summary.brief = report.brief;
  if (!summary.usable) return summary;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const Block& b = blocks[k];
    Sim3d& node = (*camera_from_world)[k];
    node.rotation = Eigen::Quaterniond(b.q[3], b.q[0], b.q[1], b.q[2]).normalized();
    node.translation = Eigen::Vector3d(b.t[0], b.t[1], b.t[2]);
    node.log_scale = b.s[0];
  }
  return summary;
}

}  // namespace monotag
