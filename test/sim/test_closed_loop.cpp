// runEpisode (sim/closed_loop.h): the in-process closed-loop episode runner of the evaluation grid
// and the Monte Carlo campaign. A PD law allocated with the TCM pseudo-inverse stands in for the
// MPC (test_physical_docking_mpc.cpp runs the MPC itself), so that every test asserts a property
// of the runner itself: the docking criterion and time, the settle-window RMS, the odometry delay FIFO,
// the noise statistics, the safety counters, the disturbance applied to the DS, bad settings.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/sim/closed_loop.h"

using namespace auv_docking;

namespace {

Vec12 state(const Vec3& p, double yaw) {
  Vec12 x = Vec12::Zero();
  x.segment<3>(idx::kPos) = p;
  x(idx::kAtt + 2) = yaw;
  return x;
}

/** Default start (docs/scenarios.md#start-states): DS at rest at (0, 0, −2), yaw 0; AUV at
 *  (3.5, 0.4, −2.3), yaw π. */
const Vec12 kDs0 = state(Vec3(0.0, 0.0, -2.0), 0.0);
const Vec12 kAuv0 = state(Vec3(3.5, 0.4, -2.3), M_PI);

/** PD on the docked-pose error in the body frame, τ = Kp e − Kd ν, f = T⁺ τ clamped. */
class PdController : public EpisodeController {
 public:
  explicit PdController(const VehicleConfig& v)
      : v_(v), tcm_pinv_(v.params.tcm.completeOrthogonalDecomposition().pseudoInverse()) {}
  ControlOutput control(double, const Vec12& x, const Vec12& x_ds) override {
    const Vec12 dp = dockedPoseState(x_ds, v_.docking.dockedPoseInDs());
    const Mat3 R = rotation(x.segment<3>(idx::kAtt));
    Vec6 e;
    e.head<3>() = R.transpose() * (dp.segment<3>(idx::kPos) - x.segment<3>(idx::kPos));
    for (int a = 0; a < 3; ++a) e(3 + a) = wrapAngle(dp(idx::kAtt + a) - x(idx::kAtt + a));
    Vec6 kp, kd;
    kp << 20, 20, 20, 2, 2, 2;
    kd << 30, 30, 30, 1.5, 1.5, 1.5;
    const Vec6 nu = x.segment<6>(idx::kLin);
    const Vec6 tau = kp.cwiseProduct(e) - kd.cwiseProduct(nu);
    Vec8 f = tcm_pinv_ * tau;
    f = f.cwiseMax(v_.params.thrust_min).cwiseMin(v_.params.thrust_max);
    ControlOutput out;
    out.command = f;
    return out;
  }

 private:
  VehicleConfig v_;
  Eigen::Matrix<double, 8, 6> tcm_pinv_;
};

/** A controller defined by a lambda; records what it was given. */
class FnController : public EpisodeController {
 public:
  using Fn = std::function<ControlOutput(double, const Vec12&, const Vec12&)>;
  explicit FnController(Fn fn) : fn_(std::move(fn)) {}
  ControlOutput control(double t, const Vec12& x, const Vec12& x_ds) override {
    calls.push_back({t, x, x_ds});
    return fn_(t, x, x_ds);
  }
  struct Call {
    double t;
    Vec12 x_auv, x_ds;
  };
  std::vector<Call> calls;

 private:
  Fn fn_;
};

ControlOutput zeroThrust(double, const Vec12&, const Vec12&) { return ControlOutput{}; }

EpisodeSettings quickSettings() {
  EpisodeSettings s;
  s.control_period = 0.02;
  s.odometry_period = 0.01;
  s.timeout = 20.0;
  s.settle_window = 1.0;
  s.sim.step = 0.002;
  return s;
}

}  // namespace

