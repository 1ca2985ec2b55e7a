#include "auv_docking/mpc/mpc_controller.h"

#include <IpIpoptApplication.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <limits>

#include "auv_docking/estimation/wrench_estimator.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/mpc/docking_nlp.h"

namespace auv_docking {

namespace {

using Clock = std::chrono::steady_clock;

/** Largest residual of the equality rows of an iterate: the dynamics and the tied held-input
 *  copies (infinite if any row value is not finite). */
double maxDynamicsResidual(const DockingNlp& nlp, const std::vector<double>& g) {
  double r = 0.0;
  auto add = [&r](double v) {
    r = std::isfinite(v) ? std::max(r, std::abs(v)) : std::numeric_limits<double>::infinity();
  };
  for (int i = 1; i <= nlp.horizon(); ++i) {
    for (int k = 0; k < kNx; ++k) add(g[nlp.rowIndex(i) + k]);
  }
  for (std::size_t j = static_cast<std::size_t>(nlp.rowIndex(nlp.horizon() + 1)); j < g.size(); ++j) add(g[j]);
  return r;
}

/** Largest violation of an inequality row (FOV and corridor rows ≤ 0; in soft mode they include
 *  the slack; infinite if a row value is not finite). */
double maxInequalityRowViolation(const DockingNlp& nlp, const std::vector<double>& g) {
  double r = 0.0;
  for (int i = 1; i <= nlp.horizon(); ++i) {
    for (int j = 0; j < nlp.inequalityRowsPerStep(); ++j) {
      const double v = g[nlp.inequalityRow(i) + j];
      r = std::isfinite(v) ? std::max(r, v) : std::numeric_limits<double>::infinity();
    }
  }
  return r;
}

}  // namespace

const char* toString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kSolved:
      return "solved";
    case SolveStatus::kAcceptable:
      return "acceptable";
    case SolveStatus::kBudgetHit:
      return "budget_hit";
    case SolveStatus::kInfeasible:
      return "infeasible";
    case SolveStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

struct MpcController::Impl {
  Impl(const MpcSettings& s, const VehicleConfig& auv_in, const VehicleConfig& ds_in)
      : settings(s),
        auv(auv_in),
        ds(ds_in),
        auv_model(auv_in.params, s.model),
        ds_model(ds_in.params, s.model),
        step_model(auv_model, s.dt, s.integrator),
        dp_in_ds(auv_in.docking.dockedPoseInDs()) {
    validateMpcSettings(settings);
    PredictorSettings ps = settings.predictor;
    if (!settings.predict) ps.type = PredictorType::kFixed;  // fixed goal (3.2)
    predictor = makePredictor(ps, ds_model);
    if (settings.offset_free.enabled) {
      WrenchEstimatorSettings es;
      es.frame = WrenchFrame::kBody;
      es.window = settings.offset_free.estimation_window;
      es.regularisation = settings.offset_free.estimation_regularisation;
      es.min_span = settings.predictor.min_estimation_span;
      es.max_sample_gap = settings.predictor.max_sample_gap;
      wrench_estimator = std::make_unique<WrenchEstimator>(es, auv_model);
    }
    ph = settings.horizon;
    ch = settings.control_horizon;
    if (settings.approach_corridor.enabled) {
      // The corridor's axis is the DS body +x (approach_corridor.h); a funnel opening along −x
      // (the DS connector behind the hull centre, collision_geometry.h funnelAxis) would get the
      // closing-speed row's sign wrong.
      const double dc_x = ds.docking.ds_connector_in_ds.p.x();
      const double hull_x = ds.collision.geometry.hull_center.x();
      if (!(dc_x >= hull_x))
        throw ConfigError("mpc.constraints.approach_corridor.enabled: the corridor runs along the "
                          "DS body +x axis, but the DS's funnel opens along -x (its "
                          "docking.ds_connector_in_ds x = " + formatNumber(dc_x) +
                          " m is behind the hull centre x = " + formatNumber(hull_x) +
                          " m); turn the corridor off for this DS, got true");
      try {
        corridor = makeApproachCorridor(settings.approach_corridor, ds.docking,
                                        ds.collision.geometry.receptacle,
                                        auv.collision.geometry.probe_radius);
      } catch (const std::invalid_argument& e) {
        throw ConfigError(std::string("mpc.constraints.") + e.what());
      }
    }
    nlp = new DockingNlp(settings, auv_model, mpcCamera(auv.camera, settings), corridor,
                         auv.docking.auv_connector_in_auv.p);
    app = IpoptApplicationFactory();
    configureIpopt();
    guess_u = Eigen::MatrixXd::Zero(kNu, ch);
    guess_x = Eigen::MatrixXd::Zero(kNx, ph);
  }

