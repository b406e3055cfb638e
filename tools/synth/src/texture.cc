#include "texture.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace monotag::synth {
namespace {

// Smooth value noise at one scale: a coarse random grid upsampled with bicubic filtering.
cv::Mat ValueNoise(int width, int height, double cells_x, double cells_y, std::mt19937& rng) {
  const int gx = std::max(2, static_cast<int>(std::ceil(cells_x)) + 1);
  const int gy = std::max(2, static_cast<int>(std::ceil(cells_y)) + 1);
  cv::Mat grid(gy, gx, CV_32F);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  for (int y = 0; y < gy; ++y)
    for (int x = 0; x < gx; ++x) grid.at<float>(y, x) = uniform(rng);
  cv::Mat noise;
  cv::resize(grid, noise, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
  return noise;
}

}  // namespace

Texture::Texture(const TextureSpec& spec, double width_m, double height_m, uint32_t seed_salt) {
  constexpr int kMaxTexels = 4096;
  texel_m_ = std::max({spec.texel_m, width_m / kMaxTexels, height_m / kMaxTexels});
  width_ = std::max(2, static_cast<int>(std::ceil(width_m / texel_m_)));
  height_ = std::max(2, static_cast<int>(std::ceil(height_m / texel_m_)));
  std::mt19937 rng(spec.seed * 7919u + seed_salt * 104729u + 17u);

  cv::Mat albedo(height_, width_, CV_32F, cv::Scalar(spec.mean));
  const bool flat = spec.type == "flat";
  const float contrast = static_cast<float>(flat ? spec.contrast * 0.06 : spec.contrast);

  // Noise at each scale, weaker at finer scales.
  float weight = 0.6f;
  for (double scale : spec.feature_scales_m) {
    albedo += ValueNoise(width_, height_, width_m / scale, height_m / scale, rng) * (contrast * weight);
    weight *= 0.6f;
  }

  if (spec.type == "blocks") {
    // Sharp-edged shapes at several scales: the corners ORB needs.
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (double scale : spec.feature_scales_m) {
      const int count = static_cast<int>(0.35 * width_m * height_m / (scale * scale)) + 1;
      for (int i = 0; i < std::min(count, 20000); ++i) {
        const double cx = uniform(rng) * width_, cy = uniform(rng) * height_;
        const double size_px = scale / texel_m_ * (0.3 + 0.7 * uniform(rng));
        const float value =
            static_cast<float>(spec.mean + (uniform(rng) * 2.0 - 1.0) * spec.contrast * 1.3);
        const int kind = static_cast<int>(uniform(rng) * 3.0);
        const cv::Point2f centre(static_cast<float>(cx), static_cast<float>(cy));
        if (kind == 0) {
          const cv::RotatedRect rect(centre, cv::Size2f(size_px, size_px * (0.4 + uniform(rng))),
                                     static_cast<float>(uniform(rng) * 180.0));
          cv::Point2f corners[4];
          rect.points(corners);
          std::vector<cv::Point> polygon;
          for (const auto& c : corners) polygon.emplace_back(cvRound(c.x * 16), cvRound(c.y * 16));
          cv::fillConvexPoly(albedo, polygon, cv::Scalar(value), cv::LINE_AA, 4);
        } else if (kind == 1) {
          cv::circle(albedo, cv::Point(cvRound(cx * 16), cvRound(cy * 16)),
                     cvRound(size_px * 0.5 * 16), cv::Scalar(value), cv::FILLED, cv::LINE_AA, 4);
        } else {
          const double angle = uniform(rng) * 3.14159265;
          const cv::Point a(cvRound((cx - std::cos(angle) * size_px) * 16),
                            cvRound((cy - std::sin(angle) * size_px) * 16));
          const cv::Point b(cvRound((cx + std::cos(angle) * size_px) * 16),
                            cvRound((cy + std::sin(angle) * size_px) * 16));
          cv::line(albedo, a, b, cv::Scalar(value), std::max(1, cvRound(size_px * 0.15)), cv::LINE_AA, 4);
        }
      }
    }
  }
  cv::GaussianBlur(albedo, albedo, cv::Size(0, 0), 0.6);
  cv::min(albedo, 0.97, albedo);
  cv::max(albedo, 0.03, albedo);
  albedo_.assign(albedo.begin<float>(), albedo.end<float>());
}

}  // namespace monotag::synth
