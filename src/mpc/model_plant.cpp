#include "auv_docking/mpc/model_plant.h"

#include <algorithm>
#include <cmath>

#include "auv_docking/model/kinematics.h"

namespace auv_docking {

ModelPlant::ModelPlant(const VehicleConfig& auv, const VehicleConfig& ds, const Vec12& x_auv0,
                       const Vec12& x_ds0, double step, const MpcModelOptions& model)
    : auv_model_(auv.params, model),
      ds_model_(stationParams(ds), model),
      auv_step_(auv_model_, step, Integrator::kRk4),
      ds_step_(ds_model_, step, Integrator::kRk4),
      thrust_min_(auv.params.thrust_min),
      thrust_max_(auv.params.thrust_max),
      step_(step),
      x_auv_(x_auv0),
      x_ds_(x_ds0) {
  // The DS has no thrusters; its disturbance wrench τ enters the model exactly like T f, and T (6×8)
  // has full row rank, so the "thrusts" T⁺ τ reproduce τ exactly (T T⁺ = I).
  const Mat6x8& T = ds.params.tcm;
  tcm_pinv_ds_ = T.transpose() * (T * T.transpose()).inverse();
}

void ModelPlant::advance(double duration, const Vec8& f, const Vec6& ds_wrench_world) {
  Vec8 f_sat;
  for (int k = 0; k < kNu; ++k) {
    const double v = std::isfinite(f(k)) ? f(k) : 0.0;
    f_sat(k) = std::min(std::max(v, thrust_min_), thrust_max_);
  }
  const int n = std::max(1, static_cast<int>(std::lround(duration / step_)));
  for (int s = 0; s < n; ++s) {
    // World wrench → body wrench at the current DS attitude (held over one internal step).
    const Mat3 R = rotation(x_ds_.segment<3>(idx::kAtt));
    Vec6 tau_body;
    tau_body << R.transpose() * ds_wrench_world.head<3>(), R.transpose() * ds_wrench_world.tail<3>();
    x_ds_ = ds_step_.step(x_ds_, tcm_pinv_ds_ * tau_body);
    x_auv_ = auv_step_.step(x_auv_, f_sat);
    t_ += step_;
  }
}

}  // namespace auv_docking
