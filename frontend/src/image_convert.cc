#include "image_convert.h"

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace monotag {

namespace {

int SignificantBits(const cv::Mat& mat) {
  double max_value = 0.0;
  cv::minMaxLoc(mat.reshape(1), nullptr, &max_value);
  for (const int bits : {10, 12, 14})
    if (max_value < (1 << bits)) return bits;
  return 16;
}

}  // namespace

bool ImageFromMat(const cv::Mat& input, bool grayscale, SixteenBitDepth* depth, Image* image) {
  cv::Mat mat = input;
  if (mat.depth() == CV_16U) {
    if (depth->significant_bits == 0 && cv::countNonZero(mat.reshape(1)) > 0)
      depth->significant_bits = SignificantBits(mat);
    const int bits = depth->significant_bits == 0 ? 16 : depth->significant_bits;
    mat.convertTo(mat, CV_8U, 1.0 / (1 << (bits - 8)));
  } else if (mat.depth() != CV_8U) {
    return false;
  }
  if (mat.channels() == 4) cv::cvtColor(mat, mat, cv::COLOR_BGRA2BGR);
  if (grayscale && mat.channels() == 3) cv::cvtColor(mat, mat, cv::COLOR_BGR2GRAY);
  if (mat.channels() != 1 && mat.channels() != 3) return false;
  *image = Image(mat.cols, mat.rows, mat.channels());
  const size_t row_bytes = static_cast<size_t>(mat.cols) * mat.channels();
  for (int y = 0; y < mat.rows; ++y) std::memcpy(image->row(y), mat.ptr(y), row_bytes);
  return true;
}

}  // namespace monotag
