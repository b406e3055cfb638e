#include "monotag/frontend/orb_matcher.h"

#include <limits>

namespace monotag {
namespace {

struct Best {
  int index = -1;
  int distance = std::numeric_limits<int>::max();
  int second = std::numeric_limits<int>::max();
};

std::vector<Best> BestMatches(const std::vector<OrbDescriptor>& from, const std::vector<OrbDescriptor>& to) {
  std::vector<Best> best(from.size());
  for (size_t i = 0; i < from.size(); ++i) {
    Best& b = best[i];
    for (size_t j = 0; j < to.size(); ++j) {
      const int d = HammingDistance(from[i], to[j]);
      if (d < b.distance) {
        b.second = b.distance;
        b.distance = d;
        b.index = static_cast<int>(j);
      } else if (d < b.second) {
        b.second = d;
      }
    }
  }
  return best;
}

}  // namespace

std::vector<DescriptorMatch> MatchBruteForce(const std::vector<OrbDescriptor>& first,
                                             const std::vector<OrbDescriptor>& second, const BruteForceOptions& options) {
  const std::vector<Best> forward = BestMatches(first, second);
  std::vector<Best> backward;
  if (options.mutual) backward = BestMatches(second, first);
  std::vector<DescriptorMatch> matches;
  for (size_t i = 0; i < forward.size(); ++i) {
    const Best& b = forward[i];
    if (b.index < 0 || b.distance > options.max_distance) continue;
    if (b.second != std::numeric_limits<int>::max() && b.distance > options.ratio * b.second) continue;
    if (options.mutual && backward[b.index].index != static_cast<int>(i)) continue;
    matches.push_back({static_cast<int>(i), b.index, b.distance});
  }
  return matches;
}

}  // namespace monotag
