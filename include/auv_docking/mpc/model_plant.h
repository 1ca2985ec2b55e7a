#pragma once
// In-process closed-loop plant on the MPC's own model (docs/scenarios.md#targets: "a closed loop on
// the MPC's own model"): the AUV is the MPC model (4.2) integrated with RK4 at a small step under
// the commanded thrust, the DS the same vehicle with no thrusters, pushed by a world-frame
// disturbance wrench. Used by the closed-loop tests and bench_nmpc; the ODE simulator (sim/) is the
// richer plant.
#include "auv_docking/model/vehicle_config.h"
#include "auv_docking/model/disturbance.h"
#include "auv_docking/model/mpc_model.h"

namespace auv_docking {

class ModelPlant {
 public:
  /** `step` is the internal RK4 step [s]; `model` the MPC model to integrate. */
  ModelPlant(const VehicleConfig& auv, const VehicleConfig& ds, const Vec12& x_auv0,
             const Vec12& x_ds0, double step = 0.002, const MpcModelOptions& model = {});

  /** Advance by `duration` [s] with the AUV thrust `f` [N] (saturated to the bounds) held and the
   *  DS disturbance (world wrench) held. */
  void advance(double duration, const Vec8& f, const Vec6& ds_wrench_world);

  /** A constant body wrench on the AUV that the MPC does not know (e.g. a weight-buoyancy
   *  mismatch) [N, N·m]; needs the fossen model. */
  void setAuvWrench(const Vec6& tau_body) { auv_step_.setWrenchOffset(tau_body); }

  double time() const { return t_; }
  const Vec12& auvState() const { return x_auv_; }
  const Vec12& dsState() const { return x_ds_; }

 private:
  MpcModel auv_model_, ds_model_;
  DiscreteModel auv_step_, ds_step_;
  Eigen::Matrix<double, 8, 6> tcm_pinv_ds_;  ///< T⁺: a body wrench as equivalent "thrusts"
  double thrust_min_, thrust_max_;
  double step_;
  double t_ = 0.0;
  Vec12 x_auv_, x_ds_;
};

}  // namespace auv_docking
