#include "eval_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "monotag/core/file_io.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/evaluate.h"
#include "monotag/core/output_guard.h"
#include "trajectory_plot.h"

namespace monotag::cli {
namespace {

struct EvalArgs {
  std::string estimate;
  std::string reference;
  std::string json;
  std::string plot;
  std::string align_with;  // an earlier eval report whose primary alignment is applied
  double tolerance_s = 0.02;
  double rpe_delta_s = 1.0;
  int min_poses = 10;
  bool force = false;
};

void RunEval(const EvalArgs& args) {
  RefuseToOverwrite(args.json, args.force);
  RefuseToOverwrite(args.plot, args.force);
  const eval::Estimate estimate = eval::ReadEstimate(args.estimate);
  const Trajectory reference = ReadTrajectory(args.reference);
  eval::EvalOptions options;
  options.association_tolerance_s = args.tolerance_s;
  options.rpe_delta_s = args.rpe_delta_s;
  options.min_associated_poses = args.min_poses;
  if (!args.align_with.empty()) {
    nlohmann::json earlier;
    try {
      earlier = nlohmann::json::parse(ReadTextFile(args.align_with));
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError("--align-with '" + args.align_with + "' is not JSON: " + e.what());
    }
    options.given_ref_from_est = eval::PrimaryAlignmentFromJson(earlier, args.align_with);
  }
  const eval::EvalReport report = eval::Evaluate(estimate, reference, options);
  std::printf("%s", eval::FormatReportTable(report).c_str());
  if (!args.json.empty()) WriteFileAtomically(args.json, eval::ReportToJson(report).dump(2) + "\n");
  if (!args.plot.empty()) WriteTopDownPlot(report, args.plot);
}

}  // namespace

void AddEvalCommand(CLI::App* app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app->add_subcommand("eval", "Evaluate an estimated trajectory against a reference");
  cmd->add_option("--est", args->estimate, "Output folder, frames.jsonl or TUM file")->required();
  cmd->add_option("--ref", args->reference, "Reference trajectory: TUM or EuRoC csv")->required();
  cmd->add_option("--json", args->json, "Write the report as JSON");
  cmd->add_option("--plot", args->plot, "Write a top-down PNG plot");
  cmd->add_option("--align-with", args->align_with,
                  "Apply the primary alignment of an earlier --json report instead of fitting one "
                  "(a run in a saved Atlas scored in the world of the run that made it)");
  cmd->add_option("--tolerance", args->tolerance_s, "Timestamp association tolerance (s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rpe-delta", args->rpe_delta_s, "RPE interval (s)")->check(CLI::PositiveNumber);
  cmd->add_option("--min-poses", args->min_poses, "Fewest associated poses an evaluation accepts")
      ->check(CLI::Range(3, 1 << 30));
  cmd->add_flag("--force", args->force, "Replace existing report files");
  cmd->callback([args] { RunEval(*args); });
}

}  // namespace monotag::cli
