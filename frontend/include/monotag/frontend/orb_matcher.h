#pragma once
// Descriptor matching for ORB features. Brute force with a distance bound, Lowe's ratio
// test and a mutual-best check: the initialisation and relocalisation matcher. (Search by
// projection with octave-aware windows belongs to tracking and comes with it.)

#include <vector>

#include "monotag/frontend/orb_extractor.h"

namespace monotag {

struct DescriptorMatch {
  int first = -1;   // index into the first set
  int second = -1;  // index into the second set
  int distance = 0;
};

struct BruteForceOptions {
  int max_distance = 50;  // of 256 bits
  double ratio = 0.8;     // best / second best
  bool mutual = true;     // also the best match from the second set back
};

// Deterministic: results sorted by `first`.
std::vector<DescriptorMatch> MatchBruteForce(const std::vector<OrbDescriptor>& first,
                                             const std::vector<OrbDescriptor>& second,
                                             const BruteForceOptions& options = {});

}  // namespace monotag
