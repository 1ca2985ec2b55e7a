// cpu_steal.h: the hypervisor's steal time from /proc/stat.
#include <gtest/gtest.h>

#include <cmath>

#include "auv_docking/sim/cpu_steal.h"

namespace auv_docking {
namespace {

TEST(CpuSteal, ParsesTheAggregateLine) {
  const std::string text =
      "cpu  2756585 7359 215918 2354588 4220 0 5708 45718 0 0\n"
      "cpu0 1378292 3679 107959 1177294 2110 0 2854 22859 0 0\n"
      "intr 123 4 5\n";
  EXPECT_DOUBLE_EQ(parseProcStatSteal(text, 100.0), 457.18);
}

TEST(CpuSteal, MissingOrMalformedIsNaN) {
  EXPECT_TRUE(std::isnan(parseProcStatSteal("", 100.0)));
  EXPECT_TRUE(std::isnan(parseProcStatSteal("cpu0 1 2 3 4 5 6 7 8\n", 100.0)));  // no aggregate
  EXPECT_TRUE(std::isnan(parseProcStatSteal("cpu 1 2 3 4 5 6 7\n", 100.0)));     // no steal column
  EXPECT_TRUE(std::isnan(parseProcStatSteal("cpu 1 2 3 4 5 6 7 x\n", 100.0)));
  EXPECT_TRUE(std::isnan(parseProcStatSteal("cpu 1 2 3 4 5 6 7 8\n", 0.0)));
}

TEST(CpuSteal, ThisMachineReportsAFiniteNonDecreasingValue) {
  const double a = cpuStealSeconds();
  if (std::isnan(a)) GTEST_SKIP() << "/proc/stat has no steal column here";
  EXPECT_GE(a, 0.0);
  EXPECT_GE(cpuStealSeconds(), a);
}

}  // namespace
}  // namespace auv_docking
