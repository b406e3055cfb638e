#pragma once
// ORB-SLAM's covisibility consistency for loop candidates: place recognition alone scores
// unrelated keyframes of a repetitive scene almost as high as true revisits, but a true
// revisit goes on being found as the camera moves along it. A candidate goes to geometric
// verification only when its neighbourhood (itself and its covisible keyframes) overlaps the
// neighbourhood of a candidate of each of the previous `min_consistency` keyframes.

#include <utility>
#include <vector>

#include "monotag/core/map.h"

namespace monotag {

class LoopConsistency {
 public:
  // `candidates` of the newest keyframe (best first, with their scores): those consistent
  // enough, in the same order. Remembers this keyframe's neighbourhoods for the next call; a
  // keyframe without candidates breaks every chain.
  std::vector<std::pair<KeyFrameId, int>> Filter(const Map& map, const std::vector<std::pair<KeyFrameId, int>>& candidates,
                                                 int min_consistency, int group_weight);

 private:
  struct Group {
    std::vector<KeyFrameId> members;  // sorted
    int consistency = 0;              // previous keyframes in a row with an overlapping candidate
  };
  std::vector<Group> groups_;
};

}  // namespace monotag
