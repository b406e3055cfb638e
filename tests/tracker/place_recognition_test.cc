// The LSH keyframe index: a keyframe's own descriptors find it first, and a removed
// (culled) keyframe is never returned again.
#include <gtest/gtest.h>

#include <random>

#include "monotag/tracker/place_recognition.h"

namespace monotag {
namespace {

std::vector<OrbDescriptor> RandomDescriptors(uint32_t seed, int count) {
  std::mt19937 rng(seed);
  std::vector<OrbDescriptor> descriptors(count);
  for (OrbDescriptor& d : descriptors)
    for (auto& byte : d) byte = static_cast<uint8_t>(rng() & 0xff);
  return descriptors;
}

TEST(PlaceRecognition, FindsAKeyFrameByItsDescriptorsAndForgetsRemovedOnes) {
  KeyFrameIndex index;
  std::vector<std::vector<OrbDescriptor>> keyframes;
  for (uint32_t k = 0; k < 4; ++k) {
    keyframes.push_back(RandomDescriptors(100 + k, 300));
    index.Add(KeyFrameId(k), keyframes.back());
  }
  const auto scores = index.Scores(keyframes[2]);
  ASSERT_TRUE(scores.count(KeyFrameId(2)));
  for (const auto& [k, score] : scores) {
    if (k != KeyFrameId(2)) {
      EXPECT_LT(score, 0.1 * scores.at(KeyFrameId(2)));
    }
  }
  index.Remove(KeyFrameId(2), keyframes[2]);
  EXPECT_EQ(index.size(), 3u);
  EXPECT_FALSE(index.Scores(keyframes[2]).count(KeyFrameId(2)));
  EXPECT_TRUE(index.Scores(keyframes[1]).count(KeyFrameId(1)));
}

}  // namespace
}  // namespace monotag
