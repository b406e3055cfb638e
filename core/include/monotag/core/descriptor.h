#pragma once
// A 256-bit binary feature descriptor (ORB's steered BRIEF), shared by the front end that
// computes it and the map that stores it.

#include <array>
#include <cstdint>
#include <cstring>

namespace monotag {

using OrbDescriptor = std::array<uint8_t, 32>;

// Bit count without the POPCNT instruction: the build targets baseline x86-64, where
// __builtin_popcountll becomes a library call (8 % of a whole run in perf).
inline int PopCount64(uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ull);
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((x * 0x0101010101010101ull) >> 56);
}

// The distance with a given 64-bit bit count: the matchers also instantiate it with the
// POPCNT builtin inside functions compiled for that instruction (orb_matcher.cc), so it is
// always inlined into its caller's target.
template <typename BitCount>
[[gnu::always_inline]] inline int HammingDistanceWith(const OrbDescriptor& a, const OrbDescriptor& b,
                                                      BitCount count) {
  int distance = 0;
  for (size_t i = 0; i < a.size(); i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a.data() + i, 8);
    std::memcpy(&y, b.data() + i, 8);
    distance += count(x ^ y);
  }
  return distance;
}

inline int HammingDistance(const OrbDescriptor& a, const OrbDescriptor& b) {
  return HammingDistanceWith(a, b, PopCount64);
}

}  // namespace monotag
