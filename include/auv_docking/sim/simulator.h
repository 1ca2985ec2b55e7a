#pragma once
// Underwater rigid-body simulator on ODE (docs/model.md): the AUV and the DS as ODE bodies, the
// full Fossen hydrodynamics applied as body wrenches every internal step. ROS-free.
//
// Scheme (no one-step-late added mass): the full model (2.5),
//   (M_RB + M_A) ν̇ + C_RB(ν_r) ν_r + C_A(ν_r) ν_r + D_L ν_r + D_Q|ν_r| ν_r + g(Θ) = τ,
// is solved for ν̇ at the current state (FossenModel::acceleration, M = M_RB + M_A inverted
// exactly), and each ODE body (which knows only M_RB) receives the world-frame wrench that makes
// its own Newton–Euler step produce exactly that ν̇ (F = M_RB ν̇ + the rigid-body Coriolis terms
// in ODE's world frame). ODE integrates the body (velocity update, then the pose with exact
// finite rotations). See SimIntegrator for the two step schemes.
//
// Physical docking (SimSettings::physical_docking, docs/physical_docking.md): the hulls, the
// AUV's probe and the DS's funnel become ODE geoms; every step, ODE's collision detection
// (dSpaceCollide, dCollide) makes contact joints between the vehicles (friction, restitution and
// a compliant contact from the DS's collision.contact settings), both bodies take the contact
// forces, and a fixed joint latches them when the probe tip reaches the throat slowly and
// aligned (collision.latch). ODE solves the contacts on the rigid bodies (M_RB); after the step
// each vehicle's contact impulse is re-applied with its full inertia M_RB + M_A, as in water.
// Between contacts the motion is unchanged.
#include <memory>
#include <vector>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/types.h"
#include "auv_docking/sim/vehicle_frames.h"

namespace auv_docking {

enum class SimIntegrator {
  /** ODE's own semi-implicit Euler: the wrench gives the full step ν̇(x_n); first order
   *  (test/sim/test_simulator.cpp checks its order against RK4). */
  kSemiImplicitEuler,
  /** Second order (Heun / kick-drift-kick): the ODE step gets the wrench of half the step ν̇(x_n),
   *  so ODE's drift uses the mid-step velocity; after dWorldStep the closing half kick
   *  h/2 ν̇(x_{n+1}, ν_n + h ν̇_n) is applied to the body velocities as an impulse. Two model
   *  evaluations per step (about 0.004 mm / 0.0002° off RK4 on the same test). */
  kHeun,
};

struct SimSettings {
  /** Internal ODE integration step [s]. */
  double step = 0.001;
  /** Step scheme (see SimIntegrator). */
  SimIntegrator integrator = SimIntegrator::kHeun;
  /** Contacts between the vehicles and the latch (see the file comment); false: the vehicles
   *  pass through each other and "docked" is only the connectors' distance. */
  bool physical_docking = false;
  /** Factors on both vehicles' added mass, damping and inertia (each finite and > 0; 1 = the
   *  vehicle configs as given). Only the plant changes: a controller built from the same
   *  configs keeps the nominal model. */
  PlantMismatch plant_mismatch;
};

/** One contact point between the vehicles in the last internal step. */
struct ContactPoint {
  /** Contact position, world frame [m]. */
  Vec3 position = Vec3::Zero();
  /** Contact normal, world frame, pointing from the DS into the AUV. */
  Vec3 normal = Vec3::UnitX();
  /** Penetration depth [m]. */
  double depth = 0.0;
  /** Normal force on the AUV at this point [N] (from the joint feedback). */
  double normal_force = 0.0;
};

/** Contact and latch figures since the last reset (physical docking). */
struct ContactReport {
  /** A fixed joint locks the AUV to the DS. */
  bool latched = false;
  /** Simulated time of the latch [s]; −1 if none. */
  double latch_time = -1.0;
  /** Speed of the AUV connector relative to the DS connector when the latch caught [m/s]. */
  double latch_speed = 0.0;
  /** Time of the first contact between the vehicles [s]; −1 if none. */
  double first_contact_time = -1.0;
  /** Largest impact speed before the latch: the normal approach speed of the vehicles at the
   *  contact points of a pair of shapes (hull, probe, stave, seat) that starts touching, taken
   *  before the contact impulse [m/s]. */
  double impact_speed = 0.0;
  /** Largest total contact force between the vehicles in one step, before the latch [N]. */
  double peak_contact_force = 0.0;
  /** Contact episodes (runs of steps with contact) before the latch. */
  int contact_episodes = 0;
  /** Entries of the probe tip into the latch sphere too fast to latch (each one trips past the
   *  catch until the tip leaves the sphere). */
  int latch_trips = 0;
  /** There is contact between the vehicles in the last step. */
  bool in_contact = false;
};

class UnderwaterSimulator {
 public:
  /** Throws ConfigError for a bad setting or parameter (naming it and the value) and
   *  std::invalid_argument for a non-finite initial state. */
  UnderwaterSimulator(const SimSettings& settings, const VehicleConfig& auv, const VehicleConfig& ds,
                      const Vec12& x_auv0, const Vec12& x_ds0);
  ~UnderwaterSimulator();
  UnderwaterSimulator(const UnderwaterSimulator&) = delete;
  UnderwaterSimulator& operator=(const UnderwaterSimulator&) = delete;

