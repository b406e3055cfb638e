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
  // Posting lists are compacted into contiguous runs once the linked postings of keyframes
  // added (or the runs' entries of keyframes removed) since the last compaction exceed this
  // share of the runs (and a floor of `min_compaction_postings`).
  double compaction_ratio = 0.25;
  size_t min_compaction_postings = 24000;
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
  // Each table maps a key to its posting list (the keyframes holding it) by open addressing.
  // A list is a contiguous run in the table's `runs` (keyframes indexed before the last
  // compaction) followed by linked postings in a shared pool (those indexed since): a query
  // reads a few thousand lists, and a linked list costs a cache miss per posting once the
  // index outgrows the cache (200 keyframes: 89 ms a query, linked only). A keyframe removed
  // from a run is skipped until the next compaction drops it. ~4-8 bytes per posting.
  struct Slot {
    uint32_t key = 0;
    uint32_t count = 0;   // keyframes holding the key now
    uint32_t head = 0;    // first linked posting + 1; 0: none
    uint32_t begin = 0;   // the run in Table::runs
    uint32_t size = 0;    // 0 with head 0: the slot is empty
  };
  struct Posting {
    int32_t keyframe = 0;
    uint32_t next = 0;  // next posting + 1; 0: the end of the list
  };
  struct Table {
    std::vector<Slot> slots;  // a power of two
    size_t used = 0;
    std::vector<int32_t> runs;
  };

  uint32_t Key(int table, const OrbDescriptor& descriptor) const;
  static bool Occupied(const Slot& slot) { return slot.head != 0 || slot.size != 0; }
  static size_t Home(const Table& table, uint32_t key);
  static const Slot* Find(const Table& table, uint32_t key);
  static Slot* Find(Table* table, uint32_t key);
  static Slot* FindOrInsert(Table* table, uint32_t key);
  static void Erase(Table* table, Slot* slot);
  uint32_t NewPosting(int32_t keyframe, uint32_t next);
  bool InRuns(int32_t keyframe) const { return keyframe < static_cast<int32_t>(in_runs_.size()) && in_runs_[keyframe]; }
  bool Skipped(int32_t keyframe) const { return keyframe < static_cast<int32_t>(removed_.size()) && removed_[keyframe]; }
  void CompactIfDue();
  void Compact();

  PlaceRecognitionOptions options_;
  std::vector<std::vector<int>> bit_positions_;  // per table
  std::vector<Table> tables_;
  std::vector<Posting> postings_;
  std::vector<uint32_t> free_postings_;
  std::vector<uint8_t> in_runs_;  // by keyframe id: its postings are in runs
  std::vector<uint8_t> removed_;  // by keyframe id: removed, its run entries wait for compaction
  size_t linked_postings_ = 0, run_postings_ = 0, removed_run_postings_ = 0;
  size_t keyframes_ = 0;
};

}  // namespace monotag
