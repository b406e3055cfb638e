#include "monotag/eval/estimate.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/trajectory.h"

namespace monotag::eval {
namespace fs = std::filesystem;
namespace {

Estimate ReadFramesJsonl(const std::string& path) {
  Estimate estimate;
  ForEachDataLine(path, [&](const std::string& line, int line_number) {
    const std::string where = "'" + path + "' line " + std::to_string(line_number);
    nlohmann::json record;
    try {
      record = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& error) {
      throw IoError(where + ": invalid JSON: " + error.what());
    }
    ++estimate.total_frames;
    try {
      const auto& camera = record.at("camera");
      if (!camera.at("valid").get<bool>()) return;
      EstimatedPose pose;
      pose.frame = record.at("frame").get<int64_t>();
      pose.timestamp_ns = SecondsToNs(record.at("timestamp_s").get<double>());
      pose.map_id = camera.value("map_id", std::string("map_0"));
      pose.metric = camera.value("metric_state", std::string("metric")) != "arbitrary-scale";
      pose.world_from_camera = PoseFromJson(camera.at("world_from_camera"), where + " camera.world_from_camera");
      const auto recovered = camera.find("recovered");
      if (recovered != camera.end() && recovered->is_object())
        pose.provenance = recovered->at("method").get<std::string>();
      else
        pose.provenance = camera.value("metric_recovered_later", false) ? "metric-later" : "live";
      estimate.poses.push_back(pose);
    } catch (const nlohmann::json::exception& error) {
      throw IoError(where + ": missing or malformed field: " + error.what());
    } catch (const ConfigError& error) {
      throw IoError(error.what());
    }
  });
  return estimate;
}

void AppendTum(const std::string& path, const std::string& map_id, Estimate* estimate) {
  for (const StampedPose& p : ReadTumTrajectory(path)) {
    EstimatedPose pose;
    pose.timestamp_ns = p.timestamp_ns;
    pose.map_id = map_id;
    pose.world_from_camera = p.world_from_body;
    estimate->poses.push_back(pose);
  }
}

}  // namespace

Estimate ReadEstimate(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("estimate '" + path + "' does not exist");
  if (fs::is_directory(path, ec)) {
    const fs::path frames = fs::path(path) / "frames.jsonl";
    if (fs::is_regular_file(frames)) return ReadFramesJsonl(frames.string());
    const fs::path maps = fs::path(path) / "maps";
    if (!fs::is_directory(maps))
      throw IoError("output folder '" + path + "' has neither frames.jsonl nor maps/");
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(maps))
      if (entry.path().extension() == ".tum") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    Estimate estimate;
    for (const fs::path& file : files) AppendTum(file.string(), file.stem().string(), &estimate);
    std::sort(estimate.poses.begin(), estimate.poses.end(),
              [](const auto& a, const auto& b) { return a.timestamp_ns < b.timestamp_ns; });
    return estimate;
  }
  if (fs::path(path).extension() == ".jsonl") return ReadFramesJsonl(path);
  Estimate estimate;
  AppendTum(path, fs::path(path).stem().string(), &estimate);
  return estimate;
}

}  // namespace monotag::eval
