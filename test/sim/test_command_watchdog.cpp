// CommandWatchdog (auv_docking/sim/command_watchdog.h): the simulator's thruster command timeout,
// on scripted commands and in the loop with the ODE simulator.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/sim/command_watchdog.h"
#include "auv_docking/sim/simulator.h"

namespace auv_docking {
namespace {

constexpr double kPeriod = 0.02;
constexpr double kTimeout = 0.1;

Vec8 surge(double f) {
  Vec8 c;
  c << f, f, -f, -f, 0, 0, 0, 0;
  return c;
}

TEST(CommandWatchdog, RejectsABadTimeout) {
  for (double bad : {0.0, -0.1, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(CommandWatchdog{bad}, std::invalid_argument) << bad;
  }
  EXPECT_DOUBLE_EQ(CommandWatchdog(0.1).timeout(), 0.1);
}

TEST(CommandWatchdog, ZeroThrustBeforeTheFirstCommand) {
  CommandWatchdog w(kTimeout);
  const CommandWatchdog::Output out = w.update(0.0);
  EXPECT_EQ(out.state, CommandWatchdog::State::kNoCommand);
  EXPECT_TRUE(out.thrust.isZero(0.0));
  EXPECT_TRUE(std::isinf(out.age));
  EXPECT_TRUE(std::isnan(w.newestStamp()));
  EXPECT_TRUE(w.endPeriod());
}

TEST(CommandWatchdog, AppliesTheCommandUntilItIsOlderThanTheTimeout) {
  CommandWatchdog w(kTimeout);
  std::string why;
  ASSERT_TRUE(w.accept(surge(10.0), 1.0, 1.0, &why)) << why;
  // Fresh up to an age of exactly the timeout (on a clock summed from 2 ms steps)...
  double t = 1.0;
  for (int k = 0; k < 50; ++k) {
    const CommandWatchdog::Output out = w.update(t);
    ASSERT_EQ(out.state, CommandWatchdog::State::kFresh) << "t = " << t;
    EXPECT_TRUE(out.thrust == surge(10.0));
    EXPECT_NEAR(out.age, t - 1.0, 1e-12);
    t += 0.002;
  }
  EXPECT_FALSE(w.endPeriod());
  // ... then zero on every thruster, with the age reported.
  const CommandWatchdog::Output old = w.update(1.0 + kTimeout + 0.002);
  EXPECT_EQ(old.state, CommandWatchdog::State::kTooOld);
  EXPECT_TRUE(old.thrust.isZero(0.0));
  EXPECT_NEAR(old.age, kTimeout + 0.002, 1e-12);
  EXPECT_TRUE(w.endPeriod());
  EXPECT_FALSE(w.endPeriod());  // the count restarts each period
  // A new command brings the thrust back.
  ASSERT_TRUE(w.accept(surge(-5.0), 1.2, 1.21, &why)) << why;
  EXPECT_TRUE(w.update(1.21).thrust == surge(-5.0));
  EXPECT_FALSE(w.endPeriod());
}

TEST(CommandWatchdog, TheAgeIsTheStampsNotTheReceipts) {
  // A command computed from a state 0.5 s old is stale the moment it arrives.
  CommandWatchdog w(kTimeout);
  std::string why;
  ASSERT_TRUE(w.accept(surge(10.0), 2.0, 2.5, &why)) << why;
  const CommandWatchdog::Output out = w.update(2.5);
  EXPECT_EQ(out.state, CommandWatchdog::State::kTooOld);
  EXPECT_NEAR(out.age, 0.5, 1e-12);
  EXPECT_TRUE(out.thrust.isZero(0.0));
  EXPECT_DOUBLE_EQ(w.newestStamp(), 2.0);
}

TEST(CommandWatchdog, ANonFiniteCommandNeverReachesThePlantNorRefreshesTheWatchdog) {
  CommandWatchdog w(kTimeout);
  std::string why;
  ASSERT_TRUE(w.accept(surge(10.0), 0.0, 0.0, &why));
  Vec8 bad = surge(10.0);
  bad(5) = std::numeric_limits<double>::quiet_NaN();
  for (int k = 1; k <= 10; ++k) {
    const double t = k * kPeriod;
    EXPECT_FALSE(w.accept(bad, t, t, &why));
    EXPECT_NE(why.find("thruster 6"), std::string::npos) << why;
    const CommandWatchdog::Output out = w.update(t);
    EXPECT_TRUE(out.thrust.allFinite());
    // The last valid command while it is fresh (5 periods), then zero.
    if (t <= kTimeout + 1e-9) {
      EXPECT_TRUE(out.thrust == surge(10.0)) << "t = " << t;
    } else {
      EXPECT_TRUE(out.thrust.isZero(0.0)) << "t = " << t;
      EXPECT_NEAR(out.age, t, 1e-12);
    }
  }
  bad(5) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(w.accept(bad, 0.2, 0.2, &why));
  EXPECT_DOUBLE_EQ(w.newestStamp(), 0.0);
}

TEST(CommandWatchdog, AStampAheadOfTheSimulatedTimeIsRejected) {
  // E.g. a wall-clock stamp against the simulated clock: it would never age.
  CommandWatchdog w(kTimeout);
  std::string why;
  ASSERT_TRUE(w.accept(surge(1.0), 3.0, 3.0, &why));
  EXPECT_FALSE(w.accept(surge(20.0), 1.7e9, 3.01, &why));
  EXPECT_NE(why.find("ahead of the simulated time"), std::string::npos) << why;
  EXPECT_FALSE(w.accept(surge(20.0), std::numeric_limits<double>::quiet_NaN(), 3.01, &why));
  EXPECT_TRUE(w.update(3.01).thrust == surge(1.0));
  EXPECT_TRUE(w.update(3.2).thrust.isZero(0.0));
  // A stamp equal to the present up to rounding (nanosecond stamps) is not "ahead".
  EXPECT_TRUE(w.accept(surge(2.0), 3.2 + 4e-10, 3.2, &why)) << why;
  EXPECT_TRUE(w.update(3.2).thrust == surge(2.0));
}

TEST(CommandWatchdog, ExpireZeroesAFreshCommandUntilTheNextOne) {
  // Lockstep: the wait for the answer of the period at t = 0.02 ran out.
  CommandWatchdog w(kTimeout);
  std::string why;
  ASSERT_TRUE(w.accept(surge(10.0), 0.0, 0.0, &why));
  w.update(0.0);
  EXPECT_FALSE(w.endPeriod());
  w.expire();
  const CommandWatchdog::Output out = w.update(kPeriod);
  EXPECT_EQ(out.state, CommandWatchdog::State::kExpired);
  EXPECT_TRUE(out.thrust.isZero(0.0));
  EXPECT_NEAR(out.age, kPeriod, 1e-12);
  EXPECT_TRUE(w.endPeriod());
  EXPECT_TRUE(w.update(2 * kPeriod).thrust.isZero(0.0));  // still, until a command arrives
  ASSERT_TRUE(w.accept(surge(3.0), 2 * kPeriod, 2 * kPeriod, &why));
  EXPECT_TRUE(w.update(2 * kPeriod).thrust == surge(3.0));
}

TEST(CommandWatchdog, StateNames) {
  EXPECT_STREQ(toString(CommandWatchdog::State::kFresh), "fresh");
  EXPECT_STREQ(toString(CommandWatchdog::State::kNoCommand), "no_command");
  EXPECT_STREQ(toString(CommandWatchdog::State::kTooOld), "too_old");
  EXPECT_STREQ(toString(CommandWatchdog::State::kExpired), "expired");
}

// In the loop: a controller surges the AUV for 1 s and then dies. With the watchdog between it
// and the ODE simulator the thrust is zero from the timeout on and the damping slows the AUV;
// without it the last command keeps driving the AUV (in a wide turn: the surge thrusters' yaw
// moments do not quite cancel in the allocation of config/bluerov2_heavy.yaml).
struct LoopResult {
  double speed_at_stop = 0.0;
  double speed_end = 0.0;
  /** Path length of the AUV after the stop [m]. */
  double path_after_stop = 0.0;
  int stale_periods = 0;
  double first_zero_t = -1.0;
};

LoopResult runControllerThatDies(bool watchdog) {
  const VehicleConfig cfg =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  Vec12 x0 = Vec12::Zero(), x_ds0 = Vec12::Zero();
  x0(2) = -2.0;
  x_ds0.head<3>() = Vec3(10.0, 10.0, -2.0);
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x_ds0);
  // With the watchdog off, the timeout never passes within the run.
  CommandWatchdog w(watchdog ? kTimeout : 1e6);
  LoopResult r;
  const int chunks = 10;
  std::string why;
  for (int k = 0; k < 150; ++k) {  // 3 s
    const double t = k * kPeriod;
    if (t < 1.0 - 1e-9) {
      EXPECT_TRUE(w.accept(surge(10.0), t, t, &why)) << why;
    }
    if (std::abs(t - 1.0) < 1e-9) r.speed_at_stop = sim.auvState().segment<3>(6).norm();
    for (int c = 0; c < chunks; ++c) {
      const CommandWatchdog::Output out = w.update(sim.time());
      if (out.stale() && r.first_zero_t < 0.0) r.first_zero_t = sim.time();
      sim.setThrustCommand(out.thrust);
      const Vec3 p0 = sim.auvState().head<3>();
      sim.advance(kPeriod / chunks);
      if (t > 1.0 - 1e-9) r.path_after_stop += (sim.auvState().head<3>() - p0).norm();
    }
    if (w.endPeriod()) ++r.stale_periods;
  }
  r.speed_end = sim.auvState().segment<3>(6).norm();
  return r;
}

TEST(CommandWatchdog, InTheLoopTheAuvCoastsToAStopAfterTheControllerDies) {
  const LoopResult on = runControllerThatDies(true);
  const LoopResult off = runControllerThatDies(false);
  // The last command was stamped 0.98 s: zero thrust after 1.08 s, at the first 2 ms chunk past it.
  EXPECT_NEAR(on.first_zero_t, 0.98 + kTimeout + 0.002, 1e-9);
  // Periods from 1.08 s (its last chunk is stale) to 3 s.
  EXPECT_EQ(on.stale_periods, 96);
  EXPECT_EQ(off.stale_periods, 0);
  EXPECT_LT(off.first_zero_t, 0.0);
  // Under way at the stop (the same history up to 1.08 s in both runs).
  EXPECT_GT(on.speed_at_stop, 0.5);
  EXPECT_NEAR(on.speed_at_stop, off.speed_at_stop, 1e-12);
  // With the watchdog the damping slows the AUV; without, the last command keeps it going.
  EXPECT_LT(on.speed_end, 0.3 * on.speed_at_stop);
  EXPECT_GT(off.speed_end, 3.0 * on.speed_end);
  EXPECT_GT(off.path_after_stop, 1.5 * on.path_after_stop);
}

}  // namespace
}  // namespace auv_docking
