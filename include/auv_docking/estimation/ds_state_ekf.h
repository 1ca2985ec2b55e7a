#pragma once
// Kalman filter of the docking station's state from camera poses (docs/camera.md#estimator), in
// the AUV's navigation (world) frame.
//
// State s = [p (world, 3), Θ (ZYX Euler, 3), ṗ (world, 3), Θ̇ (3)], a constant-velocity model
// driven by white-noise accelerations of spectral density q (per axis, Q = q [[h³/3, h²/2],
// [h²/2, h]] over a step h). The measurement is the DS pose (p, Θ), so both the model and the
// measurement are linear in s (the Euler-angle innovation wrapped to (−π, π]): the EKF is a
// Kalman filter here.
//
// Delayed measurements are fused at their stamps: the filter keeps the measurements of the last
// buffer_window seconds and the state before the oldest of them; a measurement is inserted in
// stamp order and the buffer re-filtered from that state. Each measurement is gated on its
// normalised innovation squared (NIS, a Mahalanobis distance, χ² with 6 dof). Between
// measurements the state is predicted, so a dropout is bridged with a growing covariance; an
// estimate is stale when its last accepted measurement is older than stale_age or its position
// σ exceeds stale_position_sigma.
#include <deque>

#include "auv_docking/model/kinematics.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

struct DsEkfSettings {
  /** Spectral density of the white-noise linear acceleration [m²/s³]; > 0. */
  double accel_noise_linear = 0.02;
  /** Spectral density of the white-noise Euler-angle acceleration [rad²/s³]; > 0. */
  double accel_noise_angular = 0.02;
  /** NIS above which a measurement is rejected (χ²₆: 22.46 keeps 99.9 % of good ones); > 0. */
  double gate_chi2 = 22.46;
  /** How far back a delayed measurement is still fused [s]; >= 0. */
  double buffer_window = 1.0;
  /** Age of the last accepted measurement beyond which the estimate is stale [s]; > 0. */
  double stale_age = 1.0;
  /** Position σ (the largest of the position covariance) beyond which it is stale [m]; > 0. */
  double stale_position_sigma = 0.1;
  /** σ of the velocity and the Euler rates taken at the first measurement [m/s, rad/s]; > 0. */
  double initial_velocity_sigma = 0.3;
  double initial_angular_rate_sigma = 0.3;
  /** The camera's pose at an exposure from the AUV odometry of this window before it, averaged
   *  (OdometryHistory) [s]; 0 = the exposure's sample alone. In [0, 1]. Not used by the filter
   *  itself but by the two that feed it camera poses (CameraLocalization, ds_estimator_node). */
  double odometry_window = 0.0;
};

/** Throws std::invalid_argument naming the first bad field and its value. */
void validate(const DsEkfSettings& settings);

/** A DS pose measured at `stamp` in the world frame, with the covariance of (p [m], Θ [rad]). */
struct DsPoseObservation {
  double stamp = 0.0;
  Pose pose;
  Mat6 covariance = Mat6::Identity();
};

enum class ObservationStatus {
  /** The first measurement, which sets the state. */
  kInitialised,
  kAccepted,
  /** NIS above gate_chi2. */
  kRejectedOutlier,
  /** Older than the buffer (the state before the buffer is final). */
  kTooOld,
  /** A non-finite stamp, pose or covariance, or a covariance that is not positive definite. */
  kInvalid,
};

struct ObservationResult {
  ObservationStatus status = ObservationStatus::kInvalid;
  /** Its NIS (0 unless gated). */
  double nis = 0.0;
};

class DsStateEkf {
 public:
  /** Throws std::invalid_argument for bad settings. */
  explicit DsStateEkf(const DsEkfSettings& settings);

  /** Fuse a measurement at its stamp (see the file comment). */
  ObservationResult addObservation(const DsPoseObservation& z);
  /** Forget everything (the next measurement initialises). */
  void reset();

  bool initialised() const { return initialised_; }
  /** s = [p, Θ, ṗ, Θ̇] predicted to time t (from the newest fused measurement; a t before it gives
   *  the state at that measurement). Zero before the first measurement. */
  Vec12 filterState(double t) const;
  /** Its covariance at t. */
  Mat12 covariance(double t) const;
  /** The DS 12-state in the package's layout [p, Θ, v (body), ω (body)] at t (model/types.h). */
  Vec12 dsState(double t) const;

  /** t minus the stamp of the newest accepted measurement [s]; infinite before the first. */
  double age(double t) const;
  /** √(largest eigenvalue of the position covariance) at t [m]; infinite before the first. */
  double positionSigma(double t) const;
  /** age(t) > stale_age or positionSigma(t) > stale_position_sigma (true before the first). */
  bool stale(double t) const;

  /** Measurements accepted (the first included) and rejected by the gate so far; a measurement
   *  re-filtered after a delayed one counts once, with its last decision. */
  int acceptedCount() const;
  int rejectedCount() const;
  const DsEkfSettings& settings() const { return settings_; }

 private:
  struct Filtered {
    double t = 0.0;
    Vec12 s = Vec12::Zero();
    Mat12 P = Mat12::Zero();
  };
  struct Entry {
    DsPoseObservation z;
    ObservationResult result;
    Filtered after;
  };
  Filtered predict(const Filtered& f, double t) const;
  ObservationResult update(Filtered* f, const DsPoseObservation& z) const;
  void refilter();
  void prune();

  DsEkfSettings settings_;
  bool initialised_ = false;
  /** The state before the oldest buffered measurement (or the initialising one). */
  Filtered base_;
  std::deque<Entry> buffer_;
  double newest_stamp_ = 0.0;
  double last_accepted_stamp_ = 0.0;
  int folded_accepted_ = 0;
  int folded_rejected_ = 0;
};

}  // namespace auv_docking
