// bench_nmpc: closed-loop episodes of the docking NMPC on its own model
// (docs/scenarios.md#targets), every solve instance dumped to JSON for the CasADi comparator
// (bench/casadi_nmpc.py), and our statistics.
//
//   bench_nmpc --config NAME --out FILE [--model fossen|thesis] [--episodes N] [--steps N]
//              [--scenario vertical|static] [--input-weight X] [--warm-start primal|primal_dual]
//              [--mu-strategy S] [--mu-init X] [--no-tight] [--mpc FILE] [--vehicle FILE]
//              [--model-samples N]
//
// Paths default to config/mpc.yaml and config/bluerov2_heavy.yaml relative to the working
// directory (the repository root, as bench/run_bench.py runs it). --model overrides mpc.model
// (--model thesis also switches mpc.offset_free off: (4.2) has no wrench offset).
// The dump carries the MPC model (settings.model, damping_smoothing), every vehicle parameter the
// model uses, each solve's wrench offset τ̂ (instance tau_hat, held over the horizon), and
// `model_samples`: ẋ = f(x, u) of our MPC model at N seeded random states, inputs and τ̂, so that
// the comparator checks its model against ours before it compares any solve.
// The OCP is config/mpc.yaml's (docs/ocp.md), with the approach corridor and the attitude
// envelope as the file sets them (on by default): the dump carries their settings (`settings.
// approach_corridor`, `settings.attitude`), the per-step layout of our NLP (`settings.
// step_layout`: kinds, rows, slacks, penalties, constrained steps), per instance the corridor's
// data at each step (`corridor`: the DS connector's world position and velocity and the DS
// rotation at the predicted DS state, as the controller sets them) and, in `ours_rows`, every
// per-step row as our NLP evaluates it at our plan's states, so that the comparator's rows can be
// checked against ours row by row (bench/test_bench.py).
// Configurations (docs/scenarios.md#targets), all soft FOV constraints, Euler, exact Hessian,
// each with config/mpc.yaml's corridor and attitude envelope:
//   i    ph = 25, ch = 15, dt = 0.02, DS FOV, prediction on
//   ii   (i) + AUV FOV
//   iii  ph = 50, ch = 25, dt = 0.02, every constraint
//   iv   ph = 5,  ch = 5,  dt = 0.1,  every constraint
// Scenario: the vertical oscillation of docs/scenarios.md by default (the DS keeps moving, so every
// solve of the episode tracks a moving goal, unlike the static case where solves become trivial
// once docked). Episode e > 0 perturbs the AUV start by a seeded offset (±0.2 m, ±0.1 rad in yaw).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <IpIpoptApplication.hpp>
#include <nlohmann/json.hpp>

#include "auv_docking/config/command_line.h"
#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/kkt/ipopt_ldl.h"
#include "auv_docking/model/disturbance.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/statistics.h"
#include "auv_docking/mpc/docking_nlp.h"
#include "auv_docking/mpc/ipopt_clock.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"
#include "auv_docking/mpc/mpc_settings.h"

using namespace auv_docking;

