#include "monotag/tracker/place_recognition.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

namespace monotag {

KeyFrameIndex::KeyFrameIndex(const PlaceRecognitionOptions& options) : tables_(options.tables) {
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

void KeyFrameIndex::Add(KeyFrameId keyframe, const std::vector<OrbDescriptor>& descriptors) {
  for (size_t t = 0; t < tables_.size(); ++t)
    for (const OrbDescriptor& d : descriptors) {
      std::vector<KeyFrameId>& bucket = tables_[t][Key(static_cast<int>(t), d)];
      if (bucket.empty() || bucket.back() != keyframe) bucket.push_back(keyframe);
    }
  ++keyframes_;
}

void KeyFrameIndex::Remove(KeyFrameId keyframe, const std::vector<OrbDescriptor>& descriptors) {
  for (size_t t = 0; t < tables_.size(); ++t)
    for (const OrbDescriptor& d : descriptors) {
      const auto it = tables_[t].find(Key(static_cast<int>(t), d));
      if (it == tables_[t].end()) continue;
      std::vector<KeyFrameId>& bucket = it->second;
      bucket.erase(std::remove(bucket.begin(), bucket.end(), keyframe), bucket.end());
      if (bucket.empty()) tables_[t].erase(it);
    }
  if (keyframes_ > 0) --keyframes_;
}

std::map<KeyFrameId, double> KeyFrameIndex::Scores(const std::vector<OrbDescriptor>& descriptors) const {
  // Inverse document frequency: a key most keyframes share says nothing about the place.
  // Sums by keyframe id in a flat array (the same additions in the same order as a map's).
  std::vector<double> sum;
  std::vector<char> touched;
  const double n = static_cast<double>(std::max<size_t>(1, keyframes_));
  for (const OrbDescriptor& d : descriptors)
    for (size_t t = 0; t < tables_.size(); ++t) {
      const auto it = tables_[t].find(Key(static_cast<int>(t), d));
      if (it == tables_[t].end()) continue;
      const double weight = std::log(n / static_cast<double>(it->second.size()));
      if (weight <= 0.0) continue;
      for (const KeyFrameId k : it->second) {
        const size_t slot = static_cast<size_t>(k.value());
        if (slot >= sum.size()) {
          sum.resize(slot + 1, 0.0);
          touched.resize(slot + 1, 0);
        }
        sum[slot] += weight;
        touched[slot] = 1;
      }
    }
  std::map<KeyFrameId, double> score;
  for (size_t slot = 0; slot < sum.size(); ++slot)
    if (touched[slot]) score.emplace_hint(score.end(), KeyFrameId(static_cast<KeyFrameId::ValueType>(slot)), sum[slot]);
  return score;
}

}  // namespace monotag
