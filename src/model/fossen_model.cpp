#include "auv_docking/model/fossen_model.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "auv_docking/model/kinematics.h"
#include "auv_docking/model/mpc_model.h"

namespace auv_docking {

namespace {

Mat3 skew(const Vec3& a) {
  Mat3 S;
  S << 0.0, -a(2), a(1), a(2), 0.0, -a(0), -a(1), a(0), 0.0;
  return S;
}

void requirePositive(const char* what, int i, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw std::invalid_argument(std::string("FossenModel: ") + what + "[" + std::to_string(i) +
                                "] must be positive and finite, got " + std::to_string(value));
}

void requireNonNegative(const char* what, int i, double value) {
  if (!(value >= 0.0) || !std::isfinite(value))
    throw std::invalid_argument(std::string("FossenModel: ") + what + "[" + std::to_string(i) +
                                "] must be non-negative and finite, got " +
                                std::to_string(value));
}

}  // namespace

Mat6 fossenMassMatrix(const VehicleParams& params) {
  const double m = params.mass;
  const Mat3 S_rg = skew(params.r_g);
  const Mat3 I_b = Mat3(params.inertia.asDiagonal()) - m * S_rg * S_rg;
  Mat6 M = Mat6::Zero();
  M.topLeftCorner<3, 3>() = m * Mat3::Identity();
  M.topRightCorner<3, 3>() = -m * S_rg;
  M.bottomLeftCorner<3, 3>() = m * S_rg;
  M.bottomRightCorner<3, 3>() = I_b;
  M += Mat6(params.added_mass.asDiagonal());  // M = M_RB + M_A (2.5)
  return M;
}

namespace {

Mat3 bodyInertia(const VehicleParams& params) {
  const Mat3 S_rg = skew(params.r_g);
  return Mat3(params.inertia.asDiagonal()) - params.mass * S_rg * S_rg;
}

}  // namespace

Vec6 coriolisWrench(const VehicleParams& params, const Vec6& nu) {
  const double m = params.mass;
  const Vec3& r_g = params.r_g;
  const Vec3 v = nu.head<3>();
  const Vec3 w = nu.tail<3>();
  const Vec3 I_b_w = bodyInertia(params) * w;
  const Vec3 a1v = params.added_mass.head<3>().cwiseProduct(v);
  const Vec3 a2w = params.added_mass.tail<3>().cwiseProduct(w);
  const Vec3 w_x_v = w.cross(v);
  Vec6 c;
  c.head<3>() = m * w_x_v + m * w.cross(w.cross(r_g)) + w.cross(a1v);
  c.tail<3>() = m * r_g.cross(w_x_v) + w.cross(I_b_w) + v.cross(a1v) + w.cross(a2w);
  return c;
}

// Term by term, with a×b = S(a) b = −S(b) a:
//   ∂(ω×v)/∂v = S(ω), ∂(ω×v)/∂ω = −S(v);
//   ∂(ω×(ω×r))/∂ω = (ωᵀr) I + ω rᵀ − 2 r ωᵀ   (ω×(ω×r) = ω (ωᵀr) − r (ωᵀω));
//   ∂(a×(K a))/∂a = S(a) K − S(K a) for a constant matrix K.
Mat6 coriolisJacobian(const VehicleParams& params, const Vec6& nu) {
  const double m = params.mass;
  const Vec3& r = params.r_g;
  const Vec3 v = nu.head<3>();
  const Vec3 w = nu.tail<3>();
  const Mat3 I_b = bodyInertia(params);
  const Mat3 A1 = params.added_mass.head<3>().asDiagonal();
  const Mat3 A2 = params.added_mass.tail<3>().asDiagonal();
  const Mat3 S_w = skew(w), S_v = skew(v), S_r = skew(r);
  const Mat3 d_wwr = w.dot(r) * Mat3::Identity() + w * r.transpose() - 2.0 * r * w.transpose();
  Mat6 J;
  J.topLeftCorner<3, 3>() = m * S_w + S_w * A1;
  J.topRightCorner<3, 3>() = -m * S_v + m * d_wwr - skew(A1 * v);
  J.bottomLeftCorner<3, 3>() = m * S_r * S_w + S_v * A1 - skew(A1 * v);
  J.bottomRightCorner<3, 3>() =
      -m * S_r * S_v + S_w * I_b - skew(I_b * w) + S_w * A2 - skew(A2 * w);
  return J;
}

// c is a homogeneous quadratic, so ∂c/∂ν = J(ν) is linear in ν and the contracted Hessian's
// column j is J(e_j)ᵀ μ, exactly.
Mat6 coriolisHessianContracted(const VehicleParams& params, const Vec6& mu) {
  Mat6 H;
  for (int j = 0; j < 6; ++j) H.col(j) = coriolisJacobian(params, Vec6::Unit(j)).transpose() * mu;
  return 0.5 * (H + H.transpose());
}

FossenModel::FossenModel(const VehicleParams& params) : params_(params) {
  requirePositive("mass", 0, params_.mass);
  for (int i = 0; i < 3; ++i) requirePositive("inertia", i, params_.inertia(i));
  for (int i = 0; i < 6; ++i) {
    requireNonNegative("added_mass", i, params_.added_mass(i));
    requireNonNegative("linear_damping", i, params_.linear_damping(i));
    requireNonNegative("quadratic_damping", i, params_.quadratic_damping(i));
  }
  M_ = fossenMassMatrix(params_);
  Eigen::LDLT<Mat6> ldlt(M_);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || ldlt.vectorD().minCoeff() <= 0.0)
    throw std::invalid_argument("FossenModel: mass matrix M_RB + M_A is not positive definite");
  M_inv_ = ldlt.solve(Mat6::Identity());
  M_inv_ = 0.5 * (M_inv_ + M_inv_.transpose());
}