  /** Ipopt options, set once (see config/mpc.yaml for why each suits the MPC). */
  void configureIpopt() {
    Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
    for (const IpoptOption& opt : ipoptOptions(settings)) {
      bool ok = true;
      switch (opt.type) {
        case IpoptOption::Type::kString:
          ok = o->SetStringValue(opt.name, opt.text);
          break;
        case IpoptOption::Type::kNumber:
          ok = o->SetNumericValue(opt.name, opt.number);
          break;
        case IpoptOption::Type::kInteger:
          ok = o->SetIntegerValue(opt.name, static_cast<int>(opt.number));
          break;
      }
      if (!ok) throw ConfigError("mpc.solver: Ipopt rejected the option " + opt.name);
    }
    o->SetStringValue("warm_start_init_point", "no");
    warm_dual_option = false;
    const Ipopt::ApplicationReturnStatus st = app->Initialize();
    if (st != Ipopt::Solve_Succeeded) {
      throw ConfigError("mpc.solver: Ipopt rejected the options (status " +
                        std::to_string(static_cast<int>(st)) + ")");
    }
  }

  void reset() {
    has_guess = false;
    has_dual = false;
    nlp->clearDualGuess();
    predictor->reset();
    if (wrench_estimator) wrench_estimator->reset();
    setWrenchOffset(Vec6::Zero());
    last_command.setZero();
  }

  void setWrenchOffset(const Vec6& tau_hat) {
    nlp->setWrenchOffset(tau_hat);
    step_model.setWrenchOffset(tau_hat);
  }

  /** Command when no solution of this period is usable: the previous plan's next input if there
   *  is one (it is guess_u.col(0) after the shift), else zero; clamped and finite. */
  Vec8 fallbackCommand() const {
    Vec8 u = Vec8::Zero();
    if (has_guess && guess_u.col(0).allFinite()) u = guess_u.col(0);
    return clamp(u);
  }

  Vec8 clamp(const Vec8& u) const {
    Vec8 c;
    for (int k = 0; k < kNu; ++k) {
      const double v = std::isfinite(u(k)) ? u(k) : 0.0;
      c(k) = std::min(std::max(v, auv.params.thrust_min), auv.params.thrust_max);
    }
    return c;
  }

  /** Shift a solution one step: u_k ← u_{k+1} (u_{ch−1} held), x_i ← x_{i+1}, x_ph ← Φ(x_ph, u). */
  void shiftPrimal(const Eigen::MatrixXd& u, const Eigen::MatrixXd& x) {
    Eigen::MatrixXd u_new(kNu, ch), x_new(kNx, ph);
    for (int k = 0; k < ch; ++k) u_new.col(k) = u.col(std::min(k + 1, ch - 1));
    for (int i = 0; i + 1 < ph; ++i) x_new.col(i) = x.col(i + 1);
    x_new.col(ph - 1) = step_model.step(x.col(ph - 1), u.col(ch - 1));
    if (!x_new.allFinite()) x_new.col(ph - 1) = x.col(ph - 1);
    guess_u = u_new;
    guess_x = x_new;
  }

  /** Shift the multipliers the same way (constraint rows and slack bounds by step). */
  void shiftDual(const DockingNlp::Solution& sol) {
    lambda.assign(sol.lambda.size(), 0.0);
    z_l.assign(sol.z_l.size(), 0.0);
    z_u.assign(sol.z_u.size(), 0.0);
    const int rows = nlp->rowIndex(2);
    for (int i = 1; i <= ph; ++i) {
      const int from = std::min(i + 1, ph);
      std::copy_n(sol.lambda.begin() + nlp->rowIndex(from), rows, lambda.begin() + nlp->rowIndex(i));
    }
    for (int k = 0; k < ch; ++k) {
      const int from = std::min(k + 1, ch - 1);
      std::copy_n(sol.z_l.begin() + nlp->uIndex(from), kNu, z_l.begin() + nlp->uIndex(k));
      std::copy_n(sol.z_u.begin() + nlp->uIndex(from), kNu, z_u.begin() + nlp->uIndex(k));
    }
    if (nlp->slacksPerStep() > 0) {
      const int ns = nlp->slacksPerStep();
      for (int i = 1; i <= ph; ++i) {
        const int from = std::min(i + 1, ph);
        std::copy_n(sol.z_l.begin() + nlp->slackIndex(from), ns, z_l.begin() + nlp->slackIndex(i));
      }
    }
    bool finite = true;
    for (double v : lambda) finite = finite && std::isfinite(v);
    for (double v : z_l) finite = finite && std::isfinite(v);
    has_dual = finite;
  }

