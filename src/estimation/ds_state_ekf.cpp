#include "auv_docking/estimation/ds_state_ekf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "auv_docking/common/config_error.h"

namespace auv_docking {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void requirePositive(const char* name, double v) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw std::invalid_argument(std::string(name) + ": must be a positive finite number, got " +
                                valueText(v));
}

/** Wrap roll and yaw to (−π, π]; pitch stays (the filter never crosses ±π/2 on a DS). */
void wrapAttitude(Vec12* s) {
  (*s)(3) = wrapAngle((*s)(3));
  (*s)(5) = wrapAngle((*s)(5));
}

bool finiteObservation(const DsPoseObservation& z) {
  if (!std::isfinite(z.stamp) || !z.pose.p.allFinite() || !z.pose.rpy.allFinite() ||
      !z.covariance.allFinite())
    return false;
  const Eigen::LLT<Mat6> llt(0.5 * (z.covariance + z.covariance.transpose()));
  return llt.info() == Eigen::Success;
}

}  // namespace

void validate(const DsEkfSettings& s) {
  requirePositive("accel_noise_linear", s.accel_noise_linear);
  requirePositive("accel_noise_angular", s.accel_noise_angular);
  requirePositive("gate_chi2", s.gate_chi2);
  if (!(s.buffer_window >= 0.0) || !std::isfinite(s.buffer_window))
    throw std::invalid_argument("buffer_window: must be a non-negative number of seconds, got " +
                                valueText(s.buffer_window));
  requirePositive("stale_age", s.stale_age);
  requirePositive("stale_position_sigma", s.stale_position_sigma);
  requirePositive("initial_velocity_sigma", s.initial_velocity_sigma);
  requirePositive("initial_angular_rate_sigma", s.initial_angular_rate_sigma);
  if (!(s.odometry_window >= 0.0 && s.odometry_window <= 1.0))
    throw std::invalid_argument("odometry_window: must be in [0, 1] s, got " +
                                valueText(s.odometry_window));
}

DsStateEkf::DsStateEkf(const DsEkfSettings& settings) : settings_(settings) { validate(settings_); }

void DsStateEkf::reset() {
  initialised_ = false;
  buffer_.clear();
  base_ = Filtered();
  newest_stamp_ = last_accepted_stamp_ = 0.0;
  folded_accepted_ = folded_rejected_ = 0;
}

DsStateEkf::Filtered DsStateEkf::predict(const Filtered& f, double t) const {
  const double h = t - f.t;
  if (!(h > 0.0)) return f;
  // Constant velocity: s⁺ = F s, F = [[I, h I], [0, I]] per (pose, rate) pair.
  Mat12 F = Mat12::Identity();
  F.block<6, 6>(0, 6) = h * Mat6::Identity();
  Mat12 Q = Mat12::Zero();
  for (int i = 0; i < 6; ++i) {
    const double q = i < 3 ? settings_.accel_noise_linear : settings_.accel_noise_angular;
    Q(i, i) = q * h * h * h / 3.0;
    Q(i, i + 6) = Q(i + 6, i) = q * h * h / 2.0;
    Q(i + 6, i + 6) = q * h;
  }
  Filtered out;
  out.t = t;
  out.s = F * f.s;
  wrapAttitude(&out.s);
  out.P = F * f.P * F.transpose() + Q;
  return out;
}

ObservationResult DsStateEkf::update(Filtered* f, const DsPoseObservation& z) const {
  // H = [I₆ 0]: the innovation is the pose error, the Euler angles' wrapped.
  Vec6 y;
  y.head<3>() = z.pose.p - f->s.head<3>();
  for (int i = 0; i < 3; ++i) y(3 + i) = wrapAngle(z.pose.rpy(i) - f->s(3 + i));
  const Mat6 S = f->P.topLeftCorner<6, 6>() + z.covariance;
  const Eigen::LDLT<Mat6> S_ldlt(S);
  ObservationResult result;
  result.nis = y.dot(S_ldlt.solve(y));
  if (!(result.nis <= settings_.gate_chi2)) {
    result.status = ObservationStatus::kRejectedOutlier;
    return result;
  }
  // K = P Hᵀ S⁻¹; Joseph form keeps P symmetric and positive.
  const Eigen::Matrix<double, 12, 6> K = S_ldlt.solve(f->P.topRows<6>()).transpose();
  f->s += K * y;
  wrapAttitude(&f->s);
  Mat12 IKH = Mat12::Identity();
  IKH.leftCols<6>() -= K;
  f->P = IKH * f->P * IKH.transpose() + K * z.covariance * K.transpose();
  f->t = std::max(f->t, z.stamp);
  result.status = ObservationStatus::kAccepted;
  return result;
}

