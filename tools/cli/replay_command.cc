#include "replay_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/logging.h"
#include "monotag/export/run_records.h"
#include "monotag/core/output_guard.h"
#include "monotag/frontend/calibration_io.h"
#include "monotag/frontend/recording.h"
#include "monotag/run/progress.h"
#include "replay_drawing.h"
#include "video_sink.h"

namespace monotag::cli {
namespace {
namespace fs = std::filesystem;

struct ReplayArgs {
  std::string run;
  std::string video;
  std::string input;  // default: the run's own input (summary.json)
  bool force = false;
};

nlohmann::json ReadJsonFile(const fs::path& path) {
  try {
    return nlohmann::json::parse(ReadTextFile(path.string()));
  } catch (const nlohmann::json::exception& e) {
    throw IoError("'" + path.string() + "' is not JSON: " + e.what());
  }
}

std::map<int64_t, nlohmann::json> ReadRecords(const fs::path& path) {
  std::map<int64_t, nlohmann::json> records;
  ForEachDataLine(path.string(), [&](const std::string& line, int number) {
    try {
      nlohmann::json r = nlohmann::json::parse(line);
      const int64_t frame = r.at("frame").get<int64_t>();
      records[frame] = std::move(r);
    } catch (const nlohmann::json::exception& e) {
      throw IoError(path.string() + ":" + std::to_string(number) + ": " + e.what());
    }
  });
  return records;
}

std::map<int64_t, std::vector<Eigen::Vector2f>> ReadPoseFeatures(const fs::path& path) {
  std::map<int64_t, std::vector<Eigen::Vector2f>> features;
  if (!fs::exists(path)) return features;  // mode markers: no ORB
  for (const auto& [frame, r] : ReadRecords(path)) {
    std::vector<Eigen::Vector2f>& points = features[frame];
    for (const auto& p : r.at("keypoints_px")) points.emplace_back(p.at(0).get<float>(), p.at(1).get<float>());
  }
  return features;
}

// The registered anchors of every map, by map id.
std::map<std::string, std::vector<ReplayAnchor>> ReadAnchors(const fs::path& path) {
  std::map<std::string, std::vector<ReplayAnchor>> anchors;
  if (!fs::exists(path)) return anchors;
  const nlohmann::json map = ReadJsonFile(path);
  for (const auto& m : map.at("maps"))
    for (const auto& marker : m.at("markers")) {
      if (marker.value("state", "") != "registered") continue;
      anchors[m.at("map_id").get<std::string>()].push_back(
          {marker.at("id").get<int>(), marker.at("side_m").get<double>(),
           PoseFromJson(marker.at("world_from_marker"), path.string())});
    }
  return anchors;
}

// The input's frame rate, from the run's timestamps: 1 / the median interval.
double FrameRate(const std::map<int64_t, nlohmann::json>& records) {
  std::vector<double> intervals;
  double previous = 0.0;
  int64_t previous_frame = -2;
  for (const auto& [frame, r] : records) {
    const double t = r.value("timestamp_s", 0.0);
    if (frame == previous_frame + 1 && t > previous) intervals.push_back(t - previous);
    previous = t;
    previous_frame = frame;
  }
  if (intervals.empty()) return 30.0;
  std::nth_element(intervals.begin(), intervals.begin() + intervals.size() / 2, intervals.end());
  return 1.0 / intervals[intervals.size() / 2];
}

void RunReplay(const ReplayArgs& args) {
  RefuseToOverwrite(args.video, args.force);
  const fs::path run(args.run);
  RequireFinishedRun(args.run);
  const nlohmann::json summary = ReadJsonFile(run / "summary.json");
  const std::string input = !args.input.empty() ? args.input : summary.value("input", "");
  if (!fs::exists(run / "camera.yaml"))
    throw IoError("'" + args.run + "' has no camera.yaml (written by monotag run since the replay exists)");
  const Camera camera = ReadCalibration((run / "camera.yaml").string());
  const std::map<int64_t, nlohmann::json> records = ReadRecords(run / "frames.jsonl");
  const auto features = ReadPoseFeatures(run / "pose_features.jsonl");
  const auto anchors = ReadAnchors(run / "marker_map.json");
  FrameSourceOptions options;
  options.grayscale = false;
  Recording recording = OpenRecording(input, options);
  const double fps = FrameRate(records);
  VideoSink video(args.video, fps);
  Progress progress("replay");
  const std::vector<ReplayAnchor> none;
  const std::vector<Eigen::Vector2f> no_features;
  RecordingFrame frame;
  while (recording.frames->Next(&frame)) {
    const auto record = records.find(frame.index);
    if (record == records.end()) continue;  // outside the run's --frames
    if (frame.image.width != camera.width() || frame.image.height != camera.height())
      throw IoError("'" + input + "' frame " + std::to_string(frame.index) + " is " + std::to_string(frame.image.width) +
                    "x" + std::to_string(frame.image.height) + ", the run's camera " + std::to_string(camera.width()) +
                    "x" + std::to_string(camera.height()) + ": another input than the run's (--input)");
    const cv::Mat source(frame.image.height, frame.image.width, frame.image.channels == 1 ? CV_8UC1 : CV_8UC3,
                         frame.image.pixels.data());
    cv::Mat canvas;
    if (frame.image.channels == 1)
      cv::cvtColor(source, canvas, cv::COLOR_GRAY2BGR);
    else
      canvas = source.clone();  // colour frames are read as BGR
    const nlohmann::json& camera_record = record->second.at("camera");
    const std::string map_id = camera_record["map_id"].is_string() ? camera_record["map_id"].get<std::string>() : "";
    const auto map_anchors = anchors.find(map_id);
    const auto frame_features = features.find(frame.index);
    DrawReplayFrame(record->second, frame_features == features.end() ? no_features : frame_features->second,
                    map_anchors == anchors.end() ? none : map_anchors->second, camera, &canvas);
    video.Write(canvas, frame.timestamp_ns);
    progress.Update(static_cast<int>(video.frames()), static_cast<int>(records.size()));
  }
  progress.Finish();
  if (video.frames() == 0) throw IoError("replay: no frame of '" + input + "' has a record in '" + args.run + "'");
  video.Close(fps);
  Log()->info("replay: {} frames at {:.3f} fps into {}", video.frames(), fps, args.video);
}

}  // namespace

void AddReplayCommand(CLI::App* app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app->add_subcommand("replay", "Draw a run over its input as a video, at the input's frame rate");
  cmd->add_option("run", args->run, "Output folder of `monotag run`")->required();
  cmd->add_option("--video", args->video, "Video to write (.avi or .mp4)")->required();
  cmd->add_option("--input", args->input, "The recording, when not where the run read it");
  cmd->add_flag("--force", args->force, "Replace an existing video");
  cmd->callback([args] { RunReplay(*args); });
}

}  // namespace monotag::cli