  MpcResult step(double t, const Vec12& x_auv, const Vec12& x_ds, const Vec8* thrust_since_last);

  MpcSettings settings;
  VehicleConfig auv, ds;
  MpcModel auv_model, ds_model;
  DiscreteModel step_model;
  Pose dp_in_ds;
  ApproachCorridor corridor;  ///< the approach corridor (when enabled)
  std::unique_ptr<DsPredictor> predictor;
  std::unique_ptr<WrenchEstimator> wrench_estimator;  ///< τ̂ (offset-free), null when off
  Vec8 last_command = Vec8::Zero();                   ///< the command returned last period
  int ph = 0, ch = 0;
  Ipopt::SmartPtr<DockingNlp> nlp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  bool first_solve = true;
  double last_linsolve_total = 0.0;
  bool warm_dual_option = false;
  bool has_guess = false;
  bool has_dual = false;
  Eigen::MatrixXd guess_u, guess_x;
  std::vector<double> lambda, z_l, z_u;
};

MpcResult MpcController::Impl::step(double t, const Vec12& x_auv, const Vec12& x_ds,
                                    const Vec8* thrust_since_last) {
  MpcResult res;
  res.predicted_auv = Eigen::MatrixXd::Zero(kNx, ph + 1);
  res.reference = Eigen::MatrixXd::Zero(kNx, ph);
  res.predicted_ds = Eigen::MatrixXd::Zero(kNx, ph);
  res.cost = std::numeric_limits<double>::quiet_NaN();
  if (!x_auv.allFinite() || !x_ds.allFinite() || !std::isfinite(t)) {
    // Non-finite measurement: never solve on it, never return NaN.
    res.status = SolveStatus::kFailed;
    res.used_fallback = true;
    res.command = fallbackCommand();
    res.wrench_estimate = nlp->wrenchOffset();
    last_command = res.command;
    if (has_guess) shiftPrimal(guess_u, guess_x);
    has_dual = false;
    return res;
  }

  // Offset-free MPC: τ̂ from the AUV's odometry and the thrust in effect since the last sample
  // (the thrust feedback when given, else this controller's previous command), held over the
  // horizon.
  if (wrench_estimator) {
    const bool feedback = thrust_since_last != nullptr && thrust_since_last->allFinite();
    wrench_estimator->observe(t, x_auv, feedback ? *thrust_since_last : last_command);
    setWrenchOffset(wrench_estimator->wrench());
  }
  res.wrench_estimate = nlp->wrenchOffset();

  // Pipeline (docs/ocp.md#pipeline, Fig. 4.1) step 2-3: record the DS state, predict it over the
  // horizon.
  predictor->observe(t, x_ds);
  res.predicted_ds = predictor->predict(x_ds, ph, settings.dt);
  if (!res.predicted_ds.allFinite()) {
    for (int i = 0; i < ph; ++i) res.predicted_ds.col(i) = x_ds;  // fixed goal (3.2) fallback
  }
  // Step 4: DP reference per predicted DS state (3.1), angles unwrapped
  // (docs/decisions.md#docked-pose).
  for (int i = 0; i < ph; ++i) res.reference.col(i) = dockedPoseState(res.predicted_ds.col(i), dp_in_ds);
  unwrapReferenceAngles(x_auv.segment<3>(idx::kAtt), res.reference);

  // Step 5: data of the OCP.
  nlp->setInitialState(x_auv);
  for (int i = 1; i <= ph; ++i) {
    const Vec12 x_ds_i = res.predicted_ds.col(i - 1);
    nlp->setReference(i, res.reference.col(i - 1));
    nlp->setDsPyramid(i, fovPyramid(poseOf(x_ds_i), mpcCamera(ds.camera, settings)));  // (4.8) at the predicted pose
    nlp->setDsPosition(i, x_ds_i.segment<3>(idx::kPos));
    if (settings.approach_corridor.enabled) {
      const Pose ds_i = poseOf(x_ds_i);
      const Mat3 R_ds = ds_i.R();
      const Vec3 throat_velocity =
          R_ds * (x_ds_i.segment<3>(idx::kLin) + x_ds_i.segment<3>(idx::kAng).cross(corridor.throat_in_ds));
      nlp->setCorridor(i, ds_i.p + R_ds * corridor.throat_in_ds, throat_velocity, R_ds);
    }
  }
  // The states of the MPC model from the measured x_0 under the inputs u (held after ch).
  auto rollout = [&](const Eigen::MatrixXd& u) {
    Eigen::MatrixXd xr(kNx, ph);
    Vec12 x = x_auv;
    for (int i = 0; i < ph; ++i) {
      x = step_model.step(x, u.col(std::min(i, ch - 1)));
      xr.col(i) = x;
    }
    return xr;
  };
  if (!has_guess) {
    // First guess (docs/ocp.md#pipeline step 1): zero thrust, the states rolled out from x0 under
    // it.
    guess_u.setZero();
    guess_x = rollout(guess_u);
    has_dual = false;
  } else {
    // Keep the guess's angles on the same 2π branch as the measurement.
    for (int a = 0; a < 3; ++a) {
      const double k = std::round((guess_x(idx::kAtt + a, 0) - x_auv(idx::kAtt + a)) / (2.0 * M_PI));
      if (k != 0.0) guess_x.row(idx::kAtt + a).array() -= 2.0 * M_PI * k;
    }
    if (settings.warm_start_rollout) {
      // The shifted states were predicted from last period's x_0 on the MPC model; the plant
      // (and a real vehicle) moved a little differently. Re-simulate them from the measured x_0
      // under the shifted inputs, so that the guess meets every dynamics row exactly: on the
      // ODE plant this cut the 90th-percentile solve by a quarter (fewer iterations).
      const Eigen::MatrixXd xr = rollout(guess_u);
      if (xr.allFinite()) guess_x = xr;
    }
  }
  res.guess_u = guess_u;
  res.guess_x = guess_x;
  nlp->setPrimalGuess(guess_u, guess_x);
  const bool use_dual = settings.warm_start == WarmStart::kPrimalDual && has_dual;
  if (use_dual) {
    nlp->setDualGuess(lambda, z_l, z_u);
    res.guess_lambda = lambda;
    res.guess_z_l = z_l;
    res.guess_z_u = z_u;
  } else {
    nlp->clearDualGuess();
  }
  if (use_dual != warm_dual_option) {
    app->Options()->SetStringValue("warm_start_init_point", use_dual ? "yes" : "no");
    warm_dual_option = use_dual;
  }

  const Clock::time_point t0 = Clock::now();
  nlp->setDeadline(t0 + std::chrono::microseconds(static_cast<long>(settings.time_budget_ms * 1e3)),
                   settings.time_budget_ms > 0.0);
  nlp->resetEvalTime();
  Ipopt::ApplicationReturnStatus st;
  try {
    st = first_solve ? app->OptimizeTNLP(nlp) : app->ReOptimizeTNLP(nlp);
  } catch (...) {
    st = Ipopt::NonIpopt_Exception_Thrown;
  }
  // A status below -10 (problem definition, options, exceptions, memory) means Ipopt may not
  // have set the problem's structure up: the next period then starts over with OptimizeTNLP.
  if (first_solve && static_cast<int>(st) > -10) {
    // Same structure from now on: Ipopt keeps the KKT solver's symbolic analysis (ordering,
    // elimination tree) across ReOptimizeTNLP calls instead of redoing it every period.
    app->Options()->SetStringValue("warm_start_same_structure", "yes");
    first_solve = false;
  }
  res.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  res.eval_ms = nlp->evalSeconds() * 1e3;
  const DockingNlp::Solution& sol = nlp->solution();
  res.iterations = sol.iterations;
  {
    const double total = sol.linear_solver_seconds;
    const double delta = total >= last_linsolve_total ? total - last_linsolve_total : total;
    last_linsolve_total = total;
    res.linsolve_ms = delta * 1e3;
  }

  // Status mapping.
  switch (st) {
    case Ipopt::Solve_Succeeded:
      res.status = SolveStatus::kSolved;
      break;
    case Ipopt::Solved_To_Acceptable_Level:
      res.status = SolveStatus::kAcceptable;
      break;
    case Ipopt::User_Requested_Stop:
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
      res.status = SolveStatus::kBudgetHit;
      break;
    case Ipopt::Infeasible_Problem_Detected:
      res.status = SolveStatus::kInfeasible;
      break;
    default:
      res.status = SolveStatus::kFailed;
      break;
  }
  if (st == Ipopt::User_Requested_Stop && !sol.budget_hit) res.status = SolveStatus::kFailed;

  bool finite = sol.valid;
  if (finite) {
    for (double v : sol.z) finite = finite && std::isfinite(v);
  }
  // A converged solve is used as is; an interrupted one (budget or iteration limit) only if its
  // iterate is dynamically consistent and meets the FOV rows (hard: the constraints themselves;
  // soft: with their slacks), each within 1e-3 (interior-point iterates always respect the
  // thrust bounds).
  const bool converged = res.status == SolveStatus::kSolved || res.status == SolveStatus::kAcceptable;
  const bool usable =
      finite && (converged || (res.status == SolveStatus::kBudgetHit &&
                               maxDynamicsResidual(*nlp, sol.g) < 1e-3 &&
                               maxInequalityRowViolation(*nlp, sol.g) < 1e-3));

  Eigen::MatrixXd u_sol(kNu, ch), x_sol(kNx, ph);
  if (usable) {
    for (int k = 0; k < ch; ++k) u_sol.col(k) = nlp->inputOf(sol.z.data(), k);
    for (int i = 1; i <= ph; ++i) x_sol.col(i - 1) = nlp->stateOf(sol.z.data(), i);
    res.command = clamp(u_sol.col(0));
    res.used_fallback = false;
    res.cost = converged ? sol.objective : nlp->costDirect(sol.z.data());
  } else {
    res.command = fallbackCommand();
    res.used_fallback = true;
    u_sol = guess_u;
    x_sol = guess_x;
  }
  res.predicted_auv.col(0) = x_auv;
  res.predicted_auv.rightCols(ph) = x_sol;
  res.planned_u = u_sol;

  // Largest FOV row value over the horizon of the plan (enabled constraints only).
  const FovPyramidBody auv_pyramid = fovPyramidInBody(mpcCamera(auv.camera, settings));
  double viol = -std::numeric_limits<double>::infinity();
  for (int i = 1; i <= ph; ++i) {
    const Vec12 xi = x_sol.col(i - 1);
    const Vec12 x_ds_i = res.predicted_ds.col(i - 1);
    if (settings.ds_fov) {
      const FovPyramid pyr = fovPyramid(poseOf(x_ds_i), mpcCamera(ds.camera, settings));
      viol = std::max(viol, fovPlaneValues(pyr, xi.segment<3>(idx::kPos)).maxCoeff());
    }
    if (settings.auv_fov) {
      Eigen::Vector4d h;
      fovConstraintOnObserver(xi.segment<3>(idx::kPos), xi.segment<3>(idx::kAtt),
                              x_ds_i.segment<3>(idx::kPos), auv_pyramid, &h, nullptr, nullptr,
                              nullptr);
      viol = std::max(viol, h.maxCoeff());
    }
  }
  res.max_fov_violation = std::isfinite(viol) ? viol : 0.0;

  // Step 6: keep the whole solution, shifted one step, as the next guess.
  if (usable) {
    shiftPrimal(u_sol, x_sol);
    has_guess = true;
    if (settings.warm_start == WarmStart::kPrimalDual && converged) {
      shiftDual(sol);
    } else {
      has_dual = false;
    }
  } else {
    if (has_guess) shiftPrimal(guess_u, guess_x);
    has_dual = false;
  }
  last_command = res.command;
  return res;
}

MpcController::MpcController(const MpcSettings& settings, const VehicleConfig& auv,
                             const VehicleConfig& ds)
    : impl_(std::make_unique<Impl>(settings, auv, ds)) {}

MpcController::~MpcController() = default;

MpcResult MpcController::step(double t, const Vec12& x_auv, const Vec12& x_ds) {
  return guardedStep(t, x_auv, x_ds, nullptr);
}

MpcResult MpcController::step(double t, const Vec12& x_auv, const Vec12& x_ds,
                              const Vec8& thrust_since_last) {
  return guardedStep(t, x_auv, x_ds, &thrust_since_last);
}

MpcResult MpcController::guardedStep(double t, const Vec12& x_auv, const Vec12& x_ds,
                                     const Vec8* thrust_since_last) {
  try {
    return impl_->step(t, x_auv, x_ds, thrust_since_last);
  } catch (const std::exception&) {
    // Never let an exception of a library below (predictor, Ipopt) escape the control loop: the
    // fallback command is always defined, finite and within the bounds.
    MpcResult res;
    res.status = SolveStatus::kFailed;
    res.used_fallback = true;
    res.command = impl_->fallbackCommand();
    res.cost = std::numeric_limits<double>::quiet_NaN();
    impl_->has_dual = false;
    impl_->last_command = res.command;
    return res;
  }
}

void MpcController::reset() { impl_->reset(); }

double MpcController::prepare(const Vec12& x_auv, const Vec12& x_ds) {
  const MpcResult r = step(0.0, x_auv, x_ds);
  reset();
  return r.solve_ms;
}

const MpcSettings& MpcController::settings() const { return impl_->settings; }

const Pose& MpcController::dockedPoseInDs() const { return impl_->dp_in_ds; }

}  // namespace auv_docking
