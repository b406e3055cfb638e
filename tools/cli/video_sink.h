#pragma once
// A video written at the frame rate of its source: given (`fps` > 0), or measured from the
// first two frames' timestamps. Written to a sibling temporary and moved into place by
// Close(), so an interrupted run leaves no half video under the final name.

#include <memory>
#include <string>

#include "monotag/core/time.h"

namespace cv {
class Mat;
}

namespace monotag::cli {

class VideoSink {
 public:
  // .avi (Motion JPEG) or .mp4 (MPEG-4 part 2); throws ConfigError for another extension.
  VideoSink(std::string path, double fps = 0.0);
  ~VideoSink();
  void Write(const cv::Mat& frame, TimestampNs timestamp_ns);
  // Finishes the file; `fallback_fps` for a video of a single frame without a given rate.
  void Close(double fallback_fps = 30.0);
  double fps() const;
  int64_t frames() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace monotag::cli
