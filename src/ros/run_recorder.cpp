#include "auv_docking/ros/run_recorder.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "auv_docking/model/docking.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/sim/closed_loop.h"
#include "auv_docking/sim/metrics_json.h"
#include "auv_docking/sim/run_csv.h"

namespace auv_docking {

namespace {

using Json = nlohmann::ordered_json;

/** A JSON number; non-finite values become null (JSON has no NaN). */
Json num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json vec(const Vec3& v) { return Json::array({num(v(0)), num(v(1)), num(v(2))}); }

Json numbers(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

constexpr double kDeg = 180.0 / M_PI;

}  // namespace

RunRecorder::RunRecorder(const VehicleConfig& auv, const VehicleConfig& ds,
                         const std::string& scenario, bool predict, double settle_window)
    : auv_(auv),
      ds_(ds),
      dp_in_ds_(auv.docking.dockedPoseInDs()),
      tracker_(auv.docking, auv.camera, ds.camera, settle_window),
      scenario_(scenario),
      predict_(predict) {}

const RunSample& RunRecorder::addSample(double t, const Vec12& x_auv, const Vec12& x_ds,
                                        const Vec8& command, const Vec8& applied) {
  RunSample s;
  s.t = t;
  s.x_auv = x_auv;
  s.x_ds = x_ds;
  s.x_dp = dockedPoseState(x_ds, dp_in_ds_);
  s.command = command;
  s.applied = applied;
  s.wrench_estimate = wrench_estimate_;
  s.docking = tracker_.add(t, x_auv, x_ds);
  s.fov = coVisibility(x_auv, x_ds, auv_.camera, ds_.camera);
  s.in_contact = contact_.in_contact;
  s.latched = contact_.latched;
  samples_.push_back(s);
  return samples_.back();
}

void RunRecorder::addSolve(double solve_ms, bool deadline_missed, const std::string& status,
                           bool used_fallback, bool degraded, bool recovery) {
  solve_ms_.push_back(solve_ms);
  if (deadline_missed) ++deadline_misses_;
  ++statuses_[status];
  if (used_fallback) ++fallbacks_;
  fallback_chain_ = used_fallback ? fallback_chain_ + 1 : 0;
  longest_fallback_chain_ = std::max(longest_fallback_chain_, fallback_chain_);
  if (degraded) ++degraded_periods_;
  if (recovery) ++recovery_periods_;
}

void RunRecorder::addCommand(const Vec8& command) {
  ++commands_;
  const double tol = 1e-9;
  for (int i = 0; i < kNu; ++i) {
    if (command(i) < auv_.params.thrust_min - tol || command(i) > auv_.params.thrust_max + tol) {
      ++thrust_bound_violations_;
      return;
    }
  }
}

void RunRecorder::addAnswerTimingJson(Json& j) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> answer, to_node, node, from_node;
  for (const AnswerTiming& a : answers_) {
    answer.push_back(a.answer_ms);
    to_node.push_back(a.to_node_ms);
    node.push_back(a.node_ms);
    from_node.push_back(a.from_node_ms);
  }
  auto stats = [&](const std::vector<double>& v) {
    return Json{{"median", num(quantile(v, 0.5))},
                {"p99", num(quantile(v, 0.99))},
                {"max", num(maxOf(v))}};
  };
  j["answer_ms"] = {{"total", stats(answer)},
                    {"to_node", stats(to_node)},
                    {"node", stats(node)},
                    {"from_node", stats(from_node)},
                    {"count", answers_.size()}};
  const double period = control_period_ > 0.0 ? control_period_
                        : samples_.size() > 1 ? samples_[1].t - samples_[0].t
                                              : 0.0;
  // Cumulative steal at the last reading at or before t (the first one before any).
  auto stealAt = [&](double t) {
    double v = steal_.empty() ? 0.0 : steal_.front().second;
    for (const auto& p : steal_) {
      if (p.first > t + 1e-9) break;
      v = p.second;
    }
    return v;
  };
  j["cpu_steal_ms"] =
      steal_.empty() ? Json(nullptr) : num(1e3 * (steal_.back().second - steal_.front().second));
  auto isMissed = [&](double t) {
    for (double missed : missed_period_times_) {
      if (std::abs(missed - t) < 1e-9) return true;
    }
    return false;
  };
  // One period's record: its answer's timing (null when it was not timed: no answer, or one
  // the simulator could not match to its odometry), the clock slips inside it, and the steal
  // from the start of the period before to the end of the one after (tick resolution).
  auto detail = [&](double t, const AnswerTiming* a) {
    Json o;
    o["t"] = num(t);
    if (a) {
      o["answer_ms"] = num(a->answer_ms);
      o["to_node_ms"] = num(a->to_node_ms);
      o["node_ms"] = num(a->node_ms);
      o["solve_ms"] = num(a->solve_ms);
      o["from_node_ms"] = num(a->from_node_ms);
    } else {
      o["answer_ms"] = nullptr;
    }
    double slip = 0.0;
    for (std::size_t k = 0; k < clock_slip_times_.size(); ++k) {
      if (clock_slip_times_[k] >= t - 1e-9 && clock_slip_times_[k] < t + period - 1e-9) {
        slip += clock_slip_lags_[k];
      }
    }
    o["clock_slip_ms"] = num(1e3 * slip);
    o["steal_ms_around"] = steal_.empty()
                               ? Json(nullptr)
                               : num(1e3 * (stealAt(t + 2.0 * period) - stealAt(t - period)));
    o["missed"] = isMissed(t);
    return o;
  };
  Json miss_detail = Json::array();
  for (double t : missed_period_times_) {
    const AnswerTiming* found = nullptr;
    for (const AnswerTiming& a : answers_) {
      if (std::abs(a.t - t) < 1e-9) found = &a;
    }
    miss_detail.push_back(detail(t, found));
  }
  j["deadline_miss_detail"] = miss_detail;
  Json late_detail = Json::array();
  for (const AnswerTiming& a : answers_) {
    if (!(answer_deadline_ms_ > 0.0) || !(a.answer_ms > answer_deadline_ms_)) continue;
    late_detail.push_back(detail(a.t, &a));
  }
  j["answer_deadline_ms"] = num(answer_deadline_ms_ > 0.0 ? answer_deadline_ms_ : nan);
  j["late_answers"] = late_detail.size();
  j["late_answer_detail"] = late_detail;
}

std::string RunRecorder::resultJson(const std::string& end_reason, double real_time_factor,
                                    double wall_time_s) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const RunMetrics& m = tracker_.metrics();
  const bool have = m.docked;
  Json j;
  j["scenario"] = scenario_;
  j["predict"] = predict_;
  j["docked"] = m.docked;
  j["docking_time_s"] = num(have ? m.docking_time : nan);
  j["connector_error_m"] = num(have ? m.at_docking.connector_distance : nan);
  j["connector_error_xyz_m"] = have ? vec(m.at_docking.connector_error) : Json(nullptr);
  j["attitude_error_rad"] = num(have ? m.at_docking.attitude_error : nan);
  j["relative_speed_mps"] = num(have ? m.at_docking.relative_speed : nan);
  // The AUV's peak |roll| and |pitch| on the simulator's true states, before the first docking
  // (the flight envelope's measure, docs/ocp.md#attitude-envelope).
  j["peak_roll_deg"] = num(m.peak_roll * kDeg);
  j["peak_pitch_deg"] = num(m.peak_pitch * kDeg);
  j["solve_ms"] = {{"median", num(quantile(solve_ms_, 0.5))},
                   {"p90", num(quantile(solve_ms_, 0.9))},
                   {"p99", num(quantile(solve_ms_, 0.99))},
                   {"max", num(maxOf(solve_ms_))},
                   {"mean", num(meanOf(solve_ms_))},
                   {"count", solve_ms_.size()}};
  // The physical criterion beside the thesis's (null when the run had no contacts simulated).
  j["physical_docking"] = physical_ ? Json::parse(contactReportJson(contact_)) : Json(nullptr);
  // Every solve's wall time in period order [ms], for finding where the slow ones are.
  j["solve_ms_each"] = numbers(solve_ms_);
  Json statuses = Json::object();
  for (const auto& st : statuses_) statuses[st.first] = st.second;
  j["solve_status"] = statuses;
  j["fallback_commands"] = fallbacks_;
  j["budget_hits"] = statuses_.count("budget_hit") ? statuses_.at("budget_hit") : 0;
  j["longest_fallback_chain"] = longest_fallback_chain_;
  // Periods commanded by the MPC's stabilising law (docs/ocp.md#compute-pressure).
  j["degraded_periods"] = degraded_periods_;
  // ... of them, as the attitude recovery (docs/ocp.md#attitude-recovery).
  j["recovery_periods"] = recovery_periods_;
  // Solves whose offset-free estimate used the thrust feedback (auv/thrust_feedback).
  j["thrust_feedback_solves"] = thrust_feedback_solves_;
  j["deadline_misses"] = deadline_misses_;
  // Real time only: the simulator's own stalls (its clock slipped instead of catching up).
  j["clock_slips"] = clock_slip_times_.size();
  j["clock_slip_s"] = num(clock_slip_total_);
  j["clock_slip_times_s"] = numbers(clock_slip_times_);
  // The simulated start times of the periods whose answer came too late [s].
  j["deadline_miss_times_s"] = numbers(missed_period_times_);
  // Where each period's answer time went (wall ms; see AnswerTiming); every missed period and
  // every late answer with its timing, the clock slips inside it and the steal around it.
  addAnswerTimingJson(j);
  j["thrust_bound_violations"] = thrust_bound_violations_;
  j["nan_commands"] = nan_commands_;
  j["malformed_commands"] = malformed_commands_;
  j["stale_command_periods"] = stale_command_periods_;
  j["commands"] = commands_;
  // Ground truth before the first docking (model/docking_metrics.h): co-visibility per camera
  // and the AUV's peak attitude.
  GroundTruthJsonKeys keys;
  keys.violations = "fov_violations";
  keys.worst_distance_outside = true;
  addGroundTruthJson(j, m, keys);
  j["plant_mismatch"] = {{"added_mass", num(plant_mismatch_.added_mass)},
                         {"damping", num(plant_mismatch_.damping)},
                         {"inertia", num(plant_mismatch_.inertia)}};
  // After the first docking (no latch, thesis §6.1): how well the AUV holds the docked pose over
  // the settle window.
  j["after_docking"] = {{"settle_window_s", num(m.settle_window)},
                        {"rms_connector_error_m", num(m.settle_position_rms)},
                        {"rms_attitude_error_rad", num(m.settle_attitude_rms)},
                        {"max_connector_error_m", num(m.settle_max_connector_distance)},
                        {"docked_fraction", num(m.settle_docked_fraction)},
                        {"periods", m.settle_samples}};
  const DockingMetrics end = samples_.empty() ? DockingMetrics() : samples_.back().docking;
  j["docked_at_end"] = end.docked;
  j["connector_error_at_end_m"] = num(samples_.empty() ? nan : end.connector_distance);
  j["sim_time_s"] = num(samples_.empty() ? 0.0 : samples_.back().t);
  j["wall_time_s"] = num(wall_time_s);
  j["real_time_factor"] = num(real_time_factor);
  j["end_reason"] = end_reason;
  for (const auto& block : blocks_.items()) j[block.key()] = block.value();
  return j.dump(2) + "\n";
}

