#pragma once
// Strong integer ids: a FrameId cannot be passed where a KeyFrameId is expected.
// Ids are assigned by their owner (a Map, a recording), never by global counters.

#include <cstdint>
#include <functional>
#include <ostream>

namespace monotag {

template <typename Tag>
class StrongId {
 public:
  using ValueType = int64_t;
  static constexpr ValueType kInvalid = -1;

  constexpr StrongId() = default;
  constexpr explicit StrongId(ValueType value) : value_(value) {}

  constexpr ValueType value() const { return value_; }
  constexpr bool valid() const { return value_ != kInvalid; }

  friend constexpr bool operator==(StrongId a, StrongId b) { return a.value_ == b.value_; }
  friend constexpr bool operator!=(StrongId a, StrongId b) { return a.value_ != b.value_; }
  friend constexpr bool operator<(StrongId a, StrongId b) { return a.value_ < b.value_; }
  friend std::ostream& operator<<(std::ostream& os, StrongId id) { return os << id.value_; }

 private:
  ValueType value_ = kInvalid;
};

using FrameId = StrongId<struct FrameIdTag>;
using KeyFrameId = StrongId<struct KeyFrameIdTag>;
using MapPointId = StrongId<struct MapPointIdTag>;
using MapId = StrongId<struct MapIdTag>;

// Markers are identified by (dictionary, id); the dictionary is fixed per run.
using MarkerId = StrongId<struct MarkerIdTag>;

}  // namespace monotag

template <typename Tag>
struct std::hash<monotag::StrongId<Tag>> {
  size_t operator()(monotag::StrongId<Tag> id) const noexcept {
    return std::hash<int64_t>()(id.value());
  }
};
