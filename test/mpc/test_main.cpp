#include <gtest/gtest.h>

// Weak, so that another test file of test_mpc may define its own main without a clash.
__attribute__((weak)) int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