namespace {

struct Options {
  std::string config;
  std::string out;
  int episodes = 1;
  int steps = -1;
  std::string scenario = "vertical";
  std::string mpc_file = "config/mpc.yaml";
  std::string vehicle_file = "config/bluerov2_heavy.yaml";
  double input_weight = -1.0;
  std::string warm_start;
  std::string mu_strategy;
  double mu_init = -1.0;
  bool tight = true;
  bool eliminate_held = false;
  std::string ipopt_clock;
  std::string model;
  int model_samples = 20;
};

Options parseArgs(int argc, char** argv) {
  Options o;
  bool no_tight = false;
  CommandLine cl("bench_nmpc", "--config i|ii|iii|iv --out FILE [options]",
                 "Closed-loop episodes of the NMPC on its own model; every solve instance is "
                 "dumped to FILE for bench/casadi_nmpc.py.");
  cl.text("--config", &o.config, "NAME", "benchmark configuration", {"i", "ii", "iii", "iv"})
      .text("--out", &o.out, "FILE", "JSON dump of every solve instance")
      .text("--model", &o.model, "MODEL", "prediction model (default: mpc.yaml's)", {"fossen", "thesis"})
      .integer("--model-samples", &o.model_samples, "N",
               "sampled states for the model check (default 20)", 0)
      .integer("--episodes", &o.episodes, "N", "closed-loop episodes (default 1)", 1)
      .integer("--steps", &o.steps, "N", "solves per episode (default: 4 s of control periods)", 1)
      .text("--scenario", &o.scenario, "NAME", "DS motion (default vertical)", {"vertical", "static"})
      .number("--input-weight", &o.input_weight, "X", "input-increment weight (default: mpc.yaml's)", 0.0)
      .text("--warm-start", &o.warm_start, "MODE", "warm start (default: mpc.yaml's)",
            {"primal", "primal_dual"})
      .text("--mu-strategy", &o.mu_strategy, "S", "Ipopt mu_strategy", {"monotone", "adaptive"})
      .number("--mu-init", &o.mu_init, "X", "Ipopt mu_init", 0.0, true)
      .flag("--eliminate-held", &o.eliminate_held, "eliminate the held-input copies")
      .flag("--no-tight", &no_tight, "skip our re-solve at tol 1e-8")
      .text("--mpc", &o.mpc_file, "FILE", "MPC config (default config/mpc.yaml)")
      .text("--vehicle", &o.vehicle_file, "FILE", "vehicle config (default config/bluerov2_heavy.yaml)")
      .text("--ipopt-clock", &o.ipopt_clock, "CLOCK", "Ipopt's timing clock", {"wall", "process"})
      .required("--config")
      .required("--out");
  cl.parseOrExit(argc, argv);
  o.tight = !no_tight;
  return o;
}

MpcSettings configSettings(const Options& o) {
  MpcSettings s = loadMpcSettings(o.mpc_file);
  s.integrator = Integrator::kEuler;
  s.hessian = HessianMode::kExact;
  s.soft = true;
  s.predict = true;
  s.ds_fov = true;
  // The approach corridor and the attitude envelope stay as config/mpc.yaml sets them: the CasADi
  // comparator (bench/casadi_nmpc.py) builds both, so the benchmark compares the whole default
  // OCP (docs/ocp.md#comparator).
  if (o.config == "i") {
    s.horizon = 25, s.control_horizon = 15, s.dt = 0.02, s.auv_fov = false;
  } else if (o.config == "ii") {
    s.horizon = 25, s.control_horizon = 15, s.dt = 0.02, s.auv_fov = true;
  } else if (o.config == "iii") {
    s.horizon = 50, s.control_horizon = 25, s.dt = 0.02, s.auv_fov = true;
  } else if (o.config == "iv") {
    s.horizon = 5, s.control_horizon = 5, s.dt = 0.1, s.auv_fov = true;
  } else {
    throw std::runtime_error("--config: unknown configuration '" + o.config +
                             "' (expected i, ii, iii, iv)");
  }
  if (!o.model.empty()) {
    s.model.kind = o.model == "fossen" ? ModelKind::kFossen : ModelKind::kThesis;
    // The thesis model (4.2) has no wrench offset: its runs have no offset-free estimate.
    if (s.model.kind == ModelKind::kThesis) s.offset_free.enabled = false;
  }
  if (o.input_weight >= 0.0) s.input_weight = o.input_weight;
  if (!o.ipopt_clock.empty()) s.ipopt_clock = o.ipopt_clock;
  if (!o.warm_start.empty()) {
    if (o.warm_start == "primal") s.warm_start = WarmStart::kPrimal;
    else if (o.warm_start == "primal_dual") s.warm_start = WarmStart::kPrimalDual;
    else throw std::runtime_error("--warm-start: primal or primal_dual, got " + o.warm_start);
  }
  if (!o.mu_strategy.empty()) s.mu_strategy = o.mu_strategy;
  if (o.eliminate_held) s.held_input_copies = false;
  if (o.mu_init > 0.0) s.mu_init = o.mu_init;
  // The benchmark measures solve times: no wall-clock budget (a budget would cut the tail it
  // measures). The loop itself runs with config/mpc.yaml's budget.
  s.time_budget_ms = 0.0;
  validateMpcSettings(s);
  return s;
}

// ---- JSON output (nlohmann) ----
using Json = nlohmann::ordered_json;

/** A JSON number; null when not finite (JSON has no NaN). */
Json num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

template <typename V>
Json vec(const V& v) {
  Json a = Json::array();
  for (int k = 0; k < v.size(); ++k) a.push_back(num(v(k)));
  return a;
}

/** CPU time of this thread [ms]: robust to other processes on a loaded machine. */
double threadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

void setOption(const Ipopt::SmartPtr<Ipopt::OptionsList>& o, const IpoptOption& opt) {
  switch (opt.type) {
    case IpoptOption::Type::kString:
      o->SetStringValue(opt.name, opt.text);
      break;
    case IpoptOption::Type::kNumber:
      o->SetNumericValue(opt.name, opt.number);
      break;
    case IpoptOption::Type::kInteger:
      o->SetIntegerValue(opt.name, static_cast<int>(opt.number));
      break;
  }
}

/** The approach corridor of the loop's controller (MpcController: the DS's funnel, the AUV's
 *  probe), and the point of the AUV body its rows keep inside (the AUV connector). */
struct CorridorSetup {
  ApproachCorridor corridor;
  Vec3 point = Vec3::Zero();
};

CorridorSetup corridorSetup(const MpcSettings& s, const VehicleConfig& auv, const VehicleConfig& ds) {
  CorridorSetup c;
  c.point = auv.docking.auv_connector_in_auv.p;
  if (s.approach_corridor.enabled) {
    c.corridor = makeApproachCorridor(s.approach_corridor, ds.docking, ds.collision.geometry.receptacle,
                                      auv.collision.geometry.probe_radius);
  }
  return c;
}

/** The corridor's data at the predicted DS state of one step, as MpcController sets it
 *  (mpc_controller.cpp, step 5): the DS connector's world position and velocity and the DS's
 *  body→world rotation. */
struct CorridorFrame {
  Vec3 throat, throat_velocity;
  Mat3 rotation;
};

CorridorFrame corridorFrame(const ApproachCorridor& corridor, const Vec12& x_ds) {
  const Pose ds = poseOf(x_ds);
  const Mat3 R_ds = ds.R();
  CorridorFrame f;
  f.throat = ds.p + R_ds * corridor.throat_in_ds;
  f.throat_velocity =
      R_ds * (x_ds.segment<3>(idx::kLin) + x_ds.segment<3>(idx::kAng).cross(corridor.throat_in_ds));
  f.rotation = R_ds;
  return f;
}

/** The data of one solve of the loop (its x0, references, DS pyramids and positions, corridor
 *  and τ̂) into another NLP of the same settings. */
void setInstance(DockingNlp* nlp, const Vec12& x0, const MpcResult& r, const CameraParams& ds_camera,
                 const ApproachCorridor& corridor) {
  nlp->setInitialState(x0);
  for (int i = 1; i <= nlp->horizon(); ++i) {
    const Vec12 xd = r.predicted_ds.col(i - 1);
    nlp->setReference(i, r.reference.col(i - 1));
    nlp->setDsPyramid(i, fovPyramid(poseOf(xd), ds_camera));
    nlp->setDsPosition(i, xd.segment<3>(idx::kPos));
    if (nlp->corridor()) {
      const CorridorFrame f = corridorFrame(corridor, xd);
      nlp->setCorridor(i, f.throat, f.throat_velocity, f.rotation);
    }
  }
  nlp->setWrenchOffset(r.wrench_estimate);
}

/** Our NLP's per-step rows (before slacks, placeholders 0) at given states x_1..x_ph: what the
 *  comparator's rows must equal (the dump's `ours_rows`). */
class RowProbe {
 public:
  RowProbe(const MpcSettings& s, const VehicleConfig& auv, const VehicleConfig& ds,
           const CorridorSetup& corridor)
      : ds_camera_(mpcCamera(ds.camera, s)), corridor_(corridor.corridor) {
    MpcModel model(auv.params, s.model);
    nlp_ = new DockingNlp(s, model, mpcCamera(auv.camera, s), corridor.corridor, corridor.point);
  }
  const DockingNlp& nlp() const { return *nlp_; }
  /** Row values (ph × rows per step) at the states x (12 × ph) with the instance's data. */
  Eigen::MatrixXd rows(const Vec12& x0, const MpcResult& r, const Eigen::MatrixXd& x) {
    DockingNlp& nlp = *nlp_;
    setInstance(&nlp, x0, r, ds_camera_, corridor_);
    std::vector<double> z(nlp.numVariables(), 0.0), g(nlp.numConstraints(), 0.0);
    for (int i = 1; i <= nlp.horizon(); ++i) Eigen::Map<Vec12>(z.data() + nlp.xIndex(i)) = x.col(i - 1);
    nlp.eval_g(nlp.numVariables(), z.data(), true, nlp.numConstraints(), g.data());  // slacks 0
    const int n = nlp.inequalityRowsPerStep();
    Eigen::MatrixXd out(nlp.horizon(), n);
    for (int i = 1; i <= nlp.horizon(); ++i) {
      for (int k = 0; k < n; ++k) out(i - 1, k) = g[nlp.inequalityRow(i) + k];
    }
    return out;
  }