TEST(ClosedLoop, PdControllerDocksAndTheDockingTimeIsTheFirstSampleWithinTolerance) {
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.record_trajectory = true;
  PdController pd(v);
  const EpisodeResult r = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, pd);
  ASSERT_TRUE(r.metrics.docked) << r.end_reason;
  EXPECT_EQ(r.end_reason, "settled");
  // The run is deterministic (no noise, a fixed PD law, a fixed step): its docking time changes
  // only when the plant, the PD law, the docking criterion or the sampling change. The band is
  // five odometry periods either side, room for floating-point differences between compilers
  // and math libraries to move the 4 cm crossing by a few samples; a wrong gain, a sign, a
  // missing damping term or a thrust applied a period late moves it further.
  EXPECT_NEAR(r.metrics.docking_time, 6.01, 5 * s.odometry_period);
  // The first trajectory sample that meets the 4 cm criterion is the docking time.
  double first = -1.0;
  for (const EpisodeSample& smp : r.trajectory) {
    if (isDocked(smp.x_auv, smp.x_ds, v.docking)) {
      first = smp.t;
      break;
    }
  }
  EXPECT_NEAR(first, r.metrics.docking_time, 1e-9);
  EXPECT_TRUE((r.metrics.at_docking.connector_error.array() < 0.04).all());
  EXPECT_GT(r.metrics.at_docking.connector_error.maxCoeff(), 0.02);  // it was just crossing in
  // The episode ends one settle window after docking.
  EXPECT_NEAR(r.end_time, r.metrics.docking_time + s.settle_window, 1e-9);
  // Settle RMS recomputed from the trajectory.
  double sq_p = 0.0, sq_a = 0.0;
  int n = 0;
  for (const EpisodeSample& smp : r.trajectory) {
    if (smp.t < r.metrics.docking_time - 1e-9) continue;
    sq_p += connectorError(smp.x_auv, smp.x_ds, v.docking).squaredNorm();
    const double a = dockingMetrics(smp.x_auv, smp.x_ds, v.docking).attitude_error;
    sq_a += a * a;
    ++n;
  }
  EXPECT_EQ(n, 101);  // 1 s at 10 ms, both ends included
  EXPECT_NEAR(r.metrics.settle_position_rms, std::sqrt(sq_p / n), 1e-12);
  EXPECT_NEAR(r.metrics.settle_attitude_rms, std::sqrt(sq_a / n), 1e-12);
  EXPECT_LT(r.metrics.settle_position_rms, 0.04);
  EXPECT_GT(r.metrics.settle_docked_fraction, 0.9);  // the PD keeps converging
  EXPECT_EQ(r.thrust_bound_violations, 0);
  EXPECT_EQ(r.nan_commands, 0);
  EXPECT_EQ(r.periods, static_cast<int>(r.solve_ms.size()));
  EXPECT_EQ(r.periods, static_cast<int>(r.call_cpu_ms.size()));
}

TEST(ClosedLoop, FiguresAreTheTrackersOverTheOdometrySamples) {
  // The episode's docking, settle and co-visibility figures are DockingMetricsTracker's over the
  // ground truth at every odometry sample: replaying the recorded trajectory through a fresh
  // tracker gives the same figures (one definition for every runner).
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.record_trajectory = true;
  // Start turned 50° away from the DS (outside the AUV camera) and offset sideways: the PD
  // turns back, so there are AUV-camera exits, attitude motion, and then a docking.
  Vec12 x0 = state(Vec3(3.0, 1.2, -2.0), M_PI - 50.0 * M_PI / 180.0);
  PdController pd(v);
  const EpisodeResult r = runEpisode(s, v, v, x0, kDs0, DisturbanceSettings{}, pd);
  ASSERT_TRUE(r.metrics.docked) << r.end_reason;
  DockingMetricsTracker replay(v.docking, v.camera, v.camera, s.settle_window);
  for (const EpisodeSample& smp : r.trajectory) replay.add(smp.t, smp.x_auv, smp.x_ds);
  const RunMetrics& m = replay.metrics();
  EXPECT_TRUE(replay.settled());
  EXPECT_DOUBLE_EQ(r.metrics.docking_time, m.docking_time);
  EXPECT_EQ(r.metrics.pre_docking_samples, m.pre_docking_samples);
  EXPECT_EQ(r.metrics.pre_docking_samples, std::lround(m.docking_time / s.odometry_period));
  EXPECT_GT(r.metrics.fov_exit_samples_auv_camera, 0);
  EXPECT_EQ(r.metrics.fov_exit_samples_auv_camera, m.fov_exit_samples_auv_camera);
  EXPECT_EQ(r.metrics.fov_exit_samples_ds_camera, m.fov_exit_samples_ds_camera);
  EXPECT_DOUBLE_EQ(r.metrics.fov_exit_share_auv_camera, m.fov_exit_share_auv_camera);
  EXPECT_DOUBLE_EQ(r.metrics.fov_worst_excess_auv_camera, m.fov_worst_excess_auv_camera);
  EXPECT_GT(r.metrics.fov_worst_excess_auv_camera, 0.0);
  EXPECT_DOUBLE_EQ(r.metrics.peak_roll, m.peak_roll);
  EXPECT_DOUBLE_EQ(r.metrics.peak_pitch, m.peak_pitch);
  EXPECT_DOUBLE_EQ(r.metrics.settle_position_rms, m.settle_position_rms);
  EXPECT_DOUBLE_EQ(r.metrics.settle_docked_fraction, m.settle_docked_fraction);
}

