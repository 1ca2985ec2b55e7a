#pragma once
// The stabilising law of docs/ocp.md#compute-pressure: what the controller commands when no
// usable plan is left (solves keep failing under compute pressure, or no solve has succeeded
// yet). It levels the AUV (roll and pitch PD toward 0) and brakes it (damping of the body
// velocities and of the yaw rate), cancelling the offset-free wrench estimate, and maps the body
// wrench to the eight thrusters by the TCM's least-squares inverse, scaled down as a whole when a
// thruster would saturate (the wrench's direction is kept). Always finite and within the bounds.
#include "auv_docking/model/hold_reference.h"
#include "auv_docking/model/types.h"
#include "auv_docking/model/vehicle_params.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {

class StabilisingLaw {
 public:
  StabilisingLaw(const DegradationSettings& settings, const VehicleParams& params);
  /** The body wrench the law asks for at state x (world pose, body velocities) with the
   *  unmodelled body wrench estimate tau_hat [N, N·m]. */
  Vec6 wrench(const Vec12& x, const Vec6& tau_hat) const;
  /** The same with a reference (when active): the yaw PD turns toward ref.yaw with the roll and
   *  pitch gains, and the velocity brake acts on the difference to ref.velocity_world (in the
   *  body frame). */
  Vec6 wrench(const Vec12& x, const Vec6& tau_hat, const HoldReference& ref) const;
  /** The thrusts that realise wrench(x, tau_hat), within [thrust_min, thrust_max] [N]; zero for a
   *  non-finite state. */
  Vec8 thrust(const Vec12& x, const Vec6& tau_hat) const;
  Vec8 thrust(const Vec12& x, const Vec6& tau_hat, const HoldReference& ref) const;

 private:
  DegradationSettings s_;
  Eigen::Matrix<double, 8, 6> allocation_;  ///< Tᵀ(TTᵀ)⁻¹
  double f_min_, f_max_;
};

}  // namespace auv_docking
