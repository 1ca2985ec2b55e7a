#include "auv_docking/loaders/mpc_settings_loader.h"

#include <cmath>
#include <limits>
#include <string>

#include "auv_docking/kkt/ipopt_ldl.h"

namespace auv_docking {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Integrator integratorFromName(YamlMap& map, const std::string& key) {
  const std::string name = map.getChoice(key, {"euler", "rk4"});
  return name == "rk4" ? Integrator::kRk4 : Integrator::kEuler;
}

/** constraints: (4.6)-(4.9) (docs/model.md#co-visibility), the corridor and the envelope. */
void parseConstraints(YamlMap c, MpcSettings* s) {
  s->ds_fov = c.getBool("ds_fov");
  s->auv_fov = c.getBool("auv_fov");
  s->soft = c.getBool("soft");
  s->soft_penalty = c.getDouble("soft_penalty");
  s->fov_margin = c.getDouble("fov_margin_deg") * M_PI / 180.0;
  {  // docs/physical_docking.md#approach-corridor
    YamlMap a = c.getMap("approach_corridor");
    s->approach_corridor.enabled = a.getBool("enabled");
    s->approach_corridor.throat_radius = a.getDouble("throat_radius");
    s->approach_corridor.camera_throat_radius = a.getDouble("camera_throat_radius");
    s->approach_corridor.margin = a.getDouble("margin");
    s->approach_corridor.penalty = a.getDouble("penalty");
    s->approach_corridor.throat_speed = a.getDouble("throat_speed");
    s->approach_corridor.speed_gain = a.getDouble("speed_gain");
    s->approach_corridor.step_spacing = a.getDouble("step_spacing");
    s->approach_corridor.insertion_depth = a.getDouble("insertion_depth");
    s->approach_corridor.insertion_fade_radius = a.getDouble("insertion_fade_radius");
    a.finish();
  }
  {  // docs/ocp.md#attitude-envelope
    YamlMap a = c.getMap("attitude");
    s->attitude.enabled = a.getBool("enabled");
    s->attitude.max_roll = a.getDouble("max_roll_deg") * M_PI / 180.0;
    s->attitude.max_pitch = a.getDouble("max_pitch_deg") * M_PI / 180.0;
    s->attitude.penalty = a.getDouble("penalty");
    s->attitude.reference_margin = a.getDouble("reference_margin_deg") * M_PI / 180.0;
    s->attitude.follow_limit = a.getDouble("follow_limit_deg") * M_PI / 180.0;
    s->attitude.recovery = a.getBool("recovery");
    s->attitude.recovery_margin = a.getDouble("recovery_margin_deg") * M_PI / 180.0;
    a.finish();
  }
  c.finish();
}

}  // namespace

