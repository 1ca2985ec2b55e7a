#include "auv_docking/mpc/stabilising_law.h"

#include <algorithm>
#include <cmath>

#include "auv_docking/model/kinematics.h"

namespace auv_docking {

StabilisingLaw::StabilisingLaw(const DegradationSettings& settings, const VehicleParams& params)
    : s_(settings), f_min_(params.thrust_min), f_max_(params.thrust_max) {
  const Mat6x8& T = params.tcm;
  allocation_ = T.transpose() * (T * T.transpose()).inverse();
}

Vec6 StabilisingLaw::wrench(const Vec12& x, const Vec6& tau_hat) const {
  Vec6 tau;
  tau.head<3>() = -s_.velocity_damping * x.segment<3>(idx::kLin);
  const Vec3 w = x.segment<3>(idx::kAng);
  tau(3) = -s_.attitude_gain * wrapAngle(x(idx::kAtt)) - s_.attitude_damping * w(0);
  tau(4) = -s_.attitude_gain * wrapAngle(x(idx::kAtt + 1)) - s_.attitude_damping * w(1);
  tau(5) = -s_.attitude_damping * w(2);
  return tau - (tau_hat.allFinite() ? tau_hat : Vec6::Zero());
}

Vec6 StabilisingLaw::wrench(const Vec12& x, const Vec6& tau_hat, const HoldReference& ref) const {
  Vec6 tau = wrench(x, tau_hat);
  if (!ref.active || !std::isfinite(ref.yaw) || !ref.velocity_world.allFinite()) return tau;
  const Vec3 v_ref_body = rotation(x.segment<3>(idx::kAtt)).transpose() * ref.velocity_world;
  tau.head<3>() += s_.velocity_damping * v_ref_body;
  tau(5) -= s_.attitude_gain * wrapAngle(x(idx::kAtt + 2) - ref.yaw);
  return tau;
}

Vec8 StabilisingLaw::thrust(const Vec12& x, const Vec6& tau_hat) const {
  return thrust(x, tau_hat, HoldReference());
}

Vec8 StabilisingLaw::thrust(const Vec12& x, const Vec6& tau_hat, const HoldReference& ref) const {
  if (!x.allFinite()) return Vec8::Zero();
  Vec8 u = allocation_ * wrench(x, tau_hat, ref);
  // Scale the whole vector into the bounds, so that the wrench keeps its direction.
  double scale = 1.0;
  for (int k = 0; k < kNu; ++k) {
    if (u(k) > f_max_ && u(k) > 0.0) scale = std::min(scale, f_max_ / u(k));
    if (u(k) < f_min_ && u(k) < 0.0) scale = std::min(scale, f_min_ / u(k));
  }
  u *= scale;
  for (int k = 0; k < kNu; ++k) u(k) = std::isfinite(u(k)) ? std::min(std::max(u(k), f_min_), f_max_) : 0.0;
  return u;
}

}  // namespace auv_docking
