#pragma once
// Windowed least-squares estimate of the wrench that a vehicle's MPC model leaves unexplained,
// from its odometry and the thrust it was given. One estimator, two vehicles (docs/model.md):
//   - the DS predictor drives the DS model with it (world frame: the pushes on a hanging DS are
//     fixed in the world while the DS turns under them);
//   - the offset-free MPC adds it to the AUV model as τ̂ (body frame), held over the horizon.
//
// Between two samples k, k+1 (gap h_k, input u_k in effect over the interval) the model says
//   M (ν_{k+1} − ν_k)/h_k ≈ M f_ν(x̄_k, u_k) + τ,   x̄_k the interval's mid state,
// so each interval measures y_k = M ((ν_{k+1} − ν_k)/h_k − f_ν(x̄_k, u_k)) = B_k w, with B_k = I
// (body frame) or blockdiag(R̄_kᵀ, R̄_kᵀ) (world frame, R̄_k body→world at the mid attitude).
// The estimate minimises (1/T) Σ_k h_k ‖y_k − B_k w‖² + λ‖w‖², T = Σ_k h_k. The h_k weighting
// makes the M Δν/h terms telescope to M (ν_end − ν_start)/T, so velocity noise enters through the
// window's two end samples only, not once per sample. Force and torque stay separate blocks.
// With less than min_span of usable history the estimate is zero (and valid() false).
#include <deque>

#include "auv_docking/model/mpc_model.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

enum class WrenchFrame { kWorld, kBody };

struct WrenchEstimatorSettings {
  /** Frame of the estimated wrench (and of wrench()). */
  WrenchFrame frame = WrenchFrame::kWorld;
  /** History window [s]; > 0. */
  double window = 0.5;
  /** Relative Tikhonov regularisation λ (pulls the estimate toward 0); >= 0. */
  double regularisation = 1e-6;
  /** Shortest usable history span that gives an estimate [s] (capped at window); >= 0. */
  double min_span = 0.2;
  /** Consecutive samples further apart than this are not used (a dropout, a pause) [s]; > 0. */
  double max_sample_gap = 0.2;
};

class WrenchEstimator {
 public:
  /** `model` is the vehicle's MPC model; its own wrench offset is ignored (the estimate is of
   *  what the model without τ̂ leaves unexplained). Throws std::invalid_argument for settings
   *  out of range, naming the field and the value. */
  WrenchEstimator(const WrenchEstimatorSettings& settings, const MpcModel& model);

  /** One odometry sample at time t [s], with the input that was in effect since the previous
   *  sample (zero for a vehicle without thrusters). Non-finite samples are ignored; a time that
   *  goes back clears the history (a restarted simulation); a repeated stamp replaces the last. */
  void observe(double t, const Vec12& x, const Vec8& u_since_last = Vec8::Zero());

  void reset();

  /** True once the history spans min_span. */
  bool valid() const { return valid_; }
  /** The estimate (F, M) in the settings' frame [N, N·m]; zero until valid. */
  const Vec6& wrench() const { return wrench_; }
  const WrenchEstimatorSettings& settings() const { return settings_; }

 private:
  struct Sample {
    double t;
    Vec12 x;
    Vec8 u;  ///< input over the interval that ends at this sample
  };
  void estimate();

  WrenchEstimatorSettings settings_;
  MpcModel model_;
  std::deque<Sample> history_;
  Vec6 wrench_ = Vec6::Zero();
  bool valid_ = false;
};

}  // namespace auv_docking
