// Physical docking in closed loop (docs/physical_docking.md#approach-corridor): MpcController with
// config/mpc.yaml on the ODE plant with contacts, funnel and latch, from the static scenario
// (config/scenarios/static.yaml) with physical_docking forced on. With the approach corridor the
// probe arrives along the funnel's axis and latches, and the true plant's connector stays inside
// the corridor on the way in; without it the probe arrives off the axis, outside the funnel's
// rim, and does not latch.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/approach_corridor.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/mpc/scenario.h"
#include "auv_docking/sim/closed_loop.h"
#include "auv_docking/sim/closed_loop_mpc.h"

namespace auv_docking {
namespace {

const std::string kRoot = AUV_DOCKING_SOURCE_DIR;

struct StaticRun {
  VehicleConfig vehicle;
  MpcSettings mpc;
  EpisodeResult result;
};

/** The static scenario with config/mpc.yaml and the scenario's overrides, physical docking on,
 *  the corridor on or off. No wall-clock budget per solve (max_iter still bounds it), so that the
 *  run does not depend on the machine's speed. */
/** An MPC whose DS state is `bias` off along the DS's own +x (out of the funnel, toward the
 *  AUV): a DS estimate that is short along the line of sight, as a camera's range error is. */
class ShortDsEstimate : public MpcEpisodeController {
 public:
  ShortDsEstimate(const MpcSettings& s, const VehicleConfig& v, double bias)
      : MpcEpisodeController(s, v, v), bias_(bias) {}
  ControlOutput controlAt(double t_control, double t, const Vec12& x_auv, const Vec12& x_ds,
                          const Vec8& thrust_since_last) override {
    Vec12 biased = x_ds;
    biased.head<3>() += rotation(x_ds.segment<3>(3)) * Vec3(bias_, 0.0, 0.0);
    return MpcEpisodeController::controlAt(t_control, t, x_auv, biased, thrust_since_last);
  }