TEST(ClosedLoop, PlantMismatchChangesThePlantOnlyAndFactorOneIsTheNominalRun) {
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.record_trajectory = true;
  PdController pd_nominal(v), pd_unit(v), pd_damped(v);
  const EpisodeResult nominal = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, pd_nominal);
  EpisodeSettings unit = s;
  unit.sim.plant_mismatch = PlantMismatch{1.0, 1.0, 1.0};
  const EpisodeResult same = runEpisode(unit, v, v, kAuv0, kDs0, DisturbanceSettings{}, pd_unit);
  ASSERT_EQ(nominal.trajectory.size(), same.trajectory.size());
  for (std::size_t k = 0; k < nominal.trajectory.size(); ++k) {
    ASSERT_EQ(nominal.trajectory[k].x_auv, same.trajectory[k].x_auv) << k;  // bit for bit
  }
  EXPECT_EQ(nominal.metrics.docking_time, same.metrics.docking_time);
  // Twice the damping (the controller keeps the nominal model): the same PD law approaches
  // more slowly, and the AUV docks later.
  EpisodeSettings damped = s;
  damped.sim.plant_mismatch.damping = 2.0;
  const EpisodeResult slow = runEpisode(damped, v, v, kAuv0, kDs0, DisturbanceSettings{}, pd_damped);
  ASSERT_TRUE(nominal.metrics.docked && slow.metrics.docked);
  EXPECT_GT(slow.metrics.docking_time, nominal.metrics.docking_time + 0.05);
  double peak_speed_nominal = 0.0, peak_speed_damped = 0.0;
  for (const EpisodeSample& smp : nominal.trajectory)
    peak_speed_nominal = std::max(peak_speed_nominal, smp.x_auv.segment<3>(idx::kLin).norm());
  for (const EpisodeSample& smp : slow.trajectory)
    peak_speed_damped = std::max(peak_speed_damped, smp.x_auv.segment<3>(idx::kLin).norm());
  EXPECT_LT(peak_speed_damped, peak_speed_nominal);
}

TEST(DockingMetrics, AttitudeErrorIsZeroAtTheDockedPoseAndTheYawOffsetOtherwise) {
  const VehicleConfig v;
  const Vec12 ds = state(Vec3(0.3, -0.2, -2.0), 0.4);
  Vec12 auv = dockedPoseState(ds, v.docking.dockedPoseInDs());
  EXPECT_NEAR(dockingMetrics(auv, ds, v.docking).attitude_error, 0.0, 1e-9);
  auv(idx::kAtt + 2) = wrapAngle(auv(idx::kAtt + 2) + 0.3);
  EXPECT_NEAR(dockingMetrics(auv, ds, v.docking).attitude_error, 0.3, 1e-9);
}

