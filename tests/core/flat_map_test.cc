#include <gtest/gtest.h>

#include <map>

#include "monotag/core/errors.h"
#include "monotag/core/flat_map.h"

namespace monotag {
namespace {

// The same edits on a FlatMap and a std::map leave the same entries in the same order.
TEST(FlatMap, BehavesAsAnOrderedMap) {
  FlatMap<int, int> flat;
  std::map<int, int> reference;
  uint32_t state = 7;
  for (int step = 0; step < 2000; ++step) {
    state = state * 1664525u + 1013904223u;
    const int key = static_cast<int>(state >> 24) % 40;
    if ((state >> 8) % 3 == 0) {
      EXPECT_EQ(flat.erase(key), reference.erase(key));
    } else {
      flat[key] += step;
      reference[key] += step;
    }
    ASSERT_EQ(flat.size(), reference.size());
  }
  auto it = reference.begin();
  for (const auto& [key, value] : flat) {
    EXPECT_EQ(key, it->first);
    EXPECT_EQ(value, it->second);
    ++it;
  }
  for (int key = 0; key < 40; ++key) {
    EXPECT_EQ(flat.count(key), reference.count(key));
    if (reference.count(key)) {
      EXPECT_EQ(flat.at(key), reference.at(key));
    }
  }
}

TEST(FlatMap, FindEraseAndMissingKeys) {
  FlatMap<int, double> m;
  m[5] = 0.5;
  m[1] = 0.1;
  m[3] = 0.3;
  EXPECT_EQ(m.begin()->first, 1);
  EXPECT_EQ(m.find(4), m.end());
  EXPECT_THROW(m.at(4), RunError);
  m.erase(m.find(3));
  EXPECT_EQ(m.size(), 2u);
  EXPECT_EQ(std::next(m.begin())->first, 5);
  EXPECT_EQ(m.erase(3), 0u);
}

}  // namespace
}  // namespace monotag
