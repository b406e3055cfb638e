#include "slam/loop_consistency.h"

#include <algorithm>

namespace monotag {
namespace {

bool Overlap(const std::vector<KeyFrameId>& a, const std::vector<KeyFrameId>& b) {
  auto i = a.begin(), j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (*i == *j) return true;
    *i < *j ? ++i : ++j;
  }
  return false;
}

}  // namespace

std::vector<std::pair<KeyFrameId, int>> LoopConsistency::Filter(const Map& map,
                                                                const std::vector<std::pair<KeyFrameId, int>>& candidates,
                                                                int min_consistency, int group_weight) {
  std::vector<std::pair<KeyFrameId, int>> consistent;
  std::vector<Group> next;
  std::vector<bool> continued(groups_.size(), false);
  for (const auto& candidate : candidates) {
    if (!map.HasKeyFrame(candidate.first)) continue;
    Group group;
    group.members.push_back(candidate.first);
    for (const auto& [other, weight] : map.keyframe(candidate.first).covisibility)
      if (weight >= group_weight) group.members.push_back(other);
    std::sort(group.members.begin(), group.members.end());
    bool enough = false, continues_some = false;
    for (size_t g = 0; g < groups_.size(); ++g) {
      if (!Overlap(group.members, groups_[g].members)) continue;
      continues_some = true;
      const int consistency = groups_[g].consistency + 1;
      // Each earlier chain goes on once, with the first candidate that continues it.
      if (!continued[g]) {
        next.push_back({group.members, consistency});
        continued[g] = true;
      }
      enough = enough || consistency >= min_consistency;
    }
    if (!continues_some) next.push_back({std::move(group.members), 0});
    if (enough || min_consistency <= 0) consistent.push_back(candidate);
  }
  groups_ = std::move(next);
  return consistent;
}

}  // namespace monotag
