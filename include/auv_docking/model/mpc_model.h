#pragma once
// The MPC's prediction models with hand-written first and second derivatives (docs/model.md).
// Both share ṗ = R(Θ) v and Θ̇ = J(Θ) ω (2.11); they differ in the body-velocity equation:
//   fossen (default): the full (2.5),
//     M ν̇ = T f + τ̂ − C_RB(ν) ν − C_A(ν) ν − D_L ν − D_Q ψ(ν) − g(Θ),
//     M = M_RB + M_A (6×6, with the r_g coupling), ψ(ν)_i = ν_i √(ν_i² + δ²) (a smooth |ν_i| ν_i
//     whose Hessian exists at ν_i = 0), τ̂ a constant body wrench (the offset-free estimate);
//   thesis: (4.2) exactly, ν̇ = M⁻¹ (T f − D_L ν − g(Θ)) with M = diag(M_RB + M_A), no Coriolis,
//     no quadratic damping and no τ̂ (the reproduction rows of the chapter-6 grid).
#include <string>

#include "auv_docking/model/types.h"
#include "auv_docking/model/vehicle_params.h"

namespace auv_docking {

/** Which body-velocity equation the MPC predicts with. */
enum class ModelKind {
  kFossen,  ///< the full (2.5) with smoothed quadratic damping and τ̂
  kThesis,  ///< the thesis's (4.2)
};

/** "fossen" or "thesis". */
const char* toString(ModelKind kind);

struct MpcModelOptions {
  ModelKind kind = ModelKind::kFossen;
  /** δ of ψ(ν)_i = ν_i √(ν_i² + δ²) [m/s for the linear rows, rad/s for the angular ones]; > 0.
   *  Only the fossen model uses it. */
  double damping_smoothing = 0.01;
};

/** Restoring wrench g(Θ) of (2.7), written for this package's z-up world (SPEC §2):
 *  g = −[f_g + f_b; r_g × f_g + r_b × f_b] with f_g = Rᵀ(0,0,−W), f_b = Rᵀ(0,0,B) in the body frame. */
Vec6 restoringWrench(const VehicleParams& params, const Vec3& rpy);

/** The thesis's model (4.2). */
inline MpcModelOptions thesisModel() { return {ModelKind::kThesis, 0.01}; }
/** The full Fossen model (2.5), the default. */
inline MpcModelOptions fossenModel(double damping_smoothing = 0.01) {
  return {ModelKind::kFossen, damping_smoothing};
}

class MpcModel {
 public:
  /** Throws std::invalid_argument for a mass matrix that is not positive definite or a δ that is
   *  not positive and finite (fossen). */
  MpcModel(const VehicleParams& params, const MpcModelOptions& options);

  /** ẋ = f(x, u), with the wrench offset τ̂ (fossen). */
  Vec12 f(const Vec12& x, const Vec8& u) const;

  /** ẋ with an extra body wrench added to the right-hand side of the velocity equation in place
   *  of τ̂ (the DS predictor drives the model with its estimated disturbance this way; for the
   *  thesis model too). */
  Vec12 f(const Vec12& x, const Vec8& u, const Vec6& tau_extra_body) const;

  /** τ̂, the constant body-frame wrench of the fossen model [N, N·m] (zero by default). Throws
   *  std::invalid_argument for a non-finite value, or a nonzero one on the thesis model. */
  void setWrenchOffset(const Vec6& tau_hat_body);
  const Vec6& wrenchOffset() const { return tau_hat_; }

  /** A = ∂f/∂x and B = ∂f/∂u (either pointer may be null). Analytic, no AD. */
  void jacobians(const Vec12& x, const Vec8& u, Mat12* A, Mat12x8* B) const;

  /** Second derivatives contracted with a multiplier λ ∈ R¹²: Hxx = Σ_k λ_k ∂²f_k/∂x²
   *  (symmetric 12×12). f is linear in u, so ∂²f/∂x∂u = ∂²f/∂u² = 0. */
  void hessianContracted(const Vec12& x, const Vec8& u, const Vec12& lambda, Mat12* Hxx) const;

  const VehicleParams& params() const { return params_; }
  const MpcModelOptions& options() const { return options_; }
  ModelKind kind() const { return options_.kind; }
  /** The mass matrix M the velocity equation uses (diagonal for the thesis model). */
  const Mat6& massMatrix() const { return M_; }

 private:
  /** ν̇ and, if requested, ∂ν̇/∂ν (6×6). */
  Vec6 velocityRate(const Vec12& x, const Vec8& u, const Vec6& tau_extra, Mat6* d_nu) const;

  VehicleParams params_;
  MpcModelOptions options_;
  Mat6 M_;
  Mat6 M_inv_;
  Vec6 m_inv_;  ///< diagonal of M⁻¹ (thesis model)
  Mat6x8 minv_tcm_;  ///< M⁻¹ T
  Vec6 tau_hat_ = Vec6::Zero();
};

/** Explicit discretisation of the MPC model over one step dt (SPEC §6, (4.4)). */
enum class Integrator { kEuler, kRk4 };

class DiscreteModel {
 public:
  DiscreteModel(const MpcModel& model, double dt, Integrator method);

  /** τ̂ of the underlying model (see MpcModel::setWrenchOffset). */
  void setWrenchOffset(const Vec6& tau_hat_body) { model_.setWrenchOffset(tau_hat_body); }

  /** x⁺ = Φ(x, u): Euler x + dt f(x,u), or classic RK4. */
  Vec12 step(const Vec12& x, const Vec8& u) const;

  /** ∂Φ/∂x (12×12) and ∂Φ/∂u (12×8); either pointer may be null. */
  void jacobians(const Vec12& x, const Vec8& u, Mat12* Ax, Mat12x8* Bu) const;

  /** Σ_k λ_k ∇²Φ_k over z = (x, u): Hxx (12×12), Hxu (12×8), Huu (8×8). For Euler Hxu = Huu = 0;
   *  for RK4 they come from the second-order adjoint through the four stages. */
  void hessianContracted(const Vec12& x, const Vec8& u, const Vec12& lambda, Mat12* Hxx,
                         Mat12x8* Hxu, Eigen::Matrix<double, 8, 8>* Huu) const;

  double dt() const { return dt_; }
  Integrator method() const { return method_; }
  const MpcModel& model() const { return model_; }

 private:
  MpcModel model_;
  double dt_;
  Integrator method_;
};

}  // namespace auv_docking
