#pragma once
// An 8-bit image owned by MonoTag code, so that widely used headers need no OpenCV.
// Row-major, rows contiguous, interleaved channels (1 = gray, 3 = BGR as OpenCV reads it).

#include <cstdint>
#include <vector>

namespace monotag {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<uint8_t> pixels;

  Image() = default;
  Image(int width_in, int height_in, int channels_in, uint8_t fill = 0)
      : width(width_in),
        height(height_in),
        channels(channels_in),
        pixels(static_cast<size_t>(width_in) * height_in * channels_in, fill) {}

  bool empty() const { return pixels.empty(); }
  uint8_t* row(int y) { return pixels.data() + static_cast<size_t>(y) * width * channels; }
  const uint8_t* row(int y) const {
    return pixels.data() + static_cast<size_t>(y) * width * channels;
  }
  uint8_t& at(int x, int y, int c = 0) { return row(y)[x * channels + c]; }
  uint8_t at(int x, int y, int c = 0) const { return row(y)[x * channels + c]; }
};

}  // namespace monotag