 private:
  CameraParams ds_camera_;
  ApproachCorridor corridor_;
  Ipopt::SmartPtr<DockingNlp> nlp_;
};

/** The tight re-solve (tol = 1e-8, primal start from the same guess, untimed). */
class TightSolver {
 public:
  TightSolver(const MpcSettings& s, const VehicleConfig& auv, const VehicleConfig& ds,
              const CorridorSetup& corridor)
      : ds_camera_(mpcCamera(ds.camera, s)), corridor_(corridor.corridor) {
    MpcSettings t = s;
    t.tol = 1e-8;
    t.acceptable_tol = 1e-8;
    t.max_iter = 500;
    t.time_budget_ms = 0.0;
    MpcModel model(auv.params, t.model);
    nlp_ = new DockingNlp(t, model, mpcCamera(auv.camera, s), corridor.corridor, corridor.point);
    app_ = IpoptApplicationFactory();
    // The loop's options (mpc_settings.h ipoptOptions) with the tight tolerances, primal start.
    t.print_level = 0;
    auto o = app_->Options();
    for (const IpoptOption& opt : ipoptOptions(t)) setOption(o, opt);
    o->SetStringValue("warm_start_init_point", "no");
    app_->Initialize();
  }
  void solve(const Vec12& x0, const MpcResult& r, double* cost, std::string* status) {
    setInstance(Ipopt::GetRawPtr(nlp_), x0, r, ds_camera_, corridor_);
    nlp_->setPrimalGuess(r.guess_u, r.guess_x);
    nlp_->clearDualGuess();
    nlp_->setDeadline({}, false);
    const Ipopt::ApplicationReturnStatus st =
        first_ ? app_->OptimizeTNLP(nlp_) : app_->ReOptimizeTNLP(nlp_);
    first_ = false;
    *cost = nlp_->solution().valid ? nlp_->solution().objective : std::nan("");
    *status = st == Ipopt::Solve_Succeeded                ? "solved"
              : st == Ipopt::Solved_To_Acceptable_Level   ? "acceptable"
              : st == Ipopt::Maximum_Iterations_Exceeded  ? "budget_hit"
              : st == Ipopt::Infeasible_Problem_Detected  ? "infeasible"
                                                          : "failed";
  }

