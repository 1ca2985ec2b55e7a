// Docking-station motion predictors (SPEC §6 pipeline step 3, thesis (3.2)-(3.3), and the
// disturbance-aware predictor of SPEC §6 "Beyond the thesis").
#include "auv_docking/mpc/ds_predictor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "auv_docking/config/config_error.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void validate(const PredictorSettings& s) {
  if (s.substeps < 1)
    throw ConfigError("predictor.substeps: must be a positive integer, got " +
                      std::to_string(s.substeps));
  if (!(s.estimation_window > 0.0) || !std::isfinite(s.estimation_window))
    throw ConfigError("predictor.estimation_window: must be a positive number of seconds, got " +
                      num(s.estimation_window));
  if (!(s.estimation_regularisation >= 0.0) || !std::isfinite(s.estimation_regularisation))
    throw ConfigError("predictor.estimation_regularisation: must be a non-negative number, got " +
                      num(s.estimation_regularisation));
  if (!(s.min_estimation_span >= 0.0) || !std::isfinite(s.min_estimation_span))
    throw ConfigError("predictor.min_estimation_span: must be a non-negative number of seconds, got " +
                      num(s.min_estimation_span));
  if (!(s.max_sample_gap > 0.0) || !std::isfinite(s.max_sample_gap))
    throw ConfigError("predictor.max_sample_gap: must be a positive number of seconds, got " +
                      num(s.max_sample_gap));
}

void checkHorizon(int steps, double dt) {
  if (steps < 0) throw std::invalid_argument("DsPredictor::predict: steps must be >= 0, got " + num(steps));
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("DsPredictor::predict: dt must be positive, got " + num(dt));
}

/** ẋ of the DS: the MPC model (4.2) with zero thrust, plus a world-frame external wrench
 *  w = (F, M) mapped to the body, τ_ext = [Rᵀ F; Rᵀ M], and accelerated by M⁻¹. */
Vec12 dsDerivative(const MpcModel& model, const Vec6& m_inv, const Vec12& x, const Vec6& w_world,
                   bool has_wrench) {
  Vec12 dx = model.f(x, Vec8::Zero());
  if (has_wrench) {
    const Mat3 R_world_body = rotation(x.segment<3>(idx::kAtt));
    Vec6 tau_body;
    tau_body.head<3>() = R_world_body.transpose() * w_world.head<3>();
    tau_body.tail<3>() = R_world_body.transpose() * w_world.tail<3>();
    dx.segment<6>(idx::kLin) += m_inv.cwiseProduct(tau_body);
  }
  return dx;
}

