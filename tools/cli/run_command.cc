#include "run_command.h"

#include <CLI/CLI.hpp>

#include "monotag/run/run_pipeline.h"

namespace monotag::cli {

void AddRunCommand(CLI::App* app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app->add_subcommand("run", "Reconstruct metric camera trajectories from a recording");
  cmd->add_option("input", args->input, "Recording folder, video, image folder or EuRoC folder")->required();
  cmd->add_option("--out", args->out, "Output folder to create")->required();
  cmd->add_option("--mode", args->mode, "full (default: marker-aided metric SLAM), markers (marker-only) or orb (visual only)");
  cmd->add_option("--detector", args->detector, "aruco, apriltag or a path to a plugin .so");
  cmd->add_option("--config", args->config, "Profile JSON (schema monotag.config/1)");
  cmd->add_option("--set", args->sets, "Override a config key: section.key=value (repeatable)");
  cmd->add_option("--calib", args->calib, "Camera calibration (OpenCV YAML, JSON, EuRoC sensor.yaml)");
  cmd->add_option("--markers", args->markers, "Marker configuration (markers.json)");
  cmd->add_option("--threads", args->threads, "Worker threads")->check(CLI::Range(1, 64));
  cmd->add_option("--frames", args->frames, "Only input frames A <= index < B (A:B, A: or :B)");
  cmd->add_option("--atlas-in", args->atlas_in, "Start from a saved Atlas of the same place (modes full and orb)");
  cmd->add_option("--atlas-out", args->atlas_out, "Save the final Atlas to this file (modes full and orb)");
  cmd->add_flag("--calib-scale", args->calib_scale, "Scale a calibration made at another resolution (same aspect ratio)");
  cmd->add_flag("--force", args->force, "Replace an existing output folder (and --atlas-out file)");
  cmd->callback([args] { RunRecording(*args); });
}

}  // namespace monotag::cli
