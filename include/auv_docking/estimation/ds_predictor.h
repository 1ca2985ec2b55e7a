#pragma once
// Docking-station motion predictors (docs/ocp.md#pipeline step 3, thesis (3.2)-(3.3)). ROS-free.
#include <deque>
#include <memory>
#include <string>

#include "auv_docking/model/mpc_model.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

enum class PredictorType {
  kFixed,              ///< fixed goal: the current DS state repeated over the horizon (3.2)
  kFreeDrift,          ///< dynamic goal: the DS model with zero input, as in the thesis (3.3)
  kDisturbanceAware,   ///< dynamic goal: the DS model driven by a wrench estimated from odometry
};
PredictorType predictorFromString(const std::string& name);  // "fixed" | "free_drift" | "disturbance_aware"; throws ConfigError
const char* toString(PredictorType type);

class DsPredictor {
 public:
  virtual ~DsPredictor() = default;
  /** Record one DS odometry sample (time [s], 12-state). Samples arrive in time order. */
  virtual void observe(double t, const Vec12& x_ds) = 0;
  /** States at steps 1..steps after x_ds_now, spaced dt (12 × steps). */
  virtual Eigen::MatrixXd predict(const Vec12& x_ds_now, int steps, double dt) const = 0;
  /** Forget the history. */
  virtual void reset() = 0;
  /** The world-frame wrench (Fx, Fy, Fz, Mx, My, Mz) [N, N·m] the predictor drives the DS model
   *  with: zero for the fixed and free-drift predictors, and for the disturbance-aware one until
   *  it has enough history. For diagnostics. */
  virtual Vec6 estimatedWrench() const { return Vec6::Zero(); }
};

struct PredictorSettings {
  PredictorType type = PredictorType::kDisturbanceAware;
  /** Integration sub-steps per MPC step for the DS prediction (RK4). */
  int substeps = 1;
  /** History window used to estimate the disturbance wrench [s]. */
  double estimation_window = 0.5;
  /** Tikhonov regularisation of the wrench least squares (pulls the estimate toward 0). It is
   *  relative: the estimate is the window's time-averaged wrench divided by (1 + this). */
  double estimation_regularisation = 1e-6;
  /** Shortest history span that gives a wrench estimate; below it the disturbance-aware
   *  predictor drifts freely (a short span amplifies velocity noise). Capped at
   *  estimation_window [s]. */
  double min_estimation_span = 0.2;
  /** Consecutive odometry samples further apart than this are not used for the estimate
   *  (a dropout or a paused simulation) [s]. */
  double max_sample_gap = 0.2;
};

/** The DS is the same vehicle as the AUV with no thrusters (docs/model.md): `ds_model` is its MPC
 *  model. */
std::unique_ptr<DsPredictor> makePredictor(const PredictorSettings& settings, const MpcModel& ds_model);

}  // namespace auv_docking
