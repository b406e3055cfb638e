#pragma once
// Compares a cost function's analytic (autodiff) Jacobians with central differences.

#include <gtest/gtest.h>

#include <ceres/cost_function.h>

#include <vector>

namespace monotag {

inline void ExpectJacobiansMatchNumeric(const ceres::CostFunction& cost, std::vector<double*> blocks) {
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  const int residuals = cost.num_residuals();
  std::vector<double> residual(residuals), plus(residuals), minus(residuals);
  std::vector<std::vector<double>> jacobian_storage(blocks.size());
  std::vector<double*> jacobians;
  for (size_t b = 0; b < blocks.size(); ++b) {
    jacobian_storage[b].resize(residuals * sizes[b]);
    jacobians.push_back(jacobian_storage[b].data());
  }
  ASSERT_TRUE(cost.Evaluate(blocks.data(), residual.data(), jacobians.data()));
  for (size_t b = 0; b < blocks.size(); ++b) {
    for (int p = 0; p < sizes[b]; ++p) {
      constexpr double kStep = 1e-7;
      const double saved = blocks[b][p];
      blocks[b][p] = saved + kStep;
      ASSERT_TRUE(cost.Evaluate(blocks.data(), plus.data(), nullptr));
      blocks[b][p] = saved - kStep;
      ASSERT_TRUE(cost.Evaluate(blocks.data(), minus.data(), nullptr));
      blocks[b][p] = saved;
      for (int r = 0; r < residuals; ++r) {
        const double numeric = (plus[r] - minus[r]) / (2 * kStep);
        EXPECT_NEAR(jacobians[b][r * sizes[b] + p], numeric, 1e-4 * (1 + std::abs(numeric)))
            << "block " << b << " parameter " << p << " residual " << r;
      }
    }
  }
}

}  // namespace monotag
