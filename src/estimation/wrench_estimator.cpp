#include "auv_docking/estimation/wrench_estimator.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {

namespace {

void validate(const WrenchEstimatorSettings& s) {
  if (!(s.window > 0.0) || !std::isfinite(s.window))
    throw std::invalid_argument("estimation_window: must be a positive number of seconds, got " + valueText(s.window));
  if (!(s.regularisation >= 0.0) || !std::isfinite(s.regularisation))
    throw std::invalid_argument("estimation_regularisation: must be a non-negative number, got " +
                                valueText(s.regularisation));
  if (!(s.min_span >= 0.0) || !std::isfinite(s.min_span))
    throw std::invalid_argument("min_estimation_span: must be a non-negative number of seconds, got " +
                                valueText(s.min_span));
  if (!(s.max_sample_gap > 0.0) || !std::isfinite(s.max_sample_gap))
    throw std::invalid_argument("max_sample_gap: must be a positive number of seconds, got " +
                                valueText(s.max_sample_gap));
}

MpcModel withoutOffset(const MpcModel& model) {
  MpcModel m = model;
  m.setWrenchOffset(Vec6::Zero());
  return m;
}

}  // namespace

WrenchEstimator::WrenchEstimator(const WrenchEstimatorSettings& settings, const MpcModel& model)
    : settings_(settings), model_(withoutOffset(model)) {
  validate(settings_);
}

void WrenchEstimator::observe(double t, const Vec12& x, const Vec8& u_since_last) {
  if (!std::isfinite(t) || !x.allFinite() || !u_since_last.allFinite()) return;
  if (!history_.empty()) {
    if (t < history_.back().t) history_.clear();
    else if (t == history_.back().t) history_.pop_back();
  }
  history_.push_back({t, x, u_since_last});
  while (history_.size() > 2 && history_[1].t <= t - settings_.window) history_.pop_front();
  estimate();
}

void WrenchEstimator::reset() {
  history_.clear();
  wrench_.setZero();
  valid_ = false;
}

void WrenchEstimator::estimate() {
  wrench_.setZero();
  valid_ = false;
  if (history_.size() < 2) return;
  const Mat6& M = model_.massMatrix();
  Mat6 normal = Mat6::Zero();
  Vec6 rhs = Vec6::Zero();
  double span = 0.0;
  for (size_t k = 0; k + 1 < history_.size(); ++k) {
    const Sample& s0 = history_[k];
    const Sample& s1 = history_[k + 1];
    const double h = s1.t - s0.t;
    if (!(h > 0.0) || h > settings_.max_sample_gap) continue;  // a dropout
    Vec12 x1 = s1.x;
    for (int i = 0; i < 3; ++i)
      x1(idx::kAtt + i) = unwrapNear(x1(idx::kAtt + i), s0.x(idx::kAtt + i));
    const Vec12 x_mid = 0.5 * (s0.x + x1);
    const Vec6 rate_model = model_.f(x_mid, s1.u, Vec6::Zero()).segment<6>(idx::kLin);
    const Vec6 y = M * ((x1.segment<6>(idx::kLin) - s0.x.segment<6>(idx::kLin)) / h - rate_model);
    if (settings_.frame == WrenchFrame::kBody) {
      normal.diagonal().array() += h;
      rhs += h * y;
    } else {
      const Mat3 Rt = rotation(x_mid.segment<3>(idx::kAtt)).transpose();
      Mat6 B = Mat6::Zero();
      B.topLeftCorner<3, 3>() = Rt;
      B.bottomRightCorner<3, 3>() = Rt;
      normal.noalias() += h * B.transpose() * B;
      rhs.noalias() += h * B.transpose() * y;
    }
    span += h;
  }
  const double min_span = std::min(settings_.min_span, settings_.window);
  if (span <= 0.0 || span < min_span - 1e-9) return;
  normal /= span;
  rhs /= span;
  normal.diagonal().array() += settings_.regularisation;
  const Vec6 w = normal.ldlt().solve(rhs);
  if (w.allFinite()) {
    wrench_ = w;
    valid_ = true;
  }
}

}  // namespace auv_docking
