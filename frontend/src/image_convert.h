#pragma once
// Private bridge between monotag::Image and cv::Mat (OpenCV stays out of public headers).

#include <opencv2/core/mat.hpp>

#include "monotag/core/image.h"

namespace monotag {

// How a source's 16-bit images map to 8 bits. Cameras store 10, 12 or 14 significant bits
// in 16-bit files; dividing those by 256 leaves a nearly black image. The depth is decided
// once per source, from its first 16-bit image that is not black, so that every frame of a
// recording is scaled alike (the same input gives the same bytes).
struct SixteenBitDepth {
  int significant_bits = 0;  // 0 until decided; then 10, 12, 14 or 16
};

// Copies an 8-bit or 16-bit cv::Mat (1, 3 or 4 channels) into an 8-bit Image, converting
// to gray when asked. Returns false for unsupported depths.
bool ImageFromMat(const cv::Mat& mat, bool grayscale, SixteenBitDepth* depth, Image* image);

// A cv::Mat header over the Image's pixels (no copy); valid while the Image lives.
inline cv::Mat MatView(const Image& image) {
  return cv::Mat(image.height, image.width, CV_8UC(image.channels),
                 const_cast<uint8_t*>(image.pixels.data()));
}

}  // namespace monotag
