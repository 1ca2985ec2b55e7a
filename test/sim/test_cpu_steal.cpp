// cpu_steal.h: the hypervisor's steal time from /proc/stat.
#include <gtest/gtest.h>

#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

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

/** The aggregate line of /proc/stat, read here independently of cpu_steal.cpp: its values in
 *  ticks (proc(5): user nice system idle iowait irq softirq steal ...). */
std::vector<long long> procStatCpu() {
  std::ifstream f("/proc/stat");
  std::string name;
  f >> name;
  std::vector<long long> v;
  long long x = 0;
  while (v.size() < 8 && f >> x) v.push_back(x);
  return name == "cpu" ? v : std::vector<long long>();
}

double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

TEST(CpuSteal, ReadsTheKernelsStealColumnInSeconds) {
  const double tick = 1.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
  const std::vector<long long> before = procStatCpu();
  const double steal = cpuStealSeconds();
  const std::vector<long long> after = procStatCpu();
  if (std::isnan(steal) || before.size() < 8 || after.size() < 8) {
    GTEST_SKIP() << "/proc/stat has no steal column here";
  }
  // Between the kernel's steal column just before and just after, in seconds: a wrong column,
  // a per-CPU line or a wrong tick length would land elsewhere (the other columns differ).
  EXPECT_GE(steal, before[7] * tick - 1e-9);
  EXPECT_LE(steal, after[7] * tick + 1e-9);
  EXPECT_NEAR(std::remainder(steal / tick, 1.0), 0.0, 1e-6) << "not a whole number of ticks";
}

TEST(CpuSteal, StealAndTheOtherColumnsAddUpToTheMachinesTime) {
  // Every tick of every CPU goes to exactly one column: over an interval, the steal read by
  // cpuStealSeconds() and the other seven columns add up to (CPUs x wall time). The tolerance
  // covers the tick granularity (one tick per CPU at each end) and the guest's accounting lag;
  // it is far below what a wrong column or a wrong unit would add or remove.
  const double tick = 1.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
  const double cpus = static_cast<double>(sysconf(_SC_NPROCESSORS_ONLN));
  const double window = 0.4;  // [s] per phase: a busy loop, then a sleep
  for (const bool busy : {true, false}) {
    const std::vector<long long> a = procStatCpu();
    const double steal_a = cpuStealSeconds(), wall_a = wallSeconds(), cpu_a = processCpuSeconds();
    if (std::isnan(steal_a) || a.size() < 8) GTEST_SKIP() << "/proc/stat has no steal column here";
    if (busy) {
      volatile double sink = 0.0;
      while (wallSeconds() - wall_a < window) sink = sink + 1.0;
    } else {
      std::this_thread::sleep_for(std::chrono::duration<double>(window));
    }
    const std::vector<long long> b = procStatCpu();
    const double steal_b = cpuStealSeconds(), wall_b = wallSeconds(), cpu_b = processCpuSeconds();
    ASSERT_EQ(b.size(), 8u);
    const double wall = wall_b - wall_a, cpu = cpu_b - cpu_a, steal = steal_b - steal_a;
    double others = 0.0;
    for (int i = 0; i < 7; ++i) others += (b[i] - a[i]) * tick;
    const double slack = 0.1 * cpus * wall + 4.0 * cpus * tick;
    SCOPED_TRACE(busy ? "busy loop" : "sleep");
    EXPECT_GE(steal, 0.0);
    EXPECT_LE(steal, cpus * wall + slack);
    EXPECT_NEAR(steal + others, cpus * wall, slack);
    if (busy) {
      // The loop ran; on a machine busy with other processes it shares the CPUs with them, so
      // its share of the wall time is theirs to decide (a twentieth leaves room for forty
      // runnable threads on two CPUs). The kernel books its time as user or system time, not as
      // steal.
      EXPECT_GT(cpu, 0.05 * wall);
      EXPECT_GE((b[0] - a[0] + b[1] - a[1] + b[2] - a[2]) * tick, cpu - 2.0 * cpus * tick);
    } else {
      // A sleeping thread consumes almost nothing.
      EXPECT_LT(cpu, 0.05 * wall);
    }
  }
}

}  // namespace
}  // namespace auv_docking
