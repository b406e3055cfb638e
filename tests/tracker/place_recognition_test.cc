// The LSH keyframe index: a keyframe's own descriptors find it first, and a removed
// (culled) keyframe is never returned again.
#include <gtest/gtest.h>

#include <random>
#include <string>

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

// Removing keyframes leaves exactly the index the remaining ones would build: the same
// scores, bit for bit, whether the lists are linked, compacted into runs, or both (removals
// between additions, compaction after every few keyframes or never). With 8-bit keys every
// key holds long posting lists; with 20-bit keys the tables grow and deletions shift probe
// runs.
TEST(PlaceRecognition, RemovingKeyFramesLeavesTheIndexOfTheRest) {
  for (const int bits : {8, 20})
    for (const size_t compaction : {size_t{500}, size_t{24000}, size_t{1} << 40}) {
      PlaceRecognitionOptions options;
      options.bits = bits;
      PlaceRecognitionOptions linked = options;  // the reference never compacts
      linked.min_compaction_postings = size_t{1} << 40;
      options.min_compaction_postings = compaction;
      KeyFrameIndex index(options), rest(linked);
      std::vector<std::vector<OrbDescriptor>> keyframes;
      for (uint32_t k = 0; k < 12; ++k) keyframes.push_back(RandomDescriptors(300 + k, 700));
      for (uint32_t k = 0; k < 6; ++k) index.Add(KeyFrameId(k), keyframes[k]);
      for (const uint32_t k : {3u, 0u}) index.Remove(KeyFrameId(k), keyframes[k]);
      for (uint32_t k = 6; k < 12; ++k) index.Add(KeyFrameId(k), keyframes[k]);
      for (const uint32_t k : {7u, 8u, 11u}) index.Remove(KeyFrameId(k), keyframes[k]);
      for (const uint32_t k : {1u, 2u, 4u, 5u, 6u, 9u, 10u}) rest.Add(KeyFrameId(k), keyframes[k]);
      ASSERT_EQ(index.size(), rest.size());
      for (uint32_t q = 0; q < 12; ++q) {
        const auto got = index.Scores(keyframes[q]), expected = rest.Scores(keyframes[q]);
        const std::string where =
            "bits " + std::to_string(bits) + ", compaction " + std::to_string(compaction) + ", query " + std::to_string(q);
        ASSERT_EQ(got.size(), expected.size()) << where;
        for (const auto& [k, score] : expected) {
          ASSERT_TRUE(got.count(k)) << where << ", keyframe " << k;
          EXPECT_EQ(got.at(k), score) << where << ", keyframe " << k;
        }
      }
    }
}

}  // namespace
}  // namespace monotag