TEST(ClosedLoop, ZeroThrustTimesOutUndockedAfterTheTimeout) {
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 2.0;
  FnController zero(zeroThrust);
  const EpisodeResult r = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, zero);
  EXPECT_FALSE(r.metrics.docked);
  EXPECT_EQ(r.end_reason, "timeout");
  EXPECT_NEAR(r.end_time, 2.0, 1e-9);
  EXPECT_EQ(r.periods, 100);
  EXPECT_LT(r.metrics.docking_time, 0.0);
  EXPECT_TRUE(std::isnan(r.metrics.settle_position_rms));
  // Both at rest and neutrally buoyant: nothing moves, the AUV stays in both FOVs.
  EXPECT_EQ(r.metrics.fov_exit_samples_either, 0);
}

TEST(ClosedLoop, DelayedOdometryIsTheTrueStateOneDelayEarlier) {
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 3.0;
  s.noise.delay = 0.05;
  s.record_trajectory = true;
  PdController pd(v);
  FnController rec([&](double t, const Vec12& x, const Vec12& xd) { return pd.control(t, x, xd); });
  const EpisodeResult r = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, rec);
  ASSERT_EQ(rec.calls.size(), 150u);
  std::map<long, Vec12> truth;  // by odometry index
  for (const EpisodeSample& smp : r.trajectory) truth[std::lround(smp.t / 0.01)] = smp.x_auv;
  for (size_t k = 0; k < rec.calls.size(); ++k) {
    const double t_control = 0.02 * static_cast<double>(k);
    const double expected_stamp = std::max(0.0, t_control - 0.05);
    ASSERT_NEAR(rec.calls[k].t, expected_stamp, 1e-9) << "call " << k;
    const Vec12& x_true = truth.at(std::lround(expected_stamp / 0.01));
    ASSERT_LT((rec.calls[k].x_auv - x_true).norm(), 1e-12) << "call " << k;
  }
  // The AUV moves under the PD, so the delayed state is really behind the current one.
  EXPECT_GT((truth.at(150) - truth.at(145)).segment<3>(0).norm(), 1e-3);
}

// The thrust feedback runEpisode gives the controller is the mean thrust the plant applied between
// the stamps of consecutive measurements, which the odometry delay shifts into the past: with a
// 50 ms delay, 10 ms odometry and 20 ms control, call k's interval [0.02k − 0.07, 0.02k − 0.05]
// is half under the command of call k − 4 and half under that of call k − 3.
TEST(ClosedLoop, ThrustFeedbackIsTheMeanAppliedThrustOverTheDelayedMeasurementInterval) {
  class Recorder : public EpisodeController {
   public:
    ControlOutput control(double, const Vec12&, const Vec12&) override { return ControlOutput{}; }
    ControlOutput controlWithFeedback(double, const Vec12&, const Vec12&, const Vec8& fb) override {
      feedback.push_back(fb);
      ControlOutput out;
      const double k = static_cast<double>(commands.size());
      for (int i = 0; i < 8; ++i) out.command(i) = std::fmod(3.0 * k + i, 17.0) - 8.0;
      out.command(0) = 100.0;  // saturated by the plant: the feedback is what was applied
      commands.push_back(out.command);
      return out;
    }
    std::vector<Vec8> feedback, commands;
  };
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 1.0;
  s.noise.delay = 0.05;
  Recorder rec;
  runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, rec);
  ASSERT_EQ(rec.feedback.size(), 50u);
  auto applied = [&](size_t j) {
    return Vec8(rec.commands[j].cwiseMax(v.params.thrust_min).cwiseMin(v.params.thrust_max));
  };
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(rec.feedback[k], Vec8::Zero()) << "call " << k;
  for (size_t k = 4; k < rec.feedback.size(); ++k) {
    const Vec8 expected = 0.5 * (applied(k - 4) + applied(k - 3));
    ASSERT_LT((rec.feedback[k] - expected).cwiseAbs().maxCoeff(), 1e-9) << "call " << k;
  }
  EXPECT_NEAR(rec.feedback[10](0), v.params.thrust_max, 1e-9);
}

