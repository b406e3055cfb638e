#pragma once
// A small ordered map on a sorted vector: the observations of a map point and the
// covisibility of a keyframe hold a few dozen entries each and are walked far more often
// than edited (covisibility updates, culling, bundle adjustment set-up), where a tree's
// node per entry costs a pointer chase at every step. Iteration is in key order, as
// std::map's; an insertion or erase invalidates iterators.

#include <algorithm>
#include <utility>
#include <vector>

#include "monotag/core/errors.h"

namespace monotag {

template <typename Key, typename Value>
class FlatMap {
 public:
  using value_type = std::pair<Key, Value>;
  using iterator = typename std::vector<value_type>::iterator;
  using const_iterator = typename std::vector<value_type>::const_iterator;

  iterator begin() { return entries_.begin(); }
  iterator end() { return entries_.end(); }
  const_iterator begin() const { return entries_.begin(); }
  const_iterator end() const { return entries_.end(); }
  size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  void clear() { entries_.clear(); }

  const_iterator find(const Key& key) const {
    const auto it = LowerBound(key);
    return it != entries_.end() && it->first == key ? it : entries_.end();
  }
  iterator find(const Key& key) {
    const auto it = LowerBound(key);
    return it != entries_.end() && it->first == key ? it : entries_.end();
  }
  size_t count(const Key& key) const { return find(key) != end() ? 1 : 0; }
  const Value& at(const Key& key) const {
    const auto it = find(key);
    MONOTAG_CHECK(it != end(), "FlatMap::at: no such key");
    return it->second;
  }
  Value& operator[](const Key& key) {
    auto it = LowerBound(key);
    if (it == entries_.end() || it->first != key) it = entries_.insert(it, {key, Value()});
    return it->second;
  }
  size_t erase(const Key& key) {
    const auto it = find(key);
    if (it == end()) return 0;
    entries_.erase(it);
    return 1;
  }
  iterator erase(const_iterator it) { return entries_.erase(it); }

  friend bool operator==(const FlatMap& a, const FlatMap& b) { return a.entries_ == b.entries_; }

 private:
  const_iterator LowerBound(const Key& key) const {
    return std::lower_bound(entries_.begin(), entries_.end(), key,
                            [](const value_type& entry, const Key& k) { return entry.first < k; });
  }
  iterator LowerBound(const Key& key) {
    return std::lower_bound(entries_.begin(), entries_.end(), key,
                            [](const value_type& entry, const Key& k) { return entry.first < k; });
  }

  std::vector<value_type> entries_;
};

}  // namespace monotag
