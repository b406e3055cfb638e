#pragma once
// A rigid pose as Ceres parameter blocks at a stable address: Eigen quaternion (x y z w)
// and translation. Private to the backend's solvers.

#include <ceres/ceres.h>

#include <vector>

#include "monotag/core/rigid3.h"

namespace monotag::internal {

struct PoseBlock {
  double q[4];
  double t[3];
  explicit PoseBlock(const Rigid3d& pose) {
    const Eigen::Quaterniond r = pose.rotation.normalized();
    q[0] = r.x();
    q[1] = r.y();
    q[2] = r.z();
    q[3] = r.w();
    for (int i = 0; i < 3; ++i) t[i] = pose.translation[i];
  }
  Rigid3d ToRigid() const { return Rigid3d(Eigen::Quaterniond(q[3], q[0], q[1], q[2]), Eigen::Vector3d(t[0], t[1], t[2])); }
};

// Gives the used pose blocks their quaternion manifold and holds the fixed ones constant.
inline void ConfigurePoseBlocks(ceres::Problem* problem, std::vector<PoseBlock>* blocks, const std::vector<bool>& used,
                                const std::vector<bool>& fixed, ceres::Manifold* quaternion_manifold) {
  for (size_t i = 0; i < blocks->size(); ++i) {
    if (!used[i]) continue;
    PoseBlock& block = (*blocks)[i];
    problem->SetManifold(block.q, quaternion_manifold);
    if (fixed[i]) {
      problem->SetParameterBlockConstant(block.q);
      problem->SetParameterBlockConstant(block.t);
    }
  }
}

}  // namespace monotag::internal