MpcSettings parseMpcSettings(YamlMap map) {
  // The keys' types here; their ranges, and the checks between them, in validateMpcSettings (one
  // check per setting, for the file, a scenario's overrides and settings built in code alike).
  MpcSettings s;
  s.horizon = map.getInt("horizon");
  s.control_horizon = map.getInt("control_horizon");
  s.dt = map.getDouble("dt");
  s.integrator = integratorFromName(map, "integrator");
  s.model.kind = map.getChoice("model", {"fossen", "thesis"}) == "thesis" ? ModelKind::kThesis
                                                                        : ModelKind::kFossen;
  s.model.damping_smoothing = map.getDouble("damping_smoothing");
  {  // offset-free MPC: τ̂ from the AUV's odometry and commanded thrust
    YamlMap o = map.getMap("offset_free");
    s.offset_free.enabled = o.getBool("enabled");
    s.offset_free.estimation_window = o.getDouble("estimation_window");
    s.offset_free.estimation_regularisation = o.getDouble("estimation_regularisation");
    o.finish();
  }

  {  // (4.3) weights, docs/ocp.md
    YamlMap w = map.getMap("weights");
    s.q_diag = w.getVector("q_diag", kNx, -kInf, kInf);
    s.qt_diag = w.getVector("qt_diag", kNx, -kInf, kInf);
    s.s_diag = w.getVector("s_diag", kNu, -kInf, kInf);
    s.input_weight = w.getDouble("input_weight");
    w.finish();
  }
  parseConstraints(map.getMap("constraints"), &s);
  {  // docs/ocp.md#delay-compensation
    YamlMap d = map.getMap("delay_compensation");
    s.delay_compensation.enabled = d.getBool("enabled");
    s.delay_compensation.extra_latency = d.getDouble("extra_latency_ms") * 1e-3;
    d.finish();
  }
  {  // docs/ocp.md#compute-pressure
    YamlMap d = map.getMap("degradation");
    s.degradation.max_plan_age = d.getInt("max_plan_age");  // capped at ch − 1
    s.degradation.max_interrupted_error = d.getDouble("max_interrupted_error");
    s.degradation.reduced_horizon = d.getInt("reduced_horizon");
    s.degradation.reduce_after = d.getInt("reduce_after");
    s.degradation.restore_after = d.getInt("restore_after");
    s.degradation.attitude_gain = d.getDouble("attitude_gain");
    s.degradation.attitude_damping = d.getDouble("attitude_damping");
    s.degradation.velocity_damping = d.getDouble("velocity_damping");
    d.finish();
  }
  {  // (3.2)-(3.3), docs/ocp.md#pipeline step 3
    YamlMap p = map.getMap("prediction");
    s.predict = p.getBool("predict");
    const std::string type =
        p.getChoice("predictor", {"fixed", "free_drift", "disturbance_aware"});
    s.predictor.type = predictorFromString(type);
    s.predictor.substeps = p.getInt("substeps");
    s.predictor.estimation_window = p.getDouble("estimation_window");
    s.predictor.estimation_regularisation = p.getDouble("estimation_regularisation");
    p.finish();
  }
  {  // Ipopt
    YamlMap o = map.getMap("solver");
    s.held_input_copies = o.getBool("held_input_copies");
    s.hessian = o.getChoice("hessian", {"exact", "lbfgs"}) == "lbfgs" ? HessianMode::kLbfgs
                                                                      : HessianMode::kExact;
    s.tol = o.getDouble("tol");
    s.acceptable_tol = o.getDouble("acceptable_tol");
    s.acceptable_iter = o.getInt("acceptable_iter");
    s.max_iter = o.getInt("max_iter");
    s.mu_strategy = o.getChoice("mu_strategy", {"monotone", "adaptive"});
    s.mu_init = o.getDouble("mu_init");
    s.warm_start = o.getChoice("warm_start", {"primal", "primal_dual"}) == "primal"
                       ? WarmStart::kPrimal
                       : WarmStart::kPrimalDual;
    s.warm_start_rollout = o.getBool("warm_start_rollout");
    s.bound_push = o.getDouble("bound_push");
    s.mult_bound_push = o.getDouble("mult_bound_push");
    // auto: ldl where it is built in, else mumps. An explicit ldl that is not built in is an
    // error, not a quiet switch to another solver.
    s.linear_solver = o.getChoice("linear_solver", {"auto", "ldl", "mumps"});
    if (s.linear_solver == "auto") s.linear_solver = defaultLinearSolver();
    s.mumps_pivot_order = o.getInt("mumps_pivot_order");
    s.mumps_scaling = o.getInt("mumps_scaling");
    s.mumps_mem_percent = o.getInt("mumps_mem_percent");
    s.bound_relax_factor = o.getDouble("bound_relax_factor");
    s.fast_step_computation = o.getBool("fast_step_computation");
    s.stage_kkt = o.getBool("stage_kkt");
    s.ipopt_clock = o.getChoice("ipopt_clock", {"wall", "process"});
    s.print_level = o.getInt("print_level");
    s.time_budget_ms = o.getDouble("time_budget_ms");
    o.finish();
  }
  map.finish();
  try {
    validateMpcSettings(s);
  } catch (const ConfigError& e) {
    // "mpc.<key>: ..." names a key of this file: add its file and line, as the getters do.
    const std::string what = e.what(), prefix = map.path() + ".";
    const std::size_t colon = what.find(':');
    if (colon == std::string::npos || what.compare(0, prefix.size(), prefix) != 0) throw;
    throw ConfigError(what + map.locate(what.substr(prefix.size(), colon - prefix.size())));
  }
  return s;
}

MpcSettings loadMpcSettings(const std::string& file) {
  return loadYamlSection(file, "mpc", parseMpcSettings);
}

}  // namespace auv_docking
