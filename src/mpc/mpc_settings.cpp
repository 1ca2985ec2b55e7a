#include "auv_docking/mpc/mpc_settings.h"

#include "auv_docking/common/format_number.h"
#include "auv_docking/kkt/ipopt_ldl.h"
#include "auv_docking/mpc/scenario.h"

#include <cmath>
#include <limits>

namespace auv_docking {

const char* ldlNotBuiltInReason() {
  return "ldl is not built into this package (the Ipopt it was built against has no HSL loader, "
         "HSLLoader.h / LSL_setMA27: Ipopt >= 3.13); use mumps, or auto for the best one built in";
}

std::string defaultLinearSolver() { return sparseLdlAvailable() ? "ldl" : "mumps"; }

const char* toString(HessianMode mode) {
  return mode == HessianMode::kExact ? "exact" : "lbfgs";
}

const char* toString(WarmStart mode) {
  return mode == WarmStart::kPrimal ? "primal" : "primal_dual";
}

const char* integratorName(Integrator integrator) {
  return integrator == Integrator::kRk4 ? "rk4" : "euler";
}

CameraParams mpcCamera(const CameraParams& camera, const MpcSettings& settings) {
  CameraParams c = camera;
  c.half_angle_horizontal -= settings.fov_margin;
  c.half_angle_vertical -= settings.fov_margin;
  if (!(c.half_angle_horizontal > 0.0) || !(c.half_angle_vertical > 0.0))
    throw ConfigError("mpc.constraints.fov_margin_deg: must be below both camera half-angles, got " +
                      formatNumber(settings.fov_margin * 180.0 / M_PI));
  return c;
}

MpcSettings withCameraEstimate(MpcSettings settings) {
  settings.approach_corridor.throat_radius = settings.approach_corridor.camera_throat_radius;
  return settings;
}

namespace {

/** The prefix of validateMpcSettings's keys. */
const std::string kMpc = "mpc.";

[[noreturn]] void failSetting(const std::string& key, const std::string& what,
                              const std::string& prefix = kMpc) {
  throw ConfigError(prefix + key + ": " + what);
}

/** The range of one number: [lo, hi], either end open; hi = inf means no upper limit. NaN and the
 *  infinities are never in range. */
struct Range {
  double lo, hi;
  bool lo_open = false, hi_open = false;
};
constexpr double kNoLimit = std::numeric_limits<double>::infinity();
constexpr Range atLeast(double lo) { return {lo, kNoLimit, false, true}; }
constexpr Range above(double lo) { return {lo, kNoLimit, true, true}; }
constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Range open(double lo, double hi) { return {lo, hi, true, true}; }
constexpr Range rightOpen(double lo, double hi) { return {lo, hi, false, true}; }

std::string rangeText(const Range& r) {
  if (std::isinf(r.hi)) return std::string("finite and ") + (r.lo_open ? "> " : ">= ") + formatNumber(r.lo);
  return std::string("in ") + (r.lo_open ? "(" : "[") + formatNumber(r.lo) + ", " + formatNumber(r.hi) +
         (r.hi_open ? ")" : "]");
}

/** "mpc.<key>: must be <range>, got <value>" unless value is in r. */
void checkNumber(const std::string& key, double value, const Range& r,
                 const std::string& prefix = kMpc) {
  const bool ok = std::isfinite(value) && (r.lo_open ? value > r.lo : value >= r.lo) &&
                  (r.hi_open ? value < r.hi : value <= r.hi);
  if (!ok) failSetting(key, "must be " + rangeText(r) + ", got " + formatNumber(value), prefix);
}

/** "mpc.<key>: must be an integer in [lo, hi], got <value>" unless lo <= value <= hi. */
void checkInteger(const std::string& key, int value, int lo, int hi,
                  const std::string& prefix = kMpc) {
  if (value < lo || value > hi) {
    failSetting(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                         "], got " + std::to_string(value), prefix);
  }
}

// The ranges of the settings a scenario may override (validateMpcOverrides).
constexpr int kMaxHorizon = 1000;
constexpr Range kDtRange = closed(1e-4, 10.0);
constexpr Range kTimeBudgetRange = closed(0.0, 1e5);

/** An angle setting in radians, checked in its key's unit, degrees, rounded to 1e-9 deg so that
 *  the message shows the value as written (120, not the radian round trip's 119.99999999999999). */
void checkDegrees(const std::string& key, double radians, const Range& r) {
  checkNumber(key, std::round(radians * 180.0 / M_PI * 1e9) / 1e9, r);
}

[[noreturn]] void failLdlNotBuiltIn() {
  failSetting("solver.linear_solver", std::string(ldlNotBuiltInReason()) + ", got ldl");
}

}  // namespace

void validateMpcSettings(const MpcSettings& s) {
  // The one range check of every setting, whether it comes from config/mpc.yaml, a scenario's
  // overrides or code; the ranges are those config/mpc.yaml documents.
  checkInteger("horizon", s.horizon, 1, kMaxHorizon);
  if (s.control_horizon < 1 || s.control_horizon > s.horizon) {
    failSetting("control_horizon", "must be in [1, horizon = " + std::to_string(s.horizon) +
                                       "], got " + std::to_string(s.control_horizon));
  }
  checkNumber("dt", s.dt, kDtRange);
  checkNumber("damping_smoothing", s.model.damping_smoothing, closed(1e-9, 10.0));
  if (s.offset_free.enabled && s.model.kind == ModelKind::kThesis)
    failSetting("offset_free.enabled", "true needs model: fossen (the thesis model (4.2) has no "
                                       "wrench offset), got model: thesis");
  checkNumber("offset_free.estimation_window", s.offset_free.estimation_window, closed(1e-3, 60.0));
  checkNumber("offset_free.estimation_regularisation", s.offset_free.estimation_regularisation,
              closed(0.0, 1e6));
  for (int k = 0; k < kNx; ++k) {
    checkNumber("weights.q_diag[" + std::to_string(k) + "]", s.q_diag(k), closed(0.0, 1e9));
    checkNumber("weights.qt_diag[" + std::to_string(k) + "]", s.qt_diag(k), closed(0.0, 1e9));
  }
  for (int k = 0; k < kNu; ++k)
    checkNumber("weights.s_diag[" + std::to_string(k) + "]", s.s_diag(k), closed(0.0, 1e9));
  checkNumber("weights.input_weight", s.input_weight, closed(0.0, 1e9));

  checkNumber("constraints.soft_penalty", s.soft_penalty, closed(1e-9, 1e12));
  checkDegrees("constraints.fov_margin_deg", s.fov_margin, rightOpen(0.0, 20.0));
  const ApproachCorridorSettings& a = s.approach_corridor;
  checkNumber("constraints.approach_corridor.throat_radius", a.throat_radius, closed(1e-4, 1.0));
  checkNumber("constraints.approach_corridor.camera_throat_radius", a.camera_throat_radius,
              closed(1e-4, 1.0));
  checkNumber("constraints.approach_corridor.margin", a.margin, closed(0.0, 1.0));
  checkNumber("constraints.approach_corridor.penalty", a.penalty, closed(1e-9, 1e12));
  checkNumber("constraints.approach_corridor.throat_speed", a.throat_speed, closed(1e-3, 10.0));
  checkNumber("constraints.approach_corridor.speed_gain", a.speed_gain, closed(0.0, 100.0));
  checkNumber("constraints.approach_corridor.step_spacing", a.step_spacing, closed(0.0, 10.0));
  checkNumber("constraints.approach_corridor.insertion_depth", a.insertion_depth, closed(0.0, 0.1));
  checkNumber("constraints.approach_corridor.insertion_fade_radius", a.insertion_fade_radius,
              closed(0.0, 1.0));
  // The closing speed allowed at the aim point, throat_speed − speed_gain · depth, stays > 0.
  if (!(a.throat_speed - a.speed_gain * a.insertion_depth > 0.0)) {
    failSetting("constraints.approach_corridor.insertion_depth",
                "must be below throat_speed / speed_gain = " +
                    formatNumber(a.throat_speed / a.speed_gain) +
                    " m (the corridor allows no closing speed deeper in), got " +
                    formatNumber(a.insertion_depth),
                kMpc);
  }
  checkDegrees("constraints.attitude.max_roll_deg", s.attitude.max_roll, open(0.0, 90.0));
  checkDegrees("constraints.attitude.max_pitch_deg", s.attitude.max_pitch, open(0.0, 90.0));
  checkNumber("constraints.attitude.penalty", s.attitude.penalty, above(0.0));
  checkDegrees("constraints.attitude.reference_margin_deg", s.attitude.reference_margin,
               rightOpen(0.0, 45.0));
  checkDegrees("constraints.attitude.recovery_margin_deg", s.attitude.recovery_margin,
               rightOpen(0.0, 45.0));
  checkDegrees("constraints.attitude.follow_limit_deg", s.attitude.follow_limit,
               rightOpen(std::max(s.attitude.max_roll, s.attitude.max_pitch) * 180.0 / M_PI, 90.0));

  checkNumber("delay_compensation.extra_latency_ms", s.delay_compensation.extra_latency * 1e3,
              closed(0.0, 10000.0));
  const DegradationSettings& d = s.degradation;
  checkInteger("degradation.max_plan_age", d.max_plan_age, 0, 1000000);
  checkNumber("degradation.max_interrupted_error", d.max_interrupted_error, above(0.0));
  checkInteger("degradation.reduced_horizon", d.reduced_horizon, 0, 1000000);
  checkInteger("degradation.reduce_after", d.reduce_after, 1, 1000000);
  checkInteger("degradation.restore_after", d.restore_after, 1, 1000000);
  checkNumber("degradation.attitude_gain", d.attitude_gain, atLeast(0.0));
  checkNumber("degradation.attitude_damping", d.attitude_damping, atLeast(0.0));
  checkNumber("degradation.velocity_damping", d.velocity_damping, atLeast(0.0));

  checkInteger("prediction.substeps", s.predictor.substeps, 1, 1000);
  checkNumber("prediction.estimation_window", s.predictor.estimation_window, closed(1e-3, 60.0));
  checkNumber("prediction.estimation_regularisation", s.predictor.estimation_regularisation,
              closed(0.0, 1e6));

  checkNumber("solver.tol", s.tol, closed(1e-14, 1.0));
  checkNumber("solver.acceptable_tol", s.acceptable_tol, closed(1e-14, 1e6));
  if (!(s.acceptable_tol >= s.tol))
    failSetting("solver.acceptable_tol", "must be >= tol (" + formatNumber(s.tol) + "), got " +
                                             formatNumber(s.acceptable_tol));
  checkInteger("solver.acceptable_iter", s.acceptable_iter, 0, 1000);
  checkInteger("solver.max_iter", s.max_iter, 1, 100000);
  if (s.mu_strategy != "monotone" && s.mu_strategy != "adaptive")
    failSetting("solver.mu_strategy", "must be one of monotone, adaptive, got " + s.mu_strategy);
  checkNumber("solver.mu_init", s.mu_init, closed(1e-12, 1e3));
  checkNumber("solver.bound_push", s.bound_push, closed(1e-12, 0.5));
  checkNumber("solver.mult_bound_push", s.mult_bound_push, closed(1e-12, 1e3));
  if (s.linear_solver != "mumps" && s.linear_solver != "ldl")
    failSetting("solver.linear_solver", "must be ldl or mumps, got " + s.linear_solver);
  if (s.linear_solver == "ldl" && !sparseLdlAvailable()) failLdlNotBuiltIn();
  checkInteger("solver.mumps_pivot_order", s.mumps_pivot_order, 0, 7);
  if (s.mumps_pivot_order == 1 || s.mumps_pivot_order == 3) {
    failSetting("solver.mumps_pivot_order",
                "must be 0, 2, 4, 5, 6 or 7 (1 needs a user ordering, 3 SCOTCH), got " +
                    std::to_string(s.mumps_pivot_order));
  }
  checkInteger("solver.mumps_scaling", s.mumps_scaling, -2, 77);
  checkInteger("solver.mumps_mem_percent", s.mumps_mem_percent, 0, 100000);
  checkNumber("solver.bound_relax_factor", s.bound_relax_factor, closed(0.0, 1.0));
  if (s.ipopt_clock != "wall" && s.ipopt_clock != "process")
    failSetting("solver.ipopt_clock", "must be wall or process, got " + s.ipopt_clock);
  checkInteger("solver.print_level", s.print_level, 0, 12);
  checkNumber("solver.time_budget_ms", s.time_budget_ms, kTimeBudgetRange);
}

void validateMpcOverrides(const MpcOverrides& o, const std::string& prefix) {
  if (o.horizon) checkInteger("horizon", *o.horizon, 1, kMaxHorizon, prefix);
  if (o.control_horizon) checkInteger("control_horizon", *o.control_horizon, 1, kMaxHorizon, prefix);
  if (o.dt) checkNumber("dt", *o.dt, kDtRange, prefix);
  if (o.time_budget_ms) checkNumber("time_budget_ms", *o.time_budget_ms, kTimeBudgetRange, prefix);
}

std::vector<IpoptOption> ipoptOptions(const MpcSettings& s) {
  std::vector<IpoptOption> o;
  auto str = [&o](const char* name, const std::string& v) {
    o.push_back({name, IpoptOption::Type::kString, v, 0.0});
  };
  auto num = [&o](const char* name, double v) {
    o.push_back({name, IpoptOption::Type::kNumber, "", v});
  };
  auto integer = [&o](const char* name, int v) {
    o.push_back({name, IpoptOption::Type::kInteger, "", static_cast<double>(v)});
  };
  num("tol", s.tol);
  num("acceptable_tol", s.acceptable_tol);
  integer("acceptable_iter", s.acceptable_iter);
  integer("max_iter", s.max_iter);
  str("mu_strategy", s.mu_strategy);
  num("mu_init", s.mu_init);
  if (s.linear_solver == "ldl") {
    // Our SparseLdl, installed into Ipopt as its MA27 (ipopt_ldl.h). Registering here means that
    // every IpoptApplication configured from these options has it.
    if (!registerSparseLdlWithIpopt()) failLdlNotBuiltIn();
    str("linear_solver", "ma27");
    str("linear_system_scaling", "none");  // MC19 (MA27's default scaling) is not available
  } else {
    str("linear_solver", s.linear_solver);
  }
  integer("print_level", s.print_level);
  str("sb", "yes");  // no banner
  str("hessian_approximation", s.hessian == HessianMode::kExact ? "exact" : "limited-memory");
  for (const char* name : {"bound_push", "bound_frac", "warm_start_bound_push", "warm_start_bound_frac",
                           "warm_start_slack_bound_push", "warm_start_slack_bound_frac"}) {
    num(name, s.bound_push);
  }
  num("warm_start_mult_bound_push", s.mult_bound_push);
  num("bound_relax_factor", s.bound_relax_factor);
  // Ipopt 3.11's default, stated because Ipopt 3.14 (the comparator's) changed it to "no": the
  // returned point is projected into the original bounds (slacks ≥ 0, thrusts within ±40 N).
  str("honor_original_bounds", "yes");
  // Only ldl checks its own factorisations and solves (docs/kkt_solver.md); with MUMPS Ipopt's
  // residual check stays on whatever the setting.
  str("fast_step_computation", s.fast_step_computation && s.linear_solver == "ldl" ? "yes" : "no");
  integer("mumps_pivot_order", s.mumps_pivot_order);
  integer("mumps_scaling", s.mumps_scaling);
  integer("mumps_mem_percent", s.mumps_mem_percent);
  return o;
}

}  // namespace auv_docking
