// Physical docking on ODE (docs/physical_docking.md): the probe fired at the DS's funnel stays
// inside the funnel walls and in front of the seat, the contacts do not add energy, the DS is
// pushed, a slow aligned arrival latches and a fast one bounces off unlatched; with physical
// docking off the vehicles pass through each other exactly as before.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "auv_docking/common/config_error.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/sim/simulator.h"

namespace auv_docking {
namespace {

VehicleConfig shipped() {
  return loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
}

/** The shipped vehicle without hydrodynamic damping: between contacts the energy ½ νᵀ M ν of each
 *  vehicle is conserved, so any energy a contact added would show. */
VehicleConfig lossless() {
  VehicleConfig c = shipped();
  c.params.linear_damping.setZero();
  c.params.quadratic_damping.setZero();
  return c;
}

/** ½ νᵀ (M_RB + M_A) ν of a vehicle state [J]. */
double kineticEnergy(const VehicleConfig& c, const Vec12& x) {
  const Vec6 nu = x.tail<6>();
  return 0.5 * nu.dot(c.params.totalMassDiagonal().cwiseProduct(nu));
}

/** The DS at rest at the origin (yaw 0); the AUV on its docked heading (yaw π, plus `yaw_error`),
 *  `gap` beyond the docked pose along the DS x axis, offset `dy`, `dz`, moving forward (toward
 *  the DS) at `speed`. */
struct Shot {
  Vec12 x_auv, x_ds;
};
Shot shotAt(const VehicleConfig& c, double gap, double dy, double dz, double speed, double yaw_error = 0.0) {
  const Pose dp = c.docking.dockedPoseInDs();
  Shot s;
  s.x_ds = Vec12::Zero();
  s.x_auv = Vec12::Zero();
  s.x_auv.head<3>() = dp.p + Vec3(gap, dy, dz);
  s.x_auv.segment<3>(3) = dp.rpy + Vec3(0.0, 0.0, yaw_error);
  s.x_auv(6) = speed;  // surge, body frame
  return s;
}

/** Where the probe's tip sphere centre is relative to the funnel: axial distance s from the
 *  throat toward the mouth, and radial distance from the axis [m]. */
struct FunnelCoords {
  double s, radial;
};
FunnelCoords tipInFunnel(const VehicleConfig& c, const Vec12& x_auv, const Vec12& x_ds) {
  const CollisionGeometry& g = c.collision.geometry;
  const Vec3 tip_center_in_auv =
      probeCapsule(g, c.docking.auv_connector_in_auv.p).b;  // front cap centre
  const Vec3 p_world = bodyPointInWorld(x_auv, tip_center_in_auv);
  const Pose ds = poseOf(x_ds);
  const Vec3 p_in_ds = ds.R().transpose() * (p_world - ds.p);
  const FunnelAxis axis = funnelAxis(g, c.docking.ds_connector_in_ds.p);
  const Vec3 d = p_in_ds - axis.throat;
  const double s = d.dot(axis.direction);
  return {s, (d - s * axis.direction).norm()};
}

struct ShotResult {
  ContactReport report;
  double max_energy_ratio = 0.0;     ///< max over the run of E(t) / E(0)
  double final_energy_ratio = 0.0;   ///< E(end) / E(0)
  /** While the tip is in the funnel (entered by the mouth, not yet left by it): the largest
   *  depth of the tip's front point behind the seat face, and the largest distance of the tip
   *  centre beyond the wall's outer side. Positive = through the seat / wall. */
  double worst_seat_excess = -1e9;
  double worst_wall_excess = -1e9;
  double max_ds_speed = 0.0;
  double max_latched_distance = 0.0; ///< connector distance after the latch (max) [m]
  bool entered_funnel = false;
};

ShotResult fire(const VehicleConfig& c, const Shot& shot, double duration, double step) {
  SimSettings settings;
  settings.physical_docking = true;
  settings.step = step;
  UnderwaterSimulator sim(settings, c, c, shot.x_auv, shot.x_ds);
  const double e0 = kineticEnergy(c, shot.x_auv) + kineticEnergy(c, shot.x_ds);
  const ReceptacleGeometry& r = c.collision.geometry.receptacle;
  const double probe_r = c.collision.geometry.probe_radius;
  const double wall_across = r.wall_thickness * std::hypot(r.length, r.mouth_radius - r.throat_radius) / r.length;
  ShotResult res;
  bool in_funnel = false;
  const int n = static_cast<int>(std::lround(duration / step));
  for (int i = 0; i < n; ++i) {
    sim.advance(step);
    const Vec12 xa = sim.auvState(), xd = sim.dsState();
    const double e = kineticEnergy(c, xa) + kineticEnergy(c, xd);
    res.max_energy_ratio = std::max(res.max_energy_ratio, e / e0);
    res.final_energy_ratio = e / e0;
    // The tip's centre enters the funnel through the mouth and may leave only through it; while
    // inside it must stay in front of the seat and within the wall. At these speeds it moves
    // under a millimetre a step, so going through the seat or a wall would show here.
    const FunnelCoords f = tipInFunnel(c, xa, xd);
    if (!in_funnel && f.s >= 0.0 && f.s <= r.length && f.radial < funnelRadiusAt(r, f.s)) {
      in_funnel = true;
      res.entered_funnel = true;
    } else if (in_funnel && f.s > r.length) {
      in_funnel = false;
    }
    if (in_funnel) {
      res.worst_seat_excess = std::max(res.worst_seat_excess, -(f.s - probe_r));
      if (f.s < r.length - 2.0 * probe_r) {
        const double outer = funnelRadiusAt(r, std::max(f.s, 0.0)) + wall_across + probe_r;
        res.worst_wall_excess = std::max(res.worst_wall_excess, f.radial - outer);
      }
    }
    res.max_ds_speed = std::max(res.max_ds_speed, xd.segment<3>(6).norm());
    if (sim.contactReport().latched)
      res.max_latched_distance =
          std::max(res.max_latched_distance, connectorError(xa, xd, c.docking).norm());
  }
  res.report = sim.contactReport();
  return res;
}

// A 0.5 m/s shot off the axis: the tip hits the funnel wall, is guided to the seat and bounces
// off unlatched; it never goes through the wall or the seat, at the simulator's step and at a
// step five times coarser, and the contacts never add energy.
TEST(PhysicalDocking, FastShotAtFunnelWallNeitherTunnelsNorGainsEnergy) {
  const VehicleConfig c = lossless();
  for (double step : {0.001, 0.005}) {
    SCOPED_TRACE("step " + std::to_string(step));
    const ShotResult r = fire(c, shotAt(c, 0.25, 0.05, -0.02, 0.5), 2.0, step);
    EXPECT_TRUE(r.entered_funnel);
    EXPECT_GE(r.report.contact_episodes, 1);
    EXPECT_GT(r.report.peak_contact_force, 1.0);
    // The wall is hit at least at the arrival speed's normal component (0.5 sin 32°, the funnel's
    // half angle); later impacts of the spinning probe may be faster at the contact point.
    EXPECT_GT(r.report.impact_speed, 0.2);
    // Never through the wall nor the seat: at most the contact's compliance (a few mm) into them.
    EXPECT_LT(r.worst_wall_excess, 0.0);
    EXPECT_LT(r.worst_seat_excess, 0.005);
    // Energy: never above the start (0.1 % for the integrator), and lost in the bounces.
    EXPECT_LT(r.max_energy_ratio, 1.001);
    EXPECT_LT(r.final_energy_ratio, 0.99);
    // The DS is a free body: the hit pushes it.
    EXPECT_GT(r.max_ds_speed, 0.01);
    EXPECT_FALSE(r.report.latched);
  }
}

// Head-on, on the axis: at 0.1 m/s the tip enters the latch sphere slowly and the fixed joint
// holds the connectors together for the rest of the run; at 0.5 m/s it trips past the catch,
// bounces off the seat and does not latch.
TEST(PhysicalDocking, SlowArrivalLatchesFastArrivalBounces) {
  const VehicleConfig c = lossless();
  const LatchSettings& latch = c.collision.latch;

  const ShotResult slow = fire(c, shotAt(c, 0.25, 0.004, 0.0, 0.1), 4.0, 0.001);
  ASSERT_TRUE(slow.report.latched);
  // Tip 0.25 m out at 0.1 m/s: the latch sphere (radius 1.5 cm) is reached after ~2.35 s.
  EXPECT_NEAR(slow.report.latch_time, (0.25 - latch.radius) / 0.1, 0.15);
  EXPECT_LE(slow.report.latch_speed, latch.speed);
  EXPECT_EQ(slow.report.latch_trips, 0);
  // Locked: the connectors stay within the latch radius (plus the joint's compliance).
  EXPECT_LT(slow.max_latched_distance, latch.radius + 2e-3);
  EXPECT_LT(slow.max_energy_ratio, 1.001);

  const ShotResult fast = fire(c, shotAt(c, 0.25, 0.004, 0.0, 0.5), 2.0, 0.001);
  EXPECT_FALSE(fast.report.latched);
  EXPECT_GE(fast.report.latch_trips, 1);
  EXPECT_GE(fast.report.contact_episodes, 1);
  EXPECT_NEAR(fast.report.impact_speed, 0.5, 0.01);  // head-on at the seat
  EXPECT_LT(fast.worst_seat_excess, 0.005);
  EXPECT_LT(fast.max_energy_ratio, 1.001);
  EXPECT_LT(fast.final_energy_ratio, 0.99);
}

// A slow arrival with the AUV yawed beyond the latch angle reaches the throat but is not latched.
TEST(PhysicalDocking, MisalignedArrivalIsNotLatched) {
  const VehicleConfig c = lossless();
  const double yaw = 1.5 * c.collision.latch.angle;
  const ShotResult r = fire(c, shotAt(c, 0.25, 0.0, 0.0, 0.1, yaw), 4.0, 0.001);
  EXPECT_FALSE(r.report.latched);
  EXPECT_GE(r.report.contact_episodes, 1);
}

/** The AUV's trajectory (every 10 ms), coasting with a little heave thrust, next to a DS at
 *  `x_ds`. */
std::vector<Vec12> auvTrajectory(bool physical, const Vec12& x_auv0, const Vec12& x_ds0) {
  const VehicleConfig c = shipped();
  SimSettings settings;
  settings.physical_docking = physical;
  UnderwaterSimulator sim(settings, c, c, x_auv0, x_ds0);
  Vec8 f;
  f << 0.0, 0.0, 0.0, 0.0, 0.2, 0.2, 0.2, 0.2;  // a little heave
  sim.setThrustCommand(f);
  std::vector<Vec12> out;
  for (int i = 0; i < 300; ++i) {
    sim.advance(0.01);
    out.push_back(sim.auvState());
  }
  return out;
}

// physical_docking false is the contact-free simulator: the AUV coasting straight through the DS
// moves bit for bit as with the DS far away. With physical docking on and no contact the
// trajectory is the same; driven into the DS it is not.
TEST(PhysicalDocking, OffIsContactFreeAndOnWithoutContactIsUnchanged) {
  const VehicleConfig c = shipped();
  const Shot through = shotAt(c, 0.3, 0.0, 0.0, 0.5);
  Vec12 far_ds = through.x_ds;
  far_ds(1) = 50.0;

  const std::vector<Vec12> off_near = auvTrajectory(false, through.x_auv, through.x_ds);
  const std::vector<Vec12> off_far = auvTrajectory(false, through.x_auv, far_ds);
  const std::vector<Vec12> on_far = auvTrajectory(true, through.x_auv, far_ds);
  const std::vector<Vec12> on_near = auvTrajectory(true, through.x_auv, through.x_ds);
  ASSERT_EQ(off_near.size(), off_far.size());
  double off_diff = 0.0, on_far_diff = 0.0, on_near_diff = 0.0;
  for (std::size_t i = 0; i < off_near.size(); ++i) {
    off_diff = std::max(off_diff, (off_near[i] - off_far[i]).cwiseAbs().maxCoeff());
    on_far_diff = std::max(on_far_diff, (on_far[i] - off_far[i]).cwiseAbs().maxCoeff());
    on_near_diff = std::max(on_near_diff, (on_near[i] - off_near[i]).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(off_diff, 0.0);
  EXPECT_EQ(on_far_diff, 0.0);
  // Without contacts the probe goes through the seat (its tip ends well behind the throat); with
  // them it is stopped.
  EXPECT_LT(tipInFunnel(c, off_near.back(), through.x_ds).s, -0.3);
  EXPECT_GT(on_near_diff, 0.1);
}

// The contact settings are checked by the simulator too (a programmatic config), naming the key.
TEST(PhysicalDocking, BadContactSettingIsNamed) {
  VehicleConfig c = shipped();
  c.collision.contact.restitution = 1.5;
  SimSettings settings;
  settings.physical_docking = true;
  const Shot s = shotAt(c, 0.25, 0.0, 0.0, 0.1);
  try {
    UnderwaterSimulator sim(settings, c, c, s.x_auv, s.x_ds);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ds.collision.contact.restitution"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1.5"), std::string::npos) << e.what();
  }
  // Off, the same config is not used and is accepted.
  settings.physical_docking = false;
  EXPECT_NO_THROW(UnderwaterSimulator(settings, c, c, s.x_auv, s.x_ds));
}

// reset() takes the latch off and clears the figures.
TEST(PhysicalDocking, ResetReleasesTheLatch) {
  const VehicleConfig c = lossless();
  SimSettings settings;
  settings.physical_docking = true;
  const Shot s = shotAt(c, 0.05, 0.0, 0.0, 0.1);
  UnderwaterSimulator sim(settings, c, c, s.x_auv, s.x_ds);
  sim.advance(1.0);
  ASSERT_TRUE(sim.contactReport().latched);
  const Shot away = shotAt(c, 0.5, 0.0, 0.0, -0.2);  // backing away
  sim.reset(away.x_auv, away.x_ds);
  EXPECT_FALSE(sim.contactReport().latched);
  EXPECT_EQ(sim.contactReport().contact_episodes, 0);
  sim.advance(1.0);
  EXPECT_FALSE(sim.contactReport().latched);
  EXPECT_NEAR(sim.auvState()(0) - away.x_auv(0), 0.2, 0.01);  // free: moves 0.2 m back in 1 s
}

}  // namespace
}  // namespace auv_docking