// Fossen 2011 eq. 3.60 (the linear-velocity-independent parametrisation, which makes
// Property 8.1 hold for an irrotational constant current):
//   C_RB = [m S(ω), −m S(ω) S(r_g); m S(r_g) S(ω), −S(I_b ω)].
Mat6 FossenModel::coriolisRigidBody(const Vec6& nu) const {
  const double m = params_.mass;
  const Vec3 w = nu.tail<3>();
  const Mat3 S_w = skew(w);
  const Mat3 S_rg = skew(params_.r_g);
  const Mat3 I_b = Mat3(params_.inertia.asDiagonal()) - m * S_rg * S_rg;
  Mat6 C;
  C.topLeftCorner<3, 3>() = m * S_w;
  C.topRightCorner<3, 3>() = -m * S_w * S_rg;
  C.bottomLeftCorner<3, 3>() = m * S_rg * S_w;
  C.bottomRightCorner<3, 3>() = -skew(I_b * w);
  return C;
}

// Fossen 2011 eq. 6.54 for diagonal M_A = diag(A1, A2) (added masses taken positive):
//   C_A = [0, −S(A1 v); −S(A1 v), −S(A2 ω)].
Mat6 FossenModel::coriolisAddedMass(const Vec6& nu) const {
  const Vec3 a1v = params_.added_mass.head<3>().cwiseProduct(nu.head<3>());
  const Vec3 a2w = params_.added_mass.tail<3>().cwiseProduct(nu.tail<3>());
  Mat6 C;
  C.topLeftCorner<3, 3>().setZero();
  C.topRightCorner<3, 3>() = -skew(a1v);
  C.bottomLeftCorner<3, 3>() = -skew(a1v);
  C.bottomRightCorner<3, 3>() = -skew(a2w);
  return C;
}

// (D_L + D_Q |ν|) ν, both diagonal and positive (SPEC §3 decision).
Vec6 FossenModel::dampingWrench(const Vec6& nu) const {
  return (params_.linear_damping + params_.quadratic_damping.cwiseProduct(nu.cwiseAbs()))
      .cwiseProduct(nu);
}

// (2.5) in the relative velocity ν_r = ν − ν_c, ν_c = [Rᵀ v_c^world; 0]:
//   M ν̇_r = τ − C_RB(ν_r) ν_r − C_A(ν_r) ν_r − (D_L + D_Q|ν_r|) ν_r − g(Θ),
//   ν̇ = ν̇_r + [−ω × v_c^body; 0]  (d/dt Rᵀ v_c^world = −S(ω) Rᵀ v_c^world).
// The Coriolis products are coriolisWrench() (cross products, the same as the matrices above).
Vec6 FossenModel::acceleration(const Vec12& x, const Vec6& tau_body,
                               const Vec3& current_world) const {
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  const Mat3 R_world_body = rotation(rpy);
  const Vec3 vc_body = R_world_body.transpose() * current_world;
  const Vec3 w = x.segment<3>(idx::kAng);
  const Vec3 vr = x.segment<3>(idx::kLin) - vc_body;
  Vec6 nu_r;
  nu_r << vr, w;

  const Vec6 coriolis = coriolisWrench(params_, nu_r);
  const Vec6 rhs = tau_body - coriolis - dampingWrench(nu_r) -
                   restoringWrench(params_, rpy);
  Vec6 nu_dot = M_inv_ * rhs;
  nu_dot.head<3>() -= w.cross(vc_body);
  return nu_dot;
}

Vec12 FossenModel::stateDerivative(const Vec12& x, const Vec6& tau_body,
                                   const Vec3& current_world) const {
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  Vec12 dx;
  dx.segment<3>(idx::kPos) = rotation(rpy) * x.segment<3>(idx::kLin);
  dx.segment<3>(idx::kAtt) = eulerRateMatrix(rpy) * x.segment<3>(idx::kAng);
  dx.segment<6>(idx::kLin) = acceleration(x, tau_body, current_world);
  return dx;
}

}  // namespace auv_docking
