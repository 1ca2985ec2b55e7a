#pragma once
// In-process closed-loop docking episode (docs/scenarios.md): the UnderwaterSimulator (full Fossen
// model) as the plant, a DisturbanceProfile pushing the DS, noisy and delayed odometry of both
// vehicles, and any controller called once per control period, all in lockstep in one thread with
// no ROS. The ground-truth docking, settle and co-visibility figures come from
// DockingMetricsTracker (model/docking_metrics.h, the same code as the ROS run recorder), sampled
// every odometry period; solve times and the safety counters (thrust bounds, NaN, deadline
// misses) are measured here, so that the evaluation grid and the Monte Carlo campaign measure
// every run the same way.
//
// The runner does not depend on the MPC library: closed_loop_mpc.h adapts MpcController to
// EpisodeController (header-only, for the tools that link auv_docking_mpc).
#include <string>
#include <vector>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/disturbance.h"
#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/model/types.h"
#include "auv_docking/sim/camera_localization.h"
#include "auv_docking/sim/simulator.h"

namespace auv_docking {

/** What a controller returns for one control period. */
struct ControlOutput {
  /** Thrust command [N]; the runner counts entries outside the bounds or non-finite. */
  Vec8 command = Vec8::Zero();
  /** The solver's own wall time for this period [ms] (0 if the controller has no solver). */
  double solve_ms = 0.0;
  /** Solver iterations (0 if none). */
  int iterations = 0;
  /** The solve did not converge (not solved / acceptable): budget hit, infeasible or failed. */
  bool solver_failed = false;
  /** The command is a fallback, not the solution of this period. */
  bool used_fallback = false;
  /** The solve was stopped by its wall-clock budget (or iteration limit). */
  bool budget_hit = false;
  /** The command comes from the controller's stabilising law, not from a plan. */
  bool degraded = false;
  /** ... as the attitude recovery (a subset of degraded). */
  bool recovery = false;
  /** A holdAt() period: no DS estimate, the controller holds station (not counted as degraded). */
  bool hold = false;
  /** Entries of the controller's own plan (the solver's u_0) beyond the thrust bounds before it
   *  clamped them into `command` (MpcResult::plan_bound_violations). */
  int plan_bound_violations = 0;
};

/** A feedback law, called once per control period with the measured (noisy, delayed) states. */
class EpisodeController {
 public:
  virtual ~EpisodeController() = default;
  /** `t_measurement` is the time stamp of the measurements [s] (the control time minus the
   *  odometry delay). */
  virtual ControlOutput control(double t_measurement, const Vec12& x_auv_measured,
                                const Vec12& x_ds_measured) = 0;
  /** What runEpisode calls: the same, with the plant's thrust feedback, the mean thrust applied
   *  between the previous measurement's stamp and this one [N] (zero at the first call). A
   *  controller that does not use it keeps the default, which calls control(). */
  virtual ControlOutput controlWithFeedback(double t_measurement, const Vec12& x_auv_measured,
                                            const Vec12& x_ds_measured,
                                            const Vec8& /*thrust_since_last*/) {
    return control(t_measurement, x_auv_measured, x_ds_measured);
  }
  /** What runEpisode calls: the same, with the control instant `t_control` [s], when the command
   *  takes effect on the plant (t_measurement plus the odometry delay). A controller that does
   *  not compensate the delay keeps the default, which calls controlWithFeedback(). */
  virtual ControlOutput controlAt(double t_control, double t_measurement, const Vec12& x_auv_measured,
                                  const Vec12& x_ds_measured, const Vec8& thrust_since_last) {
    return controlWithFeedback(t_measurement, x_auv_measured, x_ds_measured, thrust_since_last);
  }
  /** What runEpisode calls instead of controlAt() while there is no usable DS state (the camera
   *  localization's estimate is stale): hold station, do not fly to a guessed pose; `reference`
   *  is the search for the tags (CameraLocalization::holdReference, docs/camera.md#search). The default
   *  commands zero thrust; MpcEpisodeController commands the MPC's stabilising law. The output
   *  should set `hold`. */
  virtual ControlOutput holdAt(double /*t_control*/, double /*t_measurement*/,
                               const Vec12& /*x_auv_measured*/, const Vec8& /*thrust_since_last*/,
                               const HoldReference& /*reference*/) {
    ControlOutput out;
    out.hold = true;
    return out;
  }
};

/** Odometry imperfections (beyond the thesis, docs/scenarios.md): white Gaussian noise on every
 *  state component of each odometry sample, and a constant transport delay (a FIFO of samples). */
struct OdometryNoiseSettings {
  /** σ of the position noise, per axis [m]. */
  double position_sigma = 0.0;
  /** σ of the Euler-angle noise, per angle [rad]. */
  double attitude_sigma = 0.0;
  /** σ of the body linear-velocity noise, per axis [m/s]. */
  double linear_velocity_sigma = 0.0;
  /** σ of the body angular-rate noise, per axis [rad/s]. */
  double angular_velocity_sigma = 0.0;
  /** Odometry delay: the controller at time t sees the sample stamped t − delay [s] (≥ 0, a
   *  whole number of odometry periods). */
  double delay = 0.0;
  /** Seed of the noise generator (the same seed gives the same noise sequence). */
  unsigned seed = 1;
  /** The DS's odometry sample carries the noise too (false: the DS's true state, still delayed;
   *  its noise is drawn and discarded, so that the AUV's noise sequence is the same either
   *  way). */
  bool ds_noise = true;
};

struct EpisodeSettings {
  /** Control period: the controller is called every this many seconds [s]. */
  double control_period = 0.02;
  /** Odometry period: samples are taken (and docking checked, and the disturbance profile
   *  updated) every this many seconds; must divide control_period [s]. */
  double odometry_period = 0.01;
  /** Simulated time after which the episode ends undocked [s]. */
  double timeout = 20.0;
  /** Settle window after the first docking (model/docking_metrics.h); the episode ends at its
   *  end [s]. */
  double settle_window = 1.0;
  /** Odometry noise and delay. */
  OdometryNoiseSettings noise;
  /** The plant's integration settings and its mismatch factors (sim.plant_mismatch). */
  SimSettings sim;
  /** Keep the per-odometry-period trajectory in the result (for plots and tests). */
  bool record_trajectory = false;
  /** Where the controller's DS state comes from (camera_localization.h): the DS's odometry
   *  sample (truth, the default), or the camera, the tag detector and the DS state estimator. */
  LocalizationSettings localization;
};

/** One odometry period of the trajectory (ground truth). */
struct EpisodeSample {
  double t = 0.0;
  Vec12 x_auv = Vec12::Zero();
  Vec12 x_ds = Vec12::Zero();
  /** The AUV state the controller saw last (noisy, delayed). */
  Vec12 x_auv_measured = Vec12::Zero();
  /** The command in effect [N]. */
  Vec8 command = Vec8::Zero();
  /** Physical docking: the vehicles touch in the simulator's last step / are latched. */
  bool in_contact = false;
  bool latched = false;
  /** The last control output's flags and iterations (ControlOutput). */
  bool used_fallback = false;
  bool degraded = false;
  bool budget_hit = false;
  int iterations = 0;
  bool recovery = false;
  /** The last control output held station (ControlOutput::hold). */
  bool hold = false;
  /** With localization camera: the DS state the controller saw last (the estimate; the DS's
   *  odometry sample with truth; unchanged while holding). */
  Vec12 x_ds_measured = Vec12::Zero();
  /** The thrust the plant applies (after saturation and lag) [N]. */
  Vec8 applied = Vec8::Zero();
};

struct EpisodeResult {
  /** "settled" (docked and the settle window completed), "timeout", "non_finite_state" or
   *  "controller_exception". */
  std::string end_reason;
  /** Message of a controller exception (empty otherwise). */
  std::string error;
  /** Docking, settle-window and ground-truth co-visibility figures (model/docking_metrics.h). */
  RunMetrics metrics;
  /** Physical docking (settings.sim.physical_docking): latch, impacts and contact episodes up to
   *  the end of the episode (all zero without it). */
  ContactReport contact;
  /** Simulated time at the end [s]. */
  double end_time = 0.0;

