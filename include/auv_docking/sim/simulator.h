#pragma once
// Underwater rigid-body simulator on ODE (SPEC §3): the AUV and the DS as ODE bodies, the full
// Fossen hydrodynamics applied as body wrenches every internal step. ROS-free. (API contract.)
#include <memory>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

struct SimSettings {
  /** Internal ODE integration step [s]. */
  double step = 0.001;
};

class UnderwaterSimulator {
 public:
  UnderwaterSimulator(const SimSettings& settings, const VehicleConfig& auv, const VehicleConfig& ds,
                      const Vec12& x_auv0, const Vec12& x_ds0);
  ~UnderwaterSimulator();

  /** Commanded thruster forces of the AUV [N]; saturated to the bounds, then lagged. */
  void setThrustCommand(const Vec8& f);
  /** External disturbance wrench on the DS, force and torque in the world frame [N, N·m]. */
  void setDsDisturbance(const Vec6& wrench_world);
  /** Ocean current, world frame, the same for both vehicles [m/s]. */
  void setCurrent(const Vec3& current_world);

  /** Advance by `duration` seconds in internal steps. */
  void advance(double duration);

  double time() const;
  /** [p, Θ, v, ω] with Θ in (−π, π]. */
  Vec12 auvState() const;
  Vec12 dsState() const;
  /** Thrust actually applied (after saturation and lag) [N]. */
  Vec8 appliedThrust() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auv_docking