ObservationResult DsStateEkf::addObservation(const DsPoseObservation& z_in) {
  if (!finiteObservation(z_in)) return {ObservationStatus::kInvalid, 0.0};
  DsPoseObservation z = z_in;
  z.covariance = 0.5 * (z.covariance + z.covariance.transpose());
  if (!initialised_) {
    initialised_ = true;
    base_.t = z.stamp;
    base_.s.setZero();
    base_.s.head<3>() = z.pose.p;
    for (int i = 0; i < 3; ++i) base_.s(3 + i) = wrapAngle(z.pose.rpy(i));
    wrapAttitude(&base_.s);
    base_.P.setZero();
    base_.P.topLeftCorner<6, 6>() = z.covariance;
    base_.P.block<3, 3>(6, 6) =
        settings_.initial_velocity_sigma * settings_.initial_velocity_sigma * Mat3::Identity();
    base_.P.block<3, 3>(9, 9) = settings_.initial_angular_rate_sigma *
                                settings_.initial_angular_rate_sigma * Mat3::Identity();
    newest_stamp_ = last_accepted_stamp_ = z.stamp;
    folded_accepted_ = 1;
    return {ObservationStatus::kInitialised, 0.0};
  }
  if (z.stamp < base_.t) return {ObservationStatus::kTooOld, 0.0};
  // Insert after the measurements with the same or an earlier stamp.
  auto at = std::upper_bound(buffer_.begin(), buffer_.end(), z.stamp,
                             [](double t, const Entry& e) { return t < e.z.stamp; });
  const std::size_t index = static_cast<std::size_t>(at - buffer_.begin());
  Entry entry;
  entry.z = z;
  buffer_.insert(at, entry);
  newest_stamp_ = std::max(newest_stamp_, z.stamp);
  refilter();
  const ObservationResult result = buffer_[index].result;
  prune();
  return result;
}

void DsStateEkf::refilter() {
  Filtered f = base_;
  for (Entry& e : buffer_) {
    f = predict(f, e.z.stamp);
    e.result = update(&f, e.z);
    e.after = f;
    if (e.result.status == ObservationStatus::kAccepted)
      last_accepted_stamp_ = std::max(last_accepted_stamp_, e.z.stamp);
  }
}

void DsStateEkf::prune() {
  // Keep at least the newest measurement, whose posterior is the head of the filter.
  while (buffer_.size() > 1 && buffer_.front().z.stamp < newest_stamp_ - settings_.buffer_window) {
    const Entry& e = buffer_.front();
    (e.result.status == ObservationStatus::kAccepted ? folded_accepted_ : folded_rejected_) += 1;
    base_ = e.after;
    buffer_.pop_front();
  }
}

Vec12 DsStateEkf::filterState(double t) const {
  if (!initialised_) return Vec12::Zero();
  return predict(buffer_.empty() ? base_ : buffer_.back().after, t).s;
}

Mat12 DsStateEkf::covariance(double t) const {
  if (!initialised_) return Mat12::Identity() * kInf;
  return predict(buffer_.empty() ? base_ : buffer_.back().after, t).P;
}

Vec12 DsStateEkf::dsState(double t) const {
  const Vec12 s = filterState(t);
  Vec12 x;
  x.head<6>() = s.head<6>();
  const Vec3 rpy = s.segment<3>(3);
  // v = Rᵀ ṗ (2.10); ω = J(Θ)⁻¹ Θ̇ (2.11).
  x.segment<3>(idx::kLin) = rotation(rpy).transpose() * s.segment<3>(6);
  x.segment<3>(idx::kAng) = eulerRateMatrix(rpy).lu().solve(s.segment<3>(9));
  return x;
}

double DsStateEkf::age(double t) const {
  return initialised_ ? t - last_accepted_stamp_ : kInf;
}

double DsStateEkf::positionSigma(double t) const {
  if (!initialised_) return kInf;
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(covariance(t).topLeftCorner<3, 3>());
  const double v = eig.eigenvalues().maxCoeff();
  // A covariance that is not finite is no certainty at all (std::max(0, NaN) would be 0).
  if (!std::isfinite(v)) return kInf;
  return std::sqrt(std::max(0.0, v));
}

bool DsStateEkf::stale(double t) const {
  return !initialised_ || !(age(t) <= settings_.stale_age) ||
         !(positionSigma(t) <= settings_.stale_position_sigma);
}

int DsStateEkf::acceptedCount() const {
  int n = folded_accepted_;
  for (const Entry& e : buffer_) n += e.result.status == ObservationStatus::kAccepted;
  return n;
}

int DsStateEkf::rejectedCount() const {
  int n = folded_rejected_;
  for (const Entry& e : buffer_) n += e.result.status == ObservationStatus::kRejectedOutlier;
  return n;
}

}  // namespace auv_docking