namespace {
/** Odometry noise on every component (σ 1 cm, 0.5°, 1 cm/s, 0.02 rad/s), no delay, seed 1. */
OdometryNoiseSettings someNoise() {
  OdometryNoiseSettings n;
  n.position_sigma = 0.01;
  n.attitude_sigma = 0.5 * M_PI / 180.0;
  n.linear_velocity_sigma = 0.01;
  n.angular_velocity_sigma = 0.02;
  return n;
}
}  // namespace

TEST(ClosedLoop, OdometryNoiseHasTheConfiguredStandardDeviationsAndIsSeeded) {
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 20.0;
  s.noise = someNoise();
  s.noise.seed = 7;
  FnController rec(zeroThrust);
  runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, rec);
  ASSERT_EQ(rec.calls.size(), 1000u);
  // Nothing moves under zero thrust, so measured − initial is the noise itself.
  Eigen::Matrix<double, 24, 1> sum = Eigen::Matrix<double, 24, 1>::Zero(), sq = sum;
  for (const auto& c : rec.calls) {
    Eigen::Matrix<double, 24, 1> d;
    d << c.x_auv - kAuv0, c.x_ds - kDs0;
    for (int a = 0; a < 3; ++a) {
      d(3 + a) = wrapAngle(d(3 + a));
      d(15 + a) = wrapAngle(d(15 + a));
    }
    sum += d;
    sq += d.cwiseProduct(d);
  }
  const double n = static_cast<double>(rec.calls.size());
  const double sigmas[4] = {s.noise.position_sigma, s.noise.attitude_sigma,
                            s.noise.linear_velocity_sigma, s.noise.angular_velocity_sigma};
  for (int i = 0; i < 24; ++i) {
    const double sigma = sigmas[(i % 12) / 3];
    const double mean = sum(i) / n, sd = std::sqrt(sq(i) / n - mean * mean);
    // 1000 samples: the sample σ is within ~5 % (2.2 σ of its estimate) and the mean near 0.
    EXPECT_NEAR(sd, sigma, 0.1 * sigma) << "component " << i;
    EXPECT_LT(std::abs(mean), 4.0 * sigma / std::sqrt(n)) << "component " << i;
  }
  // The same seed gives the same noise; another seed gives other noise.
  FnController again(zeroThrust), other(zeroThrust);
  runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, again);
  s.noise.seed = 8;
  runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, other);
  EXPECT_EQ((again.calls[10].x_auv - rec.calls[10].x_auv).norm(), 0.0);
  EXPECT_GT((other.calls[10].x_auv - rec.calls[10].x_auv).norm(), 1e-4);
}

TEST(ClosedLoop, AnExactDsOdometryIsTheDsStateAndLeavesTheAuvNoiseAsItWas) {
  // noise.ds_noise = false (montecarlo --ds-odometry exact): the controller gets the DS's true
  // state, still delayed, and the AUV's samples are those of the noisy run with the same seed.
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 2.0;
  s.noise = someNoise();
  s.noise.delay = 0.05;
  s.noise.seed = 7;
  FnController noisy(zeroThrust), exact(zeroThrust);
  runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, noisy);
  s.noise.ds_noise = false;
  runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, exact);
  ASSERT_EQ(exact.calls.size(), noisy.calls.size());
  ASSERT_GT(exact.calls.size(), 50u);
  double noisy_ds_error = 0.0;
  for (std::size_t k = 0; k < exact.calls.size(); ++k) {
    // Nothing moves under zero thrust: the DS's true state is its start.
    ASSERT_EQ((exact.calls[k].x_ds - kDs0).norm(), 0.0) << "call " << k;
    ASSERT_EQ((exact.calls[k].x_auv - noisy.calls[k].x_auv).norm(), 0.0) << "call " << k;
    noisy_ds_error = std::max(noisy_ds_error, (noisy.calls[k].x_ds - kDs0).norm());
  }
  EXPECT_GT(noisy_ds_error, 0.01);  // the noisy run's DS samples were noisy
}

