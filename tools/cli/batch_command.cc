#include "batch_command.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_fields.h"
#include "monotag/core/logging.h"
#include "shell.h"

namespace monotag::cli {
namespace {
namespace fs = std::filesystem;

struct BatchArgs {
  std::string manifest;
  std::string out;
  int jobs = 2;
  std::vector<std::string> sets;
  bool slurm = false;
  bool collect = false;
  int cpus_per_task = 2;
  int mem_gb = 4;
  int time_min = 120;
  bool force = false;
};

struct BatchRecording {
  std::string name, input, mode, calib, markers;
  std::vector<std::string> sets;
};

// A JSON manifest (schema monotag.batch/1) or a text file of inputs, one per line; paths
// relative to the manifest. Names are unique folder names (an input's last component).
std::vector<BatchRecording> ReadManifest(const std::string& path) {
  const fs::path base = fs::absolute(path).parent_path();
  std::vector<BatchRecording> recordings;
  if (fs::path(path).extension() == ".json") {
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(ReadTextFile(path));
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError("manifest '" + path + "' is not JSON: " + e.what());
    }
    JsonFields fields(json, path);
    std::string schema;
    fields.Get("schema", &schema);
    const nlohmann::json* list = fields.Child("recordings");
    fields.Finish();
    if (schema != "monotag.batch/1") throw ConfigError(path + ": schema must be 'monotag.batch/1'");
    if (!list || !list->is_array()) throw ConfigError(path + ": needs a 'recordings' list");
    for (size_t i = 0; i < list->size(); ++i) {
      BatchRecording r;
      JsonFields rf((*list)[i], path + ": recordings[" + std::to_string(i) + "]");
      rf.Get("name", &r.name);
      rf.Get("input", &r.input);
      rf.Get("mode", &r.mode);
      rf.Get("calib", &r.calib);
      rf.Get("markers", &r.markers);
      rf.Get("set", &r.sets);
      rf.Finish();
      recordings.push_back(r);
    }
  } else {
    ForEachDataLine(path, [&](const std::string& line, int) {
      BatchRecording r;
      r.input = line;
      recordings.push_back(r);
    });
  }
  std::set<std::string> names;
  for (BatchRecording& r : recordings) {
    if (r.input.empty()) throw ConfigError(path + ": a recording without an 'input'");
    r.input = ResolveAgainst(base, r.input);
    r.calib = ResolveAgainst(base, r.calib);
    r.markers = ResolveAgainst(base, r.markers);
    if (!fs::exists(r.input)) throw IoError(path + ": input '" + r.input + "' does not exist");
    if (r.name.empty()) {
      r.name = fs::path(r.input).lexically_normal().filename().string();
      if (r.name.empty()) r.name = fs::path(r.input).lexically_normal().parent_path().filename().string();
      for (int k = 2; names.count(r.name); ++k) r.name = fs::path(r.input).filename().string() + "_" + std::to_string(k);
    }
    if (r.name.find('/') != std::string::npos || r.name == "." || r.name == ".." || !names.insert(r.name).second)
      throw ConfigError(path + ": recording name '" + r.name + "' is not a unique folder name");
    if (!r.mode.empty() && r.mode != "full" && r.mode != "orb" && r.mode != "markers")
      throw ConfigError(path + ": recording '" + r.name + "': mode '" + r.mode + "' is not full, orb or markers");
  }
  if (recordings.empty()) throw ConfigError("manifest '" + path + "' lists no recording");
  return recordings;
}

// One shell line per recording: skipped when its output is finished (resumable).
std::string JobLine(const std::string& self, const BatchRecording& r, const fs::path& dir, const BatchArgs& args) {
  const fs::path out = dir / "runs" / r.name;
  std::string run = ShellQuote(self) + " -v 1 run " + ShellQuote(r.input) + " --out " + ShellQuote(out.string()) + " --force";
  if (!r.mode.empty()) run += " --mode " + r.mode;
  if (!r.calib.empty()) run += " --calib " + ShellQuote(r.calib);
  if (!r.markers.empty()) run += " --markers " + ShellQuote(r.markers);
  for (const std::string& s : r.sets) run += " --set " + ShellQuote(s);
  for (const std::string& s : args.sets) run += " --set " + ShellQuote(s);
  const std::string log = ShellQuote((dir / "logs" / (r.name + ".log")).string());
  return "test -f " + ShellQuote((out / "summary.json").string()) + " || " + run + " > " + log + " 2>&1";
}

std::string SlurmScript(const fs::path& dir, size_t tasks, const BatchArgs& args) {
  const std::string jobs = ShellQuote((dir / "jobs.txt").string());
  char header[1024];
  std::snprintf(header, sizeof(header),
                "#!/bin/bash\n"
                "# One task per recording of %s (monotag batch --slurm). Submit: sbatch %s\n"
                "# A task whose output is finished does nothing: submit again to resume.\n"
                "#SBATCH --job-name=monotag\n"
                "#SBATCH --array=1-%zu\n"
                "#SBATCH --cpus-per-task=%d\n"
                "#SBATCH --mem=%dG\n"
                "#SBATCH --time=%d\n"
                "#SBATCH --output=%s/logs/slurm_%%A_%%a.out\n"
                "set -euo pipefail\n",
                args.manifest.c_str(), (dir / "batch.sbatch").c_str(), tasks, args.cpus_per_task, args.mem_gb,
                args.time_min, dir.c_str());
  return std::string(header) + "line=$(sed -n \"${SLURM_ARRAY_TASK_ID}p\" " + jobs + ")\nbash -c \"$line\"\n";
}

// DIR/summary.json and DIR/summary.md from the outputs there; the names of failed ones.
std::vector<std::string> Summarize(const std::vector<BatchRecording>& recordings, const fs::path& dir) {
  nlohmann::json rows = nlohmann::json::array();
  std::string table =
      "| recording | status | frames | valid | maps | wall s |\n|---|---|---|---|---|---|\n";
  std::vector<std::string> failed;
  for (const BatchRecording& r : recordings) {
    const fs::path summary_path = dir / "runs" / r.name / "summary.json";
    nlohmann::json row = {{"name", r.name}, {"input", r.input}};
    char line[512];
    if (fs::exists(summary_path)) {
      const nlohmann::json s = nlohmann::json::parse(ReadTextFile(summary_path.string()));
      const double wall = s["timings_s"].value("total", 0.0);
      row.update({{"status", "done"}, {"frames", s["frames"]}, {"valid_fraction", s["valid_fraction"]},
                  {"maps", s["num_maps"]}, {"wall_s", wall}});
      std::snprintf(line, sizeof(line), "| %s | done | %lld | %.3f | %d | %.1f |\n", r.name.c_str(),
                    static_cast<long long>(s["frames"].get<int64_t>()), s["valid_fraction"].get<double>(),
                    s["num_maps"].get<int>(), wall);
    } else {
      const std::string why = LastLine(dir / "logs" / (r.name + ".log"));
      row.update({{"status", "failed"}, {"error", why}});
      std::snprintf(line, sizeof(line), "| %s | failed: %s | | | | |\n", r.name.c_str(), why.substr(0, 200).c_str());
      failed.push_back(r.name);
    }
    rows.push_back(row);
    table += line;
  }
  WriteFileAtomically((dir / "summary.json").string(),
                      nlohmann::json({{"schema", "monotag.batch_summary/1"}, {"recordings", rows}}).dump(2) + "\n");
  WriteFileAtomically((dir / "summary.md").string(), table);
  return failed;
}

void RunBatch(const BatchArgs& args) {
  const std::vector<BatchRecording> recordings = ReadManifest(args.manifest);
  const fs::path dir = fs::absolute(args.out).lexically_normal();
  // DIR is a batch's own folder, kept between calls (that is what resumes): never one that
  // holds other files.
  if (fs::exists(dir) && !fs::is_directory(dir)) throw IoError("--out '" + args.out + "' is not a folder");
  if (fs::exists(dir) && !fs::is_empty(dir) && !fs::exists(dir / "jobs.txt"))
    throw IoError("--out '" + args.out + "' holds files that are not a batch's: choose another folder");
  for (const BatchRecording& r : recordings)
    if (PathIsWithin(dir.string(), r.input))
      throw IoError("--out '" + args.out + "' is or lies inside the input '" + r.input + "'");
  fs::create_directories(dir / "runs");
  fs::create_directories(dir / "logs");
  if (args.force)
    for (const BatchRecording& r : recordings) fs::remove(dir / "runs" / r.name / "summary.json");
  std::string jobs;
  const std::string self = SelfExecutable();
  for (const BatchRecording& r : recordings) jobs += JobLine(self, r, dir, args) + "\n";
  WriteFileAtomically((dir / "jobs.txt").string(), jobs);
  if (args.slurm) {
    WriteFileAtomically((dir / "batch.sbatch").string(), SlurmScript(dir, recordings.size(), args));
    fs::permissions(dir / "batch.sbatch", fs::perms::owner_exec, fs::perm_options::add);
    Log()->info("batch: {} task(s); submit with: sbatch {}", recordings.size(), (dir / "batch.sbatch").string());
    return;
  }
  if (!args.collect) {
    int finished = 0;
    for (const BatchRecording& r : recordings) finished += fs::exists(dir / "runs" / r.name / "summary.json");
    Log()->info("batch: {} recording(s), {} finished before, {} job(s) at once", recordings.size(), finished, args.jobs);
    if (std::system("command -v parallel > /dev/null 2>&1") != 0)
      throw RunError("batch: GNU parallel is not installed (scripts/setup.sh installs it; or use --slurm)");
    const std::string command = "parallel --will-cite --jobs " + std::to_string(args.jobs) + " --joblog " +
                                ShellQuote((dir / "parallel.log").string()) + " :::: " +
                                ShellQuote((dir / "jobs.txt").string());
    RunLogged(command, dir / "logs" / "parallel.out");  // failures show in the summary
  }
  const std::vector<std::string> failed = Summarize(recordings, dir);
  Log()->info("batch: {} of {} done; {}", recordings.size() - failed.size(), recordings.size(),
              (dir / "summary.md").string());
  if (!failed.empty()) {
    std::string names;
    for (const std::string& n : failed) names += (names.empty() ? "" : ", ") + n;
    throw RunError("batch: " + std::to_string(failed.size()) + " recording(s) failed: " + names +
                   " (their logs: " + (dir / "logs").string() + ")");
  }
}

}  // namespace

