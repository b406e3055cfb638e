#include "silent_solve.h"

namespace monotag::internal {

SolveReport SolveSilently(ceres::Problem* problem, ceres::LinearSolverType linear_solver, int max_iterations,
                          int num_threads, std::shared_ptr<ceres::ParameterBlockOrdering> ordering) {
  ceres::Solver::Options options;
  options.linear_solver_type = linear_solver;
  options.max_num_iterations = max_iterations;
  options.num_threads = num_threads;
  options.linear_solver_ordering = std::move(ordering);
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  SolveReport report;
  report.usable = summary.IsSolutionUsable();
  report.iterations = static_cast<int>(summary.iterations.size());
  report.initial_cost = summary.initial_cost;
  report.final_cost = summary.final_cost;
  report.brief = summary.BriefReport();
  return report;
}

}  // namespace monotag::internal