TEST(ClosedLoop, PlansBeyondTheThrustBoundsAreCountedThoughTheCommandIsClamped) {
  // The controller clamps its command into the bounds; the violation of its own plan (the
  // solver's u_0, ControlOutput::plan_bound_violations) still counts as a thrust-bound violation.
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 1.0;
  int k = 0;
  FnController clamped([&](double, const Vec12&, const Vec12&) {
    ControlOutput o;
    o.command = Vec8::Constant(v.params.thrust_max);
    o.plan_bound_violations = k++ % 5 == 0 ? 2 : 0;
    return o;
  });
  const EpisodeResult r = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, clamped);
  ASSERT_EQ(r.periods, 50);
  EXPECT_EQ(r.thrust_bound_violations, 10);
  EXPECT_DOUBLE_EQ(r.max_abs_command, v.params.thrust_max);
}

TEST(ClosedLoop, OutOfBoundAndNanCommandsAreCountedAndNanNeverReachesThePlant) {
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 1.0;
  s.record_trajectory = true;
  FnController too_big([&](double, const Vec12&, const Vec12&) {
    ControlOutput o;
    o.command = Vec8::Constant(60.0);
    o.solver_failed = true;
    return o;
  });
  const EpisodeResult big = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, too_big);
  EXPECT_EQ(big.thrust_bound_violations, big.periods);
  EXPECT_EQ(big.solver_failures, big.periods);
  EXPECT_DOUBLE_EQ(big.max_abs_command, 60.0);

  int k = 0;
  FnController nan_every_other([&](double, const Vec12&, const Vec12&) {
    ControlOutput o;
    o.command = Vec8::Constant(10.0);
    if (k++ % 2 == 1) o.command(3) = std::nan("");
    o.used_fallback = true;
    return o;
  });
  const EpisodeResult nan = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, nan_every_other);
  EXPECT_EQ(nan.nan_commands, 25);
  EXPECT_EQ(nan.fallbacks, 50);
  EXPECT_EQ(nan.thrust_bound_violations, 0);
  EXPECT_EQ(nan.end_reason, "timeout");
  for (const EpisodeSample& smp : nan.trajectory) {
    ASSERT_TRUE(smp.x_auv.allFinite());
    ASSERT_TRUE(smp.command.allFinite());
  }
}

TEST(ClosedLoop, ControllerExceptionEndsTheEpisodeWithItsMessage) {
  const VehicleConfig v;
  int k = 0;
  FnController thrower([&](double, const Vec12&, const Vec12&) -> ControlOutput {
    if (++k == 5) throw std::runtime_error("solver exploded");
    return ControlOutput{};
  });
  const EpisodeResult r =
      runEpisode(quickSettings(), v, v, kAuv0, kDs0, DisturbanceSettings{}, thrower);
  EXPECT_EQ(r.end_reason, "controller_exception");
  EXPECT_EQ(r.error, "solver exploded");
  EXPECT_EQ(r.periods, 4);
}

TEST(ClosedLoop, VerticalProfilePushesTheDsDownAndTheCurrentCarriesItAlong) {
  const VehicleConfig v;
  EpisodeSettings s = quickSettings();
  s.timeout = 2.0;
  s.record_trajectory = true;
  DisturbanceSettings vertical;
  vertical.type = DisturbanceType::kVerticalOscillation;
  FnController zero(zeroThrust);
  const EpisodeResult rv = runEpisode(s, v, v, kAuv0, kDs0, vertical, zero);
  const Vec12 ds_end = rv.trajectory.back().x_ds;
  // 5 N down on ~26 kg (heave M_RB + M_A) with damping: ~0.2-0.4 m in 2 s, no lateral motion.
  EXPECT_LT(ds_end(2) - kDs0(2), -0.15);
  EXPECT_GT(ds_end(2) - kDs0(2), -0.5);
  EXPECT_LT(ds_end.head<2>().norm(), 1e-6);
  // The AUV (no thrust) does not move.
  EXPECT_LT((rv.trajectory.back().x_auv - kAuv0).head<3>().norm(), 1e-9);

  DisturbanceSettings current;
  current.type = DisturbanceType::kCurrent;
  current.current_mean = Vec3(0.2, 0.0, 0.0);
  current.current_sigma = 0.0;
  const EpisodeResult rc = runEpisode(s, v, v, kAuv0, kDs0, current, zero);
  // Both vehicles drift downstream, the same way (same body, same current).
  const Vec3 d_ds = rc.trajectory.back().x_ds.head<3>() - kDs0.head<3>();
  const Vec3 d_auv = rc.trajectory.back().x_auv.head<3>() - kAuv0.head<3>();
  EXPECT_GT(d_ds(0), 0.05);
  EXPECT_LT(d_ds(0), 0.4);
  EXPECT_NEAR(d_auv(0), d_ds(0), 0.05);
}