  /** Control periods run. */
  int periods = 0;
  /** Solver wall time of each period [ms] (ControlOutput::solve_ms). */
  std::vector<double> solve_ms;
  /** Solver iterations of each period (ControlOutput::iterations). */
  std::vector<int> iterations;
  /** Wall time of each controller call, as measured by the runner [ms]. */
  std::vector<double> call_ms;
  /** CPU time of the calling thread during each controller call [ms]: unlike the wall time it
   *  does not grow when other processes share the cores. */
  std::vector<double> call_cpu_ms;
  /** Periods whose controller call took longer than the control period (wall time). */
  int deadline_misses = 0;
  /** Periods whose controller call used more CPU time than the control period. */
  int cpu_deadline_misses = 0;
  /** Periods whose solve did not converge. */
  int solver_failures = 0;
  /** Periods whose command was a fallback. */
  int fallbacks = 0;
  /** Periods whose solve hit its budget (ControlOutput::budget_hit). */
  int budget_hits = 0;
  /** The longest run of consecutive fallbacks [periods]. */
  int longest_fallback_chain = 0;
  /** Periods commanded by the stabilising law (ControlOutput::degraded). */
  int degraded_periods = 0;
  /** ... of them, as the attitude recovery (ControlOutput::recovery). */
  int recovery_periods = 0;
  /** Periods in which the controller held station for want of a DS estimate (holdAt). */
  int hold_periods = 0;
  /** localization.mode of the episode, and with camera its figures (all zero with truth). */
  LocalizationMode localization = LocalizationMode::kTruth;
  LocalizationMetrics localization_metrics;
  /** Periods whose command, or the controller's plan before it clamped it
   *  (ControlOutput::plan_bound_violations), had an entry outside [thrust_min, thrust_max]. */
  int thrust_bound_violations = 0;
  /** Commands with a non-finite entry (replaced by zero thrust before the plant). */
  int nan_commands = 0;
  /** Largest |command entry| seen [N]. */
  double max_abs_command = 0.0;
  /** Ground-truth trajectory (only with record_trajectory). */
  std::vector<EpisodeSample> trajectory;
};

/** Run one episode from the given initial states (docs/scenarios.md). Throws ConfigError for bad
 *  settings (naming the field and the value); a controller exception ends the episode with
 *  end_reason "controller_exception" instead of propagating. */
EpisodeResult runEpisode(const EpisodeSettings& settings, const VehicleConfig& auv,
                         const VehicleConfig& ds, const Vec12& x_auv0, const Vec12& x_ds0,
                         const DisturbanceSettings& disturbance, EpisodeController& controller);

/** The contact and latch figures as one JSON object (the result files' "physical_docking"
 *  field): latched, latch_time_s, latch_speed_mps, impact_speed_mps, peak_contact_force_n,
 *  contact_episodes, latch_trips, first_contact_time_s (times null when they did not happen). */
std::string contactReportJson(const ContactReport& report);

}  // namespace auv_docking
