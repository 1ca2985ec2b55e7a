#pragma once
// The full 6-DOF Fossen model used by the simulator (SPEC §3, thesis (2.5); Fossen 2011 ch. 6-8):
//   M ν̇_r + C_RB(ν_r) ν_r + C_A(ν_r) ν_r + D_L ν_r + D_Q|ν_r| ν_r + g(Θ) = τ + τ_dist,
//   ν_r = ν − ν_c,  M = M_RB + M_A,
// with a current that is constant and irrotational in the world frame, v_c^body = Rᵀ v_c^world,
// so ν̇ = ν̇_r + [−ω × v_c^body; 0] (Fossen 2011, Property 8.1 with the velocity-independent
// C_RB parametrisation).
#include "auv_docking/model/types.h"
#include "auv_docking/model/vehicle_params.h"

namespace auv_docking {

/** M = M_RB + M_A about the body origin with the COG at r_g (Fossen 2011 eq. 3.44, parallel
 *  axes eq. 3.37): M_RB = [m I, −m S(r_g); m S(r_g), I_g − m S(r_g)²], M_A diagonal. */
Mat6 fossenMassMatrix(const VehicleParams& params);

/** The Coriolis-centripetal wrench c(ν) = C_RB(ν) ν + C_A(ν) ν (Fossen 2011 eq. 3.60, the
 *  linear-velocity-independent C_RB, and eq. 6.54 for diagonal M_A), as cross products:
 *    [m ω×v + m ω×(ω×r_g) + ω×(A₁v);  m r_g×(ω×v) + ω×(I_b ω) + v×(A₁v) + ω×(A₂ω)],
 *  with I_b = I_g − m S(r_g)², A₁ = diag(added mass, surge..heave), A₂ = diag(roll..yaw).
 *  It is a homogeneous quadratic in ν. */
Vec6 coriolisWrench(const VehicleParams& params, const Vec6& nu);

/** ∂c/∂ν (6×6), linear in ν. */
Mat6 coriolisJacobian(const VehicleParams& params, const Vec6& nu);

/** Σ_k μ_k ∂²c_k/∂ν² (symmetric 6×6, independent of ν because c is quadratic). */
Mat6 coriolisHessianContracted(const VehicleParams& params, const Vec6& mu);

class FossenModel {
 public:
  explicit FossenModel(const VehicleParams& params);

  /** Rigid-body Coriolis-centripetal matrix C_RB(ν) (Fossen 2011 eq. 6.43, linear-velocity
   *  independent form, body origin at the COG when r_g = 0; the general r_g form otherwise). */
  Mat6 coriolisRigidBody(const Vec6& nu) const;
  /** Added-mass Coriolis matrix C_A(ν) for diagonal M_A (Fossen 2011 eq. 6.54). Skew-symmetric. */
  Mat6 coriolisAddedMass(const Vec6& nu) const;
  /** Damping wrench (D_L + D_Q |ν|) ν. */
  Vec6 dampingWrench(const Vec6& nu) const;
  /** Full 6×6 rigid-body mass matrix M_RB (with the r_g coupling terms) plus diagonal M_A. */
  const Mat6& massMatrix() const { return M_; }

  /** ν̇ for state x, applied body wrench tau (thrusters + disturbances, body frame) and a world-frame
   *  current velocity. */
  Vec6 acceleration(const Vec12& x, const Vec6& tau_body, const Vec3& current_world) const;

  /** ẋ = [R v; J ω; ν̇]. */
  Vec12 stateDerivative(const Vec12& x, const Vec6& tau_body, const Vec3& current_world) const;

  const VehicleParams& params() const { return params_; }

 private:
  VehicleParams params_;
  Mat6 M_;
  Mat6 M_inv_;
};

}  // namespace auv_docking
