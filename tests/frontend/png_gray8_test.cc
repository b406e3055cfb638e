// The greyscale PNG fast path (frontend/src/png_gray8.h) decodes exactly what libpng (through
// OpenCV) decodes, for every row filter, and declines what it does not handle or what is damaged.
#include <gtest/gtest.h>

#include <libdeflate.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>
#include <vector>

#include "monotag/core/file_io.h"
#include "png_gray8.h"

namespace monotag {
namespace {

void PutBigEndian(uint32_t v, std::string* out) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<char>((v >> shift) & 0xff));
}

void PutChunk(const char* type, const std::string& body, std::string* out) {
  PutBigEndian(static_cast<uint32_t>(body.size()), out);
  const std::string typed = std::string(type, 4) + body;
  out->append(typed);
  PutBigEndian(libdeflate_crc32(0, typed.data(), typed.size()), out);
}

int PaethReference(int a, int b, int c) {  // the PNG specification's text
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// An 8-bit greyscale PNG of `pixels` whose row y uses filter filters[y % filters.size()].
std::string EncodeGray8(const cv::Mat& pixels, const std::vector<int>& filters) {
  std::string filtered;
  for (int y = 0; y < pixels.rows; ++y) {
    const int type = filters[y % filters.size()];
    filtered.push_back(static_cast<char>(type));
    for (int x = 0; x < pixels.cols; ++x) {
      const int raw = pixels.at<uint8_t>(y, x);
      const int a = x > 0 ? pixels.at<uint8_t>(y, x - 1) : 0, b = y > 0 ? pixels.at<uint8_t>(y - 1, x) : 0;
      const int c = x > 0 && y > 0 ? pixels.at<uint8_t>(y - 1, x - 1) : 0;
      const int predictions[5] = {0, a, b, (a + b) / 2, PaethReference(a, b, c)};
      filtered.push_back(static_cast<char>((raw - predictions[type]) & 0xff));
    }
  }
  libdeflate_compressor* compressor = libdeflate_alloc_compressor(6);
  std::string stream(libdeflate_zlib_compress_bound(compressor, filtered.size()), '\0');
  stream.resize(libdeflate_zlib_compress(compressor, filtered.data(), filtered.size(), stream.data(), stream.size()));
  libdeflate_free_compressor(compressor);
  std::string png("\x89PNG\r\n\x1a\n", 8), header;
  PutBigEndian(static_cast<uint32_t>(pixels.cols), &header);
  PutBigEndian(static_cast<uint32_t>(pixels.rows), &header);
  header += std::string("\x08\x00\x00\x00\x00", 5);
  PutChunk("IHDR", header, &png);
  PutChunk("tEXt", std::string("Comment\0ancillary chunks are skipped", 36), &png);
  // Split the stream over several IDAT chunks, as encoders do.
  for (size_t at = 0; at < stream.size(); at += 1000) PutChunk("IDAT", stream.substr(at, 1000), &png);
  PutChunk("IEND", "", &png);
  return png;
}

cv::Mat OpenCvDecode(const std::string& png) {
  return cv::imdecode(std::vector<uint8_t>(png.begin(), png.end()), cv::IMREAD_UNCHANGED);
}

bool SameAsOpenCv(const std::string& png, const Image& image) {
  const cv::Mat reference = OpenCvDecode(png);
  if (reference.empty() || reference.type() != CV_8UC1 || reference.cols != image.width ||
      reference.rows != image.height || image.channels != 1)
    return false;
  for (int y = 0; y < image.height; ++y)
    if (std::memcmp(reference.ptr(y), image.row(y), image.width) != 0) return false;
  return true;
}

cv::Mat NoisyGradient(int width, int height, unsigned seed) {
  cv::Mat pixels(height, width, CV_8UC1);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> noise(-40, 40);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) pixels.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(x + y / 2 + noise(rng));
  return pixels;
}

TEST(PngGray8, EveryRowFilterDecodesAsLibpngDecodesIt) {
  const cv::Mat pixels = NoisyGradient(333, 97, 7);
  for (const std::vector<int>& filters : std::vector<std::vector<int>>{{0}, {1}, {2}, {3}, {4}, {4, 3, 2, 1, 0}}) {
    const std::string png = EncodeGray8(pixels, filters);
    Image image;
    ASSERT_TRUE(DecodeGray8Png(png, &image)) << "filter " << filters[0];
    EXPECT_TRUE(SameAsOpenCv(png, image)) << "filter " << filters[0];
    EXPECT_EQ(image.at(200, 50), pixels.at<uint8_t>(50, 200));
  }
}

TEST(PngGray8, WhatOpenCvWritesAndTheShippedFramesDecodeTheSame) {
  int decoded = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(MONOTAG_DATA_DIR)) {
    if (entry.path().extension() != ".png") continue;
    const std::string png = ReadTextFile(entry.path().string());
    Image image;
    if (!DecodeGray8Png(png, &image)) {
      EXPECT_NE(OpenCvDecode(png).type(), CV_8UC1) << entry.path() << " is 8-bit grey and was declined";
      continue;
    }
    EXPECT_TRUE(SameAsOpenCv(png, image)) << entry.path();
    ++decoded;
  }
  std::vector<uint8_t> encoded;
  ASSERT_TRUE(cv::imencode(".png", NoisyGradient(640, 480, 3), encoded));
  Image image;
  const std::string png(encoded.begin(), encoded.end());
  ASSERT_TRUE(DecodeGray8Png(png, &image));
  EXPECT_TRUE(SameAsOpenCv(png, image));
  std::printf("%d greyscale PNGs under data/ decoded as OpenCV decodes them\n", decoded);
}

TEST(PngGray8, OtherKindsAreLeftToOpenCv) {
  std::vector<uint8_t> encoded;
  cv::Mat colour(20, 30, CV_8UC3, cv::Scalar(10, 20, 30)), deep(20, 30, CV_16UC1, cv::Scalar(1000));
  Image image;
  ASSERT_TRUE(cv::imencode(".png", colour, encoded));
  EXPECT_FALSE(DecodeGray8Png(std::string(encoded.begin(), encoded.end()), &image));
  ASSERT_TRUE(cv::imencode(".png", deep, encoded));
  EXPECT_FALSE(DecodeGray8Png(std::string(encoded.begin(), encoded.end()), &image));
  ASSERT_TRUE(cv::imencode(".jpg", NoisyGradient(30, 20, 1), encoded));
  EXPECT_FALSE(DecodeGray8Png(std::string(encoded.begin(), encoded.end()), &image));
  EXPECT_FALSE(DecodeGray8Png("", &image));
}

TEST(PngGray8, TruncatedOrFlippedFilesAreDeclinedNeverMisread) {
  const cv::Mat pixels = NoisyGradient(64, 48, 11);
  const std::string png = EncodeGray8(pixels, {4, 3, 2, 1, 0});
  Image image;
  for (size_t size = 0; size < png.size(); ++size)
    EXPECT_FALSE(DecodeGray8Png(png.substr(0, size), &image)) << "truncated at " << size;
  std::mt19937 rng(5);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string damaged = png;
    damaged[rng() % damaged.size()] ^= static_cast<char>(1 + rng() % 255);
    // Each chunk's CRC (and the stream's Adler-32) catches a changed byte: declined, or in
    // the unlikely case of a harmless change, decoded to the same pixels.
    if (DecodeGray8Png(damaged, &image)) {
      EXPECT_TRUE(SameAsOpenCv(png, image)) << "trial " << trial;
    }
  }
}

}  // namespace
}  // namespace monotag
