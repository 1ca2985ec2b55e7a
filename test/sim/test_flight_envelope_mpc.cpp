// The flight envelope in closed loop (docs/ocp.md#attitude-envelope, #delay-compensation,
// #compute-pressure): MpcController with config/mpc.yaml on the ODE plant, measured on the
// simulator's true states.
//  - The lateral campaign run that rolled the AUV over (seed 116 of scripts/montecarlo: its start,
//    odometry noise and 50 ms delay) stays within the envelope with it, and rolls past 30° without.
//  - Under a 150 ms odometry delay, delay compensation docks sooner than the same run without it.
//  - Under forced compute pressure (an iteration limit that stops nearly every solve), the
//    vehicle stays within the envelope, the fallback counters are what the controller did, and no
//    command is taken from a plan older than degradation.max_plan_age.
//  - Under the same pressure, a lateral run that pitches past the envelope is flown back by the
//    attitude recovery, and pitches further without it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/mpc/scenario.h"
#include "auv_docking/mpc/stabilising_law.h"
#include "auv_docking/sim/closed_loop.h"
#include "auv_docking/sim/closed_loop_mpc.h"

namespace auv_docking {
namespace {

const std::string kRoot = AUV_DOCKING_SOURCE_DIR;
constexpr double kDeg = M_PI / 180.0;

/** An MpcController that keeps every period's result (what the controller did). */
class RecordingController : public EpisodeController {
 public:
  RecordingController(const MpcSettings& s, const VehicleConfig& v) : mpc_(s, v, v) {}
  ControlOutput control(double t, const Vec12& x_auv, const Vec12& x_ds) override {
    return controlAt(t, t, x_auv, x_ds, Vec8::Zero());
  }
  ControlOutput controlAt(double t_control, double t, const Vec12& x_auv, const Vec12& x_ds,
                          const Vec8& thrust) override {
    results.push_back(mpc_.step(MpcInput::withFeedback(t, t_control, x_auv, x_ds, thrust)));
    const MpcResult& r = results.back();
    ControlOutput out;
    out.command = r.command;
    out.iterations = r.iterations;
    out.solver_failed = !(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable);
    out.used_fallback = r.used_fallback;
    out.budget_hit = r.status == SolveStatus::kBudgetHit;
    out.degraded = r.degraded();
    out.recovery = r.recovery();
    return out;
  }
  std::vector<MpcResult> results;

