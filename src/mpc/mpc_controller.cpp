#include "auv_docking/mpc/mpc_controller.h"

#include <IpIpoptApplication.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <string>
#include <limits>

#include "auv_docking/common/config_error.h"
#include "auv_docking/common/enum_names.h"
#include "auv_docking/common/format_number.h"
#include "auv_docking/estimation/wrench_estimator.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/mpc/docking_nlp.h"
#include "auv_docking/mpc/stabilising_law.h"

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

/** Largest violation of a per-step row at the steps its kind constrains (the row values include
 *  their slacks; infinite if a row value is not finite). */
double maxInequalityRowViolation(const DockingNlp& nlp, const std::vector<double>& g) {
  double r = 0.0;
  for (int i = 1; i <= nlp.horizon(); ++i) {
    for (const StepLayout::Block& b : nlp.layout().blocks()) {
      if (!b.constraint->activeAt(i)) continue;
      for (int k = 0; k < b.constraint->rows(); ++k) {
        const double v = g[nlp.inequalityRow(i) + b.row + k];
        r = std::isfinite(v) ? std::max(r, v) : std::numeric_limits<double>::infinity();
      }
    }
  }
  return r;
}

/** The commands issued, each with the time it takes effect: what delay compensation integrates
 *  the AUV's state under between the odometry stamp and the next command's effect. */
class CommandHistory {
 public:
  void clear() { entries_.clear(); }
  void add(double t, const Vec8& u) {
    if (!entries_.empty() && t < entries_.back().first) entries_.clear();  // a restarted clock
    entries_.emplace_back(t, u);
    while (entries_.size() > 256) entries_.pop_front();
  }
  /** The command in effect at time t (zero before the first). */
  Vec8 at(double t) const {
    Vec8 u = Vec8::Zero();
    for (const auto& e : entries_) {
      if (e.first > t) break;
      u = e.second;
    }
    return u;
  }
  /** The first time a new command takes effect in (t0, t1), or t1. */
  double nextChange(double t0, double t1) const {
    for (const auto& e : entries_) {
      if (e.first > t0 && e.first < t1) return e.first;
    }
    return t1;
  }

 private:
  std::deque<std::pair<double, Vec8>> entries_;
};

}  // namespace

namespace {

constexpr EnumName<CommandSource> kCommandSourceNames[] = {
    {CommandSource::kSolution, "solution"},
    {CommandSource::kPlan, "plan"},
    {CommandSource::kStabilising, "stabilising"},
    {CommandSource::kRecovery, "recovery"},
};

constexpr EnumName<SolveStatus> kSolveStatusNames[] = {
    {SolveStatus::kSolved, "solved"},
    {SolveStatus::kAcceptable, "acceptable"},
    {SolveStatus::kBudgetHit, "budget_hit"},
    {SolveStatus::kInfeasible, "infeasible"},
    {SolveStatus::kFailed, "failed"},
};

}  // namespace

const char* toString(CommandSource source) { return enumName(kCommandSourceNames, source); }

const char* toString(SolveStatus status) { return enumName(kSolveStatusNames, status); }

struct MpcController::Impl {
  Impl(const MpcSettings& s, const VehicleConfig& auv_in, const VehicleConfig& ds_in)
      : settings(s),
        auv(auv_in),
        ds(ds_in),
        auv_model(auv_in.params, s.model),
        ds_model(stationParams(ds_in), s.model),
        step_model(auv_model, s.dt, s.integrator),
        dp_in_ds(auv_in.docking.dockedPoseInDs()),
        dp_at_connector(dp_in_ds),
        stabilising(s.degradation, auv_in.params) {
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
    full = makeSolver(settings);
    const int ph_r = settings.degradation.reduced_horizon;
    if (ph_r > 0 && ph_r < settings.horizon) {
      // The horizon while the budget is tight (docs/ocp.md#compute-pressure): the same OCP over
      // fewer steps, its control horizon scaled alike.
      MpcSettings r = settings;
      r.horizon = ph_r;
      r.control_horizon = std::max(
          1, std::min(ph_r, static_cast<int>(std::lround(static_cast<double>(settings.control_horizon) *
                                                          ph_r / settings.horizon))));
      reduced = makeSolver(r);
    }
    active = full.get();
  }

  /** One horizon's NLP, Ipopt application and warm start. */
  struct Solver {
    MpcSettings settings;  ///< the controller's, with this solver's horizon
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

  std::unique_ptr<Solver> makeSolver(const MpcSettings& s) {
    auto v = std::make_unique<Solver>();
    v->settings = s;
    v->ph = s.horizon;
    v->ch = s.control_horizon;
    v->nlp = new DockingNlp(s, auv_model, mpcCamera(auv.camera, s), corridor,
                            auv.docking.auv_connector_in_auv.p);
    v->app = IpoptApplicationFactory();
    configureIpopt(*v);
    v->guess_u = Eigen::MatrixXd::Zero(kNu, v->ch);
    v->guess_x = Eigen::MatrixXd::Zero(kNx, v->ph);
    return v;
  }

