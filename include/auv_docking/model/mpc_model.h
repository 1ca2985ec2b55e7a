#pragma once
// The MPC's prediction model (4.2) with hand-written first and second derivatives (SPEC §3).
//   ṗ = R(Θ) v,  Θ̇ = J(Θ) ω,  ν̇ = M⁻¹ (T f − D_L ν − g(Θ)),  M = M_RB + M_A (diagonal).
// No Coriolis and no quadratic damping: the thesis's model, so that results compare.
#include "auv_docking/model/types.h"
#include "auv_docking/model/vehicle_params.h"

namespace auv_docking {

/** Restoring wrench g(Θ) of (2.7), written for this package's z-up world (SPEC §2):
 *  g = −[f_g + f_b; r_g × f_g + r_b × f_b] with f_g = Rᵀ(0,0,−W), f_b = Rᵀ(0,0,B) in the body frame. */
Vec6 restoringWrench(const VehicleParams& params, const Vec3& rpy);

class MpcModel {
 public:
  explicit MpcModel(const VehicleParams& params);

  /** ẋ = f(x, u). */
  Vec12 f(const Vec12& x, const Vec8& u) const;

  /** A = ∂f/∂x and B = ∂f/∂u (either pointer may be null). Analytic, no AD. */
  void jacobians(const Vec12& x, const Vec8& u, Mat12* A, Mat12x8* B) const;

  /** Second derivatives contracted with a multiplier λ ∈ R¹²: Hxx = Σ_k λ_k ∂²f_k/∂x²
   *  (symmetric 12×12). f is linear in u, so ∂²f/∂x∂u = ∂²f/∂u² = 0. */
  void hessianContracted(const Vec12& x, const Vec8& u, const Vec12& lambda, Mat12* Hxx) const;

  const VehicleParams& params() const { return params_; }

 private:
  VehicleParams params_;
  Vec6 m_inv_;  ///< diagonal of M⁻¹
};

/** Explicit discretisation of the MPC model over one step dt (SPEC §6, (4.4)). */
enum class Integrator { kEuler, kRk4 };

class DiscreteModel {
 public:
  DiscreteModel(const MpcModel& model, double dt, Integrator method);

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
