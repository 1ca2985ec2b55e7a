#pragma once
// Rotations, Euler-rate kinematics and pose composition (docs/model.md#conventions, thesis (2.3),
// (2.4), (2.11)).
#include "auv_docking/model/types.h"

namespace auv_docking {

/** Body→world rotation R = Rz(ψ)·Ry(θ)·Rx(φ) for Θ = (φ, θ, ψ). (The thesis's printed (2.3) is
 *  its transpose; docs/decisions.md#conventions decides.) */
Mat3 rotation(const Vec3& rpy);

/** Partial derivatives ∂R/∂φ, ∂R/∂θ, ∂R/∂ψ. */
void rotationDerivatives(const Vec3& rpy, Mat3 dR[3]);

/** Second derivatives ∂²R/∂Θ_a∂Θ_b, d2R[a][b] (symmetric in a, b). */
void rotationSecondDerivatives(const Vec3& rpy, Mat3 d2R[3][3]);

/** Euler angles (φ, θ, ψ) of a rotation matrix, ψ and φ in (−π, π], θ in [−π/2, π/2]. */
Vec3 eulerFromRotation(const Mat3& R);

/** Θ̇ = J(Θ) ω (2.11). Near θ = ±π/2 cos θ is clamped away from zero (|cos θ| ≥ 1e-6) so nothing
 *  divides by zero; the singularity itself is a property of Euler angles, not a crash. */
Mat3 eulerRateMatrix(const Vec3& rpy);

/** Wrap an angle to (−π, π]. */
double wrapAngle(double a);

/** The angle a + 2πk nearest to `ref` (used to unwrap reference yaws next to the AUV's yaw so that
 *  an error never shows a 2π jump, docs/model.md#docked-pose). */
double unwrapNear(double a, double ref);

/** A pose η = (p, Θ): position of a frame's origin and its ZYX Euler angles in a parent frame. */
struct Pose {
  Vec3 p = Vec3::Zero();
  Vec3 rpy = Vec3::Zero();

  Pose() = default;
  Pose(const Vec3& p_in, const Vec3& rpy_in) : p(p_in), rpy(rpy_in) {}
  static Pose fromVec6(const Vec6& eta) { return Pose(eta.head<3>(), eta.tail<3>()); }
  Vec6 toVec6() const;
  Mat3 R() const { return rotation(rpy); }
};

/** η_b^a ⊗ η_c^b = η_c^a: p_c^a = p_b^a + R_b^a p_c^b, R_c^a = R_b^a R_c^b (2.4, printed with a
 *  typo in the thesis: it is R(Θ_b^a), not R(Θ_c^b), that rotates p_c^b). */
Pose compose(const Pose& a_b, const Pose& b_c);

/** (η_b^a)⁻¹ = η_a^b: p = −Rᵀ p_b^a, R = Rᵀ. */
Pose inverse(const Pose& a_b);

/** Angle of the rotation R_aᵀ R_b [rad], in [0, π]: an attitude error free of 2π wraps. */
double rotationAngleBetween(const Mat3& Ra, const Mat3& Rb);

}  // namespace auv_docking
