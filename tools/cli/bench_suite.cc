#include "bench_suite.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_fields.h"
#include "monotag/core/json_geometry.h"
#include "monotag/synth/scenarios.h"
#include "shell.h"

namespace monotag::cli {
namespace fs = std::filesystem;

namespace {

// The metrics a tolerance may name (bench_command.cc computes them).
const std::set<std::string>& Metrics() {
  static const std::set<std::string> names = {"se3_ate_mm", "primary_coverage", "sim3_ate_mm", "availability",
                                              "rpe_1s_mm",  "maps",             "time_x_video", "peak_rss_mb"};
  return names;
}

// `what` names the file in the error: "suite", "baseline".
nlohmann::json ParseJsonFile(const std::string& path, const std::string& what) {
  try {
    return nlohmann::json::parse(ReadTextFile(path));
  } catch (const nlohmann::json::exception& error) {
    throw ConfigError(what + " '" + path + "' is not valid JSON: " + error.what());
  }
}

}  // namespace

BenchSuite ReadBenchSuite(const std::string& path) {
  const nlohmann::json json = ParseJsonFile(path, "suite");
  const fs::path base = fs::path(path).parent_path();
  BenchSuite suite;
  suite.path = path;
  JsonFields f(json, "suite '" + path + "'");
  std::string schema;
  f.Get("schema", &schema);
  if (schema != "monotag.bench_suite/1") throw ConfigError("suite '" + path + "': schema must be 'monotag.bench_suite/1'");
  f.Get("baseline", &suite.baseline);
  suite.baseline = ResolveAgainst(base, suite.baseline);
  const nlohmann::json* entries = f.Child("entries");
  f.Finish();
  if (!entries || !entries->is_array() || entries->empty())
    throw ConfigError("suite '" + path + "': 'entries' must be a non-empty array");
  std::set<std::string> names;
  for (size_t i = 0; i < entries->size(); ++i) {
    const std::string where = "suite '" + path + "' entries[" + std::to_string(i) + "]";
    BenchEntry e;
    JsonFields ef((*entries)[i], where);
    ef.Get("name", &e.name);
    ef.Get("recording", &e.recording);
    ef.Get("scenario", &e.scenario);
    ef.Get("seed", &e.seed);
    ef.Get("frames", &e.frames);
    ef.Get("odometry_hz", &e.odometry_hz);
    ef.Get("mode", &e.mode);
    ef.Get("set", &e.sets);
    ef.Get("tolerances", &e.tolerances);
    const nlohmann::json* reference = ef.Child("reference");
    ef.Finish();
    if (e.name.empty() || e.name.find('/') != std::string::npos || e.name == "." || e.name == "..")
      throw ConfigError(where + ": needs a 'name' usable as a folder name");
    if (!names.insert(e.name).second) throw ConfigError(where + ": the name '" + e.name + "' is used twice");
    if (e.recording.empty() == e.scenario.empty())
      throw ConfigError(where + ": give exactly one of 'recording' and 'scenario'");
    if (!e.scenario.empty()) {
      const std::vector<std::string> known = synth::ScenarioNames();
      if (std::find(known.begin(), known.end(), e.scenario) == known.end())
        throw ConfigError(where + ": unknown scenario '" + e.scenario + "'");
    }
    e.recording = ResolveAgainst(base, e.recording);
    if (e.mode != "full" && e.mode != "orb" && e.mode != "markers")
      throw ConfigError(where + ": mode '" + e.mode + "' is not full, orb or markers");
    for (const auto& [metric, tolerance] : e.tolerances) {
      if (!Metrics().count(metric)) throw ConfigError(where + ".tolerances: unknown metric '" + metric + "'");
      if (!(tolerance >= 0.0)) throw ConfigError(where + ".tolerances." + metric + " must be >= 0");
    }
    if (reference) {
      JsonFields rf(*reference, where + ".reference");
      rf.Get("path", &e.reference.path);
      rf.Get("time_offset_s", &e.reference.model.time_offset_s);
      rf.Get("max_gap_s", &e.reference.model.max_gap_s);
      if (const nlohmann::json* extrinsic = rf.Child("camera_from_body"))
        e.reference.model.camera_from_body = PoseFromJson(*extrinsic, where + ".reference.camera_from_body");
      rf.Finish();
      if (e.scenario.empty() || fs::path(e.reference.path).is_absolute()) e.reference.path = ResolveAgainst(base, e.reference.path);
    }
    if (e.odometry_hz < 0.0 || (e.odometry_hz > 0.0 && e.scenario.empty()))
      throw ConfigError(where + ": 'odometry_hz' must be positive and belongs to a scenario entry");
    if (e.reference.path.empty() && e.scenario.empty())
      throw ConfigError(where + ": a recording needs a 'reference' with a 'path'");
    suite.entries.push_back(std::move(e));
  }
  return suite;
}

nlohmann::json ReadBenchBaseline(const std::string& path) {
  const nlohmann::json json = ParseJsonFile(path, "baseline");
  const bool baseline_schema = json.is_object() && json.contains("schema") && json["schema"].is_string() &&
                               json["schema"].get<std::string>() == "monotag.bench_baseline/1";
  if (!baseline_schema || !json.contains("entries") || !json["entries"].is_object())
    throw ConfigError("baseline '" + path + "': needs schema 'monotag.bench_baseline/1' and an 'entries' object");
  return json["entries"];
}

}  // namespace monotag::cli
