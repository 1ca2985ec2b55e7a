#include "auv_docking/mpc/mpc_settings.h"

#include "auv_docking/common/format_number.h"
#include "auv_docking/kkt/ipopt_ldl.h"

#include <cmath>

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

void validateMpcSettings(const MpcSettings& s) {
  auto fail = [](const std::string& what) { throw ConfigError("mpc." + what); };
  if (s.horizon < 1) fail("horizon: must be a positive integer, got " + std::to_string(s.horizon));
  if (s.control_horizon < 1 || s.control_horizon > s.horizon) {
    fail("control_horizon: must be in [1, horizon = " + std::to_string(s.horizon) + "], got " +
         std::to_string(s.control_horizon));
  }
  if (!(s.dt > 0.0) || !std::isfinite(s.dt)) fail("dt: must be > 0, got " + formatNumber(s.dt));
  if (s.model.kind == ModelKind::kFossen &&
      (!(s.model.damping_smoothing > 0.0) || !std::isfinite(s.model.damping_smoothing)))
    fail("damping_smoothing: must be finite and > 0, got " + formatNumber(s.model.damping_smoothing));
  if (s.offset_free.enabled && s.model.kind == ModelKind::kThesis)
    fail("offset_free.enabled: true needs model: fossen (the thesis model (4.2) has no wrench "
         "offset), got model: thesis");
  if (!(s.offset_free.estimation_window > 0.0) || !std::isfinite(s.offset_free.estimation_window))
    fail("offset_free.estimation_window: must be finite and > 0, got " +
         formatNumber(s.offset_free.estimation_window));
  if (!(s.offset_free.estimation_regularisation >= 0.0) ||
      !std::isfinite(s.offset_free.estimation_regularisation))
    fail("offset_free.estimation_regularisation: must be finite and >= 0, got " +
         formatNumber(s.offset_free.estimation_regularisation));
  for (int k = 0; k < kNx; ++k) {
    if (!(s.q_diag(k) >= 0.0) || !std::isfinite(s.q_diag(k)))
      fail("weights.q_diag[" + std::to_string(k) + "]: must be finite and >= 0, got " +
           formatNumber(s.q_diag(k)));
    if (!(s.qt_diag(k) >= 0.0) || !std::isfinite(s.qt_diag(k)))
      fail("weights.qt_diag[" + std::to_string(k) + "]: must be finite and >= 0, got " +
           formatNumber(s.qt_diag(k)));
  }
  for (int k = 0; k < kNu; ++k) {
    if (!(s.s_diag(k) >= 0.0) || !std::isfinite(s.s_diag(k)))
      fail("weights.s_diag[" + std::to_string(k) + "]: must be finite and >= 0, got " +
           formatNumber(s.s_diag(k)));
  }
  if (!(s.input_weight >= 0.0) || !std::isfinite(s.input_weight))
    fail("weights.input_weight: must be finite and >= 0, got " + formatNumber(s.input_weight));
  if (!(s.fov_margin >= 0.0) || !std::isfinite(s.fov_margin))
    fail("constraints.fov_margin_deg: must be finite and >= 0, got " +
         formatNumber(s.fov_margin * 180.0 / M_PI));
  if (!(s.approach_corridor.throat_radius > 0.0) || !std::isfinite(s.approach_corridor.throat_radius))
    fail("constraints.approach_corridor.throat_radius: must be finite and > 0, got " +
         formatNumber(s.approach_corridor.throat_radius));
  if (!(s.approach_corridor.penalty > 0.0) || !std::isfinite(s.approach_corridor.penalty))
    fail("constraints.approach_corridor.penalty: must be finite and > 0, got " +
         formatNumber(s.approach_corridor.penalty));
  if (!(s.approach_corridor.throat_speed > 0.0) || !std::isfinite(s.approach_corridor.throat_speed))
    fail("constraints.approach_corridor.throat_speed: must be finite and > 0, got " +
         formatNumber(s.approach_corridor.throat_speed));
  if (!(s.approach_corridor.speed_gain >= 0.0) || !std::isfinite(s.approach_corridor.speed_gain))
    fail("constraints.approach_corridor.speed_gain: must be finite and >= 0, got " +
         formatNumber(s.approach_corridor.speed_gain));
  if (!(s.approach_corridor.step_spacing >= 0.0) || !std::isfinite(s.approach_corridor.step_spacing))
    fail("constraints.approach_corridor.step_spacing: must be finite and >= 0, got " +
         formatNumber(s.approach_corridor.step_spacing));
  if (!(s.approach_corridor.margin >= 0.0) || !std::isfinite(s.approach_corridor.margin))
    fail("constraints.approach_corridor.margin: must be finite and >= 0, got " +
         formatNumber(s.approach_corridor.margin));
  {
    // In the keys' unit, rounded to 1e-9 deg so that the message shows the value as written
    // (120, not the radian round trip's 119.99999999999999).
    const auto degrees = [](double rad) { return std::round(rad * 180.0 / M_PI * 1e9) / 1e9; };
    const double roll = degrees(s.attitude.max_roll), pitch = degrees(s.attitude.max_pitch);
    if (!(roll > 0.0 && roll < 90.0))
      fail("constraints.attitude.max_roll_deg: must be in (0, 90), got " + formatNumber(roll));
    if (!(pitch > 0.0 && pitch < 90.0))
      fail("constraints.attitude.max_pitch_deg: must be in (0, 90), got " + formatNumber(pitch));
    if (!(s.attitude.penalty > 0.0) || !std::isfinite(s.attitude.penalty))
      fail("constraints.attitude.penalty: must be finite and > 0, got " + formatNumber(s.attitude.penalty));
    const double margin = degrees(s.attitude.reference_margin);
    if (!(margin >= 0.0 && margin < 45.0))
      fail("constraints.attitude.reference_margin_deg: must be in [0, 45), got " + formatNumber(margin));
    const double recovery = degrees(s.attitude.recovery_margin);
    if (!(recovery >= 0.0 && recovery < 45.0))
      fail("constraints.attitude.recovery_margin_deg: must be in [0, 45), got " + formatNumber(recovery));
  }
  if (!(s.delay_compensation.extra_latency >= 0.0 && s.delay_compensation.extra_latency <= 10.0))
    fail("delay_compensation.extra_latency_ms: must be in [0, 10000], got " +
         formatNumber(s.delay_compensation.extra_latency * 1e3));
  if (s.degradation.max_plan_age < 0)
    fail("degradation.max_plan_age: must be >= 0, got " + std::to_string(s.degradation.max_plan_age));
  if (s.degradation.reduced_horizon < 0)
    fail("degradation.reduced_horizon: must be >= 0 (0, or not below horizon: never reduce), got " +
         std::to_string(s.degradation.reduced_horizon));
  if (s.degradation.reduce_after < 1)
    fail("degradation.reduce_after: must be >= 1, got " + std::to_string(s.degradation.reduce_after));
  if (s.degradation.restore_after < 1)
    fail("degradation.restore_after: must be >= 1, got " + std::to_string(s.degradation.restore_after));
  if (!(s.degradation.max_interrupted_error > 0.0) || !std::isfinite(s.degradation.max_interrupted_error))
    fail("degradation.max_interrupted_error: must be finite and > 0, got " +
         formatNumber(s.degradation.max_interrupted_error));
  {
    const std::pair<const char*, double> gains[] = {
        {"attitude_gain", s.degradation.attitude_gain},
        {"attitude_damping", s.degradation.attitude_damping},
        {"velocity_damping", s.degradation.velocity_damping}};
    for (const auto& g : gains) {
      if (!(g.second >= 0.0) || !std::isfinite(g.second))
        fail(std::string("degradation.") + g.first + ": must be finite and >= 0, got " + formatNumber(g.second));
    }
  }
  if (!(s.soft_penalty > 0.0) || !std::isfinite(s.soft_penalty))
    fail("constraints.soft_penalty: must be finite and > 0, got " + formatNumber(s.soft_penalty));
  if (s.mu_strategy != "monotone" && s.mu_strategy != "adaptive")
    fail("solver.mu_strategy: must be one of monotone, adaptive, got " + s.mu_strategy);
  if (s.linear_solver != "mumps" && s.linear_solver != "ldl")
    fail("solver.linear_solver: must be ldl or mumps, got " + s.linear_solver);
  if (s.linear_solver == "ldl" && !sparseLdlAvailable())
    fail(std::string("solver.linear_solver: ") + ldlNotBuiltInReason() + ", got ldl");
  if (s.ipopt_clock != "wall" && s.ipopt_clock != "process")
    fail("solver.ipopt_clock: must be wall or process, got " + s.ipopt_clock);
  if (!(s.tol > 0.0)) fail("solver.tol: must be > 0, got " + formatNumber(s.tol));
  if (!(s.acceptable_tol >= s.tol))
    fail("solver.acceptable_tol: must be >= tol (" + formatNumber(s.tol) + "), got " +
         formatNumber(s.acceptable_tol));
  if (s.max_iter < 1) fail("solver.max_iter: must be >= 1, got " + std::to_string(s.max_iter));
  if (!(s.mu_init > 0.0)) fail("solver.mu_init: must be > 0, got " + formatNumber(s.mu_init));
  if (s.mumps_mem_percent < 0)
    fail("solver.mumps_mem_percent: must be >= 0, got " + std::to_string(s.mumps_mem_percent));
  if (!(s.bound_relax_factor >= 0.0 && s.bound_relax_factor <= 1.0))
    fail("solver.bound_relax_factor: must be in [0, 1], got " + formatNumber(s.bound_relax_factor));
  if (!(s.time_budget_ms >= 0.0) || !std::isfinite(s.time_budget_ms))
    fail("solver.time_budget_ms: must be finite and >= 0, got " + formatNumber(s.time_budget_ms));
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
    if (!registerSparseLdlWithIpopt()) {
      throw ConfigError(std::string("mpc.solver.linear_solver: ") + ldlNotBuiltInReason() + ", got ldl");
    }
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
