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
  // Each table maps a key to its posting list (the keyframes holding it) by open addressing;
  // the postings of all tables share one pool. About 8 bytes per posting and 17 per key: a
  // hash node and a vector per key cost about 1 MB per keyframe of 2000 descriptors.
  struct Slot {
    uint32_t key = 0;
    uint32_t head = 0;  // first posting + 1; 0: the slot is empty
    uint32_t count = 0;
  };
  struct Posting {
    int32_t keyframe = 0;
    uint32_t next = 0;  // next posting + 1; 0: the end of the list
  };
  struct Table {
    std::vector<Slot> slots;  // a power of two
    size_t used = 0;
  };

  uint32_t Key(int table, const OrbDescriptor& descriptor) const;
  static size_t Home(const Table& table, uint32_t key);
  static const Slot* Find(const Table& table, uint32_t key);
  static Slot* Find(Table* table, uint32_t key);
  static Slot* FindOrInsert(Table* table, uint32_t key);
  static void Erase(Table* table, Slot* slot);
  uint32_t NewPosting(int32_t keyframe, uint32_t next);

  std::vector<std::vector<int>> bit_positions_;  // per table
  std::vector<Table> tables_;
  std::vector<Posting> postings_;
  std::vector<uint32_t> free_postings_;
  size_t keyframes_ = 0;
};

}  // namespace monotag
