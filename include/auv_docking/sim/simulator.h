#pragma once
// Underwater rigid-body simulator on ODE (SPEC §3): the AUV and the DS as ODE bodies, the full
// Fossen hydrodynamics applied as body wrenches every internal step. ROS-free. (API contract.)
//
// Scheme (no one-step-late added mass): the full model (2.5),
//   (M_RB + M_A) ν̇ + C_RB(ν_r) ν_r + C_A(ν_r) ν_r + D_L ν_r + D_Q|ν_r| ν_r + g(Θ) = τ,
// is solved for ν̇ at the current state (FossenModel::acceleration, M = M_RB + M_A inverted
// exactly), and each ODE body (which knows only M_RB) receives the world-frame wrench that makes
// its own Newton–Euler step produce exactly that ν̇ (F = M_RB ν̇ + the rigid-body Coriolis terms
// in ODE's world frame). ODE integrates the body (velocity update, then the pose with exact
// finite rotations). See SimIntegrator for the two step schemes.
#include <memory>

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
  /** Factors on both vehicles' added mass, damping and inertia (each finite and > 0; 1 = the
   *  vehicle configs as given). Only the plant changes: a controller built from the same
   *  configs keeps the nominal model. */
  PlantMismatch plant_mismatch;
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

  // --- additions beyond the contract -------------------------------------------------------
  /** Extra world-frame wrench on the AUV (at its body origin) [N, N·m]; zero by default. */
  void setAuvDisturbance(const Vec6& wrench_world);
  /** The commanded thrust after saturation (what the lag tracks) [N]. */
  Vec8 saturatedThrustCommand() const;
  /** Body wrench τ = T f of the applied thrust [N, N·m]. */
  Vec6 appliedThrustWrench() const;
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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auv_docking