/** Classic RK4 roll-out of the DS over `steps` steps of dt, each split into `substeps`. */
Eigen::MatrixXd rollOut(const MpcModel& model, const Vec6& m_inv, const Vec12& x0, int steps,
                        double dt, int substeps, const Vec6& w_world) {
  const bool has_wrench = !w_world.isZero(0.0);
  const double h = dt / substeps;
  Eigen::MatrixXd out(kNx, steps);
  Vec12 x = x0;
  for (int k = 0; k < steps; ++k) {
    for (int s = 0; s < substeps; ++s) {
      const Vec12 k1 = dsDerivative(model, m_inv, x, w_world, has_wrench);
      const Vec12 k2 = dsDerivative(model, m_inv, x + 0.5 * h * k1, w_world, has_wrench);
      const Vec12 k3 = dsDerivative(model, m_inv, x + 0.5 * h * k2, w_world, has_wrench);
      const Vec12 k4 = dsDerivative(model, m_inv, x + h * k3, w_world, has_wrench);
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    out.col(k) = x;
  }
  return out;
}

/** Fixed goal (3.2): the current DS state repeated over the horizon. */
class FixedPredictor : public DsPredictor {
 public:
  void observe(double, const Vec12&) override {}
  Eigen::MatrixXd predict(const Vec12& x_ds_now, int steps, double dt) const override {
    checkHorizon(steps, dt);
    return x_ds_now.replicate(1, steps);
  }
  void reset() override {}
};

/** Dynamic goal (3.3), the thesis's: the DS's MPC model with zero input. */
class FreeDriftPredictor : public DsPredictor {
 public:
  FreeDriftPredictor(const PredictorSettings& settings, const MpcModel& model)
      : settings_(settings), model_(model),
        m_inv_(model.params().totalMassDiagonal().cwiseInverse()) {}
  void observe(double, const Vec12&) override {}
  Eigen::MatrixXd predict(const Vec12& x_ds_now, int steps, double dt) const override {
    checkHorizon(steps, dt);
    return rollOut(model_, m_inv_, x_ds_now, steps, dt, settings_.substeps, Vec6::Zero());
  }
  void reset() override {}

 private:
  PredictorSettings settings_;
  MpcModel model_;
  Vec6 m_inv_;
};

/** Dynamic goal driven by the external wrench estimated from the DS's recent odometry.
 *
 *  Model. Between two odometry samples k and k+1 (gap h), the MPC model's body-velocity equation
 *  ν̇ = M⁻¹ (τ_ext − D_L ν − g(Θ)) is diagonal, so with τ_ext and g held at the interval's mid
 *  attitude it integrates exactly, axis by axis (M, D_L diagonal):
 *      ν_{k+1} = a ⊙ ν_k + b ⊙ (τ_ext − ḡ),   a = e^{−D h/M},  b = (1 − a)/D  (→ h/M as D → 0).
 *  Hence each interval gives a measurement of the body wrench that explains the velocity change,
 *      y_k = (ν_{k+1} − a ⊙ ν_k) ⊘ b + ḡ = B_k w,   B_k = blockdiag(R_kᵀ, R_kᵀ),
 *  with w the unknown wrench (F, M) in the world frame and R_k the body→world rotation at the
 *  interval's mid attitude.
 *
 *  Why a world-frame wrench: the disturbances that push a hanging DS (the scenario forces of the
 *  thesis, SPEC §7, a tow by the vessel, the drag of a current) are fixed in the world while the DS
 *  turns under them; a body-frame constant would rotate with the DS, e.g. in the lateral scenario
 *  where Mz yaws it. Force and torque stay separate blocks (B_k is block diagonal), so no weighting
 *  between N and N·m is needed.
 *
 *  Estimate. Weighted least squares over the window, each interval weighted by its length h_k,
 *  with a relative Tikhonov term λ:
 *      min_w  (1/T) Σ_k h_k ‖y_k − B_k w‖² + λ ‖w‖²,   T = Σ_k h_k.
 *  Because y_k ≈ M (ν_{k+1} − ν_k)/h_k + D_L ν_k + g, the h_k-weighted sum telescopes: the estimate
 *  is M (ν_end − ν_start)/T plus the window's mean damping and restoring wrench. Velocity noise
 *  enters only through the two end samples (∝ σ_ν M / T), not once per sample (∝ σ_ν M / h); this
 *  is the "integrate the model between samples" form, robust to odometry noise, and it costs O(N)
 *  per sample with a 6 × 6 solve.
 *
 *  The estimate is the wrench seen *through the MPC model*: it also absorbs what that model leaves
 *  out (quadratic damping, Coriolis, current drag), which is what the roll-out needs to continue
 *  the DS's observed motion. Prediction is the RK4 roll-out of the model driven by w, held constant
 *  over the horizon. With < 2 usable samples or less than min_estimation_span of history it falls
 *  back to free drift (w = 0). */
class DisturbanceAwarePredictor : public DsPredictor {
 public:
  DisturbanceAwarePredictor(const PredictorSettings& settings, const MpcModel& model)
      : settings_(settings), model_(model),
        mass_(model.params().totalMassDiagonal()),
        damping_(model.params().linear_damping),
        m_inv_(mass_.cwiseInverse()) {}

  void observe(double t, const Vec12& x_ds) override {
    if (!std::isfinite(t) || !x_ds.allFinite()) return;  // a corrupt sample must not poison w
    if (!history_.empty()) {
      if (t < history_.back().t) history_.clear();  // time went back: a restarted simulation
      else if (t == history_.back().t) history_.pop_back();  // a repeated stamp: keep the newest
    }
    history_.push_back({t, x_ds});
    while (history_.size() > 2 && history_[1].t <= t - settings_.estimation_window)
      history_.pop_front();
    estimate();
  }

  Eigen::MatrixXd predict(const Vec12& x_ds_now, int steps, double dt) const override {
    checkHorizon(steps, dt);
    return rollOut(model_, m_inv_, x_ds_now, steps, dt, settings_.substeps, wrench_world_);
  }

  void reset() override {
    history_.clear();
    wrench_world_.setZero();
  }

  Vec6 estimatedWrench() const override { return wrench_world_; }

 private:
  struct Sample {
    double t;
    Vec12 x;
  };

  void estimate() {
    wrench_world_.setZero();
    if (history_.size() < 2) return;
    const VehicleParams& params = model_.params();
    Mat6 normal = Mat6::Zero();
    Vec6 rhs = Vec6::Zero();
    double span = 0.0;
    for (size_t k = 0; k + 1 < history_.size(); ++k) {
      const Sample& s0 = history_[k];
      const Sample& s1 = history_[k + 1];
      const double h = s1.t - s0.t;
      if (!(h > 0.0) || h > settings_.max_sample_gap) continue;  // skip a dropout
      const Vec3 rpy0 = s0.x.segment<3>(idx::kAtt);
      Vec3 rpy1 = s1.x.segment<3>(idx::kAtt);
      for (int i = 0; i < 3; ++i) rpy1(i) = unwrapNear(rpy1(i), rpy0(i));
      const Vec3 rpy_mid = 0.5 * (rpy0 + rpy1);
      const Mat3 R_world_body = rotation(rpy_mid);
      const Vec6 g_mid = 0.5 * (restoringWrench(params, rpy0) + restoringWrench(params, rpy1));
      const Vec6 nu0 = s0.x.segment<6>(idx::kLin);
      const Vec6 nu1 = s1.x.segment<6>(idx::kLin);
      // y_k = (ν_{k+1} − a ν_k)/b + ḡ, the body wrench explaining the velocity change.
      Vec6 y_body;
      for (int i = 0; i < 6; ++i) {
        const double r = damping_(i) * h / mass_(i);
        const double a = std::exp(-r);
        const double b = r > 1e-12 ? -std::expm1(-r) / damping_(i) : h / mass_(i);
        y_body(i) = (nu1(i) - a * nu0(i)) / b + g_mid(i);
      }
      // B_kᵀ y_k and B_kᵀ B_k with B_k = blockdiag(Rᵀ, Rᵀ): rows of the weighted normal equations.
      Mat6 Bk = Mat6::Zero();
      Bk.topLeftCorner<3, 3>() = R_world_body.transpose();
      Bk.bottomRightCorner<3, 3>() = R_world_body.transpose();
      normal.noalias() += h * Bk.transpose() * Bk;
      rhs.noalias() += h * Bk.transpose() * y_body;
      span += h;
    }
    // A full window spans at least estimation_window (observe() keeps the sample just before it).
    const double min_span = std::min(settings_.min_estimation_span, settings_.estimation_window);
    if (span < min_span - 1e-9 || span <= 0.0) return;  // free drift
    normal /= span;
    rhs /= span;
    normal.diagonal().array() += settings_.estimation_regularisation;
    const Vec6 w = normal.ldlt().solve(rhs);
    if (w.allFinite()) wrench_world_ = w;
  }

  PredictorSettings settings_;
  MpcModel model_;
  Vec6 mass_;     ///< diagonal of M = M_RB + M_A
  Vec6 damping_;  ///< diagonal of D_L
  Vec6 m_inv_;    ///< diagonal of M⁻¹
  std::deque<Sample> history_;
  Vec6 wrench_world_ = Vec6::Zero();  ///< the current estimate (F, M), world frame [N, N·m]
};

}  // namespace

