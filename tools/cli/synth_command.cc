#include "synth_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/synth/recording_writer.h"
#include "monotag/synth/scenarios.h"
#include "monotag/synth/scene_json.h"
#include "monotag/run/progress.h"

namespace monotag::cli {
namespace {

struct SynthArgs {
  std::string scenario;
  std::string scene_file;
  std::string out;
  int seed = 1;
  int frames = 0;
  double fps = 0.0;
  double odometry_hz = 0.0;
  std::string camera;
  std::string resolution;
  int threads = 2;
  bool force = false;
  bool print_scene = false;
};

void RunSynth(const SynthArgs& args) {
  if (args.scenario.empty() == args.scene_file.empty())
    throw ConfigError("synth: give exactly one of --scenario NAME or --scene FILE");
  synth::Scene scene;
  if (!args.scenario.empty()) {
    scene = synth::MakeScenario(args.scenario, static_cast<uint32_t>(args.seed));
  } else {
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(ReadTextFile(args.scene_file));
    } catch (const nlohmann::json::exception& error) {
      throw ConfigError("scene '" + args.scene_file + "' is not valid JSON: " + error.what());
    }
    scene = synth::SceneFromJson(json);
  }
  if (args.fps > 0.0) {
    // The same path over the same time, sampled at another rate.
    scene.frames = std::max(1, static_cast<int>(std::lround(scene.frames * args.fps / scene.fps)));
    scene.fps = args.fps;
  }
  if (args.frames > 0) scene.frames = args.frames;
  if (!args.camera.empty()) {
    scene.camera.model = args.camera;
    scene.camera.distortion.clear();
    if (args.camera == "fisheye") scene.camera.hfov_deg = 117.0;
  }
  if (!args.resolution.empty()) {
    int w = 0, h = 0;
    if (std::sscanf(args.resolution.c_str(), "%dx%d", &w, &h) != 2)
      throw ConfigError("synth: --resolution '" + args.resolution + "' must look like 1280x720");
    scene.camera.width = w;
    scene.camera.height = h;
  }
  synth::ValidateScene(scene);
  if (args.print_scene) {
    std::printf("%s\n", synth::SceneToJson(scene).dump(2).c_str());
    return;
  }
  if (args.out.empty()) throw ConfigError("synth: --out is required");
  Progress progress("synth " + scene.name);
  synth::WriteOptions options;
  options.force = args.force;
  options.num_threads = args.threads;
  options.odometry_hz = args.odometry_hz;
  options.progress = [&](int done, int total) { progress.Update(done, total); };
  const synth::WriteStats stats = synth::WriteSyntheticRecording(scene, args.out, options);
  progress.Finish();
  Log()->info("synth: wrote {} frames ({}x{}, {}) to '{}' in {:.2f} s ({:.1f} frames/s rendering, {:.1f} overall)",
              stats.frames, scene.camera.width, scene.camera.height, scene.camera.model, args.out,
              stats.total_seconds, stats.frames / std::max(1e-9, stats.render_seconds),
              stats.frames / std::max(1e-9, stats.total_seconds));
}

}  // namespace

void AddSynthCommand(CLI::App* app) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app->add_subcommand("synth", "Render a synthetic recording with exact ground truth");
  std::string names;
  for (const auto& n : synth::ScenarioNames()) names += (names.empty() ? "" : ", ") + n;
  cmd->add_option("--scenario", args->scenario, "Built-in scenario: " + names);
  cmd->add_option("--scene", args->scene_file, "Scene description (JSON, schema monotag.scene/1)");
  cmd->add_option("--out", args->out, "Recording folder to create");
  cmd->add_option("--seed", args->seed, "Random seed (textures, jitter, noise)");
  cmd->add_option("--frames", args->frames, "Number of frames (default: the scenario's)")->check(CLI::Range(1, 10000000));
  cmd->add_option("--odometry-hz", args->odometry_hz,
                  "Also write gt/odometry.tum: a device body fixed to the camera at this rate, its clock 7 ms ahead")
      ->check(CLI::Range(1.0, 10000.0));
  cmd->add_option("--fps", args->fps, "Frame rate: the scenario's path over its duration at this rate (default 30)")
      ->check(CLI::Range(0.1, 1000.0));
  cmd->add_option("--camera", args->camera, "Camera model: pinhole, radtan or fisheye")
      ->check(CLI::IsMember({"pinhole", "radtan", "fisheye"}));
  cmd->add_option("--resolution", args->resolution, "Image size WxH (default 640x480)");
  cmd->add_option("--threads", args->threads, "Rendering threads")->check(CLI::Range(1, 64));
  cmd->add_flag("--force", args->force, "Replace an existing output folder");
  cmd->add_flag("--print-scene", args->print_scene, "Print the scene JSON and exit");
  cmd->callback([args] { RunSynth(*args); });
}

}  // namespace monotag::cli