 private:
  MpcController mpc_;
};

struct EnvelopeRun {
  VehicleConfig vehicle;
  MpcSettings mpc;
  EpisodeResult result;
  std::vector<MpcResult> periods;
};

/** The campaign's MPC (scripts/montecarlo): config/mpc.yaml, ph 25, ch 15, both FOVs, soft,
 *  disturbance-aware prediction, no wall-clock budget (max_iter bounds each solve). */
MpcSettings campaignMpc() {
  MpcSettings m = loadMpcSettings(kRoot + "/config/mpc.yaml");
  m.horizon = 25;
  m.control_horizon = 15;
  m.dt = 0.02;
  m.ds_fov = m.auv_fov = m.soft = m.predict = true;
  m.predictor.type = PredictorType::kDisturbanceAware;
  m.time_budget_ms = 0.0;
  return m;
}

/** One run of a scenario file from x_auv0 with the campaign's odometry noise (seeded) and the
 *  given delay. */
EnvelopeRun runScenario(const std::string& scenario, const MpcSettings& mpc, const Vec12* x_auv0,
                double delay, unsigned noise_seed) {
  EnvelopeRun run;
  run.vehicle = loadVehicleConfig(kRoot + "/config/bluerov2_heavy.yaml");
  run.mpc = mpc;
  const ScenarioConfig sc = loadScenario(kRoot + "/config/scenarios/" + scenario + ".yaml");
  EpisodeSettings es;
  es.control_period = mpc.dt;
  es.odometry_period = 0.01;
  es.timeout = 20.0;
  es.settle_window = 1.0;
  es.noise.position_sigma = 0.01;
  es.noise.attitude_sigma = 0.5 * kDeg;
  es.noise.linear_velocity_sigma = 0.01;
  es.noise.angular_velocity_sigma = 0.5 * kDeg;
  es.noise.delay = delay;
  es.noise.seed = noise_seed;
  es.sim.plant_mismatch = sc.plant;
  es.sim.physical_docking = sc.physical_docking;
  RecordingController controller(mpc, run.vehicle);
  run.result = runEpisode(es, run.vehicle, run.vehicle, x_auv0 ? *x_auv0 : sc.x_auv0, sc.x_ds0,
                          sc.disturbance, controller);
  run.periods = std::move(controller.results);
  return run;
}

/** The start of lateral seed 116 of scripts/montecarlo (its replay prints it). */
Vec12 lateralSeed116Start() {
  Vec12 x = Vec12::Zero();
  x.segment<3>(idx::kPos) = Vec3(3.768001704395394, -2.757580723707157, -2.3542022535947766);
  x(idx::kAtt + 2) = wrapAngle(M_PI - 0.19852074849580031);  // the docked yaw π, offset −11.4°
  return x;
}

/** The start of lateral seed 3 of scripts/montecarlo (its replay prints it). */
Vec12 lateralSeed3Start() {
  Vec12 x = Vec12::Zero();
  x.segment<3>(idx::kPos) = Vec3(3.530283702767345, 1.6359645672659908, -2.5414091227890614);
  x(idx::kAtt + 2) = wrapAngle(M_PI - 0.01947605411786565);  // the docked yaw π, offset −1.1°
  return x;
}

double peakAttitudeDeg(const EpisodeResult& r) {
  return std::max(r.metrics.peak_roll, r.metrics.peak_pitch) / kDeg;
}

TEST(FlightEnvelopeMpc, TheLateralRunThatRolledOverStaysWithinTheEnvelope) {
  const Vec12 start = lateralSeed116Start();
  MpcSettings mpc = campaignMpc();
  ASSERT_TRUE(mpc.attitude.enabled);
  const EnvelopeRun on = runScenario("lateral", mpc, &start, 0.05, 116);
  EXPECT_TRUE(on.result.contact.latched) << on.result.end_reason;
  EXPECT_LE(peakAttitudeDeg(on.result), 20.0);
  EXPECT_LE(on.result.metrics.fov_exit_share_auv_camera, 0.05);
  EXPECT_EQ(on.result.nan_commands, 0);

  mpc.attitude.enabled = false;
  const EnvelopeRun off = runScenario("lateral", mpc, &start, 0.05, 116);
  EXPECT_GT(peakAttitudeDeg(off.result), 30.0) << "the run no longer rolls without the envelope";
}

TEST(FlightEnvelopeMpc, DelayCompensationDocksSoonerUnderA150msDelay) {
  MpcSettings mpc = campaignMpc();
  ASSERT_TRUE(mpc.delay_compensation.enabled);
  const EnvelopeRun on = runScenario("vertical", mpc, nullptr, 0.15, 7);
  mpc.delay_compensation.enabled = false;
  const EnvelopeRun off = runScenario("vertical", mpc, nullptr, 0.15, 7);
  ASSERT_TRUE(on.result.contact.latched) << on.result.end_reason;
  EXPECT_LE(peakAttitudeDeg(on.result), 20.0);
  // Compensated, each solve starts from the state the command acts on: the MPC predicted it
  // over the 150 ms.
  for (std::size_t k = 10; k < on.periods.size(); ++k) {
    ASSERT_NEAR(on.periods[k].compensated_delay, 0.15, 1e-9) << "period " << k;
  }
  for (const MpcResult& r : off.periods) ASSERT_EQ(r.compensated_delay, 0.0);
  // Without it the same run docks later, or not at all.
  const double t_on = on.result.contact.latch_time;
  const double t_off = off.result.contact.latched ? off.result.contact.latch_time : 1e9;
  EXPECT_LT(t_on + 0.2, t_off) << "compensated " << t_on << " s, uncompensated " << t_off << " s";
}

TEST(FlightEnvelopeMpc, UnderComputePressureTheVehicleStaysLevelAndPlansAgeOut) {
  MpcSettings mpc = campaignMpc();
  mpc.max_iter = 2;  // stops nearly every solve: compute pressure, deterministic
  const EnvelopeRun run = runScenario("lateral", mpc, nullptr, 0.05, 3);
  const EpisodeResult& r = run.result;
  ASSERT_EQ(run.periods.size(), static_cast<std::size_t>(r.periods));
  // Safety on the true plant.
  EXPECT_LE(peakAttitudeDeg(r), 20.0);
  EXPECT_EQ(r.nan_commands, 0);
  EXPECT_EQ(r.end_reason == "non_finite_state", false);
  // The counters are what the controller did.
  int fallbacks = 0, budget_hits = 0, degraded = 0, chain = 0, longest = 0;
  for (const MpcResult& p : run.periods) {
    fallbacks += p.used_fallback;
    budget_hits += p.status == SolveStatus::kBudgetHit;
    degraded += p.degraded();
    chain = p.used_fallback ? chain + 1 : 0;
    longest = std::max(longest, chain);
    EXPECT_EQ(p.fallback_chain, chain);
  }
  EXPECT_GT(budget_hits, r.periods / 2) << "the iteration limit did not saturate the solver";
  EXPECT_GT(fallbacks, 0);
  EXPECT_EQ(r.fallbacks, fallbacks);
  EXPECT_EQ(r.budget_hits, budget_hits);
  EXPECT_EQ(r.degraded_periods, degraded);
  EXPECT_EQ(r.longest_fallback_chain, longest);
  // No input from a plan older than max_plan_age (< ch): a plan's input k periods after its
  // solve is its column k; past the age the stabilising law commands.
  const int max_age = mpc.degradation.max_plan_age;
  ASSERT_LT(max_age, mpc.control_horizon);
  int age = -1;  // periods since the last usable solve (−1: none yet)
  const MpcResult* plan = nullptr;
  int plan_steps = 0, law_steps = 0;
  for (const MpcResult& p : run.periods) {
    if (p.recovery()) {  // the attitude recovery overrides whatever the solver gave
      if (!p.used_fallback) {
        age = 0;
        plan = &p;
      } else if (age >= 0) {
        ++age;
      }
      continue;
    }
    if (!p.used_fallback) {
      EXPECT_EQ(p.command_source, CommandSource::kSolution);
      plan = &p;
      age = 0;
      continue;
    }
    if (age >= 0) ++age;
    if (plan != nullptr && age <= max_age) {
      ASSERT_EQ(p.command_source, CommandSource::kPlan) << "age " << age;
      EXPECT_EQ(p.command, plan->planned_u.col(age)) << "age " << age;
      ++plan_steps;
    } else {
      ASSERT_EQ(p.command_source, CommandSource::kStabilising) << "age " << age;
      EXPECT_TRUE(p.degraded());
      ++law_steps;
    }
  }
  EXPECT_GT(plan_steps, 0);
  EXPECT_GT(law_steps, 0) << "no chain of fallbacks outlived its plan";
}

TEST(FlightEnvelopeMpc, UnderComputePressureTheAttitudeRecoveryFliesTheVehicleBack) {
  // One iteration per solve: interrupted iterates are flown and tip the AUV past the envelope.
  MpcSettings mpc = campaignMpc();
  mpc.max_iter = 1;
  // The start below was found with the held inputs as tied copies. A solve stopped after one
  // iteration flies an iterate that depends on the NLP's layout (the copies' equality rows and
  // their multipliers move it), and with the inputs eliminated this run stays level.
  mpc.held_input_copies = true;
  ASSERT_TRUE(mpc.attitude.enabled && mpc.attitude.recovery);
  const double bound_deg = std::max(mpc.attitude.max_roll, mpc.attitude.max_pitch) / kDeg;
  const double enter_deg = bound_deg + mpc.attitude.recovery_margin / kDeg;
  // A start whose interrupted iterates tip the AUV past the envelope: from the default start
  // the run stays level at the current defaults.
  const Vec12 start = lateralSeed3Start();
  const unsigned noise_seed = 6;
  const EnvelopeRun on = runScenario("lateral", mpc, &start, 0.05, noise_seed);
  int recovery = 0;
  for (const MpcResult& p : on.periods) recovery += p.recovery();
  EXPECT_GT(recovery, 0) << "the run no longer leaves the envelope: pick another";
  EXPECT_EQ(on.result.recovery_periods, recovery);
  EXPECT_EQ(on.result.nan_commands, 0);
  // The state is caught at bound + margin; what it overshoots by is the vehicle's response.
  EXPECT_LE(peakAttitudeDeg(on.result), enter_deg + 2.0);

  mpc.attitude.recovery = false;
  const EnvelopeRun off = runScenario("lateral", mpc, &start, 0.05, noise_seed);
  EXPECT_EQ(off.result.recovery_periods, 0);
  EXPECT_GT(peakAttitudeDeg(off.result), peakAttitudeDeg(on.result) + 10.0)
      << "without the recovery the run stays as level: the test shows nothing";
  std::printf("[ info     ] peak attitude with recovery %.1f deg (%d periods), without %.1f deg\n",
              peakAttitudeDeg(on.result), recovery, peakAttitudeDeg(off.result));
}

TEST(StabilisingLaw, LevelsAndBrakesWithinTheThrustBounds) {
  const VehicleConfig v = loadVehicleConfig(kRoot + "/config/bluerov2_heavy.yaml");
  const MpcSettings s = loadMpcSettings(kRoot + "/config/mpc.yaml");
  const StabilisingLaw law(s.degradation, v.params);
  Vec12 x = Vec12::Zero();
  x(idx::kAtt) = 0.4;        // rolled right
  x(idx::kAtt + 1) = -0.3;   // pitched down
  x(idx::kLin) = 0.5;        // surging
  x(idx::kAng + 2) = 0.2;    // yawing
  const Vec8 u = law.thrust(x, Vec6::Zero());
  ASSERT_TRUE(u.allFinite());
  EXPECT_LE(u.maxCoeff(), v.params.thrust_max + 1e-12);
  EXPECT_GE(u.minCoeff(), v.params.thrust_min - 1e-12);
  const Vec6 tau = v.params.tcm * u;  // the wrench the thrusters make
  EXPECT_LT(tau(0), 0.0);  // brakes the surge
  EXPECT_LT(tau(3), 0.0);  // rolls back
  EXPECT_GT(tau(4), 0.0);  // pitches back
  EXPECT_LT(tau(5), 0.0);  // damps the yaw rate
  // Within the bounds the thrusters make the wrench asked for, in its direction when saturated.
  const Vec6 want = law.wrench(x, Vec6::Zero());
  EXPECT_LT((tau.normalized() - want.normalized()).norm(), 1e-9);
  // The unmodelled wrench estimate is cancelled; a non-finite state gives zero thrust.
  Vec12 level = Vec12::Zero();
  Vec6 tau_hat = Vec6::Zero();
  tau_hat(2) = 5.0;
  EXPECT_NEAR((v.params.tcm * law.thrust(level, tau_hat))(2), -5.0, 1e-9);
  level(0) = std::nan("");
  EXPECT_EQ(law.thrust(level, tau_hat), Vec8::Zero());
}

}  // namespace
}  // namespace auv_docking
