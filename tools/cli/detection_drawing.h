#pragma once
// Annotated frames for `monotag detect --annotate`: outlines, the first corner, ids.

#include <string>
#include <vector>

#include "monotag/core/image.h"
#include "monotag/core/time.h"
#include "monotag/frontend/marker_detector.h"

namespace monotag::cli {

// Writes annotated frames: one PNG when `path` ends in .png/.jpg, a video for .avi/.mp4 at
// the input's frame rate (from its timestamps), otherwise a folder of PNGs named by frame.
class AnnotationWriter {
 public:
  AnnotationWriter(std::string path, bool single_image);
  ~AnnotationWriter();
  void Write(int64_t frame, TimestampNs timestamp_ns, const Image& image,
             const std::vector<MarkerDetection>& detections);
  void Finish();  // completes a video

 private:
  class Impl;
  Impl* impl_;
};

}  // namespace monotag::cli