 private:
  CameraParams ds_camera_;
  ApproachCorridor corridor_;
  Ipopt::SmartPtr<DockingNlp> nlp_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  bool first_ = true;
};

/** The settings of the run as the comparator reads them (its OCP is built from these). */
Json settingsJson(const MpcSettings& s, const VehicleConfig& veh) {
  const int ph = s.horizon, ch = s.control_horizon;
  Json sj;
  sj["ph"] = ph;
  sj["ch"] = ch;
  sj["dt"] = num(s.dt);
  sj["integrator"] = integratorName(s.integrator);
  sj["model"] = toString(s.model.kind);
  sj["damping_smoothing"] = num(s.model.damping_smoothing);
  sj["offset_free"] = s.offset_free.enabled;
  sj["ds_fov"] = s.ds_fov;
  sj["auv_fov"] = s.auv_fov;
  sj["soft"] = s.soft;
  sj["soft_penalty"] = num(s.soft_penalty);
  sj["q_diag"] = vec(s.q_diag);
  sj["qt_diag"] = vec(s.qt_diag);
  sj["s_diag"] = vec(s.s_diag);
  sj["input_weight"] = num(s.input_weight);
  sj["thrust_min"] = num(veh.params.thrust_min);
  sj["thrust_max"] = num(veh.params.thrust_max);
  sj["tol"] = num(s.tol);
  sj["acceptable_tol"] = num(s.acceptable_tol);
  sj["acceptable_iter"] = s.acceptable_iter;
  sj["max_iter"] = s.max_iter;
  sj["mu_strategy"] = s.mu_strategy;
  sj["mu_init"] = num(s.mu_init);
  sj["linear_solver_ours"] = s.linear_solver;
  // Not an Ipopt option (ipopt_clock.h): ours with Ipopt 3.11's timing on the monotonic clock
  // or on getrusage; the comparator's Ipopt 3.14 has its timing statistics off by default.
  sj["ipopt_clock_ours"] = s.ipopt_clock;
  sj["warm_start"] = s.warm_start == WarmStart::kPrimalDual ? "primal_dual" : "primal";
  sj["held_input_copies"] = s.held_input_copies;
  sj["bound_push"] = num(s.bound_push);
  sj["mult_bound_push"] = num(s.mult_bound_push);
  return sj;
}

/** The per-step rows beyond the FOV pyramids (docs/ocp.md#per-step-rows), with what the
 *  comparator needs to build them: the corridor's constants (approach_corridor.h; the DS's
 *  connector and funnel, the AUV's probe) and the envelope's limits [rad]; and our NLP's layout
 *  of the rows within a step (StepLayout), which the comparator checks its own against. */
void addStepRowsJson(Json& sj, const MpcSettings& s, const CorridorSetup& corridor, RowProbe& probe) {
  const int ph = s.horizon;
  const ApproachCorridor& c = corridor.corridor;
  sj["approach_corridor"] = {{"enabled", s.approach_corridor.enabled},
                             {"penalty", num(s.approach_corridor.penalty)},
                             {"step_spacing", num(s.approach_corridor.step_spacing)}};
  if (s.approach_corridor.enabled) {
    Json& cj = sj["approach_corridor"];
    cj["step_interval"] = probe.nlp().corridorStepInterval();
    cj["throat_radius"] = num(c.throat_radius);
    cj["curvature"] = num(c.curvature);
    cj["smoothing"] = num(c.smoothing);
    cj["throat_speed"] = num(c.throat_speed);
    cj["speed_gain"] = num(c.speed_gain);
    cj["throat_in_ds"] = vec(c.throat_in_ds);
    cj["point_in_body"] = vec(corridor.point);
  }
  sj["attitude"] = {{"enabled", s.attitude.enabled},
                    {"max_roll", num(s.attitude.max_roll)},
                    {"max_pitch", num(s.attitude.max_pitch)},
                    {"penalty", num(s.attitude.penalty)},
                    {"reference_margin", num(s.attitude.reference_margin)},
                    {"follow_limit", num(s.attitude.follow_limit)}};
  // Our NLP's layout of the rows within a step (StepLayout): the comparator checks its own.
  Json layout = Json::array();
  for (const StepLayout::Block& b : probe.nlp().layout().blocks()) {
    const StepConstraint& k = *b.constraint;
    Json steps = Json::array();
    for (int i = 1; i <= ph; ++i) {
      if (k.activeAt(i)) steps.push_back(i);
    }
    layout.push_back({{"kind", toString(k.kind())},
                      {"rows", k.rows()},
                      {"slacked", k.slacked()},
                      {"penalty", k.slacked() ? num(k.penalty()) : Json(nullptr)},
                      {"steps", std::move(steps)}});
  }
  sj["step_layout"] = std::move(layout);
}

/** Every other Ipopt option of the loop, verbatim, so that the comparator runs Ipopt with
 *  exactly our options (the keys of settingsJson it sets itself; the tight solve changes tol). A
 *  numeric option is a JSON float (it keeps a decimal point: a Python float), an integer one is
 *  not. */
Json comparatorIpoptOptions(const MpcSettings& s) {
  const std::vector<std::string> own = {"tol", "acceptable_tol", "acceptable_iter", "max_iter",
                                        "mu_strategy", "mu_init", "print_level", "sb",
                                        "hessian_approximation", "bound_push", "bound_frac",
                                        "warm_start_bound_push", "warm_start_bound_frac",
                                        "warm_start_slack_bound_push",
                                        "warm_start_slack_bound_frac",
                                        "warm_start_mult_bound_push"};
  Json options = Json::object();
  for (const IpoptOption& o : ipoptOptions(s)) {
    if (std::find(own.begin(), own.end(), o.name) != own.end()) continue;
    if (o.name == "linear_solver" && o.text == "ma27") {
      // Ours is StageKkt / SparseLdl installed as Ipopt's MA27 (ipopt_ldl.h); the comparator's Ipopt has
      // no such hook and runs MUMPS with the same MUMPS options.
      options[o.name] = "mumps";
    } else if (o.type == IpoptOption::Type::kString) {
      options[o.name] = o.text;
    } else if (o.type == IpoptOption::Type::kInteger) {
      options[o.name] = static_cast<int>(o.number);
    } else {
      options[o.name] = o.number;
    }
  }
  return options;
}

/** The vehicle as the comparator's model needs it. */
Json vehicleJson(const MpcSettings& s, const VehicleConfig& veh) {
  Json vj;
  vj["mass_diag"] = vec(veh.params.totalMassDiagonal());
  vj["mass"] = num(veh.params.mass);
  vj["inertia"] = vec(veh.params.inertia);
  vj["added_mass"] = vec(veh.params.added_mass);
  vj["linear_damping"] = vec(veh.params.linear_damping);
  vj["quadratic_damping"] = vec(veh.params.quadratic_damping);
  vj["tcm"] = Json::array();
  for (int r = 0; r < 6; ++r) vj["tcm"].push_back(vec(Vec8(veh.params.tcm.row(r).transpose())));
  vj["weight"] = num(veh.params.weight);
  vj["buoyancy"] = num(veh.params.buoyancy);
  vj["r_g"] = vec(veh.params.r_g);
  vj["r_b"] = vec(veh.params.r_b);
  vj["camera_position"] = vec(veh.camera.position_in_body);
  const FovPyramidBody pyr_body = fovPyramidInBody(mpcCamera(veh.camera, s));
  vj["camera_normals_body"] = Json::array();
  for (int k = 0; k < 4; ++k) vj["camera_normals_body"].push_back(vec(pyr_body.normals[k]));
  return vj;
}

/** ẋ = f(x, u) of our MPC model with a τ̂ at seeded random points: the comparator's model must
 *  give the same (bench/casadi_nmpc.py check_model_samples). */
Json modelSamplesJson(const Options& opt, const MpcSettings& s, const VehicleConfig& veh) {
  Json samples = Json::array();
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> unif(-1.0, 1.0);
  for (int k = 0; k < opt.model_samples; ++k) {
    Vec12 x;
    Vec8 u;
    Vec6 tau;
    for (int q = 0; q < 12; ++q) x(q) = (q >= 3 && q < 6 ? 0.6 : 1.0) * unif(rng);
    for (int q = 0; q < 8; ++q) u(q) = veh.params.thrust_max * unif(rng);
    for (int q = 0; q < 6; ++q) tau(q) = (q < 3 ? 3.0 : 0.3) * unif(rng);
    if (s.model.kind == ModelKind::kThesis) tau.setZero();
    MpcModel model(veh.params, s.model);
    model.setWrenchOffset(tau);
    samples.push_back({{"x", vec(x)}, {"u", vec(u)}, {"tau_hat", vec(tau)}, {"xdot", vec(model.f(x, u))}});
  }
  return samples;
}

/** One solve of the loop as the comparator re-solves it: x0, the references, the DS's pyramids and
 *  corridor frames, our guess, our rows at our plan and our result (and the tight solve's). */
Json instanceJson(int e, int k, const MpcResult& r, double cpu_ms, const MpcSettings& s,
                  const VehicleConfig& veh, const CorridorSetup& corridor, RowProbe& probe,
                  TightSolver* tight) {
  const int ph = s.horizon, ch = s.control_horizon;
  // x0 of the solve: the measured state, or with delay compensation the state predicted
  // to the time the command acts (the controller's x_0, MpcResult::predicted_auv).
  const Vec12 x0 = r.predicted_auv.col(0);
  Json in;
  in["episode"] = e;
  in["step"] = k;
  in["x0"] = vec(x0);
  Json refs = Json::array(), ds_poses = Json::array();
  for (int i = 0; i < ph; ++i) {
    refs.push_back(vec(Vec12(r.reference.col(i))));
    ds_poses.push_back(vec(Vec6(r.predicted_ds.col(i).head<6>())));
  }
  in["refs"] = std::move(refs);
  in["ds_poses"] = std::move(ds_poses);
  Json apex = Json::array(), normals = Json::array();
  for (int i = 0; i < ph; ++i) {
    const FovPyramid pyr = fovPyramid(poseOf(r.predicted_ds.col(i)), mpcCamera(veh.camera, s));
    apex.push_back(vec(pyr.apex));
    Json n = Json::array();
    for (int q = 0; q < 4; ++q) n.push_back(vec(pyr.normals[q]));
    normals.push_back(std::move(n));
  }
  in["ds_apex"] = std::move(apex);
  in["ds_normals"] = std::move(normals);
  if (s.approach_corridor.enabled) {
    Json throat = Json::array(), velocity = Json::array(), rotation = Json::array();
    for (int i = 0; i < ph; ++i) {
      const CorridorFrame f = corridorFrame(corridor.corridor, r.predicted_ds.col(i));
      throat.push_back(vec(f.throat));
      velocity.push_back(vec(f.throat_velocity));
      Json rows = Json::array();
      for (int q = 0; q < 3; ++q) rows.push_back(vec(Vec3(f.rotation.row(q).transpose())));
      rotation.push_back(std::move(rows));
    }
    in["corridor"] = {{"throat", std::move(throat)},
                      {"throat_velocity", std::move(velocity)},
                      {"ds_rotation", std::move(rotation)}};
  }
  in["tau_hat"] = vec(r.wrench_estimate);
  Json guess_u = Json::array(), guess_x = Json::array();
  for (int c = 0; c < ch; ++c) guess_u.push_back(vec(Vec8(r.guess_u.col(c))));
  for (int i = 0; i < ph; ++i) guess_x.push_back(vec(Vec12(r.guess_x.col(i))));
  in["guess_u"] = std::move(guess_u);
  in["guess_x"] = std::move(guess_x);
  if (!r.guess_lambda.empty()) {
    // The shifted multipliers our solve started from, in the same layout as the CasADi
    // comparator's w and g (docking_nlp.h), so that it can start from them too.
    auto dvec = [](const std::vector<double>& v) {
      Json a = Json::array();
      for (double x : v) a.push_back(num(x));
      return a;
    };
    in["guess_lambda"] = dvec(r.guess_lambda);
    in["guess_z_l"] = dvec(r.guess_z_l);
    in["guess_z_u"] = dvec(r.guess_z_u);
  }
  {
    // Every per-step row of our NLP at our plan's states (before slacks; placeholders 0).
    const Eigen::MatrixXd plan = r.predicted_auv.rightCols(ph);
    const Eigen::MatrixXd g = probe.rows(x0, r, plan);
    Json xs = Json::array(), gs = Json::array();
    for (int i = 0; i < ph; ++i) {
      xs.push_back(vec(Vec12(plan.col(i))));
      gs.push_back(vec(Eigen::VectorXd(g.row(i).transpose())));
    }
    in["ours_rows"] = {{"x", std::move(xs)}, {"g", std::move(gs)}};
  }
  in["ours"] = {{"ms", num(r.solve_ms)},
                {"cpu_ms", num(cpu_ms)},
                {"iters", r.iterations},
                {"cost", num(r.cost)},
                {"status", toString(r.status)},
                {"eval_ms", num(r.eval_ms)},
                {"linsolve_ms", num(r.linsolve_ms)}};
  if (tight) {
    double c = 0.0;
    std::string status;
    tight->solve(x0, r, &c, &status);
    in["ours_tight"] = {{"cost", num(c)}, {"status", status}};
  }
  return in;
}

/** What the loop's solves measured, over all episodes. */
struct BenchStats {
  std::vector<double> ms, cpu_ms, eval_ms, lin_ms;
  std::vector<double> iters;
  int failures = 0, fallbacks = 0, docked_episodes = 0;
  std::vector<double> dock_times;
};

/** The closed loops of the benchmark (the plant is the MPC's own model), each solve appended to
 *  `instances` when the dump is written. */
BenchStats runEpisodes(const Options& opt, const MpcSettings& s, const VehicleConfig& veh,
                       const CorridorSetup& corridor, RowProbe& probe, Json& instances) {
  const int steps = opt.steps > 0 ? opt.steps : static_cast<int>(std::lround(4.0 / s.dt));
  BenchStats b;
  std::vector<double>& ms = b.ms;
  std::vector<double>& cpu_ms = b.cpu_ms;
  std::vector<double>& eval_ms = b.eval_ms;
  std::vector<double>& lin_ms = b.lin_ms;
  std::vector<double>& iters = b.iters;
  std::vector<double>& dock_times = b.dock_times;
  std::unique_ptr<TightSolver> tight;
  if (opt.tight) tight = std::make_unique<TightSolver>(s, veh, veh, corridor);

  for (int e = 0; e < opt.episodes; ++e) {
    // Default starts (docs/scenarios.md#start-states): DS at rest at (0, 0, −2), yaw 0; AUV at rest
    // at (3.5, 0.4, −2.3), yaw π, facing the DS and inside both FOVs.
    Vec12 x_ds0 = Vec12::Zero(), x_auv0 = Vec12::Zero();
    x_ds0.segment<3>(0) = Vec3(0.0, 0.0, -2.0);
    x_auv0.segment<3>(0) = Vec3(3.5, 0.4, -2.3);
    x_auv0(5) = M_PI;
    if (e > 0) {
      std::mt19937 rng(1000 + e);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      x_auv0(0) += 0.2 * u(rng);
      x_auv0(1) += 0.2 * u(rng);
      x_auv0(2) += 0.2 * u(rng);
      x_auv0(5) = wrapAngle(x_auv0(5) + 0.1 * u(rng));
    }
    DisturbanceSettings ds_set;
    ds_set.type = opt.scenario == "vertical" ? DisturbanceType::kVerticalOscillation
                                             : DisturbanceType::kNone;
    DisturbanceProfile dist(ds_set);
    // The plant is the MPC's own model (the same kind and smoothing).
    ModelPlant plant(veh, veh, x_auv0, x_ds0, 0.002, s.model);
    MpcController mpc(s, veh, veh);
    bool docked = false;
    for (int k = 0; k < steps; ++k) {
      const double t = plant.time();
      const Vec12 x_auv = plant.auvState(), x_ds = plant.dsState();
      dist.update(t, x_ds);
      const double cpu0 = threadCpuMs();
      const MpcResult r = mpc.step(t, x_auv, x_ds);
      cpu_ms.push_back(threadCpuMs() - cpu0);
      ms.push_back(r.solve_ms);
      eval_ms.push_back(r.eval_ms);
      lin_ms.push_back(r.linsolve_ms);
      iters.push_back(r.iterations);
      const bool ok = r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable;
      if (!ok) ++b.failures;
      if (r.used_fallback) ++b.fallbacks;
      if (!docked && isDocked(x_auv, x_ds, veh.docking)) {
        docked = true;
        dock_times.push_back(t);
      }

      if (!opt.out.empty()) {
        instances.push_back(instanceJson(e, k, r, cpu_ms.back(), s, veh, corridor, probe, tight.get()));
      }
      plant.advance(s.dt, r.command, dist.wrench());
    }
    if (docked) ++b.docked_episodes;
  }
  return b;
}

/** The one-line summary of the run on stdout, and the ldl and clock counters. */
void printSummary(const Options& opt, const MpcSettings& s, const BenchStats& b) {
  const int ph = s.horizon, ch = s.control_horizon;
  const std::vector<double>& ms = b.ms;
  const std::vector<double>& cpu_ms = b.cpu_ms;
  const std::vector<double>& eval_ms = b.eval_ms;
  const std::vector<double>& lin_ms = b.lin_ms;
  const std::vector<double>& iters = b.iters;
  double sum_ms = 0, sum_eval = 0, sum_lin = 0;
  for (size_t k = 0; k < ms.size(); ++k) {
    sum_ms += ms[k];
    sum_eval += eval_ms[k];
    sum_lin += lin_ms[k];
  }
  std::printf(
      "config %s (%s, model %s, ph=%d ch=%d dt=%g, ds_fov=%d auv_fov=%d soft=%d, corridor=%d "
      "attitude=%d, eps=%g): "
      "%zu solves, "
      "median %.3f ms, p90 %.3f, p99 %.3f, max %.3f ms (CPU median %.3f, p99 %.3f ms), "
      "median iters %.0f, failures %d "
      "(fallbacks %d); time in evals %.0f%%, in MUMPS %.0f%%; docked %d/%d episodes "
      "(first at %.2f s)\n",
      opt.config.c_str(), opt.scenario.c_str(), toString(s.model.kind), ph, ch, s.dt, s.ds_fov, s.auv_fov, s.soft,
      s.approach_corridor.enabled, s.attitude.enabled, s.input_weight, ms.size(), quantile(ms, 0.5),
      quantile(ms, 0.9), quantile(ms, 0.99),
      quantile(ms, 1.0), quantile(cpu_ms, 0.5), quantile(cpu_ms, 0.99),
      quantile(iters, 0.5), b.failures, b.fallbacks,
      100.0 * sum_eval / std::max(sum_ms, 1e-12), 100.0 * sum_lin / std::max(sum_ms, 1e-12),
      b.docked_episodes, opt.episodes, b.dock_times.empty() ? std::nan("") : b.dock_times.front());
  if (s.linear_solver == "ldl") {
    const SparseLdlIpoptCounters k = sparseLdlIpoptCounters();
    std::printf("ldl: %lld factorisations (%lld stage-wise), %lld threshold repairs, %lld verification "
                "failures, %lld solves without a factorisation\n",
                static_cast<long long>(k.factorizations), static_cast<long long>(k.stage_factorizations),
                static_cast<long long>(k.threshold_repairs),
                static_cast<long long>(k.verify_failures), static_cast<long long>(k.missing_handles));
  }
  // Whether the clock took effect: the calls libipopt made to the interposed clock.
  const long long clock_calls = static_cast<long long>(ipoptClockCalls());
  std::printf("ipopt clock %s: %lld calls from libipopt reached the interposed clock\n",
              s.ipopt_clock.c_str(), clock_calls);
  if (clock_calls == 0 && ipoptClock() == IpoptClock::kWall) {
    std::fprintf(stderr, "bench_nmpc: solver.ipopt_clock is wall, but libipopt never called the "
                         "interposed clock (libipopt linked before libauv_docking_mpc?)\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  MpcSettings s;
  VehicleConfig veh;
  CorridorSetup corridor;
  try {
    opt = parseArgs(argc, argv);
    s = configSettings(opt);
    veh = loadVehicleConfig(opt.vehicle_file);
    corridor = corridorSetup(s, veh, veh);
    // Ipopt's timing clock is opt-in (ipopt_clock.h): the benchmark runs the configured one.
    setIpoptClock(ipoptClockFromName(s.ipopt_clock));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_nmpc: %s\n", e.what());
    return 2;
  }

  Json j;
  j["name"] = opt.config;
  j["scenario"] = opt.scenario;
  j["settings"] = settingsJson(s, veh);
  Json& sj = j["settings"];
  RowProbe probe(s, veh, veh, corridor);
  addStepRowsJson(sj, s, corridor, probe);
  sj["ipopt_options"] = comparatorIpoptOptions(s);
  j["vehicle"] = vehicleJson(s, veh);
  j["model_samples"] = modelSamplesJson(opt, s, veh);
  Json& instances = j["instances"];
  instances = Json::array();
  const BenchStats stats = runEpisodes(opt, s, veh, corridor, probe, instances);
  if (!opt.out.empty()) {
    FILE* f = std::fopen(opt.out.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "bench_nmpc: cannot write %s\n", opt.out.c_str());
      return 1;
    }
    const std::string text = j.dump();
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
  }
  printSummary(opt, s, stats);
  return 0;
}
