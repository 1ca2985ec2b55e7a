#pragma once
// Ground-truth monitor of one docking run (docs/scenarios.md): the docking, settle and
// co-visibility figures (DockingMetricsTracker, model/docking_metrics.h: the same code and
// definitions as the in-process closed loop), solve-time statistics, safety counters, and the
// result JSON + per-period CSV. ROS-free, so the in-process campaigns can use it too.
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/model/statistics.h"
#include "auv_docking/model/types.h"
#include "auv_docking/sim/simulator.h"

namespace auv_docking {

/** One control period of the run, for the CSV. */
struct RunSample {
  double t = 0.0;
  Vec12 x_auv = Vec12::Zero();
  Vec12 x_ds = Vec12::Zero();
  /** Docked-pose reference (DP state of the true DS, docs/model.md#docked-pose). */
  Vec12 x_dp = Vec12::Zero();
  /** Thrust command in effect [N]. */
  Vec8 command = Vec8::Zero();
  /** Thrust applied by the simulator (after saturation and lag) [N]. */
  Vec8 applied = Vec8::Zero();
  /** The newest offset-free wrench estimate τ̂ of the MPC (AUV body frame) [N, N·m]. */
  Vec6 wrench_estimate = Vec6::Zero();
  DockingMetrics docking;
  /** Co-visibility of the true states (DS centre in the AUV camera pyramid and vice versa). */
  CoVisibility fov;
  /** Physical docking: the vehicles touched in the simulator's last step / are latched. */
  bool in_contact = false;
  bool latched = false;
};

class RunRecorder {
 public:
  /** `settle_window` [s]: the window after the first docking of the settle figures (the
   *  scenario's run.settle_time). Throws std::invalid_argument for a negative one. */
  RunRecorder(const VehicleConfig& auv, const VehicleConfig& ds, const std::string& scenario,
              bool predict, double settle_window);

  /** The simulator's plant mismatch factors, reported in the result. */
  void setPlantMismatch(const PlantMismatch& m) { plant_mismatch_ = m; }

  /** Record one control period: ground-truth states, the command in effect and the applied
   *  thrust. Updates the docking, settle and co-visibility figures. */
  const RunSample& addSample(double t, const Vec12& x_auv, const Vec12& x_ds, const Vec8& command,
                             const Vec8& applied);
  /** A block of figures that another part of the run measured (the camera's), written under
   *  `key` at the end of the result JSON. */
  void setBlock(const std::string& key, const nlohmann::ordered_json& block) { blocks_[key] = block; }
  /** The MPC's newest offset-free wrench estimate τ̂ (body frame), recorded with the next samples. */
  void setWrenchEstimate(const Vec6& tau_hat) { wrench_estimate_ = tau_hat; }
  /** One solve whose τ̂ paired its odometry interval with the thrust feedback (result JSON:
   *  thrust_feedback_solves). */
  void addThrustFeedbackSolve() { ++thrust_feedback_solves_; }
  /** A solve whose plan (u_0, before the MPC node clamped the command) was beyond the thrust
   *  bounds (SolverDiagnostics.plan_bound_violations): a thrust-bound violation like a command
   *  outside them. */
  void addPlanBoundViolation() { ++thrust_bound_violations_; }
  /** One MPC solve: its wall time [ms], whether it missed the control period, its status name,
   *  whether the command was the fallback, whether it came from the stabilising law and whether
   *  that was the attitude recovery. */
  void addSolve(double solve_ms, bool deadline_missed, const std::string& status = "solved",
                bool used_fallback = false, bool degraded = false, bool recovery = false);
  /** A period (starting at simulated time t) whose command did not arrive in time (counts as a
   *  deadline miss, no solve time). */
  void addMissedPeriod(double t) {
    ++deadline_misses_;
    missed_period_times_.push_back(t);
  }
  /** Real time: the simulator lagged wall-clock pacing by `lag` [s] at simulated time t and its
   *  clock slipped by that much (not a controller deadline miss; reported separately). */
  void addClockSlip(double t, double lag) {
    clock_slip_times_.push_back(t);
    clock_slip_lags_.push_back(lag);
    clock_slip_total_ += lag;
  }
  /** Timing of the answer to the odometry of the period starting at simulated time t, all wall
   *  time [ms]: `answer_ms` from the odometry's first publication to the simulator's receipt of
   *  the controller's SolverDiagnostics for it (published right after the thrust command); of it,
   *  `to_node_ms` until the controller had the odometry pair, `node_ms` the controller's work
   *  (solve + publish), `solve_ms` the solve alone, `from_node_ms` back to the simulator. */
  struct AnswerTiming {
    double t = 0.0;
    double answer_ms = 0.0;
    double to_node_ms = 0.0;
    double node_ms = 0.0;
    double solve_ms = 0.0;
    double from_node_ms = 0.0;
  };
  void addAnswer(const AnswerTiming& a) { answers_.push_back(a); }
  /** Control period [s of simulated time] and the wall time an answer may take [ms] (the period
   *  divided by the real-time factor; in lockstep the period). An answer over it is a *late
   *  answer*, counted whatever the simulator's clock did (slips included): the strict,
   *  wall-clock view of the controller and its transport, beside deadline_misses, which judge
   *  against the simulator's paced (and slipped) clock. */
  void setTiming(double control_period, double answer_deadline_ms) {
    control_period_ = control_period;
    answer_deadline_ms_ = answer_deadline_ms;
  }
  /** Drop the steal readings so far (the next one is the run's start). */
  void restartSteal() { steal_.clear(); }
  /** The machine's cumulative CPU steal [s] (sim/cpu_steal.h) read at the start of the period at
   *  simulated time t; NaN values are ignored. */
  void addSteal(double t, double steal_s) {
    if (steal_s == steal_s) steal_.emplace_back(t, steal_s);
  }
  /** Physical docking: the simulator's contact and latch figures so far (call before each
   *  addSample). Without a call the result's "physical_docking" is null. */
  void setContactReport(const ContactReport& report) {
    contact_ = report;
    physical_ = true;
  }
  /** A received command: counts a thrust-bound violation if any entry is outside the bounds. */
  void addCommand(const Vec8& command);
  /** A rejected command with a non-finite entry. */
  void addNanCommand() { ++nan_commands_; }
  /** A rejected command stamped ahead of the simulated time (a stamp of another clock). */
  void addMalformedCommand() { ++malformed_commands_; }
  /** A control period in which the command watchdog zeroed the thrust (the newest command was
   *  older than the command timeout, or none came). */
  void addStaleCommandPeriod() { ++stale_command_periods_; }