void AddBatchCommand(CLI::App* app) {
  auto args = std::make_shared<BatchArgs>();
  CLI::App* cmd = app->add_subcommand("batch", "Run many recordings: locally with GNU parallel, or as a Slurm array");
  cmd->add_option("manifest", args->manifest, "monotag.batch/1 JSON, or a text file of inputs, one per line")->required();
  cmd->add_option("--out", args->out, "The batch's folder (kept between calls: finished outputs are skipped)")->required();
  cmd->add_option("--jobs", args->jobs, "Runs at once (local)")->check(CLI::Range(1, 256));
  cmd->add_option("--set", args->sets, "A config override for every run: section.key=value (repeatable)");
  cmd->add_flag("--slurm", args->slurm, "Write DIR/batch.sbatch (a job array, one task per recording) instead of running");
  cmd->add_option("--cpus-per-task", args->cpus_per_task, "Slurm: cores per task")->check(CLI::Range(1, 256));
  cmd->add_option("--mem-gb", args->mem_gb, "Slurm: memory per task (GiB)")->check(CLI::Range(1, 4096));
  cmd->add_option("--time-min", args->time_min, "Slurm: time limit per task (minutes)")->check(CLI::Range(1, 100000));
  cmd->add_flag("--collect", args->collect, "Only write the summary of the outputs there (after a Slurm array)");
  cmd->add_flag("--force", args->force, "Run every recording again, finished or not");
  cmd->callback([args] { RunBatch(*args); });
}

}  // namespace monotag::cli
