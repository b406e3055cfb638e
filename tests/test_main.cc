// Shared GoogleTest main: every test starts from the same random state.
#include <gtest/gtest.h>

#include <cstdlib>

int main(int argc, char** argv) {
  std::srand(42);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
