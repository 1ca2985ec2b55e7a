#include "auv_docking/estimation/odometry_history.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {

OdometryHistory::OdometryHistory(double window, double keep)
    : window_(window), keep_(std::isfinite(keep) && keep > 0.0 ? keep : 0.0) {
  if (!(window >= 0.0) || !std::isfinite(window))
    throw std::invalid_argument("odometry_window: must be a non-negative number of seconds, got " +
                                valueText(window));
}

void OdometryHistory::add(double t, const Vec12& x) {
  if (!std::isfinite(t) || !x.allFinite()) return;
  if (!samples_.empty() && !(t > samples_.back().t)) return;
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  samples_.push_back({t, x, rotation(rpy) * x.segment<3>(idx::kLin),
                      eulerRateMatrix(rpy) * x.segment<3>(idx::kAng)});
  // Keep what a query at the newest stamp (or later) can use, and one sample more.
  while (samples_.size() > 2 && samples_[1].t < t - keep_ - window_ - 1e-9) samples_.pop_front();
}

bool OdometryHistory::stateAt(double t, double max_gap, Vec12* x, int* samples) const {
  // The newest sample at or before t.
  int last = static_cast<int>(samples_.size()) - 1;
  while (last >= 0 && samples_[static_cast<std::size_t>(last)].t > t + 1e-9) --last;
  if (last < 0) return false;
  const Sample& newest = samples_[static_cast<std::size_t>(last)];
  if (t - newest.t > max_gap + 1e-9) return false;
  // Carried backwards from t: the displacement from sample i to t, accumulated newest first.
  Vec3 dp = newest.p_dot * (t - newest.t), dth = newest.theta_dot * (t - newest.t);
  Vec3 sum_p = newest.x.segment<3>(idx::kPos) + dp;
  Vec3 sum_th = Vec3::Zero();
  const Vec3 ref = newest.x.segment<3>(idx::kAtt) + dth;
  int n = 1;
  for (int i = last - 1; i >= 0; --i) {
    const Sample& a = samples_[static_cast<std::size_t>(i)];
    if (a.t < t - window_ - 1e-9) break;
    const Sample& b = samples_[static_cast<std::size_t>(i + 1)];
    const double h = b.t - a.t;
    dp += 0.5 * h * (a.p_dot + b.p_dot);
    dth += 0.5 * h * (a.theta_dot + b.theta_dot);
    sum_p += a.x.segment<3>(idx::kPos) + dp;
    for (int k = 0; k < 3; ++k)
      sum_th(k) += unwrapNear(a.x(idx::kAtt + k) + dth(k), ref(k)) - ref(k);
    ++n;
  }
  *x = newest.x;
  x->segment<3>(idx::kPos) = sum_p / n;
  for (int k = 0; k < 3; ++k) (*x)(idx::kAtt + k) = wrapAngle(ref(k) + sum_th(k) / n);
  *samples = n;
  return true;
}

void addCameraPoseError(Mat6* covariance, double range, double position_sigma,
                        double attitude_sigma, int samples) {
  const double n = samples > 1 ? static_cast<double>(samples) : 1.0;
  const double sp = position_sigma, sa = attitude_sigma;
  covariance->topLeftCorner<3, 3>() += (sp * sp + sa * sa * range * range) / n * Mat3::Identity();
  covariance->bottomRightCorner<3, 3>() += sa * sa / n * Mat3::Identity();
}

}  // namespace auv_docking
