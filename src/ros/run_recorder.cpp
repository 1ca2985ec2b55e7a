#include "auv_docking/ros/run_recorder.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/sim/closed_loop.h"

namespace auv_docking {

namespace {

/** A JSON number; non-finite values become null (JSON has no NaN). */
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

std::string vec(const Vec3& v) { return "[" + num(v(0)) + ", " + num(v(1)) + ", " + num(v(2)) + "]"; }

}  // namespace

Vec3 bodyPointVelocityInWorld(const Vec12& x, const Vec3& point_in_body) {
  const Vec3 v = x.segment<3>(idx::kLin);
  const Vec3 w = x.segment<3>(idx::kAng);
  return rotation(x.segment<3>(idx::kAtt)) * (v + w.cross(point_in_body));
}

DockingMetrics dockingMetrics(const Vec12& x_auv, const Vec12& x_ds, const DockingGeometry& g) {
  DockingMetrics m;
  m.connector_error = connectorError(x_auv, x_ds, g);
  m.docked = isDocked(x_auv, x_ds, g);
  const Vec3 p_ac = bodyPointInWorld(x_auv, g.auv_connector_in_auv.p);
  const Vec3 p_dc = bodyPointInWorld(x_ds, g.ds_connector_in_ds.p);
  m.connector_distance = (p_ac - p_dc).norm();
  // Attitude error against the docked pose: R_dp = R_ds R_dp^ds (SPEC §4).
  const Mat3 R_world_dp = rotation(x_ds.segment<3>(idx::kAtt)) * g.dockedPoseInDs().R();
  m.attitude_error = rotationAngleBetween(rotation(x_auv.segment<3>(idx::kAtt)), R_world_dp);
  m.relative_speed = (bodyPointVelocityInWorld(x_auv, g.auv_connector_in_auv.p) -
                      bodyPointVelocityInWorld(x_ds, g.ds_connector_in_ds.p))
                         .norm();
  return m;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

RunRecorder::RunRecorder(const VehicleConfig& auv, const std::string& scenario, bool predict)
    : auv_(auv), dp_in_ds_(auv.docking.dockedPoseInDs()), scenario_(scenario), predict_(predict) {}

const RunSample& RunRecorder::addSample(double t, const Vec12& x_auv, const Vec12& x_ds,
                                        const Vec8& command, const Vec8& applied) {
  RunSample s;
  s.t = t;
  s.x_auv = x_auv;
  s.x_ds = x_ds;
  s.x_dp = dockedPoseState(x_ds, dp_in_ds_);
  s.command = command;
  s.applied = applied;
  s.docking = dockingMetrics(x_auv, x_ds, auv_.docking);
  s.in_contact = contact_.in_contact;
  s.latched = contact_.latched;
  if (s.docking.docked && !docked_) {
    docked_ = true;
    docking_time_ = t;
    at_docking_ = s.docking;
  }
  // Co-visibility on the true states (SPEC §5): the DS centre in the AUV pyramid, the AUV centre
  // in the DS pyramid.
  const double auv_margin = fovMargin(fovPyramid(poseOf(x_auv), auv_.camera), x_ds.head<3>());
  const double ds_margin = fovMargin(fovPyramid(poseOf(x_ds), auv_.camera), x_auv.head<3>());
  const bool auv_sees_ds = auv_margin >= 0.0;
  const bool ds_sees_auv = ds_margin >= 0.0;
  max_fov_violation_ = std::max(max_fov_violation_, -std::min(auv_margin, ds_margin));
  if (!auv_sees_ds) ++auv_fov_violations_;
  if (!ds_sees_auv) ++ds_fov_violations_;
  if (!auv_sees_ds || !ds_sees_auv) ++fov_violations_;
  samples_.push_back(s);
  return samples_.back();
}

void RunRecorder::addSolve(double solve_ms, bool deadline_missed, const std::string& status,
                           bool used_fallback) {
  solve_ms_.push_back(solve_ms);
  if (deadline_missed) ++deadline_misses_;
  ++statuses_[status];
  if (used_fallback) ++fallbacks_;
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

std::string RunRecorder::resultJson(const std::string& end_reason, double real_time_factor,
                                    double wall_time_s) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool have = docked_;
  std::ostringstream os;
  os << "{\n";
  os << "  \"scenario\": \"" << scenario_ << "\",\n";
  os << "  \"predict\": " << (predict_ ? "true" : "false") << ",\n";
  os << "  \"docked\": " << (docked_ ? "true" : "false") << ",\n";
  os << "  \"docking_time_s\": " << num(have ? docking_time_ : nan) << ",\n";
  os << "  \"connector_error_m\": " << num(have ? at_docking_.connector_distance : nan) << ",\n";
  os << "  \"connector_error_xyz_m\": "
     << (have ? vec(at_docking_.connector_error) : std::string("null")) << ",\n";
  os << "  \"attitude_error_rad\": " << num(have ? at_docking_.attitude_error : nan) << ",\n";
  os << "  \"relative_speed_mps\": " << num(have ? at_docking_.relative_speed : nan) << ",\n";
  // The physical criterion beside the thesis's (null when the run had no contacts simulated).
  os << "  \"physical_docking\": " << (physical_ ? contactReportJson(contact_) : std::string("null"))
     << ",\n";
  double mean = nan;
  if (!solve_ms_.empty()) {
    mean = 0.0;
    for (double v : solve_ms_) mean += v;
    mean /= static_cast<double>(solve_ms_.size());
  }
  os << "  \"solve_ms\": {\"median\": " << num(quantile(solve_ms_, 0.5))
     << ", \"p90\": " << num(quantile(solve_ms_, 0.9)) << ", \"p99\": " << num(quantile(solve_ms_, 0.99))
     << ", \"max\": " << num(quantile(solve_ms_, 1.0)) << ", \"mean\": " << num(mean)
     << ", \"count\": " << solve_ms_.size() << "},\n";
  // Every solve's wall time in period order [ms], for finding where the slow ones are.
  os << "  \"solve_ms_each\": [";
  for (std::size_t k = 0; k < solve_ms_.size(); ++k) os << (k ? ", " : "") << num(solve_ms_[k]);
  os << "],\n";
  os << "  \"solve_status\": {";
  for (auto it = statuses_.begin(); it != statuses_.end(); ++it) {
    os << (it == statuses_.begin() ? "" : ", ") << "\"" << it->first << "\": " << it->second;
  }
  os << "},\n";
  os << "  \"fallback_commands\": " << fallbacks_ << ",\n";
  os << "  \"deadline_misses\": " << deadline_misses_ << ",\n";
  // The simulated start times of the periods whose answer came too late [s].
  // Real time only: the simulator's own stalls (its clock slipped instead of catching up).
  os << "  \"clock_slips\": " << clock_slip_times_.size() << ",\n";
  os << "  \"clock_slip_s\": " << num(clock_slip_total_) << ",\n";
  os << "  \"clock_slip_times_s\": [";
  for (std::size_t k = 0; k < clock_slip_times_.size(); ++k) {
    os << (k ? ", " : "") << num(clock_slip_times_[k]);
  }
  os << "],\n";
  os << "  \"deadline_miss_times_s\": [";
  for (std::size_t k = 0; k < missed_period_times_.size(); ++k) {
    os << (k ? ", " : "") << num(missed_period_times_[k]);
  }
  os << "],\n";
  // Where each period's answer time went (wall ms; see AnswerTiming); every missed period and
  // every late answer with its timing, the clock slips inside it and the steal around it.
  {
    std::vector<double> answer, to_node, node, from_node;
    for (const AnswerTiming& a : answers_) {
      answer.push_back(a.answer_ms);
      to_node.push_back(a.to_node_ms);
      node.push_back(a.node_ms);
      from_node.push_back(a.from_node_ms);
    }
    auto stats = [&](const std::vector<double>& v) {
      std::ostringstream o;
      o << "{\"median\": " << num(quantile(v, 0.5)) << ", \"p99\": " << num(quantile(v, 0.99))
        << ", \"max\": " << num(quantile(v, 1.0)) << "}";
      return o.str();
    };
    os << "  \"answer_ms\": {\"total\": " << stats(answer) << ", \"to_node\": " << stats(to_node)
       << ", \"node\": " << stats(node) << ", \"from_node\": " << stats(from_node)
       << ", \"count\": " << answers_.size() << "},\n";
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
    os << "  \"cpu_steal_ms\": "
       << (steal_.empty() ? std::string("null")
                          : num(1e3 * (steal_.back().second - steal_.front().second)))
       << ",\n";
    auto isMissed = [&](double t) {
      for (double m : missed_period_times_) {
        if (std::abs(m - t) < 1e-9) return true;
      }
      return false;
    };
    // One period's record: its answer's timing (null when it was not timed: no answer, or one
    // the simulator could not match to its odometry), the clock slips inside it, and the steal
    // from the start of the period before to the end of the one after (tick resolution).
    auto detail = [&](double t, const AnswerTiming* a) {
      std::ostringstream o;
      o << "{\"t\": " << num(t);
      if (a) {
        o << ", \"answer_ms\": " << num(a->answer_ms) << ", \"to_node_ms\": " << num(a->to_node_ms)
          << ", \"node_ms\": " << num(a->node_ms) << ", \"solve_ms\": " << num(a->solve_ms)
          << ", \"from_node_ms\": " << num(a->from_node_ms);
      } else {
        o << ", \"answer_ms\": null";
      }
      double slip = 0.0;
      for (std::size_t j = 0; j < clock_slip_times_.size(); ++j) {
        if (clock_slip_times_[j] >= t - 1e-9 && clock_slip_times_[j] < t + period - 1e-9) {
          slip += clock_slip_lags_[j];
        }
      }
      o << ", \"clock_slip_ms\": " << num(1e3 * slip);
      o << ", \"steal_ms_around\": "
        << (steal_.empty() ? std::string("null")
                           : num(1e3 * (stealAt(t + 2.0 * period) - stealAt(t - period))))
        << ", \"missed\": " << (isMissed(t) ? "true" : "false") << "}";
      return o.str();
    };
    os << "  \"deadline_miss_detail\": [";
    for (std::size_t k = 0; k < missed_period_times_.size(); ++k) {
      const double t = missed_period_times_[k];
      const AnswerTiming* found = nullptr;
      for (const AnswerTiming& a : answers_) {
        if (std::abs(a.t - t) < 1e-9) found = &a;
      }
      os << (k ? ", " : "") << detail(t, found);
    }
    os << "],\n";
    int late = 0;
    std::ostringstream late_detail;
    for (const AnswerTiming& a : answers_) {
      if (!(answer_deadline_ms_ > 0.0) || !(a.answer_ms > answer_deadline_ms_)) continue;
      late_detail << (late ? ", " : "") << detail(a.t, &a);
      ++late;
    }
    os << "  \"answer_deadline_ms\": " << num(answer_deadline_ms_ > 0.0 ? answer_deadline_ms_ : nan)
       << ",\n";
    os << "  \"late_answers\": " << late << ",\n";
    os << "  \"late_answer_detail\": [" << late_detail.str() << "],\n";
  }
  os << "  \"thrust_bound_violations\": " << thrust_bound_violations_ << ",\n";
  os << "  \"nan_commands\": " << nan_commands_ << ",\n";
  os << "  \"malformed_commands\": " << malformed_commands_ << ",\n";
  os << "  \"commands\": " << commands_ << ",\n";
  os << "  \"fov_violations\": " << fov_violations_ << ",\n";
  os << "  \"fov_violations_detail\": {\"ds_fov\": " << ds_fov_violations_
     << ", \"auv_fov\": " << auv_fov_violations_ << ", \"periods\": " << samples_.size()
     << ", \"max_violation_m\": " << num(samples_.empty() ? nan : std::max(0.0, max_fov_violation_))
     << "},\n";
  // After the first docking (no latch, thesis §6.1): how well the AUV holds the docked pose.
  double sq = 0.0, worst = 0.0;
  int n_after = 0, n_docked = 0;
  for (const RunSample& s : samples_) {
    if (!docked_ || s.t < docking_time_) continue;
    ++n_after;
    sq += s.docking.connector_distance * s.docking.connector_distance;
    worst = std::max(worst, s.docking.connector_distance);
    if (s.docking.docked) ++n_docked;
  }
  os << "  \"after_docking\": {\"rms_connector_error_m\": "
     << num(n_after ? std::sqrt(sq / n_after) : nan) << ", \"max_connector_error_m\": "
     << num(n_after ? worst : nan) << ", \"docked_fraction\": "
     << num(n_after ? static_cast<double>(n_docked) / n_after : nan) << ", \"periods\": " << n_after
     << "},\n";
  const DockingMetrics end = samples_.empty() ? DockingMetrics() : samples_.back().docking;
  os << "  \"docked_at_end\": " << (end.docked ? "true" : "false") << ",\n";
  os << "  \"connector_error_at_end_m\": " << num(samples_.empty() ? nan : end.connector_distance)
     << ",\n";
  os << "  \"sim_time_s\": " << num(samples_.empty() ? 0.0 : samples_.back().t) << ",\n";
  os << "  \"wall_time_s\": " << num(wall_time_s) << ",\n";
  os << "  \"real_time_factor\": " << num(real_time_factor) << ",\n";
  os << "  \"end_reason\": \"" << end_reason << "\"\n";
  os << "}\n";
  return os.str();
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
  static const char* kState[12] = {"x", "y", "z", "roll", "pitch", "yaw",
                                   "u", "v", "w", "p", "q", "r"};
  out << "t";
  for (const char* who : {"auv", "ds", "dp"}) {
    for (const char* s : kState) out << "," << who << "_" << s;
  }
  for (int i = 1; i <= kNu; ++i) out << ",cmd_" << i;
  for (int i = 1; i <= kNu; ++i) out << ",thrust_" << i;
  out << ",connector_dx,connector_dy,connector_dz,docked,contact,latched\n";
  out << std::setprecision(9);
  for (const RunSample& s : samples_) {
    out << s.t;
    for (const Vec12* x : {&s.x_auv, &s.x_ds, &s.x_dp}) {
      for (int i = 0; i < kNx; ++i) out << "," << (*x)(i);
    }
    for (int i = 0; i < kNu; ++i) out << "," << s.command(i);
    for (int i = 0; i < kNu; ++i) out << "," << s.applied(i);
    out << "," << s.docking.connector_error(0) << "," << s.docking.connector_error(1) << ","
        << s.docking.connector_error(2) << "," << (s.docking.docked ? 1 : 0) << ","
        << (s.in_contact ? 1 : 0) << "," << (s.latched ? 1 : 0) << "\n";
  }
  return true;
}

}  // namespace auv_docking