 private:
  double bias_;
};

StaticRun runStatic(bool corridor, double insertion_depth = -1.0, double ds_bias = 0.0) {
  StaticRun run;
  run.vehicle = loadVehicleConfig(kRoot + "/config/bluerov2_heavy.yaml");
  const std::string scenario_file = kRoot + "/config/scenarios/static.yaml";
  const ScenarioConfig sc = loadScenario(scenario_file);
  run.mpc = loadRunMpcSettings(kRoot + "/config/mpc.yaml", scenario_file);
  run.mpc.time_budget_ms = 0.0;
  run.mpc.approach_corridor.enabled = corridor;
  if (insertion_depth >= 0.0) run.mpc.approach_corridor.insertion_depth = insertion_depth;
  EpisodeSettings es;
  es.control_period = run.mpc.dt;
  es.odometry_period = 0.01;
  es.timeout = sc.run.timeout;
  es.settle_window = sc.run.settle_time;
  es.sim.plant_mismatch = sc.plant;
  es.sim.physical_docking = true;
  es.record_trajectory = true;
  ShortDsEstimate controller(run.mpc, run.vehicle, ds_bias);
  run.result = runEpisode(es, run.vehicle, run.vehicle, sc.x_auv0, sc.x_ds0, sc.disturbance, controller);
  return run;
}

TEST(PhysicalDockingMpc, StaticScenarioLatchesWithTheCorridorAndNotWithoutIt) {
  const StaticRun on = runStatic(true);
  const EpisodeResult& r = on.result;
  const VehicleConfig& veh = on.vehicle;
  const ContactReport& c = r.contact;
  ASSERT_TRUE(c.latched) << r.end_reason;
  EXPECT_EQ(r.end_reason, "settled");
  EXPECT_GT(c.latch_time, 0.0);
  EXPECT_LE(c.latch_time, 6.0);
  EXPECT_LT(c.peak_contact_force, 100.0);
  EXPECT_LE(c.latch_speed, veh.collision.latch.speed);
  EXPECT_EQ(r.nan_commands, 0);
  EXPECT_EQ(r.thrust_bound_violations, 0);

  // The ground truth in the corridor: from 1 m out along the funnel axis to the first contact
  // (or the latch), the AUV connector is within the corridor's radius plus 1 cm.
  const ApproachCorridor corridor =
      makeApproachCorridor(on.mpc.approach_corridor, veh.docking, veh.collision.geometry.receptacle,
                           veh.collision.geometry.probe_radius);
  const Vec3 r_ac = veh.docking.auv_connector_in_auv.p;
  const double end = c.first_contact_time >= 0.0 ? c.first_contact_time : c.latch_time;
  int checked = 0;
  bool within_1m = false;
  for (const EpisodeSample& s : r.trajectory) {
    if (s.t > end) break;
    const Vec3 d = corridorOffset(corridor, poseOf(s.x_ds), bodyPointInWorld(s.x_auv, r_ac));
    if (!within_1m && d.x() > 1.0) continue;
    within_1m = true;
    const double excess = std::hypot(d.y(), d.z()) - corridor.radius(d.x());
    EXPECT_LT(excess, 0.01) << "t " << s.t << " d " << d.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 50);  // at least half a second of approach was checked

  // Without the corridor the MPC steers the connector to the throat on its own path, off the
  // funnel's axis: the probe comes in outside the rim, hits the DS beside the funnel and the run
  // times out unlatched.
  const StaticRun off = runStatic(false);
  const ContactReport& c0 = off.result.contact;
  const std::string summary = off.result.end_reason + ", first contact at " +
                              std::to_string(c0.first_contact_time) + " s, peak force " +
                              std::to_string(c0.peak_contact_force) + " N";
  EXPECT_FALSE(c0.latched) << summary;
  EXPECT_EQ(off.result.end_reason, "timeout") << summary;
  EXPECT_FALSE(off.result.metrics.docked) << summary;  // the 4 cm criterion is not met either
  ASSERT_GE(c0.contact_episodes, 1) << summary;     // it got there and touched
  // At the first contact the probe's tip is farther off the axis than the funnel's mouth.
  const ReceptacleGeometry& rec = veh.collision.geometry.receptacle;
  bool found = false;
  for (const EpisodeSample& s : off.result.trajectory) {
    if (!s.in_contact) continue;
    const Vec3 d = corridorOffset(corridor, poseOf(s.x_ds), bodyPointInWorld(s.x_auv, r_ac));
    EXPECT_GT(std::hypot(d.y(), d.z()), rec.mouth_radius) << "t " << s.t << " d " << d.transpose();
    EXPECT_LT(d.x(), rec.length) << "t " << s.t;  // already level with the funnel
    found = true;
    break;
  }
  EXPECT_TRUE(found);
}

TEST(PhysicalDockingMpc, TheInsertionTargetLatchesThroughAShortDsEstimate) {
  // docs/physical_docking.md#insertion. The MPC's DS state is 2.5 cm short along the funnel's
  // axis (out toward the AUV). Aimed at the connector itself, the AUV settles with its probe
  // about that far out, outside the latch sphere (radius 1.5 cm), and never latches; aimed
  // insertion_depth (3 cm) past it, the probe reaches the seat and latches, slowly.
  constexpr double kBias = 0.025;
  const StaticRun at = runStatic(true, 0.0, kBias);
  const ContactReport& c0 = at.result.contact;
  EXPECT_FALSE(c0.latched) << at.result.end_reason;
  EXPECT_EQ(at.result.end_reason, "timeout");
  // Settled short of the connector: over the last second the probe's tip stays outside the
  // latch sphere, on the funnel's side of the connector.
  const VehicleConfig& veh = at.vehicle;
  const Vec3 r_ac = veh.docking.auv_connector_in_auv.p;
  int late = 0;
  for (const EpisodeSample& s : at.result.trajectory) {
    if (s.t < at.result.trajectory.back().t - 1.0) continue;
    const Vec3 d = corridorOffset(makeApproachCorridor(at.mpc.approach_corridor, veh.docking,
                                                       veh.collision.geometry.receptacle,
                                                       veh.collision.geometry.probe_radius),
                                  poseOf(s.x_ds), bodyPointInWorld(s.x_auv, r_ac));
    EXPECT_GT(d.norm(), veh.collision.latch.radius) << "t " << s.t << " d " << d.transpose();
    EXPECT_GT(d.x(), 0.0) << "t " << s.t;
    ++late;
  }
  EXPECT_GT(late, 50);

  const StaticRun in = runStatic(true, 0.03, kBias);
  const ContactReport& c = in.result.contact;
  ASSERT_TRUE(c.latched) << in.result.end_reason;
  EXPECT_LE(c.latch_speed, veh.collision.latch.speed);
  EXPECT_LT(c.peak_contact_force, 100.0);
  EXPECT_EQ(in.result.nan_commands, 0);
}

}  // namespace
}  // namespace auv_docking