  bool docked() const { return tracker_.metrics().docked; }
  double dockingTime() const { return tracker_.metrics().docking_time; }
  /** Docked and the settle window complete (the run may end). */
  bool settled() const { return tracker_.settled(); }
  /** The docking, settle and co-visibility figures so far. */
  const RunMetrics& metrics() const { return tracker_.metrics(); }
  /** Solve times recorded so far [ms]. */
  const std::vector<double>& solveTimes() const { return solve_ms_; }
  int deadlineMisses() const { return deadline_misses_; }
  int thrustBoundViolations() const { return thrust_bound_violations_; }
  int nanCommands() const { return nan_commands_; }
  int staleCommandPeriods() const { return stale_command_periods_; }
  /** Samples before the first docking with either centre outside the other's pyramid. */
  int fovViolations() const { return tracker_.metrics().fov_exit_samples_either; }
  const std::vector<RunSample>& samples() const { return samples_; }

  /** The result JSON: docked, docking_time_s, connector_error_m, attitude_error_rad,
   *  relative_speed_mps, solve_ms {median, p90, p99, max}, deadline_misses,
   *  thrust_bound_violations, nan_commands, fov_violations, the ground-truth co-visibility and
   *  attitude figures (fov_exit_samples_auv_camera, fov_exit_share_auv_camera, the same for the
   *  ds_camera, fov_worst_excess_deg_auv_camera / _ds_camera, peak_roll_deg, peak_pitch_deg),
   *  plant_mismatch {added_mass, damping, inertia}, plus details. `end_reason` is "settled" or
   *  "timeout". */
  std::string resultJson(const std::string& end_reason, double real_time_factor,
                         double wall_time_s) const;
  /** Write the JSON to `file` and the CSV to the same path with extension .csv. Returns false
   *  with `error` set when a file cannot be written. */
  bool write(const std::string& file, const std::string& end_reason, double real_time_factor,
             double wall_time_s, std::string* error) const;
  /** The CSV path beside a result file: "r.json" -> "r.csv". */
  static std::string csvPathFor(const std::string& result_file);

 private:
  /** The answer-time keys of the result JSON (answer_ms, cpu_steal_ms, the missed and late
   *  periods' details), added to `j`. */
  void addAnswerTimingJson(nlohmann::ordered_json& j) const;

  VehicleConfig auv_;
  VehicleConfig ds_;
  Pose dp_in_ds_;
  DockingMetricsTracker tracker_;
  PlantMismatch plant_mismatch_;
  nlohmann::ordered_json blocks_ = nlohmann::ordered_json::object();
  std::string scenario_;
  bool predict_;
  std::vector<RunSample> samples_;
  std::vector<double> solve_ms_;
  Vec6 wrench_estimate_ = Vec6::Zero();
  int deadline_misses_ = 0;
  std::vector<double> missed_period_times_;
  std::vector<double> clock_slip_times_;
  std::vector<double> clock_slip_lags_;
  double clock_slip_total_ = 0.0;
  std::vector<AnswerTiming> answers_;
  double control_period_ = 0.0;
  double answer_deadline_ms_ = 0.0;
  std::vector<std::pair<double, double>> steal_;  // (t, cumulative steal [s])
  int thrust_bound_violations_ = 0;
  int nan_commands_ = 0;
  int malformed_commands_ = 0;
  int stale_command_periods_ = 0;
  int commands_ = 0;
  int fallbacks_ = 0;
  int fallback_chain_ = 0, longest_fallback_chain_ = 0, degraded_periods_ = 0, recovery_periods_ = 0;
  int thrust_feedback_solves_ = 0;
  std::map<std::string, int> statuses_;
  bool physical_ = false;
  ContactReport contact_;
};

}  // namespace auv_docking