  /** Commanded thruster forces of the AUV [N]; saturated to the bounds, then lagged.
   *  Throws std::invalid_argument on a non-finite entry (never NaN thrust). */
  void setThrustCommand(const Vec8& f);
  /** External disturbance wrench on the DS, force and torque in the world frame [N, N·m]. */
  void setDsDisturbance(const Vec6& wrench_world);
  /** Ocean current, world frame, the same for both vehicles [m/s]. */
  void setCurrent(const Vec3& current_world);

  /** Advance by `duration` seconds in internal steps (whole steps of settings.step, then one
   *  shorter step for any remainder, so that time() is exact). */
  void advance(double duration);

  double time() const;
  /** [p, Θ, v, ω] with Θ in (−π, π]. */
  Vec12 auvState() const;
  Vec12 dsState() const;
  /** Thrust actually applied (after saturation and lag) [N]. */
  Vec8 appliedThrust() const;

  // --- extras beyond the core API -------------------------------------------------------
  /** Extra world-frame wrench on the AUV (at its body origin) [N, N·m]; zero by default. */
  void setAuvDisturbance(const Vec6& wrench_world);
  /** The commanded thrust after saturation (what the lag tracks) [N]. */
  Vec8 saturatedThrustCommand() const;
  /** Body wrench τ = T f of the applied thrust [N, N·m]. */
  Vec6 appliedThrustWrench() const;
  /** ∫ f dt of the applied thrust since the start or the last reset() [N·s], exact under the
   *  lag: the difference of two readings over their time gap is the mean thrust that acted in
   *  between (what a thrust-feedback sensor reports; the offset-free MPC's estimator uses it). */
  Vec8 thrustImpulse() const;
  /** Put both vehicles at new states, time to 0, applied thrust, command, disturbances and
   *  current to zero (for campaigns that reuse one simulator). */
  void reset(const Vec12& x_auv0, const Vec12& x_ds0);
  /** World poses of the body, connector and camera frames of each vehicle. */
  VehicleFrames auvFrames() const;
  VehicleFrames dsFrames() const;
  /** The plant's vehicle configs: the given ones with settings().plant_mismatch applied. */
  const VehicleConfig& auvConfig() const;
  const VehicleConfig& dsConfig() const;
  const SimSettings& settings() const;
  /** Contact and latch figures since the last reset (all zero without physical docking). */
  const ContactReport& contactReport() const;
  /** Contact points of the last internal step (empty without physical docking). */
  const std::vector<ContactPoint>& contactPoints() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auv_docking
