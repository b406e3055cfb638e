// MonoTag's ORB extractor against cv::ORB (same 2000 features, 8 levels, 1.2): time per
// frame and spatial spread, on frames of a named synthetic recording or scenario.
// Usage: orb_benchmark [--scenario desk_loop] [--frames 30] [--resolution 640x480]

#include <cstdio>
#include <cstring>
#include <opencv2/features2d.hpp>
#include <set>

#include "monotag/core/stopwatch.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace {


// Share of 32x32 cells holding at least one keypoint, and of cells holding more than 3x the
// mean count (clumping).
std::pair<double, double> Spread(const std::vector<Eigen::Vector2d>& points, int width, int height) {
  const int cw = (width + 31) / 32, ch = (height + 31) / 32;
  std::vector<int> counts(cw * ch, 0);
  for (const auto& p : points) ++counts[static_cast<int>(p.y() / 32) * cw + static_cast<int>(p.x() / 32)];
  int filled = 0, crowded = 0;
  const double mean = static_cast<double>(points.size()) / counts.size();
  for (int c : counts) {
    filled += c > 0;
    crowded += c > 3 * mean;
  }
  return {static_cast<double>(filled) / counts.size(), static_cast<double>(crowded) / counts.size()};
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario = "desk_loop";
  int frames = 30, width = 640, height = 480;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--scenario")) scenario = argv[i + 1];
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--resolution")) std::sscanf(argv[i + 1], "%dx%d", &width, &height);
  }
  monotag::synth::Scene scene = monotag::synth::MakeScenario(scenario, 1);
  scene.camera.width = width;
  scene.camera.height = height;
  const monotag::synth::Renderer renderer(scene, 2);
  std::vector<monotag::Image> images;
  for (int f = 0; f < frames; ++f) images.push_back(renderer.Render(f * scene.frames / frames));

  const monotag::OrbExtractor ours;
  cv::Ptr<cv::ORB> opencv = cv::ORB::create(2000, 1.2f, 8, 19, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20);
  double ours_s = 0, opencv_s = 0, ours_filled = 0, opencv_filled = 0, ours_crowded = 0, opencv_crowded = 0;
  size_t ours_count = 0, opencv_count = 0;
  for (int repeat = 0; repeat < 2; ++repeat) {  // the first pass warms caches
    ours_s = opencv_s = ours_filled = opencv_filled = ours_crowded = opencv_crowded = 0;
    ours_count = opencv_count = 0;
    for (const auto& image : images) {
      monotag::Stopwatch watch;
      const monotag::OrbFeatures features = ours.Extract(image);
      ours_s += watch.Seconds();
      watch = monotag::Stopwatch();
      const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()));
      std::vector<cv::KeyPoint> keypoints;
      cv::Mat descriptors;
      opencv->detectAndCompute(mat, cv::noArray(), keypoints, descriptors);
      opencv_s += watch.Seconds();
      std::vector<Eigen::Vector2d> a, b;
      for (const auto& k : features.keypoints) a.push_back(k.pixel);
      for (const auto& k : keypoints) b.emplace_back(k.pt.x, k.pt.y);
      const auto sa = Spread(a, width, height), sb = Spread(b, width, height);
      ours_filled += sa.first;
      ours_crowded += sa.second;
      opencv_filled += sb.first;
      opencv_crowded += sb.second;
      ours_count += a.size();
      opencv_count += b.size();
    }
  }
  const double n = static_cast<double>(images.size());
  std::printf("%s %dx%d, %zu frames\n\n", scenario.c_str(), width, height, images.size());
  std::printf("| extractor | ms/frame | keypoints/frame | 32 px cells filled | cells > 3x mean |\n|---|---|---|---|---|\n");
  std::printf("| MonoTag ORB (grid FAST 20/7, quadtree) | %.2f | %.0f | %.1f %% | %.1f %% |\n", 1000 * ours_s / n,
              ours_count / n, 100 * ours_filled / n, 100 * ours_crowded / n);
  std::printf("| cv::ORB (Harris, FAST 20) | %.2f | %.0f | %.1f %% | %.1f %% |\n", 1000 * opencv_s / n, opencv_count / n,
              100 * opencv_filled / n, 100 * opencv_crowded / n);
  return 0;
}
