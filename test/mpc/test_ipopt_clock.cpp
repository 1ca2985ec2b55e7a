// Ipopt 3.11's timing clock (ipopt_clock.h): opt-in (linking the library or configuring a
// controller changes no clock; setIpoptClock() does), libipopt's calls reach the interposed
// functions (counted during solves), the two clocks mean what they say in Ipopt's own
// statistics, and the choice changes no result of the controller.
#include <gtest/gtest.h>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <IpUtils.hpp>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include "auv_docking/loaders/mpc_settings_loader.h"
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

/** min (x - 1)², x in [-10, 10]; every objective evaluation sleeps `sleep_ms` (a stand-in for
 *  time in which the process uses no CPU). */
class SleepyNlp : public Ipopt::TNLP {
 public:
  explicit SleepyNlp(int sleep_ms) : sleep_ms_(sleep_ms) {}
  int evaluations = 0;
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = 1, m = 0, nnz_jac = 0, nnz_h = 1, style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index,
                       Ipopt::Number*, Ipopt::Number*) override {
    xl[0] = -10.0, xu[0] = 10.0;
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    x[0] = 5.0;
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    ++evaluations;
    f = (x[0] - 1.0) * (x[0] - 1.0);
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    g[0] = 2.0 * (x[0] - 1.0);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override {
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index*, Ipopt::Index*, Ipopt::Number*) override {
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* r, Ipopt::Index* c,
              Ipopt::Number* v) override {
    if (v == nullptr) {
      r[0] = c[0] = 0;
    } else {
      v[0] = 2.0 * obj_factor;
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    x_opt = x[0];
  }
  double x_opt = 0.0;

 private:
  int sleep_ms_;
};

struct SleepySolve {
  double ipopt_cpu_s = 0.0;  ///< Ipopt's own "CPU time" of the solve (its timing clock)
  double slept_s = 0.0;      ///< time the evaluations slept
  std::int64_t clock_calls = 0;  ///< calls that reached the interposed clock during the solve
  double x = 0.0;
};

SleepySolve solveSleepy() {
  Ipopt::SmartPtr<SleepyNlp> nlp = new SleepyNlp(10);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("linear_solver", "mumps");
  EXPECT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  const std::int64_t before = ipoptClockCalls();
  EXPECT_EQ(app->OptimizeTNLP(nlp), Ipopt::Solve_Succeeded);
  SleepySolve r;
  r.clock_calls = ipoptClockCalls() - before;
  r.ipopt_cpu_s = app->Statistics()->TotalCpuTime();
  r.slept_s = 0.010 * nlp->evaluations;
  r.x = nlp->x_opt;
  return r;
}

TEST(IpoptClock, OptInOnly) {
  // Nothing in this test binary turned the clock on before (tests that do turn it off again).
  EXPECT_EQ(ipoptClock(), IpoptClock::kIpopt);
  // Neither configuring a controller nor solving with it chooses a clock, whatever its settings.
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(3.0, 0.3, -2.2);
  x_auv(5) = M_PI;
  MpcController mpc(clockSettings("wall"), veh, veh);
  const std::int64_t before = ipoptClockCalls();
  const MpcResult r = mpc.step(0.0, x_auv, x_ds);
  EXPECT_FALSE(r.used_fallback) << toString(r.status);
  EXPECT_EQ(ipoptClock(), IpoptClock::kIpopt);
  // libipopt's timing calls still reach the interposed functions, which forward them to
  // libipopt's own: Ipopt times ~100 sections per iteration, each with CpuTime() and SysTime()
  // at start and end.
  EXPECT_GT(ipoptClockCalls() - before, 100);
  // The names of config/mpc.yaml solver.ipopt_clock.
  EXPECT_EQ(ipoptClockFromName("wall"), IpoptClock::kWall);
  EXPECT_EQ(ipoptClockFromName("process"), IpoptClock::kIpopt);
  EXPECT_THROW(ipoptClockFromName("tsc"), std::invalid_argument);
}

TEST(IpoptClock, IpoptsStatisticsFollowTheChosenClock) {
  // Ipopt's own default: CPU time of the process, so the evaluations' sleep is not in it.
  setIpoptClock(IpoptClock::kIpopt);
  const SleepySolve own = solveSleepy();
  EXPECT_NEAR(own.x, 1.0, 1e-6);
  EXPECT_GT(own.clock_calls, 0) << "libipopt's timing calls do not reach the interposed clock";
  EXPECT_LT(own.ipopt_cpu_s, 0.5 * own.slept_s)
      << "Ipopt counted " << own.ipopt_cpu_s << " s of CPU over " << own.slept_s << " s asleep";
  // Turned on: the same solve's statistics count elapsed time, the sleep included.
  setIpoptClock(IpoptClock::kWall);
  const SleepySolve wall = solveSleepy();
  setIpoptClock(IpoptClock::kIpopt);
  EXPECT_NEAR(wall.x, 1.0, 1e-6);
  EXPECT_GT(wall.clock_calls, 0);
  EXPECT_GE(wall.ipopt_cpu_s, wall.slept_s)
      << "Ipopt counted " << wall.ipopt_cpu_s << " s over " << wall.slept_s << " s asleep";
  // The wall clock's SysTime() is 0; Ipopt's own is the process's system time.
  setIpoptClock(IpoptClock::kWall);
  EXPECT_EQ(Ipopt::SysTime(), 0.0);
  setIpoptClock(IpoptClock::kIpopt);
  EXPECT_GE(Ipopt::SysTime(), 0.0);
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

  // Ipopt's own (process): CPU time. Asleep, it advances by much less than the time slept ...
  setIpoptClock(IpoptClock::kIpopt);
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
  setIpoptClock(IpoptClock::kIpopt);
}

TEST(IpoptClock, ChoiceChangesNoCommand) {
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(3.5, -0.4, -2.4);
  x_auv(5) = M_PI - 0.2;
  ModelPlant plant(veh, veh, x_auv, x_ds, 0.002);
  // The clock is process-wide: each step below runs under its controller's clock.
  MpcController wall(clockSettings("wall"), veh, veh);
  MpcController own(clockSettings("process"), veh, veh);
  for (int k = 0; k < 15; ++k) {
    setIpoptClock(IpoptClock::kWall);
    const MpcResult a = wall.step(plant.time(), plant.auvState(), plant.dsState());
    setIpoptClock(IpoptClock::kIpopt);
    const MpcResult b = own.step(plant.time(), plant.auvState(), plant.dsState());
    ASSERT_FALSE(a.used_fallback) << "step " << k << " " << toString(a.status);
    EXPECT_EQ(a.iterations, b.iterations) << "step " << k;
    EXPECT_EQ((a.command - b.command).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
    plant.advance(0.02, a.command, Vec6::Zero());
  }
  setIpoptClock(IpoptClock::kIpopt);
}

}  // namespace
}  // namespace auv_docking
