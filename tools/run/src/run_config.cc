#include "monotag/run/run_config.h"

#include <algorithm>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_fields.h"
#include "monotag/core/json_overrides.h"
#include "monotag/plugins/detector_registry.h"

namespace monotag {
namespace {

std::string DetectorSection(const std::string& detector) {
  return IsExternalPluginPath(detector) ? "plugin" : detector;
}

// The top-level keys and section `output`.
template <typename V>
void DeclareTopLevel(V& v, RunConfig& c) {
  v.Field("mode", c.mode, AnyValue(), "",
          "full (marker-aided metric SLAM), markers (marker-only) or orb (visual only)");
  v.Field("detector", c.detector, AnyValue(), "", "aruco, apriltag or the path of a detector plugin (.so)");
  v.Field("threads", c.threads, Between(1, 64), "threads", "worker threads (the output is the same for any count)");
}

template <typename V>
void DeclareOutput(V& v, RunConfig& c) {
  v.Field("arbitrary_scale", c.publish_arbitrary_scale, AnyValue(), "",
          "mode full: also publish maps that never became metric (as their own maps)");
}

void Require(bool valid, const std::string& error) {
  if (!valid) throw ConfigError(error);
}

}  // namespace

bool RunConfig::IsValid(std::string* error) const {
  RunConfig copy = *this;
  OptionChecker top("config");
  DeclareTopLevel(top, copy);
  if (!top.error().empty()) return *error = top.error(), false;
  if (mode != "full" && mode != "markers" && mode != "orb")
    return *error = "config.mode: '" + mode + "' is not one of full, markers, orb", false;
  return OptionsAreValid(admission, "admission", error) && OptionsAreValid(reconstruction, "marker_map", error) &&
         OptionsAreValid(tracker, "tracker", error) && OptionsAreValid(tracker.metric, "metric", error) &&
         OptionsAreValid(tracker.recovery, "recovery", error);
}

RunConfig RunConfig::FromJson(const nlohmann::json& json) {
  RunConfig config;
  JsonFields f(json, "config");
  std::string schema;
  f.Get("schema", &schema);
  if (!schema.empty() && schema != "monotag.config/1") throw ConfigError("config.schema must be 'monotag.config/1'");
  nlohmann::json built_by;
  f.Get("built_by", &built_by);  // written into effective_config.json; informational
  f.Get("mode", &config.mode);
  f.Get("detector", &config.detector);
  f.Get("threads", &config.threads);
  if (const auto* a = f.Child("admission")) ReadOptions(*a, "admission", &config.admission);
  if (const auto* r = f.Child("marker_map")) ReadOptions(*r, "marker_map", &config.reconstruction);
  if (const auto* t = f.Child("tracker")) ReadOptions(*t, "tracker", &config.tracker);
  if (const auto* m = f.Child("metric")) ReadOptions(*m, "metric", &config.tracker.metric);
  if (const auto* r = f.Child("recovery")) ReadOptions(*r, "recovery", &config.tracker.recovery);
  if (const auto* o = f.Child("output")) {
    OptionReader output(*o, "output");
    DeclareOutput(output, config);
    output.Finish();
  }
  // Every detector section may be present (a profile can tune several); the chosen one is used.
  for (const char* section : {"aruco", "apriltag", "plugin"}) {
    if (const auto* d = f.Child(section)) {
      if (!d->is_object()) throw ConfigError(std::string("config.") + section + ": expected an object");
      if (DetectorSection(config.detector) == section) {
        config.detector_config = *d;
      } else if (std::string(section) != "plugin") {
        CreateMarkerDetector(section, *d);  // a tuned section not used now is still checked
      }
    }
  }
  f.Finish();
  std::string error;
  Require(config.IsValid(&error), error);
  // Ceres' multi-threaded Schur elimination sums in a varying order (last-digit differences
  // between identical runs): the bundle stays single-threaded so outputs are byte-stable.
  config.reconstruction.bundle.num_threads = 1;
  // The thread budget. One thread: everything inline. From two on, the front end runs ahead
  // on its own thread beside the tracker. In mode orb it only reads and extracts, lighter
  // than the tracker, so ORB's pyramid gets only the threads beyond those two (its helper
  // thread beside both cost up to 14 % on a quiet 2-core VM); with marker detection the
  // front end is as heavy as the tracker and keeps the helper (without it the tracker
  // waits: desk_loop full 8.6-8.9 s -> 9.1 s).
  if (config.threads == 1) {
    config.tracker.orb.num_threads = 1;
  } else if (config.mode == "orb") {
    config.tracker.orb.num_threads = std::max(1, config.threads - 2);
  }
  return config;
}

nlohmann::json RunConfig::ToJson() const {
  RunConfig copy = *this;
  OptionWriter top;
  DeclareTopLevel(top, copy);
  OptionWriter output;
  DeclareOutput(output, copy);
  nlohmann::json json = top.json();
  json["schema"] = "monotag.config/1";
  json["admission"] = OptionsToJson(admission);
  json["marker_map"] = OptionsToJson(reconstruction);
  json["tracker"] = OptionsToJson(tracker);
  json["metric"] = OptionsToJson(tracker.metric);
  json["recovery"] = OptionsToJson(tracker.recovery);
  json["output"] = output.json();
  // The detector's effective section, its defaults included.
  json[DetectorSection(detector)] = CreateMarkerDetector(detector, detector_config)->config();
  return json;
}

RunConfig LoadRunConfig(const std::string& profile_path, const std::vector<std::string>& sets, const std::string& mode,
                        const std::string& detector, int threads) {
  nlohmann::json json = nlohmann::json::object();
  if (!profile_path.empty()) {
    try {
      json = nlohmann::json::parse(ReadTextFile(profile_path));
    } catch (const nlohmann::json::exception& error) {
      throw ConfigError("config '" + profile_path + "' is not valid JSON: " + error.what());
    }
  }
  if (!json.is_object()) throw ConfigError("config '" + profile_path + "' must hold a JSON object");
  if (!mode.empty()) json["mode"] = mode;
  if (!detector.empty()) json["detector"] = detector;
  if (threads > 0) json["threads"] = threads;
  ApplyOverrides(&json, sets);
  return RunConfig::FromJson(json);
}

std::vector<OptionInfo> ListRunOptions() {
  RunConfig defaults;
  OptionLister top("");
  DeclareTopLevel(top, defaults);
  std::vector<OptionInfo> rows = top.rows();
  for (OptionInfo& row : rows) row.key = row.key.substr(1);  // top-level keys have no section
  const auto append = [&rows](const std::vector<OptionInfo>& more) { rows.insert(rows.end(), more.begin(), more.end()); };
  OptionLister output("output");
  DeclareOutput(output, defaults);
  append(output.rows());
  append(ListOptions(defaults.admission, "admission"));
  append(ListOptions(defaults.reconstruction, "marker_map"));
  append(ListOptions(defaults.tracker, "tracker"));
  append(ListOptions(defaults.tracker.metric, "metric"));
  append(ListOptions(defaults.tracker.recovery, "recovery"));
  for (const char* detector : {"aruco", "apriltag"}) append(DetectorOptionList(detector));
  return rows;
}

}  // namespace monotag