std::string RunRecorder::csvPathFor(const std::string& result_file) {
  const size_t slash = result_file.find_last_of('/');
  const size_t dot = result_file.find_last_of('.');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    return result_file.substr(0, dot) + ".csv";
  }
  return result_file + ".csv";
}

bool RunRecorder::write(const std::string& file, const std::string& end_reason,
                        double real_time_factor, double wall_time_s, std::string* error) const {
  {
    std::ofstream out(file);
    if (!out) {
      if (error) *error = "cannot write result file '" + file + "'";
      return false;
    }
    out << resultJson(end_reason, real_time_factor, wall_time_s);
  }
  const std::string csv = csvPathFor(file);
  std::ofstream out(csv);
  if (!out) {
    if (error) *error = "cannot write CSV file '" + csv + "'";
    return false;
  }
  writeRunCsvHeader(out);
  for (const RunSample& s : samples_) {
    RunCsvRow row;
    row.t = s.t;
    row.x_auv = s.x_auv;
    row.x_ds = s.x_ds;
    row.x_dp = s.x_dp;
    row.command = s.command;
    row.applied = s.applied;
    row.connector_error = s.docking.connector_error;
    row.docked = s.docking.docked;
    row.fov_excess_auv_camera = s.fov.excess_auv_camera;
    row.fov_excess_ds_camera = s.fov.excess_ds_camera;
    row.wrench_estimate = s.wrench_estimate;
    row.in_contact = s.in_contact;
    row.latched = s.latched;
    writeRunCsvRow(out, row);
  }
  return true;
}

}  // namespace auv_docking
