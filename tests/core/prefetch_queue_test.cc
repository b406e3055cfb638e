#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "monotag/core/prefetch_queue.h"

namespace monotag {
namespace {

// Items come out in the order the producer made them, whatever the depth, then nullopt.
TEST(PrefetchQueue, DeliversEveryItemInOrderThenEnds) {
  for (int depth : {1, 3, 100}) {
    int next = 0;
    PrefetchQueue<int> queue([&]() -> std::optional<int> { return next < 50 ? std::optional<int>(next++) : std::nullopt; },
                             depth);
    std::vector<int> seen;
    while (const auto item = queue.Next()) seen.push_back(*item);
    ASSERT_EQ(seen.size(), 50u) << depth;
    for (int i = 0; i < 50; ++i) EXPECT_EQ(seen[i], i);
    EXPECT_FALSE(queue.Next().has_value());
  }
}

// A producer's exception reaches the consumer after the items made before it.
TEST(PrefetchQueue, ProducerErrorArrivesInOrder) {
  int next = 0;
  PrefetchQueue<int> queue(
      [&]() -> std::optional<int> {
        if (next == 3) throw std::runtime_error("bad frame 3");
        return next++;
      },
      2);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(queue.Next().value(), i);
  EXPECT_THROW(queue.Next(), std::runtime_error);
}

// Destroying the queue early stops the producer.
TEST(PrefetchQueue, StopsWhenDestroyedEarly) {
  int produced = 0;
  {
    PrefetchQueue<int> queue([&]() -> std::optional<int> { return produced++; }, 2);
    EXPECT_EQ(queue.Next().value(), 0);
  }
  EXPECT_LE(produced, 4);
}

}  // namespace
}  // namespace monotag
