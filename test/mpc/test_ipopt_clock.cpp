// Ipopt 3.11's timing clock (ipopt_clock.h): libipopt's calls reach our definitions, the two
// clocks mean what they say, and the choice changes no result of the controller.
#include <gtest/gtest.h>

#include <IpUtils.hpp>

#include <chrono>
#include <string>
#include <thread>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/mpc/ipopt_clock.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {
namespace {

MpcSettings clockSettings(const std::string& clock) {
  MpcSettings s = loadMpcSettings(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml");
  s.ipopt_clock = clock;
  s.time_budget_ms = 0.0;  // the loop must not depend on the machine's speed
  s.ds_fov = s.auv_fov = true;
  return s;
}

TEST(IpoptClock, LibipoptCallsReachOurTimer) {
  ASSERT_TRUE(ipoptClockInterposed())
      << "Ipopt::CpuTime resolves outside libauv_docking_mpc: is libipopt linked before it?";
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(3.0, 0.3, -2.2);
  x_auv(5) = M_PI;
  ModelPlant plant(veh, veh, x_auv, x_ds, 0.002);
  MpcController mpc(clockSettings("wall"), veh, veh);
  EXPECT_EQ(ipoptClock(), IpoptClock::kWall);
  const std::int64_t before = ipoptClockCalls();
  const MpcResult r = mpc.step(plant.time(), plant.auvState(), plant.dsState());
  EXPECT_FALSE(r.used_fallback) << toString(r.status);
  // Ipopt times ~100 sections per iteration, each with CpuTime() and SysTime() at start and end.
  EXPECT_GT(ipoptClockCalls() - before, 100);
}

TEST(IpoptClock, WallCountsElapsedTimeProcessCountsCpuTime) {
  // Behaviour, not speed: each clock is compared with an independent measurement of the same
  // interval, so a slow or loaded machine changes the numbers but not the outcome.
  using namespace std::chrono_literals;
  using Steady = std::chrono::steady_clock;
  auto seconds = [](Steady::duration d) { return std::chrono::duration<double>(d).count(); };

  // Wall: CLOCK_MONOTONIC, the clock of steady_clock. It counts a sleep, and its interval lies
  // within the steady_clock interval around it.
  setIpoptClock(IpoptClock::kWall);
  Steady::time_point s0 = Steady::now();
  double t0 = Ipopt::CpuTime();
  std::this_thread::sleep_for(30ms);
  const double wall = Ipopt::CpuTime() - t0;
  const double wall_around = seconds(Steady::now() - s0);
  EXPECT_GE(wall, 0.030 - 1e-6);
  EXPECT_LE(wall, wall_around + 1e-6);
  EXPECT_EQ(Ipopt::SysTime(), 0.0);

  // Process: CPU time. Asleep, it advances by much less than the time slept ...
  setIpoptClock(IpoptClock::kProcess);
  s0 = Steady::now();
  t0 = Ipopt::CpuTime();
  std::this_thread::sleep_for(30ms);
  const double asleep = Ipopt::CpuTime() - t0;
  const double slept = seconds(Steady::now() - s0);
  EXPECT_GE(asleep, 0.0);
  EXPECT_LT(asleep, 0.5 * slept);
  EXPECT_GE(Ipopt::SysTime(), 0.0);
  // ... and computing, it advances: a busy loop reaches 20 ms of CPU time (however long that
  // takes in wall time; the 60 s guard only keeps a broken clock from hanging the test).
  t0 = Ipopt::CpuTime();
  s0 = Steady::now();
  volatile double sink = 0.0;
  while (Ipopt::CpuTime() - t0 < 0.020 && Steady::now() - s0 < 60s) {
    for (int i = 0; i < 1000; ++i) sink = sink + 1e-9 * i;
  }
  EXPECT_GE(Ipopt::CpuTime() - t0, 0.020);
  setIpoptClock(IpoptClock::kWall);
}

TEST(IpoptClock, ChoiceChangesNoCommand) {
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(3.5, -0.4, -2.4);
  x_auv(5) = M_PI - 0.2;
  ModelPlant plant(veh, veh, x_auv, x_ds, 0.002);
  // The clock is process-wide and set when a controller is configured: each step below runs
  // under its controller's clock.
  MpcController wall(clockSettings("wall"), veh, veh);
  MpcController process(clockSettings("process"), veh, veh);
  for (int k = 0; k < 15; ++k) {
    setIpoptClock(IpoptClock::kWall);
    const MpcResult a = wall.step(plant.time(), plant.auvState(), plant.dsState());
    setIpoptClock(IpoptClock::kProcess);
    const MpcResult b = process.step(plant.time(), plant.auvState(), plant.dsState());
    ASSERT_FALSE(a.used_fallback) << "step " << k << " " << toString(a.status);
    EXPECT_EQ(a.iterations, b.iterations) << "step " << k;
    EXPECT_EQ((a.command - b.command).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
    plant.advance(0.02, a.command, Vec6::Zero());
  }
  setIpoptClock(IpoptClock::kWall);
}

}  // namespace
}  // namespace auv_docking