  /** Make `to` the active solver, its primal warm start the active one's guess (inputs and
   *  states cut or held to its horizon; the states are re-simulated before its first solve when
   *  warm_start_rollout is on), without multipliers. */
  void switchSolver(Solver* to) {
    Solver& from = *active;
    to->has_guess = from.has_guess;
    to->has_dual = false;
    for (int k = 0; k < to->ch; ++k) to->guess_u.col(k) = from.guess_u.col(std::min(k, from.ch - 1));
    for (int i = 0; i < to->ph; ++i) {
      if (i < from.ph) {
        to->guess_x.col(i) = from.guess_x.col(i);
      } else {
        to->guess_x.col(i) = step_model.step(to->guess_x.col(i - 1), to->guess_u.col(std::min(i, to->ch - 1)));
      }
    }
    to->nlp->setWrenchOffset(from.nlp->wrenchOffset());
    active = to;
    pressure = relief = 0;
  }

  /** Ipopt options, set once (see config/mpc.yaml for why each suits the MPC). */
  void configureIpopt(Solver& v) {
    Ipopt::SmartPtr<Ipopt::OptionsList> o = v.app->Options();
    for (const IpoptOption& opt : ipoptOptions(v.settings)) {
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
    v.warm_dual_option = false;
    const Ipopt::ApplicationReturnStatus st = v.app->Initialize();
    if (st != Ipopt::Solve_Succeeded) {
      throw ConfigError("mpc.solver: Ipopt rejected the options (status " +
                        std::to_string(static_cast<int>(st)) + ")");
    }
  }

  void reset() {
    for (Solver* v : {full.get(), reduced.get()}) {
      if (v == nullptr) continue;
      v->has_guess = false;
      v->has_dual = false;
      v->nlp->clearDualGuess();
    }
    active = full.get();
    pressure = relief = 0;
    has_plan = false;
    plan_age = 0;
    fallback_chain = 0;
    recovering = false;
    predictor->reset();
    if (wrench_estimator) wrench_estimator->reset();
    setWrenchOffset(Vec6::Zero());
    last_command.setZero();
    commands.clear();
  }

  MpcResult hold(const MpcInput& in) {
    MpcResult res;
    res.status = SolveStatus::kFailed;
    res.used_fallback = false;
    res.command_source = CommandSource::kStabilising;
    res.cost = std::numeric_limits<double>::quiet_NaN();
    const double t = in.stamp;
    if (in.x_auv.allFinite() && std::isfinite(t)) observeWrench(in);
    res.wrench_estimate = full->nlp->wrenchOffset();
    // The law acts on the AUV state predicted to when the command takes effect, as a solve's
    // plan does (delay compensation): on the delayed sample itself it chases a past attitude.
    Vec12 x = in.x_auv;
    if (settings.delay_compensation.enabled && x.allFinite() && std::isfinite(t)) {
      const double delay = compensationDelay(t, std::isnan(in.apply_time) ? t : in.apply_time);
      if (delay > 1e-9) {
        const Vec12 xa = predictAuv(x, t, t + delay);
        if (xa.allFinite()) x = xa;
      }
    }
    res.command = x.allFinite()
                      ? clamp(stabilising.thrust(x, full->nlp->wrenchOffset(), in.hold_reference))
                      : clamp(Vec8::Zero());
    // Nothing of the last plan applies to the DS state the next solve will be given.
    for (Solver* v : {full.get(), reduced.get()}) {
      if (v == nullptr) continue;
      v->has_guess = false;
      v->has_dual = false;
      v->nlp->clearDualGuess();
    }
    has_plan = false;
    plan_age = 0;
    fallback_chain = 0;
    recovering = false;
    predictor->reset();
    last_command = res.command;
    const double apply = std::isnan(in.apply_time) ? t : in.apply_time;
    if (std::isfinite(apply)) {
      commands.add(std::max(apply, t) + settings.delay_compensation.extra_latency, res.command);
    }
    return res;
  }

  /** Offset-free MPC: τ̂ from the AUV's odometry and the thrust in effect since the last sample
   *  (the thrust feedback when given, else this controller's previous command), held over the
   *  horizon. */
  void observeWrench(const MpcInput& in) {
    if (!wrench_estimator) return;
    const bool feedback = in.has_thrust_feedback && in.thrust_since_last.allFinite();
    wrench_estimator->observe(in.stamp, in.x_auv, feedback ? in.thrust_since_last : last_command);
    setWrenchOffset(wrench_estimator->wrench());
  }

  void setWrenchOffset(const Vec6& tau_hat) {
    full->nlp->setWrenchOffset(tau_hat);
    if (reduced) reduced->nlp->setWrenchOffset(tau_hat);
    step_model.setWrenchOffset(tau_hat);
  }

  /** Command of a period without a usable solve (docs/ocp.md#compute-pressure): the last usable
   *  plan's input for this period while the plan is at most degradation.max_plan_age periods old
   *  (never past its control horizon), else the stabilising law at x. Clamped and finite. */
  Vec8 fallbackCommand(const Vec12& x, CommandSource* source) const {
    if (has_plan && plan_age <= settings.degradation.max_plan_age && plan_age < plan_u.cols() &&
        plan_u.col(plan_age).allFinite()) {
      *source = CommandSource::kPlan;
      return clamp(plan_u.col(plan_age));
    }
    *source = CommandSource::kStabilising;
    return clamp(stabilising.thrust(x, full->nlp->wrenchOffset()));
  }

  /** Attitude recovery (docs/ocp.md#attitude-recovery): enters when |roll| or |pitch| of x, the
   *  state the command acts on, exceeds the envelope's bound at the first step (the limit, or
   *  the docked pose's angle plus reference_margin where the station tilts beyond it, up to
   *  follow_limit: envelopeBound) by
   *  recovery_margin; leaves when both are within the bound. Meanwhile the stabilising law's
   *  command replaces whatever the solver or the fallback gave. */
  void applyRecovery(MpcResult* res, const Vec12& x) {
    const AttitudeEnvelopeSettings& a = settings.attitude;
    if (!a.enabled || !a.recovery || !x.allFinite() || res->reference.cols() < 1) {
      recovering = false;
      return;
    }
    const Vec12 r = res->reference.col(0);
    const double roll = std::abs(wrapAngle(x(idx::kAtt))), pitch = std::abs(wrapAngle(x(idx::kAtt + 1)));
    const double roll_bound =
        envelopeBound(a.max_roll, wrapAngle(r(idx::kAtt)), a.reference_margin, a.follow_limit);
    const double pitch_bound =
        envelopeBound(a.max_pitch, wrapAngle(r(idx::kAtt + 1)), a.reference_margin, a.follow_limit);
    if (recovering) {
      recovering = !(roll <= roll_bound && pitch <= pitch_bound);
    } else {
      recovering = roll > roll_bound + a.recovery_margin || pitch > pitch_bound + a.recovery_margin;
    }
    if (!recovering) return;
    res->command = clamp(stabilising.thrust(x, full->nlp->wrenchOffset()));
    res->command_source = CommandSource::kRecovery;
  }

  /** A period that gives the fallback: the plan ages by one period and the chain grows. */
  void recordFallback(MpcResult* res, const Vec12& x) {
    ++plan_age;
    ++fallback_chain;
    res->used_fallback = true;
    res->command = fallbackCommand(x, &res->command_source);
    res->fallback_chain = fallback_chain;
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
  void shiftPrimal(Solver& v, const Eigen::MatrixXd& u, const Eigen::MatrixXd& x) {
    const int ph = v.ph, ch = v.ch;
    Eigen::MatrixXd u_new(kNu, ch), x_new(kNx, ph);
    for (int k = 0; k < ch; ++k) u_new.col(k) = u.col(std::min(k + 1, ch - 1));
    for (int i = 0; i + 1 < ph; ++i) x_new.col(i) = x.col(i + 1);
    x_new.col(ph - 1) = step_model.step(x.col(ph - 1), u.col(ch - 1));
    if (!x_new.allFinite()) x_new.col(ph - 1) = x.col(ph - 1);
    v.guess_u = u_new;
    v.guess_x = x_new;
  }

  /** Shift the multipliers the same way, over the NLP's step layout: the dynamics rows by one
   *  step, each kind of per-step rows (and their slacks' bound multipliers) from
   *  StepLayout::shiftSource, so that a kind constraining a subset of the steps keeps its
   *  multipliers on its own steps. */
  void shiftDual(Solver& v, const DockingNlp::Solution& sol) {
    const int ph = v.ph, ch = v.ch;
    const DockingNlp* nlp = Ipopt::GetRawPtr(v.nlp);
    std::vector<double>& lambda = v.lambda;
    std::vector<double>& z_l = v.z_l;
    std::vector<double>& z_u = v.z_u;
    lambda.assign(sol.lambda.size(), 0.0);
    z_l.assign(sol.z_l.size(), 0.0);
    z_u.assign(sol.z_u.size(), 0.0);
    const StepLayout& layout = nlp->layout();
    for (int i = 1; i <= ph; ++i) {
      const int next = std::min(i + 1, ph);
      std::copy_n(sol.lambda.begin() + nlp->rowIndex(next), kNx, lambda.begin() + nlp->rowIndex(i));
      for (const StepLayout::Block& b : layout.blocks()) {
        const int from = layout.shiftSource(b, i, ph);
        const int rows = b.constraint->rows();
        std::copy_n(sol.lambda.begin() + nlp->inequalityRow(from) + b.row, rows,
                    lambda.begin() + nlp->inequalityRow(i) + b.row);
        if (b.slack >= 0) {
          std::copy_n(sol.z_l.begin() + nlp->slackIndex(from) + b.slack, rows,
                      z_l.begin() + nlp->slackIndex(i) + b.slack);
        }
      }
    }
    for (int k = 0; k < ch; ++k) {
      const int from = std::min(k + 1, ch - 1);
      std::copy_n(sol.z_l.begin() + nlp->uIndex(from), kNu, z_l.begin() + nlp->uIndex(k));
      std::copy_n(sol.z_u.begin() + nlp->uIndex(from), kNu, z_u.begin() + nlp->uIndex(k));
    }
    bool finite = true;
    for (double e : lambda) finite = finite && std::isfinite(e);
    for (double e : z_l) finite = finite && std::isfinite(e);
    for (double e : z_u) finite = finite && std::isfinite(e);
    v.has_dual = finite;
  }

  /** Delay compensation: how far to predict a sample stamped t for a command applied at
   *  `apply` (plus delay_compensation.extra_latency) [s], never more than a second (a stale
   *  sample is not extrapolated by seconds). */
  double compensationDelay(double t, double apply) const {
    return std::min(std::max(apply, t) + settings.delay_compensation.extra_latency - t, 1.0);
  }

  /** Delay compensation: x predicted from `from` to `to` on the MPC model (with τ̂) under the
   *  commands in effect in between (RK4, sub-steps of at most dt / 2). */
  Vec12 predictAuv(Vec12 x, double from, double to) const {
    const MpcModel& m = step_model.model();
    const double h_max = 0.5 * settings.dt;
    double t = from;
    while (t < to - 1e-12) {
      const double t_end = commands.nextChange(t, to);
      const Vec8 u = commands.at(t);
      const int n = std::max(1, static_cast<int>(std::ceil((t_end - t) / h_max - 1e-9)));
      const double h = (t_end - t) / n;
      for (int k = 0; k < n; ++k) {
        const Vec12 k1 = m.f(x, u);
        const Vec12 k2 = m.f(x + 0.5 * h * k1, u);
        const Vec12 k3 = m.f(x + 0.5 * h * k2, u);
        const Vec12 k4 = m.f(x + h * k3, u);
        x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      }
      t = t_end;
    }
    return x;
  }

  MpcResult step(const MpcInput& in);
  // The stages of step():
  /** Pipeline (docs/ocp.md#pipeline) steps 2-4: the AUV state the command acts on (returned),
   *  the predicted DS states and the references (into res). */
  Vec12 predictStates(const MpcInput& in, double apply, int ph, MpcResult* res);
  /** Step 5: the OCP's data (x_0, references, pyramids, corridor frames). */
  void setOcpData(DockingNlp* nlp, const Vec12& x_auv, const MpcResult& res, int ph);
  /** The states of the MPC model from x0 under the inputs u (held after ch). */
  Eigen::MatrixXd rollout(const Vec12& x0, const Eigen::MatrixXd& u, int ph, int ch) const;
  /** The primal (and dual) starting point of the solve. */
  void prepareGuess(Solver& S, const Vec12& x_auv, MpcResult* res);
  /** The solve, timed, with the solve's counters into res. */
  Ipopt::ApplicationReturnStatus solveOcp(Solver& S, double budget_used_ms, MpcResult* res);
  static SolveStatus statusOf(Ipopt::ApplicationReturnStatus st, const DockingNlp::Solution& sol);
  /** Largest FOV row value over the horizon of the plan x_sol (enabled constraints only). */
  double maxFovViolation(const Eigen::MatrixXd& x_sol, const Eigen::MatrixXd& predicted_ds, int ph) const;
  /** The insertion depth of this period (approach_corridor.insertion_fade_radius) [m]. */
  double insertionDepth(const Vec12& x_auv, const Vec12& x_ds) const;
  /** Compute pressure: the reduced or the full horizon for the next period. */
  void adaptHorizon(const DockingNlp::Solution& sol, bool converged, double solve_ms);

  MpcSettings settings;
  VehicleConfig auv, ds;
  MpcModel auv_model, ds_model;
  DiscreteModel step_model;
  Pose dp_in_ds;          ///< the DP the references aim at this period (with the insertion depth)
  Pose dp_at_connector;   ///< the DP with the AUV connector at the DS connector
  ApproachCorridor corridor;  ///< the approach corridor (when enabled)
  std::unique_ptr<DsPredictor> predictor;
  std::unique_ptr<WrenchEstimator> wrench_estimator;  ///< τ̂ (offset-free), null when off
  Vec8 last_command = Vec8::Zero();                   ///< the command returned last period
  StabilisingLaw stabilising;
  CommandHistory commands;  ///< commands issued, by the time they take effect
  bool has_plan = false;    ///< plan_u holds the last usable solve's inputs
  Eigen::MatrixXd plan_u;   ///< the last usable plan's inputs u_0..u_{ch−1}
  int plan_age = 0;         ///< periods since plan_u was solved
  int fallback_chain = 0;   ///< consecutive fallbacks up to the last period
  bool recovering = false;  ///< the attitude recovery flies the AUV (applyRecovery)
  int ph = 0, ch = 0;
  std::unique_ptr<Solver> full;     ///< the configured horizon
  std::unique_ptr<Solver> reduced;  ///< degradation.reduced_horizon (null when off)
  Solver* active = nullptr;         ///< the one that solves this period
  int pressure = 0;  ///< consecutive budget hits of the full horizon
  int relief = 0;    ///< consecutive reduced solves converged within half the budget
};

MpcResult MpcController::Impl::step(const MpcInput& in) {
  Solver& S = *active;  // the full horizon, or the reduced one under compute pressure
  const int ph = S.ph, ch = S.ch;
  DockingNlp* nlp = Ipopt::GetRawPtr(S.nlp);
  const double t = in.stamp;
  MpcResult res;
  res.predicted_auv = Eigen::MatrixXd::Zero(kNx, ph + 1);
  res.reference = Eigen::MatrixXd::Zero(kNx, ph);
  res.predicted_ds = Eigen::MatrixXd::Zero(kNx, ph);
  res.cost = std::numeric_limits<double>::quiet_NaN();
  const double apply = std::isnan(in.apply_time) ? t : in.apply_time;
  if (!in.x_auv.allFinite() || !in.x_ds.allFinite() || !std::isfinite(t) || !std::isfinite(apply)) {
    // Non-finite measurement: never solve on it, never return NaN.
    res.status = SolveStatus::kFailed;
    recordFallback(&res, in.x_auv);
    res.wrench_estimate = nlp->wrenchOffset();
    last_command = res.command;
    if (S.has_guess) shiftPrimal(S, S.guess_u, S.guess_x);
    S.has_dual = false;
    return res;
  }

  observeWrench(in);
  res.wrench_estimate = nlp->wrenchOffset();
  const Vec12 x_auv = predictStates(in, apply, ph, &res);
  setOcpData(nlp, x_auv, res, ph);
  prepareGuess(S, x_auv, &res);
  const Ipopt::ApplicationReturnStatus st = solveOcp(S, in.budget_used_ms, &res);
  const DockingNlp::Solution& sol = nlp->solution();
  res.status = statusOf(st, sol);

  bool finite = sol.valid;
  if (finite) {
    for (double v : sol.z) finite = finite && std::isfinite(v);
  }
  // A converged solve is used as is; an interrupted one (budget or iteration limit) only if it
  // took at least one iteration (else it is the unimproved guess), is nearly converged
  // (degradation.max_interrupted_error) and its iterate is dynamically consistent and meets the
  // per-step rows (hard: the constraints themselves; soft: with their slacks), each within 1e-3
  // (interior-point iterates always respect the thrust bounds).
  const bool converged = res.status == SolveStatus::kSolved || res.status == SolveStatus::kAcceptable;
  const bool interrupted = finite && res.status == SolveStatus::kBudgetHit && sol.iterations > 0;
  const bool usable =
      finite && (converged || (interrupted && sol.nlp_error <= settings.degradation.max_interrupted_error &&
                               maxDynamicsResidual(*nlp, sol.g) < 1e-3 &&
                               maxInequalityRowViolation(*nlp, sol.g) < 1e-3));

  Eigen::MatrixXd u_sol(kNu, ch), x_sol(kNx, ph);
  if (finite && (usable || interrupted)) {
    for (int k = 0; k < ch; ++k) u_sol.col(k) = nlp->inputOf(sol.z.data(), k);
    for (int i = 1; i <= ph; ++i) x_sol.col(i - 1) = nlp->stateOf(sol.z.data(), i);
  } else {
    u_sol = S.guess_u;
    x_sol = S.guess_x;
  }
  if (usable) {
    res.plan_bound_violations = thrustBoundViolations(u_sol.col(0), auv.params);
    res.command = clamp(u_sol.col(0));
    res.used_fallback = false;
    res.command_source = CommandSource::kSolution;
    res.cost = converged ? sol.objective : nlp->costDirect(sol.z.data());
    plan_u = u_sol;
    has_plan = true;
    plan_age = 0;
    fallback_chain = 0;
  } else {
    recordFallback(&res, x_auv);
  }
  res.predicted_auv.col(0) = x_auv;
  res.predicted_auv.rightCols(ph) = x_sol;
  res.planned_u = u_sol;
  res.max_fov_violation = maxFovViolation(x_sol, res.predicted_ds, ph);

  // Step 6: keep the solution, shifted one step, as the next guess. An interrupted solve's
  // iterate (primal and dual) is kept too, even when its command was not used: the next solve
  // goes on from where this one stopped (docs/ocp.md#compute-pressure) instead of from an ever
  // older plan.
  if (usable || interrupted) {
    shiftPrimal(S, u_sol, x_sol);
    S.has_guess = true;
    if (settings.warm_start == WarmStart::kPrimalDual && (converged || interrupted)) {
      shiftDual(S, sol);
    } else {
      S.has_dual = false;
    }
  } else {
    if (S.has_guess) shiftPrimal(S, S.guess_u, S.guess_x);
    S.has_dual = false;
  }
  adaptHorizon(sol, converged, res.solve_ms);
  applyRecovery(&res, x_auv);
  res.horizon = ph;
  last_command = res.command;
  commands.add(std::max(apply, t) + settings.delay_compensation.extra_latency, res.command);
  return res;
}

Vec12 MpcController::Impl::predictStates(const MpcInput& in, double apply, int ph, MpcResult* res) {
  // Pipeline (docs/ocp.md#pipeline, Fig. 4.1) step 2-3: record the DS state, predict it over the
  // horizon. With delay compensation both states are first predicted from their stamp to the
  // time the command takes effect (docs/ocp.md#delay-compensation).
  const double t = in.stamp;
  predictor->observe(t, in.x_ds);
  Vec12 x_auv = in.x_auv, x_ds = in.x_ds;
  if (settings.delay_compensation.enabled) {
    const double delay = compensationDelay(t, apply);
    if (delay > 1e-9) {
      const Vec12 xa = predictAuv(in.x_auv, t, t + delay);
      const Eigen::MatrixXd xd = predictor->predict(in.x_ds, 1, delay);
      if (xa.allFinite() && xd.allFinite()) {
        x_auv = xa;
        x_ds = xd.col(0);
        res->compensated_delay = delay;
      }
    }
  }
  res->predicted_ds = predictor->predict(x_ds, ph, settings.dt);
  if (!res->predicted_ds.allFinite()) {
    for (int i = 0; i < ph; ++i) res->predicted_ds.col(i) = x_ds;  // fixed goal (3.2) fallback
  }
  // Step 4: DP reference per predicted DS state (3.1), angles unwrapped
  // (docs/decisions.md#docked-pose), aimed insertion_depth past the connector.
  dp_in_ds = dp_at_connector;
  dp_in_ds.p.x() -= insertionDepth(x_auv, x_ds);
  res->insertion_depth = dp_at_connector.p.x() - dp_in_ds.p.x();
  for (int i = 0; i < ph; ++i) res->reference.col(i) = dockedPoseState(res->predicted_ds.col(i), dp_in_ds);
  unwrapReferenceAngles(x_auv.segment<3>(idx::kAtt), res->reference);

  return x_auv;
}

double MpcController::Impl::insertionDepth(const Vec12& x_auv, const Vec12& x_ds) const {
  // docs/physical_docking.md#insertion: the funnel opens along the DS body +x (checked with the
  // corridor), so inward is −x; the depth fades with the AUV connector's distance from the axis.
  const ApproachCorridorSettings& a = settings.approach_corridor;
  if (!a.enabled || a.insertion_depth <= 0.0) return 0.0;
  if (a.insertion_fade_radius <= 0.0) return a.insertion_depth;
  const Pose ds_pose = poseOf(x_ds);
  const Vec3 connector = x_auv.segment<3>(idx::kPos) +
                         rotation(x_auv.segment<3>(idx::kAtt)) * auv.docking.auv_connector_in_auv.p;
  const Vec3 in_ds = ds_pose.R().transpose() * (connector - ds_pose.p) - corridor.throat_in_ds;
  const double rho = std::hypot(in_ds.y(), in_ds.z());
  if (!std::isfinite(rho)) return 0.0;
  return a.insertion_depth * std::max(0.0, 1.0 - rho / a.insertion_fade_radius);
}

void MpcController::Impl::setOcpData(DockingNlp* nlp, const Vec12& x_auv, const MpcResult& res, int ph) {
  // Step 5 of the pipeline: data of the OCP.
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
}

Eigen::MatrixXd MpcController::Impl::rollout(const Vec12& x0, const Eigen::MatrixXd& u, int ph, int ch) const {
  Eigen::MatrixXd xr(kNx, ph);
  Vec12 x = x0;
  for (int i = 0; i < ph; ++i) {
    x = step_model.step(x, u.col(std::min(i, ch - 1)));
    xr.col(i) = x;
  }
  return xr;
}

void MpcController::Impl::prepareGuess(Solver& S, const Vec12& x_auv, MpcResult* res) {
  const int ph = S.ph, ch = S.ch;
  DockingNlp* nlp = Ipopt::GetRawPtr(S.nlp);
  if (!S.has_guess) {
    // First guess (docs/ocp.md#pipeline step 1): zero thrust, the states rolled out from x0 under
    // it.
    S.guess_u.setZero();
    S.guess_x = rollout(x_auv, S.guess_u, ph, ch);
    S.has_dual = false;
  } else {
    // Keep the guess's angles on the same 2π branch as the measurement.
    for (int a = 0; a < 3; ++a) {
      const double k = std::round((S.guess_x(idx::kAtt + a, 0) - x_auv(idx::kAtt + a)) / (2.0 * M_PI));
      if (k != 0.0) S.guess_x.row(idx::kAtt + a).array() -= 2.0 * M_PI * k;
    }
    if (settings.warm_start_rollout) {
      // The shifted states were predicted from last period's x_0 on the MPC model; the plant
      // (and a real vehicle) moved a little differently. Re-simulate them from x_0 under the
      // shifted inputs, so that the guess meets every dynamics row exactly (fewer iterations).
      const Eigen::MatrixXd xr = rollout(x_auv, S.guess_u, ph, ch);
      if (xr.allFinite()) S.guess_x = xr;
    }
  }
  res->guess_u = S.guess_u;
  res->guess_x = S.guess_x;
  nlp->setPrimalGuess(S.guess_u, S.guess_x);
  const bool use_dual = settings.warm_start == WarmStart::kPrimalDual && S.has_dual;
  if (use_dual) {
    nlp->setDualGuess(S.lambda, S.z_l, S.z_u);
    res->guess_lambda = S.lambda;
    res->guess_z_l = S.z_l;
    res->guess_z_u = S.z_u;
  } else {
    nlp->clearDualGuess();
  }
  if (use_dual != S.warm_dual_option) {
    S.app->Options()->SetStringValue("warm_start_init_point", use_dual ? "yes" : "no");
    S.warm_dual_option = use_dual;
  }
}

Ipopt::ApplicationReturnStatus MpcController::Impl::solveOcp(Solver& S, double budget_used_ms,
                                                              MpcResult* res) {
  DockingNlp* nlp = Ipopt::GetRawPtr(S.nlp);
  const Clock::time_point t0 = Clock::now();
  // The budget counts from the arrival of the period's measurements (MpcInput::budget_used_ms).
  const double used = std::isfinite(budget_used_ms) ? std::max(budget_used_ms, 0.0) : 0.0;
  const double budget_ms = std::max(settings.time_budget_ms - used, 0.0);
  nlp->setDeadline(t0 + std::chrono::microseconds(static_cast<long>(budget_ms * 1e3)),
                   settings.time_budget_ms > 0.0);
  nlp->resetEvalTime();
  Ipopt::ApplicationReturnStatus st;
  // The KKT solver factorises the OCP's matrices stage-wise where it can (stage_kkt.h); it
  // matches the layout to the matrices it analyses in this solve (this thread's).
  if (settings.linear_solver == "ldl" && settings.stage_kkt) {
    setOcpKktLayoutHint(nlp->kktLayout());
  } else {
    clearOcpKktLayoutHint();
  }
  try {
    st = S.first_solve ? S.app->OptimizeTNLP(S.nlp) : S.app->ReOptimizeTNLP(S.nlp);
  } catch (...) {
    st = Ipopt::NonIpopt_Exception_Thrown;
  }
  clearOcpKktLayoutHint();
  // A status below -10 (problem definition, options, exceptions, memory) means Ipopt may not
  // have set the problem's structure up: the next period then starts over with OptimizeTNLP.
  if (S.first_solve && static_cast<int>(st) > -10) {
    // Same structure from now on: Ipopt keeps the KKT solver's symbolic analysis (ordering,
    // elimination tree) across ReOptimizeTNLP calls instead of redoing it every period.
    S.app->Options()->SetStringValue("warm_start_same_structure", "yes");
    S.first_solve = false;
  }
  res->solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  res->eval_ms = nlp->evalSeconds() * 1e3;
  const DockingNlp::Solution& sol = nlp->solution();
  res->iterations = sol.iterations;
  {
    const double total = sol.linear_solver_seconds;
    const double delta = total >= S.last_linsolve_total ? total - S.last_linsolve_total : total;
    S.last_linsolve_total = total;
    res->linsolve_ms = delta * 1e3;
  }

  return st;
}

SolveStatus MpcController::Impl::statusOf(Ipopt::ApplicationReturnStatus st, const DockingNlp::Solution& sol) {
  SolveStatus status;
  switch (st) {
    case Ipopt::Solve_Succeeded:
      status = SolveStatus::kSolved;
      break;
    case Ipopt::Solved_To_Acceptable_Level:
      status = SolveStatus::kAcceptable;
      break;
    case Ipopt::User_Requested_Stop:
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
      status = SolveStatus::kBudgetHit;
      break;
    case Ipopt::Infeasible_Problem_Detected:
      status = SolveStatus::kInfeasible;
      break;
    default:
      status = SolveStatus::kFailed;
      break;
  }
  if (st == Ipopt::User_Requested_Stop && !sol.budget_hit) status = SolveStatus::kFailed;
  return status;
}

double MpcController::Impl::maxFovViolation(const Eigen::MatrixXd& x_sol, const Eigen::MatrixXd& predicted_ds,
                                            int ph) const {
  // Largest FOV row value over the horizon of the plan (enabled constraints only).
  const FovPyramidBody auv_pyramid = fovPyramidInBody(mpcCamera(auv.camera, settings));
  double viol = -std::numeric_limits<double>::infinity();
  for (int i = 1; i <= ph; ++i) {
    const Vec12 xi = x_sol.col(i - 1);
    const Vec12 x_ds_i = predicted_ds.col(i - 1);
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
  return std::isfinite(viol) ? viol : 0.0;
}

void MpcController::Impl::adaptHorizon(const DockingNlp::Solution& sol, bool converged, double solve_ms) {
  // Compute pressure (docs/ocp.md#compute-pressure): after reduce_after consecutive wall-clock
  // budget hits the reduced horizon takes over; after restore_after consecutive reduced solves
  // that converged within half the budget the full one is back.
  if (reduced) {
    const DegradationSettings& d = settings.degradation;
    if (active == full.get()) {
      pressure = sol.budget_hit ? pressure + 1 : 0;
      if (pressure >= d.reduce_after) switchSolver(reduced.get());
    } else {
      relief = converged && solve_ms < 0.5 * settings.time_budget_ms ? relief + 1 : 0;
      if (relief >= d.restore_after) switchSolver(full.get());
    }
  }
}

MpcController::MpcController(const MpcSettings& settings, const VehicleConfig& auv,
                             const VehicleConfig& ds)
    : impl_(std::make_unique<Impl>(settings, auv, ds)) {}

MpcController::~MpcController() = default;

namespace {

/** The input of a step at time t whose command acts at t. */
MpcInput inputAt(double t, const Vec12& x_auv, const Vec12& x_ds) {
  MpcInput in;
  in.stamp = t;
  in.apply_time = t;
  in.x_auv = x_auv;
  in.x_ds = x_ds;
  return in;
}

}  // namespace

MpcResult MpcController::step(double t, const Vec12& x_auv, const Vec12& x_ds) {
  return guardedStep(inputAt(t, x_auv, x_ds));
}

MpcResult MpcController::step(double t, const Vec12& x_auv, const Vec12& x_ds,
                              const Vec8& thrust_since_last) {
  MpcInput in = inputAt(t, x_auv, x_ds);
  in.has_thrust_feedback = true;
  in.thrust_since_last = thrust_since_last;
  return guardedStep(in);
}

MpcResult MpcController::step(const MpcInput& input) { return guardedStep(input); }

MpcResult MpcController::guardedStep(const MpcInput& input) {
  try {
    return impl_->step(input);
  } catch (const std::exception&) {
    // Never let an exception of a library below (predictor, Ipopt) escape the control loop: the
    // fallback command is always defined, finite and within the bounds.
    MpcResult res;
    res.status = SolveStatus::kFailed;
    impl_->recordFallback(&res, input.x_auv);
    res.cost = std::numeric_limits<double>::quiet_NaN();
    impl_->active->has_dual = false;
    impl_->last_command = res.command;
    return res;
  }
}

MpcResult MpcController::hold(const MpcInput& input) {
  try {
    return impl_->hold(input);
  } catch (const std::exception&) {
    MpcResult res;
    res.status = SolveStatus::kFailed;
    res.used_fallback = false;
    res.command = impl_->clamp(Vec8::Zero());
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

void MpcController::setTimeBudget(double time_budget_ms) {
  if (!(time_budget_ms >= 0.0) || !std::isfinite(time_budget_ms))
    throw ConfigError("mpc.solver.time_budget_ms: must be finite and >= 0, got " + formatNumber(time_budget_ms));
  impl_->settings.time_budget_ms = time_budget_ms;
}

const Pose& MpcController::dockedPoseInDs() const { return impl_->dp_in_ds; }

}  // namespace auv_docking
