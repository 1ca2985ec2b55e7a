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
// Configurations (docs/scenarios.md#targets), all soft FOV constraints, Euler, exact Hessian:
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
#include "auv_docking/config/mpc_settings_loader.h"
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
  // The thesis's configurations have the FOV rows only; the CasADi comparator (bench/
  // casadi_nmpc.py) builds those and neither the approach corridor of physical docking nor the
  // attitude envelope, so both are off here: the benchmark compares one OCP, which is the
  // default OCP without those two kinds of rows (docs/ocp.md#comparator).
  s.approach_corridor.enabled = false;
  s.attitude.enabled = false;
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

/** The tight re-solve (tol = 1e-8, primal start from the same guess, untimed). */
class TightSolver {
 public:
  TightSolver(const MpcSettings& s, const VehicleConfig& auv, const VehicleConfig& ds)
      : ds_camera_(mpcCamera(ds.camera, s)) {
    MpcSettings t = s;
    t.tol = 1e-8;
    t.acceptable_tol = 1e-8;
    t.max_iter = 500;
    t.time_budget_ms = 0.0;
    MpcModel model(auv.params, t.model);
    nlp_ = new DockingNlp(t, model, mpcCamera(auv.camera, s));
    app_ = IpoptApplicationFactory();
    // The loop's options (mpc_settings.h ipoptOptions) with the tight tolerances, primal start.
    t.print_level = 0;
    auto o = app_->Options();
    for (const IpoptOption& opt : ipoptOptions(t)) setOption(o, opt);
    o->SetStringValue("warm_start_init_point", "no");
    app_->Initialize();
  }
  void solve(const Vec12& x0, const MpcResult& r, double* cost, std::string* status) {
    nlp_->setInitialState(x0);
    for (int i = 1; i <= nlp_->horizon(); ++i) {
      const Vec12 xd = r.predicted_ds.col(i - 1);
      nlp_->setReference(i, r.reference.col(i - 1));
      nlp_->setDsPyramid(i, fovPyramid(poseOf(xd), ds_camera_));
      nlp_->setDsPosition(i, xd.segment<3>(idx::kPos));
    }
    nlp_->setWrenchOffset(r.wrench_estimate);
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
  Ipopt::SmartPtr<DockingNlp> nlp_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  bool first_ = true;
};

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  MpcSettings s;
  VehicleConfig veh;
  try {
    opt = parseArgs(argc, argv);
    s = configSettings(opt);
    veh = loadVehicleConfig(opt.vehicle_file);
    // Ipopt's timing clock is opt-in (ipopt_clock.h): the benchmark runs the configured one.
    setIpoptClock(ipoptClockFromName(s.ipopt_clock));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_nmpc: %s\n", e.what());
    return 2;
  }
  const int steps = opt.steps > 0 ? opt.steps : static_cast<int>(std::lround(4.0 / s.dt));
  const int ph = s.horizon, ch = s.control_horizon;

  Json j;
  j["name"] = opt.config;
  j["scenario"] = opt.scenario;
  Json& sj = j["settings"];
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
  // Every other Ipopt option of the loop, verbatim, so that the comparator runs Ipopt with
  // exactly our options (the keys above it sets itself; the tight solve changes tol). A numeric
  // option is a JSON float (it keeps a decimal point: a Python float), an integer one is not.
  {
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
        // Ours is SparseLdl installed as Ipopt's MA27 (ipopt_ldl.h); the comparator's Ipopt has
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
    sj["ipopt_options"] = options;
  }
  Json& vj = j["vehicle"];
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
  {
    // ẋ = f(x, u) of our MPC model with a τ̂ at seeded random points: the comparator's model must
    // give the same (bench/casadi_nmpc.py check_model_samples).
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
    j["model_samples"] = std::move(samples);
  }
  Json& instances = j["instances"];
  instances = Json::array();

  std::vector<double> ms, cpu_ms, eval_ms, lin_ms;
  std::vector<double> iters;
  int failures = 0, fallbacks = 0, docked_episodes = 0;
  std::vector<double> dock_times;
  std::unique_ptr<TightSolver> tight;
  if (opt.tight) tight = std::make_unique<TightSolver>(s, veh, veh);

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
      if (!ok) ++failures;
      if (r.used_fallback) ++fallbacks;
      if (!docked && isDocked(x_auv, x_ds, veh.docking)) {
        docked = true;
        dock_times.push_back(t);
      }

      if (!opt.out.empty()) {
        Json in;
        in["episode"] = e;
        in["step"] = k;
        in["x0"] = vec(x_auv);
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
        in["ours"] = {{"ms", num(r.solve_ms)},
                      {"cpu_ms", num(cpu_ms.back())},
                      {"iters", r.iterations},
                      {"cost", num(r.cost)},
                      {"status", toString(r.status)},
                      {"eval_ms", num(r.eval_ms)},
                      {"linsolve_ms", num(r.linsolve_ms)}};
        if (tight) {
          double c = 0.0;
          std::string status;
          tight->solve(x_auv, r, &c, &status);
          in["ours_tight"] = {{"cost", num(c)}, {"status", status}};
        }
        instances.push_back(std::move(in));
      }
      plant.advance(s.dt, r.command, dist.wrench());
    }
    if (docked) ++docked_episodes;
  }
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
  double sum_ms = 0, sum_eval = 0, sum_lin = 0;
  for (size_t k = 0; k < ms.size(); ++k) {
    sum_ms += ms[k];
    sum_eval += eval_ms[k];
    sum_lin += lin_ms[k];
  }
  std::printf(
      "config %s (%s, model %s, ph=%d ch=%d dt=%g, ds_fov=%d auv_fov=%d soft=%d, eps=%g): "
      "%zu solves, "
      "median %.3f ms, p90 %.3f, p99 %.3f, max %.3f ms (CPU median %.3f, p99 %.3f ms), "
      "median iters %.0f, failures %d "
      "(fallbacks %d); time in evals %.0f%%, in MUMPS %.0f%%; docked %d/%d episodes "
      "(first at %.2f s)\n",
      opt.config.c_str(), opt.scenario.c_str(), toString(s.model.kind), ph, ch, s.dt, s.ds_fov, s.auv_fov, s.soft,
      s.input_weight, ms.size(), quantile(ms, 0.5), quantile(ms, 0.9), quantile(ms, 0.99),
      quantile(ms, 1.0), quantile(cpu_ms, 0.5), quantile(cpu_ms, 0.99),
      quantile(iters, 0.5), failures, fallbacks,
      100.0 * sum_eval / std::max(sum_ms, 1e-12), 100.0 * sum_lin / std::max(sum_ms, 1e-12),
      docked_episodes, opt.episodes, dock_times.empty() ? std::nan("") : dock_times.front());
  if (s.linear_solver == "ldl") {
    const SparseLdlIpoptCounters k = sparseLdlIpoptCounters();
    std::printf("ldl: %lld factorisations, %lld threshold repairs, %lld verification failures, "
                "%lld solves without a factorisation\n",
                static_cast<long long>(k.factorizations), static_cast<long long>(k.threshold_repairs),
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
  return 0;
}
