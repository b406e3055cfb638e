#pragma once
// Private bridge between monotag::Image and cv::Mat (OpenCV stays out of public headers).

#include <opencv2/core/mat.hpp>

#include "monotag/core/image.h"

namespace monotag {

// Copies an 8-bit cv::Mat (1, 3 or 4 channels; 16-bit is scaled down) into an Image,
// converting to gray when asked. Returns false for unsupported depths.
bool ImageFromMat(const cv::Mat& mat, bool grayscale, Image* image);

// A cv::Mat header over the Image's pixels (no copy); valid while the Image lives.
inline cv::Mat MatView(const Image& image) {
  return cv::Mat(image.height, image.width, CV_8UC(image.channels),
                 const_cast<uint8_t*>(image.pixels.data()));
}

}  // namespace monotag
