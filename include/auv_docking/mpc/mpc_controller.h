#pragma once
// The docking NMPC loop (docs/ocp.md#pipeline, Fig. 4.1): predict the DS, build DP references,
// solve the OCP of docs/ocp.md with Ipopt, return u_0 and keep the shifted solution as the next
// guess. ROS-free. (mpc_settings.h holds MpcSettings and its loader.)
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "auv_docking/model/hold_reference.h"
#include "auv_docking/model/vehicle_config.h"
#include "auv_docking/model/types.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {

/** Outcome of one solve. */
enum class SolveStatus { kSolved, kAcceptable, kBudgetHit, kInfeasible, kFailed };
const char* toString(SolveStatus status);

/** Where a period's command came from (docs/ocp.md#compute-pressure). */
enum class CommandSource {
  kSolution,    ///< u_0 of this period's solve
  kPlan,        ///< the last usable plan's input for this period (a fallback within its age)
  kStabilising,  ///< the stabilising law (a fallback past the plan's age, or without a plan)
  kRecovery      ///< the stabilising law flying the AUV back into the attitude envelope
};
const char* toString(CommandSource source);

/** One control period's measurements. */
struct MpcInput {
  /** Stamp of the measurements [s]. */
  double stamp = 0.0;
  /** When the command takes effect [s] (>= stamp; NaN: at the stamp). With delay compensation
   *  on, the AUV and DS states are predicted from the stamp to this time plus
   *  delay_compensation.extra_latency before the solve. */
  double apply_time = std::numeric_limits<double>::quiet_NaN();
  Vec12 x_auv = Vec12::Zero();
  Vec12 x_ds = Vec12::Zero();
  /** The mean thrust that acted on the AUV between the previous AUV sample and this one [N]
   *  (thrust feedback), if there is one. */
  bool has_thrust_feedback = false;
  Vec8 thrust_since_last = Vec8::Zero();
  /** Wall-clock time this period has already spent before step() was called [ms], >= 0: the
   *  solve's budget (time_budget_ms) is counted from when the period's measurements arrived,
   *  so that the command meets the period's deadline after a wait for them (mpc_node waits for
   *  the DS estimator's answer to each odometry, and for the thrust feedback). The solve gets
   *  time_budget_ms minus this; none left, it stops before its first iteration (a fallback,
   *  counted as a budget hit). 0 in-process. */
  double budget_used_ms = 0.0;
  /** hold() only: what the stabilising law holds (a search for the DS, docs/camera.md#search);
   *  inactive: level and brake. */
  HoldReference hold_reference;

  /** The input of one period of a loop: states stamped `stamp`, the command acting at
   *  `apply_time`, with the thrust that acted since the previous sample. */
  static MpcInput withFeedback(double stamp, double apply_time, const Vec12& x_auv,
                               const Vec12& x_ds, const Vec8& thrust_since_last) {
    MpcInput in;
    in.stamp = stamp;
    in.apply_time = apply_time;
    in.x_auv = x_auv;
    in.x_ds = x_ds;
    in.has_thrust_feedback = true;
    in.thrust_since_last = thrust_since_last;
    return in;
  }
};

struct MpcResult {
  /** Thrust command to apply now [N]; always finite and within the bounds (fallback if needed). */
  Vec8 command = Vec8::Zero();
  SolveStatus status = SolveStatus::kFailed;
  /** True when `command` is the fallback rather than u_0 of this solve: the solve was not
   *  usable, or it was stopped before its first iteration (its unimproved guess). */
  bool used_fallback = true;
  /** Where `command` came from; kStabilising and kRecovery mean degraded. */
  CommandSource command_source = CommandSource::kStabilising;
  bool degraded() const {
    return command_source == CommandSource::kStabilising || command_source == CommandSource::kRecovery;
  }
  /** The command is the attitude recovery's (constraints.attitude.recovery), not the solver's
   *  or the fallback's; `used_fallback` and `status` still say what the solver did. */
  bool recovery() const { return command_source == CommandSource::kRecovery; }
  /** Consecutive fallbacks up to and including this period (0 when this one is not). */
  int fallback_chain = 0;
  /** The time the initial state was predicted over (delay compensation) [s]; 0 without it. */
  double compensated_delay = 0.0;
  /** How far past the DS connector the references aimed this period [m]
   *  (approach_corridor.insertion_depth, faded off the funnel's axis). */
  double insertion_depth = 0.0;
  /** The horizon this period solved over [steps]: mpc.horizon, or degradation.reduced_horizon
   *  under compute pressure. */
  int horizon = 0;
  /** Wall time of the solve [ms]. */
  double solve_ms = 0.0;
  int iterations = 0;
  /** Optimal cost J of docs/ocp.md (NaN if no solution). */
  double cost = 0.0;
  /** Predicted AUV states x_0..x_ph (12 × (ph+1)). */
  Eigen::MatrixXd predicted_auv;
  /** DP references r_1..r_ph (12 × ph), after angle unwrapping: the predicted DP path. */
  Eigen::MatrixXd reference;
  /** Predicted (or repeated) DS states at steps 1..ph (12 × ph). */
  Eigen::MatrixXd predicted_ds;
  /** Largest FOV constraint value over the horizon (> 0 means violated) [m]. */
  double max_fov_violation = 0.0;
  /** Entries of the solver's first input u_0 beyond the thrust bounds (by more than
   *  kThrustBoundTolerance) before `command` clamped it; 0 when the solve was not usable (the
   *  command is a fallback). Interior-point iterates keep the bounds, so a count is a fault of
   *  the plan. */
  int plan_bound_violations = 0;
  /** τ̂, the AUV body wrench the offset-free MPC held over this horizon [N, N·m] (zero when
   *  offset_free is off or the estimate has too little history). */
  Vec6 wrench_estimate = Vec6::Zero();

