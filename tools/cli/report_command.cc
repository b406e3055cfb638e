#include "report_command.h"

#include "shell.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/export/run_records.h"
#include "monotag/core/staged_directory.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/evaluate.h"

namespace monotag::cli {
namespace {
namespace fs = std::filesystem;

struct ReportArgs {
  std::string run;
  std::string out;
  std::string reference;
  bool force = false;
};

std::string ReportScript() {
  if (const char* path = std::getenv("MONOTAG_REPORT_SCRIPT")) return path;
  return MONOTAG_REPORT_SCRIPT;
}

void RunReport(const ReportArgs& args) {
  const fs::path run(args.run);
  RequireFinishedRun(args.run);
  std::string reference = args.reference;
  if (reference.empty()) {
    // A recording folder's own ground truth, when it has one.
    const std::string input = nlohmann::json::parse(ReadTextFile((run / "summary.json").string())).value("input", "");
    if (!input.empty() && fs::is_regular_file(fs::path(input) / "gt" / "camera.tum")) {
      reference = (fs::path(input) / "gt" / "camera.tum").string();
      Log()->info("report: reference {} (the recording's ground truth)", reference);
    }
  }
  const std::string script = ReportScript();
  if (!fs::is_regular_file(script)) throw RunError("the report script '" + script + "' is missing (MONOTAG_REPORT_SCRIPT)");
  StagedDirectory out(args.out, args.force, {args.run, reference});
  std::string command = "/usr/bin/python3 " + ShellQuote(script) + " --run " + ShellQuote(args.run) + " --out-dir " + ShellQuote(out.path());
  if (!reference.empty()) {
    const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(args.run), ReadTrajectory(reference), {});
    const std::string evaluation = out.path() + "/eval.json";
    WriteFileAtomically(evaluation, eval::ReportToJson(report).dump(2) + "\n");
    command += " --ref " + ShellQuote(reference) + " --eval " + ShellQuote(evaluation);
  }
  const std::string log = out.path() + "/.plot.log";
  const int code = RunLogged(command, log);
  const std::string printed = fs::exists(log) ? ReadTextFile(log) : "";
  fs::remove(log);
  if (code != 0) {
    const bool no_matplotlib = printed.find("No module named 'matplotlib'") != std::string::npos ||
                               printed.find("No module named 'numpy'") != std::string::npos;
    throw RunError(no_matplotlib ? "report: python3-matplotlib is not installed (scripts/setup.sh installs it)"
                                 : "report: the plotting script failed:\n" + printed);
  }
  out.Commit();
  Log()->info("report: {}/report.html", args.out);
}

}  // namespace

void AddReportCommand(CLI::App* app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app->add_subcommand("report", "Plots and one self-contained HTML page of a run");
  cmd->add_option("run", args->run, "Output folder of `monotag run`")->required();
  cmd->add_option("--out", args->out, "Folder to create: report.html, plots as PNG and SVG")->required();
  cmd->add_option("--ref", args->reference,
                  "Reference trajectory (TUM or EuRoC csv); default: the recording's gt/camera.tum when it has one");
  cmd->add_flag("--force", args->force, "Replace an existing report folder");
  cmd->callback([args] { RunReport(*args); });
}

}  // namespace monotag::cli