TEST(ClosedLoop, BadSettingsThrowConfigErrorNamingTheField) {
  const VehicleConfig v;
  FnController zero(zeroThrust);
  auto expectError = [&](EpisodeSettings s, const std::string& key) {
    try {
      runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, zero);
      ADD_FAILURE() << "no ConfigError for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  EpisodeSettings s = quickSettings();
  s.odometry_period = 0.015;  // does not divide 0.02
  expectError(s, "episode.control_period");
  s = quickSettings();
  s.noise.delay = 0.055;  // not a whole number of 10 ms samples
  expectError(s, "episode.noise.delay");
  s = quickSettings();
  s.noise.position_sigma = -0.01;
  expectError(s, "episode.noise.position_sigma");
  s = quickSettings();
  s.timeout = std::nan("");
  expectError(s, "episode.timeout");
  s = quickSettings();
  s.odometry_period = 0.04;
  expectError(s, "episode.control_period");
}

// Physical docking in the closed loop: the PD law, started 1.5 m out on the funnel's axis (it is
// too slow in heave to enter the funnel from the default start of docs/scenarios.md), drives the probe into the throat;
// the episode reports the latch beside the 4 cm docking and the samples carry the latch state.
TEST(ClosedLoop, PhysicalDockingReportsTheLatchBesideTheFourCentimetreCriterion) {
  const VehicleConfig v;
  const Vec12 kAuv0 = state(Vec3(2.5, 0.03, -2.02), M_PI);
  EpisodeSettings s = quickSettings();
  s.record_trajectory = true;
  s.settle_window = 3.0;
  s.sim.physical_docking = true;
  PdController pd(v);
  const EpisodeResult r = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, pd);
  ASSERT_TRUE(r.metrics.docked) << r.end_reason;
  ASSERT_TRUE(r.contact.latched) << "impact " << r.contact.impact_speed << " trips " << r.contact.latch_trips;
  // The latch needs the tip within 1.5 cm of the throat, inside the 4 cm box: not before docking.
  EXPECT_GE(r.contact.latch_time, r.metrics.docking_time - 1e-9);
  EXPECT_LE(r.contact.latch_speed, v.collision.latch.speed);
  bool seen_latched = false;
  for (const EpisodeSample& smp : r.trajectory) {
    if (smp.t < r.contact.latch_time - 1e-9) {
      EXPECT_FALSE(smp.latched) << smp.t;
    } else if (smp.t > r.contact.latch_time + 0.01) {
      EXPECT_TRUE(smp.latched) << smp.t;
      seen_latched = true;
      // Locked: the connectors stay together (the latch radius plus the joint's compliance).
      EXPECT_LT(connectorError(smp.x_auv, smp.x_ds, v.docking).norm(), v.collision.latch.radius + 2e-3);
    }
  }
  EXPECT_TRUE(seen_latched);
  // Without physical docking the report stays empty.
  s.sim.physical_docking = false;
  PdController pd_off(v);
  const EpisodeResult off = runEpisode(s, v, v, kAuv0, kDs0, DisturbanceSettings{}, pd_off);
  EXPECT_TRUE(off.metrics.docked);
  EXPECT_FALSE(off.contact.latched);
  EXPECT_EQ(off.contact.contact_episodes, 0);
  EXPECT_EQ(contactReportJson(off.contact).rfind("{\"latched\": false, \"latch_time_s\": null", 0), 0u);
}
