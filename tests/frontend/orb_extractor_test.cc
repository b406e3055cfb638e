#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "monotag/core/errors.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace monotag {
namespace {

Image DeskFrame(int frame) {
  const synth::Scene scene = synth::MakeScenario("no_markers", 1);
  return synth::Renderer(scene, 2).Render(frame);
}

TEST(OrbExtractor, FillsItsQuotaSpreadOverTheImage) {
  const Image image = DeskFrame(0);
  const OrbExtractor extractor;
  const OrbFeatures features = extractor.Extract(image);
  EXPECT_GE(features.keypoints.size(), 1800u);
  EXPECT_LE(features.keypoints.size(), 2000u);
  EXPECT_EQ(features.descriptors.size(), features.keypoints.size());
  // Spread: most 40x40 cells of the image hold a keypoint.
  std::set<int> cells;
  std::set<int> octaves;
  for (const auto& k : features.keypoints) {
    cells.insert(static_cast<int>(k.pixel.y() / 40) * 16 + static_cast<int>(k.pixel.x() / 40));
    octaves.insert(k.octave);
    EXPECT_TRUE(k.pixel.x() >= 0 && k.pixel.y() >= 0 && k.pixel.x() < 640 && k.pixel.y() < 480);
  }
  EXPECT_GE(cells.size(), 0.85 * 16 * 12);
  EXPECT_EQ(octaves.size(), 8u);
}

TEST(OrbExtractor, MaskedRegionsGetNoKeypointsAndOutputIsDeterministic) {
  const Image image = DeskFrame(10);
  const std::array<Eigen::Vector2d, 4> square = {Eigen::Vector2d(200, 150), Eigen::Vector2d(400, 150),
                                                 Eigen::Vector2d(400, 330), Eigen::Vector2d(200, 330)};
  const Image mask = MakeExclusionMask(image.width, image.height, {square});
  const double padding = std::max(8.0, 0.012 * std::hypot(640.0, 480.0));
  EXPECT_EQ(mask.at(300, 240), 0);
  EXPECT_EQ(mask.at(static_cast<int>(200 - padding + 1), 240), 0);
  EXPECT_EQ(mask.at(static_cast<int>(200 - padding - 2), 240), 255);
  const OrbExtractor extractor;
  const OrbFeatures features = extractor.Extract(image, &mask);
  for (const auto& k : features.keypoints) {
    const bool inside = k.pixel.x() > 200 - padding + 1 && k.pixel.x() < 400 + padding - 1 &&
                        k.pixel.y() > 150 - padding + 1 && k.pixel.y() < 330 + padding - 1;
    EXPECT_FALSE(inside) << k.pixel.transpose();
  }
  OrbOptions single_thread;
  single_thread.num_threads = 1;
  const OrbFeatures again = OrbExtractor(single_thread).Extract(image, &mask);
  ASSERT_EQ(again.keypoints.size(), features.keypoints.size());
  for (size_t i = 0; i < features.keypoints.size(); ++i) {
    EXPECT_EQ(again.descriptors[i], features.descriptors[i]);
    EXPECT_EQ(again.keypoints[i].pixel, features.keypoints[i].pixel);
  }
}

// Steered BRIEF: descriptors of a rotated image still match at the rotated positions.
TEST(OrbExtractor, DescriptorsSurviveInPlaneRotation) {
  const Image image = DeskFrame(20);
  // Rotate by 90 degrees (exact resampling): (x, y) -> (h - 1 - y, x).
  Image rotated(image.height, image.width, 1);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) rotated.at(image.height - 1 - y, x) = image.at(x, y);
  const OrbExtractor extractor;
  const OrbFeatures a = extractor.Extract(image);
  const OrbFeatures b = extractor.Extract(rotated);
  int matched = 0, correct = 0;
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    int best = 257, second = 257;
    size_t best_j = 0;
    for (size_t j = 0; j < b.keypoints.size(); ++j) {
      const int d = HammingDistance(a.descriptors[i], b.descriptors[j]);
      if (d < best) {
        second = best;
        best = d;
        best_j = j;
      } else if (d < second) {
        second = d;
      }
    }
    if (best > 50 || best > 0.8 * second) continue;
    ++matched;
    const Eigen::Vector2d expected(image.height - 1 - a.keypoints[i].pixel.y(), a.keypoints[i].pixel.x());
    correct += (b.keypoints[best_j].pixel - expected).norm() < 3.0 * a.keypoints[i].scale;
  }
  std::printf("rotation: %d matches, %d correct\n", matched, correct);
  EXPECT_GE(matched, 300);
  EXPECT_GE(correct, 0.9 * matched);
}

TEST(OrbExtractor, BearingsFollowTheCameraAndOptionsAreValidated) {
  const synth::Scene scene = synth::MakeScenario("no_markers", 1);
  const synth::Renderer renderer(scene, 2);
  const Image image = renderer.Render(0);
  const OrbFeatures features = OrbExtractor().Extract(image, nullptr, &renderer.camera());
  ASSERT_EQ(features.bearings.size(), features.keypoints.size());
  for (size_t i = 0; i < features.bearings.size(); i += 97) {
    const auto pixel = renderer.camera().Project(features.bearings[i]);
    ASSERT_TRUE(pixel.has_value());
    EXPECT_LT((*pixel - features.keypoints[i].pixel).norm(), 1e-6);
  }
  OrbOptions bad;
  bad.fast_min_threshold = 30;
  EXPECT_THROW(OrbExtractor{bad}, ConfigError);
}

}  // namespace
}  // namespace monotag
