#pragma once
// One way the backend's solvers run Ceres: quiet, a given linear solver, iteration cap and
// thread count, and the few facts of the outcome their summaries report. Private to the
// backend.

#include <ceres/ceres.h>

#include <memory>
#include <string>

namespace monotag::internal {

struct SolveReport {
  bool usable = false;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::string brief;  // Ceres' one-line report
};

// `ordering` (optional) names the Schur elimination groups; without it Ceres searches for
// an independent set, which costs more than a small solve.
SolveReport SolveSilently(ceres::Problem* problem, ceres::LinearSolverType linear_solver, int max_iterations,
                          int num_threads, std::shared_ptr<ceres::ParameterBlockOrdering> ordering = nullptr);

}  // namespace monotag::internal
