// The camera in the loop (docs/camera.md#closed-loop): MpcController with config/mpc.yaml on the
// ODE plant of the static scenario (config/scenarios/static.yaml, physical docking), its DS state
// from the rendered image, the tag detector and the DS state estimator of config/camera.yaml
// (localization camera). It latches with a small estimate error; with the camera blacked out for
// a stretch the controller holds station while the estimate is stale and re-acquires after; and
// localization truth ignores every camera setting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "auv_docking/common/config_error.h"
#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/mpc/scenario.h"
#include "auv_docking/mpc/stabilising_law.h"
#include "auv_docking/sim/camera_localization.h"
#include "auv_docking/sim/closed_loop.h"
#include "auv_docking/sim/closed_loop_mpc.h"

namespace auv_docking {
namespace {

const std::string kRoot = AUV_DOCKING_SOURCE_DIR;

struct LoopRun {
  VehicleConfig vehicle;
  EpisodeResult result;
};

/** A scenario of config/scenarios with config/mpc.yaml and the scenario's overrides, no
 *  wall-clock budget (max_iter bounds a solve: the run does not depend on the machine's speed). */
LoopRun runScenario(const std::string& name, const LocalizationSettings& loc,
                    const Vec12* x_auv0 = nullptr,
                    const OdometryNoiseSettings& noise = OdometryNoiseSettings{},
                    bool delay_compensation = true) {
  LoopRun run;
  run.vehicle = loadVehicleConfig(kRoot + "/config/bluerov2_heavy.yaml");
  const std::string scenario_file = kRoot + "/config/scenarios/" + name + ".yaml";
  const ScenarioConfig sc = loadScenario(scenario_file);
  MpcSettings mpc = loadRunMpcSettings(kRoot + "/config/mpc.yaml", scenario_file);
  mpc.time_budget_ms = 0.0;
  mpc.delay_compensation.enabled = delay_compensation;
  EpisodeSettings es;
  es.control_period = mpc.dt;
  es.odometry_period = 0.01;
  es.timeout = sc.run.timeout;
  es.settle_window = sc.run.settle_time;
  es.sim.plant_mismatch = sc.plant;
  es.sim.physical_docking = sc.physical_docking;
  es.record_trajectory = true;
  es.localization = loc;
  es.noise = noise;
  MpcEpisodeController controller(mpc, run.vehicle, run.vehicle);
  run.result = runEpisode(es, run.vehicle, run.vehicle, x_auv0 ? *x_auv0 : sc.x_auv0, sc.x_ds0,
                          sc.disturbance, controller);
  return run;
}

LoopRun runStatic(const LocalizationSettings& loc, const Vec12* x_auv0 = nullptr) {
  return runScenario("static", loc, x_auv0);
}

void print(const char* what, const EpisodeResult& r) {
  const LocalizationMetrics& c = r.localization_metrics;
  std::printf("%s: latched %d at %.2f s; %d/%d frames with a pose, longest dropout %.2f s, "
              "acquired at %.2f s, %d stale periods (longest %.2f s, %d held periods); estimate "
              "error RMS %.1f mm / %.2f deg, at docking %.1f mm / %.2f deg\n",
              what, r.contact.latched, r.contact.latch_time, c.frames_detected, c.frames,
              c.longest_dropout, c.acquisition_time, c.stale_periods, c.longest_stale,
              r.hold_periods, 1e3 * c.position_error_rms, c.attitude_error_rms * 180 / M_PI,
              1e3 * c.position_error_at_docking, c.attitude_error_at_docking * 180 / M_PI);
}

LocalizationSettings cameraSettings() {
  LocalizationSettings loc;
  loc.mode = LocalizationMode::kCamera;
  loc.config = loadLocalizationConfig(kRoot + "/config/camera.yaml");
  loc.seed = 7;
  return loc;
}

TEST(CameraLoopMpc, StaticScenarioLatchesOnTheCameraEstimate) {
  const LoopRun run = runStatic(cameraSettings());
  const EpisodeResult& r = run.result;
  const LocalizationMetrics& c = r.localization_metrics;
  print("camera", r);
  ASSERT_EQ(r.localization, LocalizationMode::kCamera);
  EXPECT_TRUE(r.contact.latched) << r.end_reason;
  EXPECT_TRUE(r.metrics.docked);
  EXPECT_EQ(r.nan_commands, 0);
  EXPECT_EQ(r.thrust_bound_violations, 0);
  // One frame per 0.1 s of the episode, the first at t = 0.
  EXPECT_NEAR(c.frames, std::floor(r.end_time * 10.0 + 1e-9) + 1, 1);
  // The start (3.5 m out) and the whole approach are in range of the large tag and the two small
  // ones take over near the DS: nearly every frame has a pose.
  EXPECT_GE(c.detectionRate(), 0.9) << c.frames_detected << " of " << c.frames;
  EXPECT_LE(c.longest_dropout, 0.5);
  // It holds until the first pose has arrived (the latency) and the filter's σ is below
  // stale_position_sigma; at most one short stale period follows while the velocity settles.
  EXPECT_LT(c.acquisition_time, 0.5);
  EXPECT_LE(c.stale_periods, 1);
  EXPECT_LE(c.longest_stale, 0.5);
  EXPECT_EQ(r.hold_periods, c.hold_control_periods);
  EXPECT_LT(r.hold_periods, 50);
  EXPECT_GT(c.error_samples, 100);
  // At docking the small tags fill the image and the range is short: the target, 2 cm.
  EXPECT_LE(c.position_error_at_docking, 0.02);
  EXPECT_LE(c.attitude_error_at_docking, 3.0 * M_PI / 180.0);
  EXPECT_LE(c.position_error_rms, 0.10);
  ASSERT_FALSE(c.detection_ms.empty());
  for (double ms : c.detection_ms) EXPECT_TRUE(std::isfinite(ms) && ms >= 0.0);

  // Replayable: the same seed gives the same run.
  const LoopRun again = runStatic(cameraSettings());
  EXPECT_EQ(again.result.periods, r.periods);
  EXPECT_EQ(again.result.localization_metrics.frames_detected, c.frames_detected);
  EXPECT_DOUBLE_EQ(again.result.localization_metrics.position_error_rms, c.position_error_rms);
}

TEST(CameraLoopMpc, HoldsStationWhileBlindAndReacquires) {
  LocalizationSettings loc = cameraSettings();
  const double from = 1.0, to = 4.0;
  loc.blackouts = {{from, to}};
  const LoopRun run = runStatic(loc);
  const EpisodeResult& r = run.result;
  const LocalizationMetrics& c = r.localization_metrics;
  print("camera, blind 1-4 s", r);
  // Stale once the last pose is older than stale_age or its σ has grown past the limit (plus the
  // latency and the odometry delay), fresh again once the first pose after the blackout arrived.
  EXPECT_GE(c.stale_periods, 1);
  EXPECT_GT(r.hold_periods, 50);
  EXPECT_EQ(r.hold_periods, c.hold_control_periods);
  EXPECT_GE(c.longest_dropout, to - from);
  EXPECT_GE(c.longest_stale, to - from - loc.config.estimator.stale_age);
  const double stale_age = loc.config.estimator.stale_age;
  // The hold of the blackout: the one that starts after the blackout did (the acquisition at
  // the start is not part of it).
  double hold_start = -1.0, hold_end = -1.0;
  Vec3 p_start = Vec3::Zero(), p_end = Vec3::Zero();
  double speed_end = 0.0;
  bool previous_hold = false;
  for (const EpisodeSample& s : r.trajectory) {
    const bool starts = s.hold && !previous_hold;
    previous_hold = s.hold;
    if (s.t < from) continue;
    if (starts && hold_start >= 0.0 && s.t > to + 0.5) break;  // a later, unrelated hold
    if (starts && hold_start < 0.0) {
      hold_start = s.t;
      p_start = s.x_auv.segment<3>(idx::kPos);
    }
    if (s.hold) {
      hold_end = s.t;
      p_end = s.x_auv.segment<3>(idx::kPos);
      speed_end = s.x_auv.segment<3>(idx::kLin).norm();
    }
  }
  ASSERT_GE(hold_start, 0.0);
  // Stale once the newest pose is older than stale_age or the predicted position σ has grown
  // past stale_position_sigma, whichever comes first: after the blackout began, by stale_age.
  EXPECT_GT(hold_start, from);
  EXPECT_LT(hold_start, from + stale_age + 0.3);
  EXPECT_GT(hold_end, to);
  EXPECT_LT(hold_end, to + 0.5);
  // Holding: the stabilising law brakes the AUV; it does not fly on toward the docked pose.
  EXPECT_LT((p_end - p_start).norm(), 0.5) << p_start.transpose() << " -> " << p_end.transpose();
  EXPECT_LT(speed_end, 0.1);
  EXPECT_FALSE(r.metrics.docked && r.metrics.docking_time < hold_end);
  // Re-acquired: the approach goes on and latches.
  EXPECT_TRUE(r.contact.latched) << r.end_reason;
  EXPECT_TRUE(r.metrics.docked);
  EXPECT_EQ(r.nan_commands, 0);
  EXPECT_EQ(r.thrust_bound_violations, 0);
}

TEST(CameraLoopMpc, TheHoldIsDelayCompensatedAndStaysLevelUnderALongDelay) {
  // Blind from 1 s to 9 s with a 150 ms odometry delay: the AUV holds and searches for most of
  // the run on the stabilising law. That law acts on the AUV state predicted to when its command
  // takes effect, as a solve does; on the delayed sample itself it chases a past attitude.
  LocalizationSettings loc = cameraSettings();
  loc.blackouts = {{1.0, 9.0}};
  OdometryNoiseSettings noise;
  noise.delay = 0.15;
  auto peakWhileHolding = [](const EpisodeResult& r, int* held) {
    double peak = 0.0;
    *held = 0;
    for (const EpisodeSample& s : r.trajectory) {
      if (!s.hold || s.t < 1.0) continue;
      ++*held;
      peak = std::max({peak, std::abs(wrapAngle(s.x_auv(idx::kAtt))),
                       std::abs(wrapAngle(s.x_auv(idx::kAtt + 1)))});
    }
    return peak * 180.0 / M_PI;
  };
  const LoopRun on = runScenario("static", loc, nullptr, noise, true);
  const LoopRun off = runScenario("static", loc, nullptr, noise, false);
  int held_on = 0, held_off = 0;
  const double peak_on = peakWhileHolding(on.result, &held_on);
  const double peak_off = peakWhileHolding(off.result, &held_off);
  std::printf("peak |roll|, |pitch| while holding, 150 ms delay: compensated %.1f deg (%d periods), "
              "uncompensated %.1f deg (%d periods)\n", peak_on, held_on, peak_off, held_off);
  EXPECT_GT(held_on, 200);
  EXPECT_LE(peak_on, 20.0);
  // The same run with the law on the delayed sample rocks past the envelope.
  EXPECT_GT(peak_off, 20.0);
  EXPECT_EQ(on.result.nan_commands, 0);
}

TEST(CameraLoopMpc, TheOdometryWindowAveragesTheCameraPosesOdometryError) {
  // With the campaigns' odometry noise (σ 1 cm, 0.5°, 1 cm/s, 0.5°/s per sample, independent
  // between samples) and no delay, the DS estimate within 1.5 m of the DS: from the odometry
  // sample of each exposure alone, and from the 0.5 s window before it (docs/camera.md#camera-pose).
  // The detector's own error there is a millimetre or two; the sample's error is about 1 cm per
  // axis, and the window's 51 samples divide it by several. Both runs latch.
  OdometryNoiseSettings noise;
  noise.position_sigma = 0.01;
  noise.attitude_sigma = 0.5 * M_PI / 180.0;
  noise.linear_velocity_sigma = 0.01;
  noise.angular_velocity_sigma = 0.5 * M_PI / 180.0;
  noise.seed = 11;
  auto nearRms = [](const EpisodeResult& r) {
    double sq = 0.0;
    int n = 0;
    for (const EpisodeSample& s : r.trajectory) {
      const double range = (s.x_auv.head<3>() - s.x_ds.head<3>()).norm();
      if (s.hold || range > 1.5 || s.latched) continue;
      sq += (s.x_ds_measured.head<3>() - s.x_ds.head<3>()).squaredNorm();
      ++n;
    }
    EXPECT_GT(n, 50);
    return std::sqrt(sq / std::max(n, 1));
  };
  LocalizationSettings single = cameraSettings(), window = cameraSettings();
  single.config.estimator.odometry_window = 0.0;
  window.config.estimator.odometry_window = 0.5;
  const LoopRun a = runScenario("static", single, nullptr, noise);
  const LoopRun b = runScenario("static", window, nullptr, noise);
  print("camera, one odometry sample per exposure", a.result);
  print("camera, 0.5 s odometry window", b.result);
  EXPECT_TRUE(a.result.contact.latched) << a.result.end_reason;
  EXPECT_TRUE(b.result.contact.latched) << b.result.end_reason;
  const double rms_single = nearRms(a.result), rms_window = nearRms(b.result);
  std::printf("  DS position error within 1.5 m, RMS: one sample %.1f mm, window %.1f mm\n",
              1e3 * rms_single, 1e3 * rms_window);
  EXPECT_GT(rms_single, 0.006);
  EXPECT_LT(rms_window, 0.5 * rms_single);
  EXPECT_LT(rms_window, 0.006);
}

TEST(CameraLoopMpc, TruthIgnoresTheCameraSettings) {
  LocalizationSettings loc = cameraSettings();
  loc.mode = LocalizationMode::kTruth;
  loc.blackouts = {{0.0, 100.0}};
  const LoopRun with = runStatic(loc);
  const LoopRun plain = runStatic(LocalizationSettings{});
  const EpisodeResult& a = with.result;
  const EpisodeResult& b = plain.result;
  EXPECT_EQ(a.localization, LocalizationMode::kTruth);
  EXPECT_EQ(a.localization_metrics.frames, 0);
  EXPECT_EQ(a.hold_periods, 0);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    ASSERT_EQ(a.trajectory[i].x_auv, b.trajectory[i].x_auv) << "t " << a.trajectory[i].t;
    ASSERT_EQ(a.trajectory[i].command, b.trajectory[i].command) << "t " << a.trajectory[i].t;
  }
  EXPECT_EQ(a.metrics.docking_time, b.metrics.docking_time);
}

TEST(CameraLoopMpc, BadSettingsNameTheKey) {
  EXPECT_THROW(localizationModeFromName("cam"), ConfigError);
  try {
    localizationModeFromName("cam", "montecarlo --localization");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("montecarlo --localization"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cam"), std::string::npos);
  }
  LocalizationSettings loc = cameraSettings();
  loc.config.camera.rate = -1.0;
  try {
    validate(loc);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("camera.rate"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
  loc = cameraSettings();
  loc.blackouts = {{3.0, 1.0}};
  EXPECT_THROW(validate(loc), ConfigError);
  loc = cameraSettings();
  loc.config.estimator.stale_age = std::nan("");
  try {
    validate(loc);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("stale_age"), std::string::npos) << e.what();
  }
}


// ---------------------------------------------------------------------------------------------
// The search for the tags while the estimate is stale (docs/camera.md#search).

TEST(AcquisitionSearch, FacesTheLastPositionClosesInToTheStandoffAndSweepsWithoutOne) {
  SearchSettings s;
  s.standoff = 2.0;
  s.speed = 0.15;
  s.facing_tolerance = 15.0 * M_PI / 180.0;
  s.scan_amplitude = 30.0 * M_PI / 180.0;
  s.scan_period = 8.0;
  Vec12 x = Vec12::Zero();
  x(idx::kAtt + 2) = 0.3;
  {
    AcquisitionSearch search(s);
    const Vec3 far(3.0, 3.0, -0.5);  // bearing 45 deg: not faced yet
    HoldReference r = search.reference(0.0, x, &far);
    ASSERT_TRUE(r.active);
    EXPECT_NEAR(r.yaw, M_PI / 4.0, 1e-12);
    EXPECT_EQ(r.velocity_world.norm(), 0.0) << "closing in before facing the DS";
    x(idx::kAtt + 2) = M_PI / 4.0 + 0.1;  // within the tolerance
    r = search.reference(0.1, x, &far);
    EXPECT_NEAR(r.velocity_world.norm(), s.speed, 1e-12);
    EXPECT_NEAR(r.velocity_world.normalized().dot(far.normalized()), 1.0, 1e-12);
    const Vec3 near(1.0, 1.0, 0.0);  // inside the standoff
    EXPECT_EQ(search.reference(0.2, x, &near).velocity_world.norm(), 0.0);
  }
  {
    AcquisitionSearch search(s);
    x(idx::kAtt + 2) = 0.3;
    EXPECT_NEAR(search.reference(5.0, x, nullptr).yaw, 0.3, 1e-12);
    x(idx::kAtt + 2) = 1.0;  // the sweep keeps its centre while it goes on
    EXPECT_NEAR(search.reference(5.0 + s.scan_period / 4.0, x, nullptr).yaw, 0.3 + s.scan_amplitude, 1e-12);
    EXPECT_EQ(search.reference(6.0, x, nullptr).velocity_world.norm(), 0.0);
    search.stop();  // a fresh estimate: the next search is centred on the heading then
    EXPECT_NEAR(search.reference(9.0, x, nullptr).yaw, 1.0, 1e-12);
  }
  s.enabled = false;
  AcquisitionSearch off(s);
  EXPECT_FALSE(off.reference(0.0, x, nullptr).active);
}

TEST(AcquisitionSearch, TheStabilisingLawTurnsAndFliesToTheReference) {
  const VehicleConfig v = loadVehicleConfig(kRoot + "/config/bluerov2_heavy.yaml");
  const MpcSettings mpc = loadRunMpcSettings(kRoot + "/config/mpc.yaml", kRoot + "/config/scenarios/static.yaml");
  const StabilisingLaw law(mpc.degradation, v.params);
  Vec12 x = Vec12::Zero();
  x(idx::kAtt + 2) = M_PI / 2.0;  // facing world +y
  HoldReference ref;
  ref.active = true;
  ref.yaw = M_PI / 2.0 + 0.2;
  ref.velocity_world = Vec3(0.0, 0.1, 0.0);  // straight ahead
  const Vec6 tau = law.wrench(x, Vec6::Zero(), ref);
  EXPECT_GT(tau(5), 0.0) << "yaw torque toward the reference";
  EXPECT_GT(tau(0), 0.0) << "surge toward the reference velocity (body x is world +y)";
  EXPECT_NEAR(tau(1), 0.0, 1e-9);
  const Vec6 plain = law.wrench(x, Vec6::Zero());
  EXPECT_EQ(law.wrench(x, Vec6::Zero(), HoldReference()), plain);
  const Vec8 f = law.thrust(x, Vec6::Zero(), ref);
  EXPECT_TRUE(f.allFinite());
  EXPECT_LE(f.maxCoeff(), v.params.thrust_max + 1e-9);
  EXPECT_GE(f.minCoeff(), v.params.thrust_min - 1e-9);
}

TEST(CameraLoopMpc, ASearchFindsTagsThatTheStartLeavesOutOfTheImage) {
  // A static start 1.1 m from the docked pose with the DS's centre in the AUV camera's pyramid
  // but its tags beyond the image's edge: holding in place never sees them, the search turns
  // to them, acquires and latches.
  Vec12 x0 = Vec12::Zero();
  x0.head<3>() = Vec3(1.582, -0.811, -1.557);
  x0(idx::kAtt + 2) = -177.1 * M_PI / 180.0;
  LocalizationSettings loc = cameraSettings();
  const LoopRun searching = runStatic(loc, &x0);
  print("camera, tags outside the image, search on", searching.result);
  EXPECT_TRUE(searching.result.contact.latched) << searching.result.end_reason;
  EXPECT_TRUE(std::isfinite(searching.result.localization_metrics.acquisition_time));
  loc.config.search.enabled = false;
  const LoopRun holding = runStatic(loc, &x0);
  print("camera, tags outside the image, search off", holding.result);
  EXPECT_FALSE(holding.result.contact.latched);
  EXPECT_EQ(holding.result.localization_metrics.frames_detected, 0);
}

// ---------------------------------------------------------------------------------------------
// The acoustic fix (docs/camera.md#acoustic-fix).

TEST(AcousticFixSource, FixesAtTheRateAfterTheLatencyWithTheirNoise) {
  AcousticFixSettings s;
  s.rate = 2.0;
  s.latency = 0.3;
  s.position_sigma = 0.2;
  s.yaw_sigma = 0.05;
  AcousticFixSource source(s, 11);
  Vec12 ds = Vec12::Zero();
  ds.head<3>() = Vec3(1.0, -2.0, -3.0);
  ds(idx::kAtt + 2) = 0.7;
  EXPECT_FALSE(source.sample(0.0, ds));
  EXPECT_EQ(source.newest(), nullptr) << "a fix before its latency";
  EXPECT_FALSE(source.sample(0.29, ds));
  ASSERT_TRUE(source.sample(0.30, ds));
  ASSERT_NE(source.newest(), nullptr);
  EXPECT_DOUBLE_EQ(source.newest()->stamp, 0.0);
  EXPECT_FALSE(source.sample(0.5, ds)) << "the fix of 0.5 s arrives at 0.8 s";
  EXPECT_TRUE(source.sample(0.8, ds));
  EXPECT_DOUBLE_EQ(source.newest()->stamp, 0.5);
  // The noise: unbiased, with the configured sigma.
  double sum = 0.0, sum_sq = 0.0, yaw_sq = 0.0;
  int n = 0;
  for (int k = 9; k < 10009; ++k) {  // odometry instants 0.1 s apart, as in a loop
    const double t = 0.1 * k;
    if (!source.sample(t, ds)) continue;
    const DsFix& f = *source.newest();
    EXPECT_NEAR(f.stamp, t - s.latency, 1e-9) << "a fix arrives latency after its stamp";
    const double e = f.position.x() - 1.0;
    sum += e;
    sum_sq += e * e;
    yaw_sq += std::pow(wrapAngle(f.yaw - 0.7), 2);
    ++n;
  }
  ASSERT_EQ(n, 2000);
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.2, 0.02);
  EXPECT_NEAR(std::sqrt(yaw_sq / n), 0.05, 0.005);
  s.enabled = false;
  AcousticFixSource off(s, 11);
  for (double t = 0.0; t < 3.0; t += 0.1) EXPECT_FALSE(off.sample(t, ds));
  EXPECT_EQ(off.newest(), nullptr);
}

TEST(AcquisitionSearch, FliesToTheViewpointOfANewerAcousticFixFacingTheDs) {
  SearchSettings s;
  s.view_distance = 1.5;
  s.transit_speed = 0.4;
  const Pose dp_in_ds = DockingGeometry().dockedPoseInDs();  // (1, 0, 0), yaw pi
  AcquisitionSearch search(s, dp_in_ds);
  DsFix fix;
  fix.stamp = 2.0;
  fix.position = Vec3(0.0, 0.0, -2.0);
  fix.yaw = M_PI / 2.0;  // the DS faces world +y: its tags look along +y
  const Vec3 view = search.viewpoint(fix);
  EXPECT_NEAR((view - Vec3(0.0, 2.5, -2.0)).norm(), 0.0, 1e-12)
      << view.transpose() << ": view_distance out from the docked pose along the approach axis";
  Vec12 x = Vec12::Zero();
  x.head<3>() = Vec3(3.0, -1.0, -2.0);  // beside the DS, its tags turned away
  const Vec3 camera_fix(0.5, 0.5, -2.0);
  HoldReference r = search.reference(3.0, x, &camera_fix, 1.0, &fix);
  ASSERT_TRUE(r.active);
  EXPECT_TRUE(r.acoustic);
  EXPECT_NEAR(r.yaw, std::atan2(1.0, -3.0), 1e-12) << "facing the fix's DS position";
  EXPECT_NEAR(r.velocity_world.norm(), s.transit_speed, 1e-12);
  EXPECT_NEAR(r.velocity_world.normalized().dot((view - x.head<3>()).normalized()), 1.0, 1e-12);
  // Near the viewpoint it slows down; at it, it stops.
  x.head<3>() = view + Vec3(0.0, 0.25, 0.0);  // beyond it on the axis
  EXPECT_NEAR(search.reference(3.1, x, &camera_fix, 1.0, &fix).velocity_world.norm(),
              0.5 * s.transit_speed, 1e-12);
  x.head<3>() = view;
  EXPECT_EQ(search.reference(3.2, x, &camera_fix, 1.0, &fix).velocity_world.norm(), 0.0);
  // Inside the view cone about the approach axis from the DS, nearer than the viewpoint (the
  // tags face the camera): it stays. Just outside the cone, or beyond the viewpoint, it flies.
  const double tan_cone = std::tan(s.view_cone);
  x.head<3>() = fix.position + Vec3(0.9 * 2.0 * tan_cone, 2.0, 0.0);
  r = search.reference(3.21, x, &camera_fix, 1.0, &fix);
  EXPECT_TRUE(r.acoustic);
  EXPECT_EQ(r.velocity_world.norm(), 0.0);
  x.head<3>() = fix.position + Vec3(1.1 * 2.0 * tan_cone, 2.0, 0.0);
  EXPECT_GT(search.reference(3.22, x, &camera_fix, 1.0, &fix).velocity_world.norm(), 0.0);
  x.head<3>() = fix.position + Vec3(0.0, 2.6, 0.0);
  EXPECT_GT(search.reference(3.23, x, &camera_fix, 1.0, &fix).velocity_world.norm(), 0.0);
  // A camera pose newer than the fix gives the DS position, the fix its heading.
  x.head<3>() = Vec3(3.0, -1.0, -2.0);
  r = search.reference(3.3, x, &camera_fix, 2.5, &fix);
  EXPECT_TRUE(r.acoustic);
  EXPECT_NEAR(r.yaw, std::atan2(1.5, -2.5), 1e-12);
  DsFix moved = fix;
  moved.position = camera_fix;
  EXPECT_NEAR(r.velocity_world.normalized().dot((search.viewpoint(moved) - x.head<3>()).normalized()),
              1.0, 1e-12);
  // Without a camera pose the fix decides; the old overload ignores fixes (and then faces the
  // camera's position).
  EXPECT_TRUE(search.reference(3.4, x, nullptr, 0.0, &fix).acoustic);
  EXPECT_FALSE(search.reference(3.5, x, &camera_fix).acoustic);
}

TEST(CameraLoopMpc, TheAcousticFixFindsAStationThatTurnedItsTagsAway) {
  // A lateral start 2.6 m out: the station turns under its push and shows the AUV its side.
  // Without the acoustic fix the heading sweep never finds a tag; with it the search flies to
  // where the tags face the camera, acquires and latches.
  Vec12 x0 = Vec12::Zero();
  x0.head<3>() = Vec3(2.885, -1.655, -1.276);
  x0(idx::kAtt + 2) = -174.8 * M_PI / 180.0;
  LocalizationSettings loc = cameraSettings();
  const LoopRun with_fix = runScenario("lateral", loc, &x0);
  print("lateral, acoustic fix on", with_fix.result);
  EXPECT_TRUE(with_fix.result.contact.latched) << with_fix.result.end_reason;
  EXPECT_GT(with_fix.result.localization_metrics.acoustic_search_periods, 0);
  loc.config.acoustic_fix.enabled = false;
  const LoopRun without = runScenario("lateral", loc, &x0);
  print("lateral, acoustic fix off", without.result);
  EXPECT_FALSE(without.result.contact.latched);
  EXPECT_EQ(without.result.localization_metrics.acoustic_search_periods, 0);
}

TEST(CameraLoopMpc, TheLevelPriorKeepsTheEstimateOnTheTruePoseOfThePlanarAmbiguity) {
  // A lateral start 2 m out, where only the large tag decodes and the station turns under its
  // push: the better-fitting pose of the planar ambiguity is, frame after frame, the one tilted
  // 10-17 deg with its heading turning the wrong way. With the level prior the filter fuses the
  // level pose and its heading follows the station's; with the prior off it follows the
  // mirrored pose.
  Vec12 x0 = Vec12::Zero();
  x0.head<3>() = Vec3(3.030, 0.286, -2.313);
  x0(idx::kAtt + 2) = -164.0 * M_PI / 180.0;
  LocalizationSettings loc = cameraSettings();
  const LoopRun with_prior = runScenario("lateral", loc, &x0);
  print("lateral, level prior", with_prior.result);
  loc.config.detector.level_sigma = 0.0;
  const LoopRun without = runScenario("lateral", loc, &x0);
  print("lateral, better-fitting pose always", without.result);
  const LocalizationMetrics& a = with_prior.result.localization_metrics;
  const LocalizationMetrics& b = without.result.localization_metrics;
  std::printf("alternative poses %d / %d, re-initialisations %d / %d, rejected %d / %d\n",
              a.alternative_poses, b.alternative_poses, a.reinitialisations, b.reinitialisations,
              a.observations_rejected, b.observations_rejected);
  EXPECT_GT(a.alternative_poses, 0);
  EXPECT_EQ(b.alternative_poses, 0);
  EXPECT_TRUE(with_prior.result.contact.latched) << with_prior.result.end_reason;
  EXPECT_LT(a.attitude_error_rms, 0.75 * b.attitude_error_rms);
}

TEST(PlanarBranch, TheCornersDecideNearAndTheLevelPriorFar) {
  // The camera level, looking along the world's x axis; the DS 3 m ahead. The better-fitting
  // pose is pitched 20 deg, the alternative level.
  const Pose camera(Vec3::Zero(), Vec3::Zero());
  DsPoseMeasurement m;
  m.valid = true;
  m.ids = {0};
  m.ds_in_camera = Pose(Vec3(3.0, 0.0, 0.0), Vec3(0.0, 20.0 * M_PI / 180.0, 0.0));
  m.alternative_in_camera = Pose(Vec3(3.0, 0.0, 0.0), Vec3(0.0, 0.0, 0.1));
  m.has_alternative = true;
  const double sigma_px = 0.5, level = 10.0 * M_PI / 180.0;
  // Far: both fit the four corners within a tenth of a pixel; the prior, (20/10)^2 = 4, decides.
  m.reprojection_rms = 0.03;
  m.alternative_reprojection_rms = 0.10;
  EXPECT_TRUE(choosePlanarBranch(m, camera, sigma_px, level));
  // Near: the alternative misfits by 1 px, chi-square 4 * 1 / 0.25 = 16 > 4: the corners decide.
  m.alternative_reprojection_rms = 1.0;
  EXPECT_FALSE(choosePlanarBranch(m, camera, sigma_px, level));
  // The tilt is the world's, through the camera's attitude: a camera pitched -20 deg sees the
  // first pose level and the alternative tilted.
  m.alternative_reprojection_rms = 0.10;
  const Pose pitched(Vec3::Zero(), Vec3(0.0, -20.0 * M_PI / 180.0, 0.0));
  EXPECT_FALSE(choosePlanarBranch(m, pitched, sigma_px, level));
  // Off, or nothing to choose from.
  EXPECT_FALSE(choosePlanarBranch(m, camera, sigma_px, 0.0));
  m.has_alternative = false;
  EXPECT_FALSE(choosePlanarBranch(m, camera, sigma_px, level));
}

}  // namespace
}  // namespace auv_docking

