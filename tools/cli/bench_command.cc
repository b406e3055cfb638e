#include "bench_command.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench_suite.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/core/stopwatch.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/estimate.h"
#include "monotag/eval/evaluate.h"
#include "monotag/run/run_config.h"
#include "shell.h"

namespace monotag::cli {
namespace {
namespace fs = std::filesystem;

struct BenchArgs {
  std::string suite;
  std::string out;
  int jobs = 1;
  std::vector<std::string> sets;
  bool update_baseline = false;
  bool force = false;
  bool check = false;
};

struct EntryResult {
  std::string name, mode, recording;
  bool ok = false;
  std::string error;
  std::string note;  // a result without an error score says why
  std::map<std::string, double> metrics;
  int64_t frames = 0;
  int frames_without_reference = 0;
};

// Duration of the video: first to last frame plus one median frame period.
double VideoSeconds(const fs::path& frames_jsonl) {
  std::vector<double> t;
  ForEachDataLine(frames_jsonl.string(),
                  [&](const std::string& line, int) { t.push_back(nlohmann::json::parse(line)["timestamp_s"].get<double>()); });
  if (t.size() < 2) return 0.0;
  std::vector<double> periods;
  for (size_t i = 1; i < t.size(); ++i) periods.push_back(t[i] - t[i - 1]);
  std::nth_element(periods.begin(), periods.begin() + periods.size() / 2, periods.end());
  return t.back() - t.front() + periods[periods.size() / 2];
}

EntryResult RunEntry(const std::string& self, const BenchEntry& entry, const fs::path& dir,
                     const std::vector<std::string>& global_sets) {
  EntryResult result;
  result.name = entry.name;
  result.mode = entry.mode;
  try {
    fs::path recording = entry.recording;
    if (!entry.scenario.empty()) {
      // One rendering per scenario, seed and length, shared by the entries that use it.
      recording = dir / "recordings" /
                  (entry.scenario + "_seed" + std::to_string(entry.seed) +
                   (entry.frames > 0 ? "_frames" + std::to_string(entry.frames) : std::string()) +
                   (entry.odometry_hz > 0 ? "_odometry" + std::to_string(std::lround(entry.odometry_hz)) : std::string()));
      static std::mutex rendering;
      const std::lock_guard<std::mutex> lock(rendering);
      if (!fs::exists(recording / "recording.json")) {
        std::string command = ShellQuote(self) + " -v 0 synth --scenario " + ShellQuote(entry.scenario) + " --seed " +
                              std::to_string(entry.seed) + " --out " + ShellQuote(recording.string()) + " --force";
        if (entry.frames > 0) command += " --frames " + std::to_string(entry.frames);
        if (entry.odometry_hz > 0) command += " --odometry-hz " + std::to_string(entry.odometry_hz);
        if (RunLogged(command, dir / "logs" / (entry.name + ".synth.log")) != 0)
          throw RunError("rendering scenario '" + entry.scenario + "' failed: " +
                         LastLine(dir / "logs" / (entry.name + ".synth.log")));
      }
    }
    result.recording = recording.string();
    const fs::path out = dir / "runs" / entry.name;
    std::string command = ShellQuote(self) + " -v 1 run " + ShellQuote(recording.string()) + " --mode " + entry.mode + " --out " +
                          ShellQuote(out.string()) + " --force";
    for (const std::string& set : entry.sets) command += " --set " + ShellQuote(set);
    for (const std::string& set : global_sets) command += " --set " + ShellQuote(set);
    const Stopwatch watch;
    const int code = RunLogged(command, dir / "logs" / (entry.name + ".run.log"));
    const double wall_s = watch.Seconds();
    if (code != 0)
      throw RunError("monotag run exited " + std::to_string(code) + ": " + LastLine(dir / "logs" / (entry.name + ".run.log")));

    const eval::Estimate estimate = eval::ReadEstimate(out.string());
    result.frames = estimate.total_frames;
    std::vector<TimestampNs> times;
    for (const eval::EstimatedPose& p : estimate.poses) times.push_back(p.timestamp_ns);
    const std::string reference_path =
        entry.reference.path.empty()                  ? (recording / "gt" / "camera.tum").string()
        : fs::path(entry.reference.path).is_absolute() ? entry.reference.path
                                                       : (recording / entry.reference.path).string();
    const eval::ReferenceAtTimes reference = eval::ReferenceAt(ReadTrajectory(reference_path), times, entry.reference.model);
    result.frames_without_reference = reference.unreferenced;
    eval::EvalOptions options;
    options.association_tolerance_s = 1e-4;  // the reference was interpolated at the estimate's own times
    const nlohmann::json summary = nlohmann::json::parse(ReadTextFile((out / "summary.json").string()));
    const double video_s = VideoSeconds(out / "frames.jsonl");
    const double time_x_video = video_s > 0 ? wall_s / video_s : 0.0;
    const double peak_rss_mb = summary.value("peak_rss_mb", 0.0);
    if (static_cast<int>(reference.poses.size()) < options.min_associated_poses) {
      // Too few scored poses for an error: a result of its own (coverage), not a failure.
      result.metrics = {{"primary_coverage", 0.0},
                        {"availability", summary["valid_fraction"].get<double>()},
                        {"maps", static_cast<double>(summary["num_maps"].get<int>())},
                        {"time_x_video", time_x_video},
                        {"peak_rss_mb", peak_rss_mb}};
      result.note = std::to_string(reference.poses.size()) + " poses with a reference: no error score";
      result.ok = true;
      return result;
    }
    const eval::EvalReport report = eval::Evaluate(estimate, reference.poses, options);
    const eval::MapReport& primary = report.maps.front();
    result.metrics = {{"se3_ate_mm", 1000.0 * primary.ate_rmse_m},
                      {"primary_coverage", primary.coverage},
                      {"sim3_ate_mm", 1000.0 * primary.sim3_ate_rmse_m},
                      {"sim3_scale", primary.sim3_scale},
                      {"availability", summary["valid_fraction"].get<double>()},
                      {"maps", static_cast<double>(report.maps.size())},
                      {"rpe_1s_mm", primary.rpe_1s_trans_mm},
                      {"time_x_video", time_x_video},
                      {"peak_rss_mb", peak_rss_mb}};
    result.ok = true;
  } catch (const std::exception& error) {
    result.error = error.what();
  }
  return result;
}

// Worse than the baseline beyond the tolerance (errors and maps grow, shares drop, time grows
// by a factor).
std::vector<std::string> Regressions(const BenchEntry& entry, const EntryResult& result, const nlohmann::json& baseline) {
  std::vector<std::string> found;
  if (!result.ok) return {"entry " + entry.name + ": failed to run: " + result.error};
  if (!baseline.contains(entry.name)) return found;
  const nlohmann::json& base = baseline[entry.name];
  for (const auto& [metric, tolerance] : entry.tolerances) {
    if (!base.contains(metric) || !result.metrics.count(metric)) continue;
    const double b = base[metric].get<double>(), v = result.metrics.at(metric);
    bool worse = false;
    if (metric == "primary_coverage" || metric == "availability") worse = v < b - tolerance;
    else if (metric == "time_x_video" || metric == "peak_rss_mb") worse = v > b * (1.0 + tolerance);
    else worse = v > b + tolerance;
    if (worse) {
      char text[256];
      std::snprintf(text, sizeof(text), "entry %s: %s %.4g against the baseline's %.4g (tolerance %.4g)",
                    entry.name.c_str(), metric.c_str(), v, b, tolerance);
      found.push_back(text);
    }
  }
  return found;
}

std::string Cell(const EntryResult& r, const char* metric, const char* format) {
  if (!r.ok || !r.metrics.count(metric)) return "—";
  char text[64];
  std::snprintf(text, sizeof(text), format, r.metrics.at(metric));
  return text;
}

std::string MarkdownReport(const std::vector<EntryResult>& results, const nlohmann::json& baseline) {
  std::string md = "| recording | mode | SE(3) ATE mm / primary coverage | Sim(3) ATE mm (scale) | availability | maps | "
                   "RPE 1 s mm | time × video | peak RSS MiB | ATE vs baseline |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const EntryResult& r : results) {
    std::string versus = "—";
    if (r.ok && baseline.contains(r.name) && baseline[r.name].contains("se3_ate_mm")) {
      char text[64];
      std::snprintf(text, sizeof(text), "%+.2f mm", r.metrics.at("se3_ate_mm") - baseline[r.name]["se3_ate_mm"].get<double>());
      versus = text;
    }
    md += "| " + r.name + " | " + r.mode + " | " +
          (r.ok ? Cell(r, "se3_ate_mm", "%.2f") + " / " + Cell(r, "primary_coverage", "%.3f") : "failed: " + r.error) +
          (r.note.empty() ? "" : " (" + r.note + ")") +
          " | " + Cell(r, "sim3_ate_mm", "%.2f") + " (" + Cell(r, "sim3_scale", "%.4f") + ") | " +
          Cell(r, "availability", "%.3f") + " | " + Cell(r, "maps", "%.0f") + " | " + Cell(r, "rpe_1s_mm", "%.2f") +
          " | " + Cell(r, "time_x_video", "%.2f") + " | " + Cell(r, "peak_rss_mb", "%.0f") + " | " + versus + " |\n";
  }
  return md;
}

// Each entry's run settings (its mode, its own sets, then the command line's, in the order
// RunEntry passes them) read as `monotag run` reads them: a wrong key or value stops the
// suite here, before anything is rendered or run.
void CheckEntrySettings(const BenchSuite& suite, const std::vector<std::string>& global_sets) {
  for (const BenchEntry& e : suite.entries) {
    std::vector<std::string> sets = e.sets;
    sets.insert(sets.end(), global_sets.begin(), global_sets.end());
    try {
      LoadRunConfig("", sets, e.mode, "", 0);
    } catch (const ConfigError& error) {
      throw ConfigError("bench: entry " + e.name + ": " + error.what());
    }
  }
}

// --check: the suite, its entries' settings and its baseline are read; one line per entry
// says what it runs and whether the baseline holds it. Nothing is rendered, run or written.
void CheckSuite(const BenchSuite& suite) {
  nlohmann::json baseline = nlohmann::json::object();
  if (!suite.baseline.empty() && fs::exists(suite.baseline)) baseline = ReadBenchBaseline(suite.baseline);
  int missing = 0;
  for (const BenchEntry& e : suite.entries) {
    const std::string what = e.scenario.empty() ? "recording " + e.recording
                                                : "scenario " + e.scenario + " seed " + std::to_string(e.seed);
    const bool held = baseline.contains(e.name);
    missing += !held;
    std::printf("%s: %s, mode %s%s\n", e.name.c_str(), what.c_str(), e.mode.c_str(), held ? "" : ", not in the baseline");
  }
  for (const auto& [name, metrics] : baseline.items())
    if (std::none_of(suite.entries.begin(), suite.entries.end(), [&](const BenchEntry& e) { return e.name == name; }))
      Log()->warn("bench: the baseline holds '{}', which the suite no longer has", name);
  std::string status = std::to_string(missing) + " not in the baseline";
  if (suite.baseline.empty()) status = "no baseline named";
  else if (!fs::exists(suite.baseline)) status = "its baseline not written yet";
  else if (missing == 0) status = "every one in the baseline";
  std::printf("%zu entries, %s\n", suite.entries.size(), status.c_str());
}

void RunBench(const BenchArgs& args) {
  const BenchSuite suite = ReadBenchSuite(args.suite);
  CheckEntrySettings(suite, args.sets);
  if (args.check) {
    CheckSuite(suite);
    return;
  }
  if (args.out.empty()) throw ConfigError("bench: --out is required (or --check)");
  // Everything below reaches a shell between single quotes: none may hold one.
  const auto unquoted = [](const std::string& text, const std::string& what) {
    if (text.find('\'') != std::string::npos) throw ConfigError("bench: " + what + " '" + text + "' holds a quote");
  };
  unquoted(args.out, "--out");
  for (const std::string& set : args.sets) unquoted(set, "--set");
  for (const BenchEntry& e : suite.entries) {
    unquoted(e.recording, "recording");
    unquoted(e.scenario, "scenario");
    unquoted(e.reference.path, "reference");
    for (const std::string& set : e.sets) unquoted(set, "set");
  }
  const fs::path dir = args.out;
  if (fs::exists(dir) && !fs::is_directory(dir)) throw IoError("bench: --out '" + args.out + "' is a file");
  if (fs::exists(dir) && !fs::is_empty(dir) && !fs::exists(dir / "report.json") && !args.force)
    throw IoError("bench: --out '" + args.out + "' holds files that are not a bench output (use --force)");
  if (fs::exists(dir / "report.json") && !args.force)
    throw IoError("bench: '" + args.out + "' holds a report (use --force to run again; its recordings are reused)");
  fs::create_directories(dir / "logs");
  nlohmann::json baseline = nlohmann::json::object();
  if (!suite.baseline.empty() && fs::exists(suite.baseline) && !args.update_baseline)
    baseline = ReadBenchBaseline(suite.baseline);

  const std::string self = SelfExecutable();
  std::vector<EntryResult> results(suite.entries.size());
  std::atomic<size_t> next{0};
  std::mutex log_mutex;
  const auto worker = [&] {
    for (size_t i = next++; i < suite.entries.size(); i = next++) {
      results[i] = RunEntry(self, suite.entries[i], dir, args.sets);
      const std::lock_guard<std::mutex> lock(log_mutex);
      Log()->info("bench: {} {}", suite.entries[i].name, results[i].ok ? "done" : "failed: " + results[i].error);
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(1, args.jobs); ++j) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();

  std::vector<std::string> regressions;
  nlohmann::json entries = nlohmann::json::array();
  for (size_t i = 0; i < results.size(); ++i) {
    const EntryResult& r = results[i];
    const std::vector<std::string> found = Regressions(suite.entries[i], r, baseline);
    regressions.insert(regressions.end(), found.begin(), found.end());
    nlohmann::json entry = {{"name", r.name},   {"mode", r.mode},   {"recording", r.recording}, {"ok", r.ok},
                            {"frames", r.frames}, {"frames_without_reference", r.frames_without_reference},
                            {"metrics", r.metrics}, {"regressions", found}};
    if (!r.ok) entry["error"] = r.error;
    if (!r.note.empty()) entry["note"] = r.note;
    entries.push_back(entry);
  }
  const nlohmann::json report = {{"schema", "monotag.bench_report/1"}, {"suite", suite.path},
                                 {"baseline", suite.baseline}, {"entries", entries}, {"regressions", regressions}};
  WriteFileAtomically((dir / "report.json").string(), report.dump(2) + "\n");
  const std::string md = MarkdownReport(results, baseline);
  WriteFileAtomically((dir / "report.md").string(), md);
  std::printf("%s", md.c_str());
  if (args.update_baseline) {
    if (suite.baseline.empty()) throw ConfigError("bench: --update-baseline needs a 'baseline' path in the suite");
    nlohmann::json stored = {{"schema", "monotag.bench_baseline/1"}, {"entries", nlohmann::json::object()}};
    for (const EntryResult& r : results) {
      if (!r.ok) throw RunError("bench: entry " + r.name + " failed, the baseline is not written: " + r.error);
      stored["entries"][r.name] = r.metrics;
    }
    WriteFileAtomically(suite.baseline, stored.dump(2) + "\n");
    Log()->info("bench: baseline written to '{}'", suite.baseline);
    return;
  }
  if (!regressions.empty()) {
    std::string text;
    for (const std::string& r : regressions) text += "\n  " + r;
    throw RunError("bench: " + std::to_string(regressions.size()) + " regression(s) against '" + suite.baseline + "':" + text);
  }
}

}  // namespace

void AddBenchCommand(CLI::App* app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app->add_subcommand("bench", "Run a benchmark suite against its references and its baseline");
  cmd->add_option("suite", args->suite, "Suite file (schema monotag.bench_suite/1)")->required();
  CLI::Option* out =
      cmd->add_option("--out", args->out, "Folder for recordings, runs, logs, report.json and report.md (required but with --check)");
  cmd->add_option("--jobs", args->jobs, "Entries run at once")->check(CLI::Range(1, 64));
  cmd->add_option("--set", args->sets, "Override a config key in every entry: section.key=value (repeatable)");
  CLI::Option* update =
      cmd->add_flag("--update-baseline", args->update_baseline, "Write the results as the suite's new baseline");
  cmd->add_flag("--force", args->force, "Run into an --out that holds an earlier report");
  cmd->add_flag("--check", args->check,
                "Read the suite, every entry's settings and the baseline, list the entries, and stop: nothing is run")
      ->excludes(out)
      ->excludes(update);
  cmd->callback([args] { RunBench(*args); });
}

}  // namespace monotag::cli
