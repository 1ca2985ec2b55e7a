#pragma once
// The AUV's recent odometry, and its state at an instant averaged over a window
// (docs/camera.md#camera-pose). ROS-free.
//
// A camera pose enters the world frame through the AUV's odometry at the exposure, and with it
// that one sample's error. Each sample of the window before the exposure, carried to the
// exposure with the odometry's own velocities (trapezoidal integration of the world-frame
// velocity R(Θ) ν and of the Euler rates J(Θ) ω between consecutive samples), is an estimate of
// the same pose with its own error; their mean has that error divided by about the square root
// of their number.
#include <deque>

#include "auv_docking/model/types.h"

namespace auv_docking {

class OdometryHistory {
 public:
  /** `window` [s], >= 0: the samples stamped in [t − window, t] are averaged; 0 keeps only the
   *  newest sample at or before t. `keep` [s]: how far back from the newest sample queries can
   *  reach (at least the window). */
  explicit OdometryHistory(double window, double keep = 0.0);

  /** Record one odometry sample (12-state; stamps in increasing order, else ignored). Samples
   *  older than keep + window before the newest are dropped. */
  void add(double t, const Vec12& x);
  void clear() { samples_.clear(); }

  /** The state at t from the samples stamped in [t − window, t] (`max_gap` [s]: the newest of
   *  them at most this far before t). Position and attitude are the carried samples' mean,
   *  the velocities the newest sample's. False when no sample qualifies. */
  bool stateAt(double t, double max_gap, Vec12* x, int* samples) const;

  double window() const { return window_; }

 private:
  struct Sample {
    double t;
    Vec12 x;
    Vec3 p_dot;      ///< world-frame velocity R(Θ) ν
    Vec3 theta_dot;  ///< Euler rates J(Θ) ω
  };
  double window_, keep_;
  std::deque<Sample> samples_;
};

/** Add the error of a camera pose taken from `samples` odometry samples (OdometryHistory) to a
 *  DS pose's covariance (p [m], Θ [rad]): per sample, position σ² + (attitude σ · range)² and
 *  attitude σ², divided by the number of samples. */
void addCameraPoseError(Mat6* covariance, double range, double position_sigma,
                        double attitude_sigma, int samples);

}  // namespace auv_docking