  // ---- additions (nmpc) ----
  /** The primal initial guess this solve started from: inputs u_0..u_{ch−1} (8 × ch) and states
   *  x_1..x_ph (12 × ph), after the 2π re-alignment of its angles (for the benchmark dump). */
  Eigen::MatrixXd guess_u;
  Eigen::MatrixXd guess_x;
  /** The plan's inputs u_0..u_{ch−1} (8 × ch); u_i = u_{ch−1} beyond (the guess when no
   *  solution was usable). */
  Eigen::MatrixXd planned_u;
  /** The dual initial guess this solve started from (Ipopt's λ, z_L, z_U in DockingNlp's
   *  layout); empty when the solve had none (primal warm start, first solve, after a reset). */
  std::vector<double> guess_lambda, guess_z_l, guess_z_u;
  /** Wall time spent in the TNLP's eval_* callbacks during this solve [ms] (profiling). */
  double eval_ms = 0.0;
  /** Wall time spent in the linear solver (MUMPS) during this solve [ms] (profiling). */
  double linsolve_ms = 0.0;
};

class MpcController {
 public:
  MpcController(const MpcSettings& settings, const VehicleConfig& auv, const VehicleConfig& ds);
  ~MpcController();

  /** One control period at time t [s]: measured AUV and DS states. Records the DS state in the
   *  predictor's history. Never throws for finite input; returns the fallback for non-finite. */
  MpcResult step(double t, const Vec12& x_auv, const Vec12& x_ds);
  /** The same, with the mean thrust that acted on the AUV between the previous AUV sample and
   *  this one [N] (thrust feedback: the plant's applied thrust, after any delay, saturation,
   *  watchdog or lag). The offset-free estimate τ̂ pairs each odometry interval with it; the
   *  overload above assumes the previous command acted over the whole interval instead, which
   *  is only true when the command lands at the odometry instant. Ignored when offset_free is
   *  off; a non-finite entry falls back to the previous command. */
  MpcResult step(double t, const Vec12& x_auv, const Vec12& x_ds, const Vec8& thrust_since_last);
  /** The same, with the time the command takes effect (delay compensation) and the optional
   *  thrust feedback in one struct: the overloads above are this with apply_time = t. */
  MpcResult step(const MpcInput& input);

  /** A period without a usable DS state (the camera's estimate is stale, docs/camera.md#closed-loop):
   *  no solve; the stabilising law's command at input.x_auv (levels and brakes the AUV,
   *  cancelling the offset-free τ̂, which keeps tracking the AUV's odometry and thrust; input.x_ds
   *  is ignored). The plan, the warm start and the DS predictor's history are dropped, so the
   *  next step() starts cold from the DS state it is given. command_source kStabilising,
   *  status kFailed (nothing was solved), used_fallback false. Never throws; finite command. */
  MpcResult hold(const MpcInput& input);

  /** Forget warm start and DS history. */
  void reset();

  /** One solve on the given states, then reset(): Ipopt's set-up, the KKT solver's analysis of
   *  the problem's structure and the first touch of its memory happen here, not
   *  in the first control period, which then starts cold as after reset(). Returns that solve's
   *  wall time [ms]. */
  double prepare(const Vec12& x_auv, const Vec12& x_ds);

  const MpcSettings& settings() const;

  /** Change the wall-clock budget per solve [ms] (0: none) from the next period on, e.g. when
   *  the companion computer's load changes. Throws ConfigError for a negative or non-finite
   *  value. */
  void setTimeBudget(double time_budget_ms);

  /** The DP of the AUV body frame in the DS frame that the references aimed at in the last
   *  step, η_dp^ds (docs/model.md#docked-pose), moved the period's insertion depth along the
   *  DS's −x when the corridor is on (MpcResult::insertion_depth). */
  const Pose& dockedPoseInDs() const;

 private:
  MpcResult guardedStep(const MpcInput& input);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auv_docking
