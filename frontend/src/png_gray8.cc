#include "png_gray8.h"

#include <libdeflate.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

namespace monotag {
namespace {

constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr uint32_t kMaxSide = 1u << 15;  // beyond any camera; keeps sizes far from overflow

uint32_t BigEndian(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

int Abs(int v) {
  const int sign = v >> 31;
  return (v ^ sign) - sign;
}

// The PNG Paeth predictor without branches: on noisy images the choice is unpredictable and
// a mispredicted branch per pixel doubles the filter's cost.
int Paeth(int a, int b, int c) {
  const int e = b - c, d = a - c;
  const int pa = Abs(e), pb = Abs(d), pc = Abs(d + e);
  const int c_beats_b = -(pb > pc);
  const int b_or_c = b ^ ((b ^ c) & c_beats_b);
  const int a_loses = -((pa > pb) | (pa > pc));
  return a ^ ((a ^ b_or_c) & a_loses);
}

// Undoes one row's filter (one byte per pixel); `prev` is the row above (zeros for the first).
bool Unfilter(int type, const unsigned char* in, const unsigned char* prev, unsigned char* row, int width) {
  switch (type) {
    case 0:
      std::memcpy(row, in, width);
      return true;
    case 1: {
      unsigned a = 0;
      for (int x = 0; x < width; ++x) row[x] = static_cast<unsigned char>(a = (in[x] + a) & 255u);
      return true;
    }
    case 2:
      for (int x = 0; x < width; ++x) row[x] = static_cast<unsigned char>(in[x] + prev[x]);
      return true;
    case 3: {
      unsigned a = 0;
      for (int x = 0; x < width; ++x) row[x] = static_cast<unsigned char>(a = (in[x] + ((a + prev[x]) >> 1)) & 255u);
      return true;
    }
    case 4: {
      int a = 0, c = 0;
      for (int x = 0; x < width; ++x) {
        const int b = prev[x];
        row[x] = static_cast<unsigned char>(a = (in[x] + Paeth(a, b, c)) & 255);
        c = b;
      }
      return true;
    }
    default:
      return false;
  }
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

}  // namespace

bool DecodeGray8Png(const std::string& bytes, Image* image) {
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t size = bytes.size();
  if (size < 8 + 25 || std::memcmp(data, kSignature, 8) != 0) return false;
  uint32_t width = 0, height = 0;
  std::vector<unsigned char> stream;
  stream.reserve(size);
  bool header = false, end = false;
  for (size_t pos = 8; pos + 12 <= size && !end;) {
    const uint32_t length = BigEndian(data + pos);
    if (length > size - pos - 12) return false;
    const unsigned char* type = data + pos + 4;
    const unsigned char* body = data + pos + 8;
    if (libdeflate_crc32(0, type, length + 4) != BigEndian(body + length)) return false;
    if (std::memcmp(type, "IHDR", 4) == 0) {
      // 8-bit greyscale, deflate, standard filters, not interlaced: nothing else here.
      if (header || length != 13 || body[8] != 8 || body[9] != 0 || body[10] != 0 || body[11] != 0 || body[12] != 0)
        return false;
      width = BigEndian(body);
      height = BigEndian(body + 4);
      if (width == 0 || height == 0 || width > kMaxSide || height > kMaxSide) return false;
      header = true;
    } else if (std::memcmp(type, "IDAT", 4) == 0) {
      if (!header) return false;
      stream.insert(stream.end(), body, body + length);
    } else if (std::memcmp(type, "IEND", 4) == 0) {
      end = true;
    } else if (std::memcmp(type, "tRNS", 4) == 0 || !(type[0] & 0x20)) {
      return false;  // transparency, or a critical chunk this path does not know (PLTE)
    }
    pos += 12 + length;
  }
  if (!header || !end || stream.empty()) return false;
  const size_t stride = size_t{width} + 1;  // the filter byte, then the row
  std::vector<unsigned char> filtered(stride * height);
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> decompressor(
      libdeflate_alloc_decompressor());
  size_t written = 0;
  if (!decompressor ||
      libdeflate_zlib_decompress(decompressor.get(), stream.data(), stream.size(), filtered.data(), filtered.size(),
                                 &written) != LIBDEFLATE_SUCCESS ||
      written != filtered.size())
    return false;
  Image decoded(static_cast<int>(width), static_cast<int>(height), 1);
  const std::vector<unsigned char> zeros(width, 0);
  const unsigned char* prev = zeros.data();
  for (uint32_t y = 0; y < height; ++y) {
    unsigned char* row = decoded.row(static_cast<int>(y));
    if (!Unfilter(filtered[y * stride], &filtered[y * stride + 1], prev, row, static_cast<int>(width))) return false;
    prev = row;
  }
  *image = std::move(decoded);
  return true;
}

}  // namespace monotag
