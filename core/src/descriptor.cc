#include "monotag/core/descriptor.h"

#include <cstring>

namespace monotag {

int HammingDistance(const OrbDescriptor& a, const OrbDescriptor& b) {
  int distance = 0;
  for (size_t i = 0; i < a.size(); i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a.data() + i, 8);
    std::memcpy(&y, b.data() + i, 8);
    distance += __builtin_popcountll(x ^ y);
  }
  return distance;
}

}  // namespace monotag
