#include "monotag/export/run_records.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"

namespace monotag {
namespace {

std::optional<Rigid3d> OptionalPose(const nlohmann::json& j, const std::string& context) {
  if (j.is_null()) return std::nullopt;
  try {
    return PoseFromJson(j, context);
  } catch (const Error& e) {
    throw IoError(e.what());
  }
}

}  // namespace

void RequireFinishedRun(const std::string& folder) {
  const std::filesystem::path run(folder);
  if (!std::filesystem::is_regular_file(run / "frames.jsonl") || !std::filesystem::is_regular_file(run / "summary.json"))
    throw IoError("'" + folder + "' is not the output of a finished run (no frames.jsonl and summary.json)");
}

RunRecords ReadRunRecords(const std::string& folder) {
  namespace fs = std::filesystem;
  RunRecords run;
  run.folder = folder;
  RequireFinishedRun(folder);
  const fs::path frames = fs::path(folder) / "frames.jsonl", summary_path = fs::path(folder) / "summary.json";
  try {
    const nlohmann::json summary = nlohmann::json::parse(ReadTextFile(summary_path.string()));
    run.input = summary.value("input", "");
    run.mode = summary.value("mode", "");
  } catch (const nlohmann::json::exception& e) {
    throw IoError("'" + summary_path.string() + "' is not JSON: " + e.what());
  }
  ForEachDataLine(frames.string(), [&](const std::string& line, int number) {
    const std::string where = frames.string() + ":" + std::to_string(number);
    try {
      const nlohmann::json r = nlohmann::json::parse(line);
      FrameView f;
      f.frame = r.at("frame").get<int64_t>();
      f.timestamp_s = r.at("timestamp_s").get<double>();
      const nlohmann::json& camera = r.at("camera");
      if (camera.at("valid").get<bool>()) {
        f.world_from_camera = OptionalPose(camera.at("world_from_camera"), where);
        f.map_id = camera.at("map_id").get<std::string>();
        f.metric = camera.value("metric_state", "") == "metric";
        if (std::find(run.map_ids.begin(), run.map_ids.end(), f.map_id) == run.map_ids.end())
          run.map_ids.push_back(f.map_id);
      }
      const nlohmann::json wrists = r.value("wrists", nlohmann::json::object());
      for (const auto& [name, wrist] : wrists.items()) {
        WristView w;
        if (wrist.at("valid").get<bool>()) w.camera_from_body = OptionalPose(wrist.at("camera_from_body"), where);
        w.world_from_body = OptionalPose(wrist.at("world_from_body"), where);
        f.wrists[name] = w;
        if (std::find(run.wrist_names.begin(), run.wrist_names.end(), name) == run.wrist_names.end())
          run.wrist_names.push_back(name);
      }
      run.frames.push_back(std::move(f));
    } catch (const nlohmann::json::exception& e) {
      throw IoError(where + ": not a frame record: " + e.what());
    }
  });
  std::sort(run.wrist_names.begin(), run.wrist_names.end());
  return run;
}

}  // namespace monotag
