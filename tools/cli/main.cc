// monotag: the command-line entry point. Exit codes: 0 ok, 1 failed run,
// 2 usage/config error, 3 I/O error.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <spdlog/spdlog.h>

#include "batch_command.h"
#include "bench_command.h"
#include "calib_command.h"
#include "config_command.h"
#include "detect_command.h"
#include "eval_command.h"
#include "export_command.h"
#include "replay_command.h"
#include "report_command.h"
#include "monotag/backend/solver_logging.h"
#include "monotag/core/errors.h"
#include "monotag/core/logging.h"
#include "monotag/core/version.h"
#include "print_command.h"
#include "run_command.h"
#include "synth_command.h"

int main(int argc, char** argv) {
  monotag::QuietSolverLogging();
  CLI::App app{"MonoTag: metric camera and wrist trajectories from one monocular video"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("monotag ") + monotag::Version() + " (" + monotag::GitRevision() + ")");
  int verbosity = 1;
  app.add_option("-v,--verbosity", verbosity, "0 warnings, 1 info, 2 debug")->check(CLI::Range(0, 2));
  app.parse_complete_callback([&] { monotag::SetLogVerbosity(verbosity); });
  monotag::cli::AddSynthCommand(&app);
  monotag::cli::AddDetectCommand(&app);
  monotag::cli::AddEvalCommand(&app);
  monotag::cli::AddRunCommand(&app);
  monotag::cli::AddConfigCommand(&app);
  monotag::cli::AddCalibCommand(&app);
  monotag::cli::AddPrintCommand(&app);
  monotag::cli::AddBenchCommand(&app);
  monotag::cli::AddExportCommand(&app);
  monotag::cli::AddReplayCommand(&app);
  monotag::cli::AddReportCommand(&app);
  monotag::cli::AddBatchCommand(&app);
  // CLI11 says only "a subcommand is required" for a misspelt one: name it.
  int first = 1;  // the first argument after the global options
  while (first < argc && argv[first][0] == '-')
    first += (std::string(argv[first]) == "-v" || std::string(argv[first]) == "--verbosity") ? 2 : 1;
  if (first < argc) {
    try {
      app.get_subcommand(argv[first]);
    } catch (const CLI::OptionNotFound&) {
      monotag::Log()->error("unknown command '{}' (synth, detect, eval, run, config; --help lists them)", argv[first]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const monotag::Error& error) {
    monotag::Log()->error("{}", error.what());
    return error.exit_code();
  } catch (const std::filesystem::filesystem_error& error) {
    monotag::Log()->error("file system error: {}", error.what());
    return static_cast<int>(monotag::ErrorKind::kIo);
  } catch (const std::exception& error) {
    monotag::Log()->error("unexpected failure: {}", error.what());
    return 1;
  }
  return 0;
}