PredictorType predictorFromString(const std::string& name) {
  if (name == "fixed") return PredictorType::kFixed;
  if (name == "free_drift") return PredictorType::kFreeDrift;
  if (name == "disturbance_aware") return PredictorType::kDisturbanceAware;
  throw ConfigError("predictor.type: unknown predictor '" + name +
                    "', expected one of fixed, free_drift, disturbance_aware");
}

const char* toString(PredictorType type) {
  switch (type) {
    case PredictorType::kFixed:
      return "fixed";
    case PredictorType::kFreeDrift:
      return "free_drift";
    case PredictorType::kDisturbanceAware:
      return "disturbance_aware";
  }
  return "unknown";
}

std::unique_ptr<DsPredictor> makePredictor(const PredictorSettings& settings,
                                           const MpcModel& ds_model) {
  validate(settings);
  switch (settings.type) {
    case PredictorType::kFixed:
      return std::make_unique<FixedPredictor>();
    case PredictorType::kFreeDrift:
      return std::make_unique<FreeDriftPredictor>(settings, ds_model);
    case PredictorType::kDisturbanceAware:
      return std::make_unique<DisturbanceAwarePredictor>(settings, ds_model);
  }
  throw ConfigError("predictor.type: invalid enum value " +
                    std::to_string(static_cast<int>(settings.type)));
}

}  // namespace auv_docking
