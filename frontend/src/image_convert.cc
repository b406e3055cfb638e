#include "image_convert.h"

#include <cstring>
#include <opencv2/imgproc.hpp>

namespace monotag {

bool ImageFromMat(const cv::Mat& input, bool grayscale, Image* image) {
  cv::Mat mat = input;
  if (mat.depth() == CV_16U) {
    mat.convertTo(mat, CV_8U, 1.0 / 256.0);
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
