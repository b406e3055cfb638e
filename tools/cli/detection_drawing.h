#pragma once
// Annotated frames for `monotag detect --annotate`: outlines, the first corner, ids.

#include <string>
#include <vector>

#include "monotag/core/image.h"
#include "monotag/frontend/marker_detector.h"

namespace monotag::cli {

// Writes annotated frames: one PNG when `path` ends in .png/.jpg, a video for .avi/.mp4,
// otherwise a folder of PNGs named by frame index.
class AnnotationWriter {
 public:
  AnnotationWriter(std::string path, bool single_image, double fps);
  ~AnnotationWriter();
  void Write(int64_t frame, const Image& image, const std::vector<MarkerDetection>& detections);

 private:
  class Impl;
  Impl* impl_;
};

}  // namespace monotag::cli
