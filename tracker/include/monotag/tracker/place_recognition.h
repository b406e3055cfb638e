#pragma once
// Place recognition without a downloaded vocabulary: a locality-sensitive hash index over
// keyframe ORB descriptors. Each of `tables` hash tables keys a descriptor by `bits` fixed,
// seeded bit positions; two descriptors at Hamming distance d share a key with probability
// (1 - d/256)^bits, so true matches (d ~ 20-40) collide across some table while unrelated
// ones (d ~ 128) almost never do. A query scores the keyframes whose descriptors share a key
// with its own, each shared key weighted by its inverse document frequency (a key most
// keyframes hold says nothing about the place). Deterministic: the bit positions come from
// the seed. Why not a vocabulary: one
// trained offline would have to ship in data/ and fit every scene; an LSH index needs no
// training and adapts to the map it indexes (benchmark: benchmarks/place_recognition_benchmark).

#include <cstdint>
#include <map>
#include <unordered_map>
#include <utility>
#include <vector>

#include "monotag/core/descriptor.h"
#include "monotag/core/ids.h"

namespace monotag {

struct PlaceRecognitionOptions {
  int tables = 6;
  int bits = 20;
  uint32_t seed = 7;
};

class KeyFrameIndex {
 public:
  explicit KeyFrameIndex(const PlaceRecognitionOptions& options = {});
  void Add(KeyFrameId keyframe, const std::vector<OrbDescriptor>& descriptors);
  // Forgets a keyframe (culled); `descriptors` are the ones it was added with.
  void Remove(KeyFrameId keyframe, const std::vector<OrbDescriptor>& descriptors);
  // The similarity score of every indexed keyframe sharing a key with `descriptors`.
  std::map<KeyFrameId, double> Scores(const std::vector<OrbDescriptor>& descriptors) const;
  size_t size() const { return keyframes_; }

 private:
  uint32_t Key(int table, const OrbDescriptor& descriptor) const;

  std::vector<std::vector<int>> bit_positions_;  // per table
  std::vector<std::unordered_map<uint32_t, std::vector<KeyFrameId>>> tables_;
  size_t keyframes_ = 0;
};

}  // namespace monotag
