#include "monotag/tracker/place_recognition.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "monotag/core/errors.h"

namespace monotag {

KeyFrameIndex::KeyFrameIndex(const PlaceRecognitionOptions& options) : options_(options), tables_(options.tables) {
  std::mt19937 rng(options.seed);
  for (int t = 0; t < options.tables; ++t) {
    std::vector<int> all(256);
    for (int b = 0; b < 256; ++b) all[b] = b;
    // A seeded Fisher-Yates shuffle (std::shuffle's algorithm is implementation-defined).
    for (int b = 255; b > 0; --b) std::swap(all[b], all[rng() % (b + 1)]);
    bit_positions_.emplace_back(all.begin(), all.begin() + options.bits);
  }
}

uint32_t KeyFrameIndex::Key(int table, const OrbDescriptor& descriptor) const {
  uint32_t key = 0;
  for (const int bit : bit_positions_[table]) key = (key << 1) | ((descriptor[bit >> 3] >> (bit & 7)) & 1u);
  return key;
}

size_t KeyFrameIndex::Home(const Table& table, uint32_t key) {
  // An odd multiplier permutes the low bits: LSH keys are random already, this spreads runs.
  return static_cast<size_t>(key * 2654435761u) & (table.slots.size() - 1);
}

const KeyFrameIndex::Slot* KeyFrameIndex::Find(const Table& table, uint32_t key) {
  if (table.slots.empty()) return nullptr;
  const size_t mask = table.slots.size() - 1;
  for (size_t i = Home(table, key);; i = (i + 1) & mask) {
    const Slot& slot = table.slots[i];
    if (!Occupied(slot)) return nullptr;
    if (slot.key == key) return &slot;
  }
}

KeyFrameIndex::Slot* KeyFrameIndex::Find(Table* table, uint32_t key) {
  return const_cast<Slot*>(Find(*static_cast<const Table*>(table), key));  // the same probe, for a writer
}

KeyFrameIndex::Slot* KeyFrameIndex::FindOrInsert(Table* table, uint32_t key) {
  if (10 * (table->used + 1) > 7 * table->slots.size()) {  // keep the load under 0.7
    std::vector<Slot> old = std::move(table->slots);
    table->slots.assign(std::max<size_t>(1024, 2 * old.size()), Slot());
    const size_t mask = table->slots.size() - 1;
    for (const Slot& slot : old) {
      if (!Occupied(slot)) continue;
      size_t i = Home(*table, slot.key);
      while (Occupied(table->slots[i])) i = (i + 1) & mask;
      table->slots[i] = slot;
    }
  }
  const size_t mask = table->slots.size() - 1;
  size_t i = Home(*table, key);
  while (Occupied(table->slots[i]) && table->slots[i].key != key) i = (i + 1) & mask;
  Slot& slot = table->slots[i];
  if (!Occupied(slot)) {
    slot = Slot();
    slot.key = key;
    ++table->used;  // the caller gives it a posting
  }
  return &slot;
}

// Linear probing's deletion: later slots of the same probe run move back into the hole.
void KeyFrameIndex::Erase(Table* table, Slot* slot) {
  const size_t mask = table->slots.size() - 1;
  size_t hole = static_cast<size_t>(slot - table->slots.data());
  for (size_t j = (hole + 1) & mask; Occupied(table->slots[j]); j = (j + 1) & mask) {
    const size_t home = Home(*table, table->slots[j].key);
    // The entry at j may fill the hole unless its home lies cyclically in (hole, j].
    const bool home_between = hole <= j ? (home > hole && home <= j) : (home > hole || home <= j);
    if (home_between) continue;
    table->slots[hole] = table->slots[j];
    hole = j;
  }
  table->slots[hole] = Slot();
  --table->used;
}

uint32_t KeyFrameIndex::NewPosting(int32_t keyframe, uint32_t next) {
  uint32_t index;
  if (!free_postings_.empty()) {
    index = free_postings_.back();
    free_postings_.pop_back();
  } else {
    index = static_cast<uint32_t>(postings_.size());
    postings_.emplace_back();
  }
  postings_[index] = {keyframe, next};
  return index + 1;
}

void KeyFrameIndex::Add(KeyFrameId keyframe, const std::vector<OrbDescriptor>& descriptors) {
  const int32_t id = static_cast<int32_t>(keyframe.value());
  for (size_t t = 0; t < tables_.size(); ++t)
    for (const OrbDescriptor& d : descriptors) {
      Slot* slot = FindOrInsert(&tables_[t], Key(static_cast<int>(t), d));
      // The newest posting comes first: a keyframe's repeated key is kept once.
      if (slot->head != 0 && postings_[slot->head - 1].keyframe == id) continue;
      slot->head = NewPosting(id, slot->head);  // the pool is apart from the slots: `slot` stays valid
      ++slot->count;
      ++linked_postings_;
    }
  ++keyframes_;
  CompactIfDue();
}

void KeyFrameIndex::Remove(KeyFrameId keyframe, const std::vector<OrbDescriptor>& descriptors) {
  const int32_t id = static_cast<int32_t>(keyframe.value());
  const bool in_runs = InRuns(id);
  for (size_t t = 0; t < tables_.size(); ++t) {
    std::vector<uint32_t> keys;
    for (const OrbDescriptor& d : descriptors) keys.push_back(Key(static_cast<int>(t), d));
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    for (const uint32_t key : keys) {
      Slot* slot = Find(&tables_[t], key);
      if (!slot) continue;
      if (in_runs) {
        // Its run entry stays, skipped, until the next compaction.
        --slot->count;
        ++removed_run_postings_;
        continue;
      }
      for (uint32_t* link = &slot->head; *link != 0;) {
        Posting& posting = postings_[*link - 1];
        if (posting.keyframe != id) {
          link = &posting.next;
          continue;
        }
        free_postings_.push_back(*link - 1);
        *link = posting.next;
        --slot->count;
        --linked_postings_;
      }
      if (!Occupied(*slot)) Erase(&tables_[t], slot);
    }
  }
  if (in_runs) {
    if (removed_.size() <= static_cast<size_t>(id)) removed_.resize(static_cast<size_t>(id) + 1, 0);
    removed_[id] = 1;
    in_runs_[id] = 0;
  }
  if (keyframes_ > 0) --keyframes_;
  CompactIfDue();
}

void KeyFrameIndex::CompactIfDue() {
  const double limit = std::max(static_cast<double>(options_.min_compaction_postings),
                                options_.compaction_ratio * static_cast<double>(run_postings_));
  if (static_cast<double>(linked_postings_) > limit || static_cast<double>(removed_run_postings_) > limit) Compact();
}

void KeyFrameIndex::Compact() {
  for (Table& table : tables_) {
    Table compacted;
    size_t live_keys = 0;
    for (const Slot& slot : table.slots) live_keys += Occupied(slot) && slot.count > 0;
    size_t capacity = 1024;
    while (10 * (live_keys + 1) > 7 * capacity) capacity *= 2;
    compacted.slots.assign(capacity, Slot());
    compacted.runs.reserve(table.runs.size() + linked_postings_ / tables_.size());
    const size_t mask = capacity - 1;
    // Slots in array order, each list's run then its linked postings: deterministic.
    for (const Slot& slot : table.slots) {
      if (!Occupied(slot) || slot.count == 0) continue;
      const uint32_t begin = static_cast<uint32_t>(compacted.runs.size());
      for (uint32_t r = slot.begin; r < slot.begin + slot.size; ++r)
        if (!Skipped(table.runs[r])) compacted.runs.push_back(table.runs[r]);
      for (uint32_t p = slot.head; p != 0; p = postings_[p - 1].next) {
        const int32_t k = postings_[p - 1].keyframe;
        compacted.runs.push_back(k);  // a keyframe added since the last compaction joins the runs
        if (in_runs_.size() <= static_cast<size_t>(k)) in_runs_.resize(static_cast<size_t>(k) + 1, 0);
        in_runs_[k] = 1;
      }
      MONOTAG_CHECK(compacted.runs.size() - begin == slot.count, "KeyFrameIndex: a key's count disagrees with its list");
      size_t i = Home(compacted, slot.key);
      while (Occupied(compacted.slots[i])) i = (i + 1) & mask;
      Slot& moved = compacted.slots[i];
      moved.key = slot.key;
      moved.count = slot.count;
      moved.begin = begin;
      moved.size = static_cast<uint32_t>(compacted.runs.size()) - begin;
      ++compacted.used;
    }
    table = std::move(compacted);
  }
  postings_.clear();
  free_postings_.clear();
  removed_.clear();
  run_postings_ = 0;
  for (const Table& table : tables_) run_postings_ += table.runs.size();
  linked_postings_ = 0;
  removed_run_postings_ = 0;
}

std::map<KeyFrameId, double> KeyFrameIndex::Scores(const std::vector<OrbDescriptor>& descriptors) const {
  // Inverse document frequency: a key most keyframes share says nothing about the place.
  // Sums by keyframe id in a flat array (the same additions in the same order as a map's).
  std::vector<double> sum;
  std::vector<char> touched;
  const double n = static_cast<double>(std::max<size_t>(1, keyframes_));
  const auto add = [&](int32_t keyframe, double weight) {
    const size_t slot = static_cast<size_t>(keyframe);
    if (slot >= sum.size()) {
      sum.resize(slot + 1, 0.0);
      touched.resize(slot + 1, 0);
    }
    sum[slot] += weight;
    touched[slot] = 1;
  };
  for (const OrbDescriptor& d : descriptors)
    for (size_t t = 0; t < tables_.size(); ++t) {
      const Table& table = tables_[t];
      const Slot* found = Find(table, Key(static_cast<int>(t), d));
      if (!found || found->count == 0) continue;
      const double weight = std::log(n / static_cast<double>(found->count));
      if (weight <= 0.0) continue;
      // Each keyframe appears once per list: the order within it does not change the sums.
      const int32_t* run = table.runs.data() + found->begin;
      for (uint32_t r = 0; r < found->size; ++r)
        if (!Skipped(run[r])) add(run[r], weight);
      for (uint32_t p = found->head; p != 0; p = postings_[p - 1].next) add(postings_[p - 1].keyframe, weight);
    }
  std::map<KeyFrameId, double> score;
  for (size_t slot = 0; slot < sum.size(); ++slot)
    if (touched[slot]) score.emplace_hint(score.end(), KeyFrameId(static_cast<KeyFrameId::ValueType>(slot)), sum[slot]);
  return score;
}

}  // namespace monotag
