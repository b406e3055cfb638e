// Covisibility consistency of loop candidates: only a place found again by consecutive
// keyframes reaches geometric verification.
#include <gtest/gtest.h>

#include "slam/loop_consistency.h"

namespace monotag {
namespace {

// Keyframes 0..9 in a chain (each shares 40 points with the next), 20..22 apart from them.
Map ChainMap() {
  Map map{MapId(0)};
  for (int i = 0; i < 23; ++i) {
    KeyFrame kf;
    kf.frame = FrameId(i);
    map.AddKeyFrame(kf);
  }
  const auto link = [&](int a, int b) {
    map.mutable_keyframe(KeyFrameId(a)).covisibility[KeyFrameId(b)] = 40;
    map.mutable_keyframe(KeyFrameId(b)).covisibility[KeyFrameId(a)] = 40;
  };
  for (int i = 0; i + 1 < 10; ++i) link(i, i + 1);
  link(20, 21);
  return map;
}

using Candidates = std::vector<std::pair<KeyFrameId, int>>;

TEST(LoopConsistency, APlaceFoundByConsecutiveKeyFramesPassesAfterTheThreshold) {
  const Map map = ChainMap();
  LoopConsistency consistency;
  // The revisit moves along the chain; an unrelated keyframe (20, then 22) scores once each.
  EXPECT_TRUE(consistency.Filter(map, {{KeyFrameId(2), 90}, {KeyFrameId(20), 80}}, 3, 15).empty());
  EXPECT_TRUE(consistency.Filter(map, {{KeyFrameId(3), 90}}, 3, 15).empty());
  EXPECT_TRUE(consistency.Filter(map, {{KeyFrameId(22), 95}, {KeyFrameId(4), 90}}, 3, 15).empty());
  const Candidates passed = consistency.Filter(map, {{KeyFrameId(22), 95}, {KeyFrameId(5), 90}}, 3, 15);
  ASSERT_EQ(passed.size(), 1u);
  EXPECT_EQ(passed[0], std::make_pair(KeyFrameId(5), 90));
}

TEST(LoopConsistency, AKeyFrameWithoutCandidatesBreaksTheChain) {
  const Map map = ChainMap();
  LoopConsistency consistency;
  consistency.Filter(map, {{KeyFrameId(2), 90}}, 2, 15);
  consistency.Filter(map, {{KeyFrameId(3), 90}}, 2, 15);
  consistency.Filter(map, {}, 2, 15);
  EXPECT_TRUE(consistency.Filter(map, {{KeyFrameId(4), 90}}, 2, 15).empty());
  EXPECT_TRUE(consistency.Filter(map, {{KeyFrameId(5), 90}}, 2, 15).empty());
  EXPECT_EQ(consistency.Filter(map, {{KeyFrameId(6), 90}}, 2, 15).size(), 1u);
}

TEST(LoopConsistency, WeakCovisibilityDoesNotLinkNeighbourhoodsAndZeroPassesEverything) {
  Map map = ChainMap();
  map.mutable_keyframe(KeyFrameId(20)).covisibility[KeyFrameId(21)] = 5;  // below the group weight
  map.mutable_keyframe(KeyFrameId(21)).covisibility[KeyFrameId(20)] = 5;
  LoopConsistency consistency;
  EXPECT_TRUE(consistency.Filter(map, {{KeyFrameId(20), 90}}, 1, 15).empty());
  EXPECT_TRUE(consistency.Filter(map, {{KeyFrameId(21), 90}}, 1, 15).empty());
  EXPECT_EQ(consistency.Filter(map, {{KeyFrameId(21), 90}}, 1, 15).size(), 1u);  // itself again

  LoopConsistency off;
  const Candidates all = {{KeyFrameId(22), 95}, {KeyFrameId(5), 90}};
  EXPECT_EQ(off.Filter(map, all, 0, 15), all);
}

}  // namespace
}  // namespace monotag
