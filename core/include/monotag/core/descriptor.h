#pragma once
// A 256-bit binary feature descriptor (ORB's steered BRIEF), shared by the front end that
// computes it and the map that stores it.

#include <array>
#include <cstdint>

namespace monotag {

using OrbDescriptor = std::array<uint8_t, 32>;

int HammingDistance(const OrbDescriptor& a, const OrbDescriptor& b);

}  // namespace monotag
