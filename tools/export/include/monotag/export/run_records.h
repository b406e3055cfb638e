#pragma once
// A finished run's records as the exports read them: one per input frame from
// OUT/frames.jsonl (camera pose where valid, map, wrists), and what summary.json says of
// the input. Missing stays missing: an invalid frame has no pose here either.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "monotag/core/rigid3.h"

namespace monotag {

struct WristView {
  std::optional<Rigid3d> camera_from_body;  // measured in this frame
  std::optional<Rigid3d> world_from_body;   // with a valid metric camera pose of the frame
};

struct FrameView {
  int64_t frame = 0;
  double timestamp_s = 0.0;
  std::string map_id;                         // empty when the frame has no pose
  bool metric = false;
  std::optional<Rigid3d> world_from_camera;   // only for valid frames
  std::map<std::string, WristView> wrists;    // every declared constellation
};

struct RunRecords {
  std::string folder;
  std::string input;  // the recording the run read
  std::string mode;
  std::vector<FrameView> frames;
  std::vector<std::string> map_ids;      // of the valid frames, in order of first appearance
  std::vector<std::string> wrist_names;  // sorted
};

// Throws IoError when `folder` is not a finished run's output (frames.jsonl, summary.json).
void RequireFinishedRun(const std::string& folder);

// Throws IoError naming the file and line when the folder is not a finished run's output.
RunRecords ReadRunRecords(const std::string& folder);

}  // namespace monotag
