#pragma once
// Recordings: every tool reads frames through this interface. Frames stream one at a time
// (a video is never held in memory). Supported inputs:
//   - a video file (anything the installed OpenCV/ffmpeg reads),
//   - an image folder (sorted by name, optional timestamps.txt),
//   - the EuRoC layout (mav0/cam0/data.csv, cam0/data.csv, or a folder with data.csv + data/),
//   - a MonoTag recording folder (recording.json, docs/recording_format.md).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "monotag/core/camera.h"
#include "monotag/core/image.h"
#include "monotag/core/time.h"

namespace monotag {

struct RecordingFrame {
  int64_t index = 0;
  TimestampNs timestamp_ns = 0;
  Image image;
  std::string origin;  // file name, or "video.mp4#12": named in errors and logs
};

struct FrameSourceOptions {
  bool grayscale = true;  // convert colour input to 8-bit gray
  // Used when the input has no timestamps of its own (with a warning).
  double fallback_fps = 30.0;
  // Optional timestamps file overriding the input's own (`index timestamp_s` per line).
  std::string timestamps_path;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Reads the next frame; false at the end. Throws IoError naming file and frame on bad data
  // (unreadable image, size change, non-monotonic timestamps).
  virtual bool Next(RecordingFrame* frame) = 0;
  // Number of frames when known up front, else -1.
  virtual int64_t frame_count() const = 0;
  virtual std::string description() const = 0;
};

std::unique_ptr<FrameSource> OpenFrameSource(const std::string& path,
                                             const FrameSourceOptions& options);

// A recording: frames plus what the input says about the camera and markers.
struct Recording {
  std::string path;
  std::unique_ptr<FrameSource> frames;
  std::optional<Camera> camera;  // from recording.json or EuRoC sensor.yaml
  std::string markers_path;      // empty when the input declares none
  std::string ground_truth_dir;  // REC/gt when present
};

// Opens any supported input. For a recording folder the camera, markers and timestamps
// come from recording.json; `calibration_path` (if not empty) overrides the camera.
Recording OpenRecording(const std::string& path, const FrameSourceOptions& options,
                        const std::string& calibration_path = "");

}  // namespace monotag
