#include "auv_docking/model/mpc_model.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "auv_docking/model/kinematics.h"

namespace auv_docking {

namespace {

// g(Θ) of (2.7) with the rotation (or one of its derivatives) passed in, so that the same code
// gives g, ∂g/∂Θ_a (pass ∂R/∂Θ_a) and ∂²g/∂Θ_a∂Θ_b (pass ∂²R/∂Θ_a∂Θ_b): g is linear in R.
//   f_g = Rᵀ (0, 0, −W), f_b = Rᵀ (0, 0, B)   (z-up world, SPEC §2),
//   g = −[f_g + f_b; r_g × f_g + r_b × f_b].
Vec6 restoringFromRotation(const VehicleParams& params, const Mat3& R_world_body) {
  const Vec3 f_g_body = R_world_body.transpose() * Vec3(0.0, 0.0, -params.weight);
  const Vec3 f_b_body = R_world_body.transpose() * Vec3(0.0, 0.0, params.buoyancy);
  Vec6 g;
  g.head<3>() = -(f_g_body + f_b_body);
  g.tail<3>() = -(params.r_g.cross(f_g_body) + params.r_b.cross(f_b_body));
  return g;
}

// Clamped cos θ, the same clamp as eulerRateMatrix() so f and its derivatives agree.
double clampedCos(double theta) {
  double ct = std::cos(theta);
  if (std::abs(ct) < 1e-6) ct = std::copysign(1e-6, ct == 0.0 ? 1.0 : ct);
  return ct;
}

// ∂J/∂φ and ∂J/∂θ of (2.11) (J does not depend on ψ).
void eulerRateDerivatives(const Vec3& rpy, Mat3 dJ[2]) {
  const double cf = std::cos(rpy(0)), sf = std::sin(rpy(0));
  const double ct = clampedCos(rpy(1)), st = std::sin(rpy(1));
  const double tt = st / ct, sec = 1.0 / ct, sec2 = sec * sec;
  dJ[0] << 0.0, cf * tt, -sf * tt,  //
      0.0, -sf, -cf,                //
      0.0, cf * sec, -sf * sec;
  dJ[1] << 0.0, sf * sec2, cf * sec2,  //
      0.0, 0.0, 0.0,                   //
      0.0, sf * tt * sec, cf * tt * sec;
}

// ∂²J/∂Θ_a∂Θ_b for a, b ∈ {φ, θ}: d2J[0] = φφ, d2J[1] = φθ, d2J[2] = θθ.
void eulerRateSecondDerivatives(const Vec3& rpy, Mat3 d2J[3]) {
  const double cf = std::cos(rpy(0)), sf = std::sin(rpy(0));
  const double ct = clampedCos(rpy(1)), st = std::sin(rpy(1));
  const double tt = st / ct, sec = 1.0 / ct, sec2 = sec * sec;
  // d/dθ sec²θ = 2 sec²θ tanθ;  d/dθ (tanθ secθ) = secθ (sec²θ + tan²θ).
  const double a = 2.0 * sec2 * tt, b = sec * (sec2 + tt * tt);
  d2J[0] << 0.0, -sf * tt, -cf * tt,  //
      0.0, -cf, sf,                   //
      0.0, -sf * sec, -cf * sec;
  d2J[1] << 0.0, cf * sec2, -sf * sec2,  //
      0.0, 0.0, 0.0,                     //
      0.0, cf * tt * sec, -sf * tt * sec;
  d2J[2] << 0.0, sf * a, cf * a,  //
      0.0, 0.0, 0.0,              //
      0.0, sf * b, cf * b;
}

}  // namespace

Vec6 restoringWrench(const VehicleParams& params, const Vec3& rpy) {
  return restoringFromRotation(params, rotation(rpy));
}

MpcModel::MpcModel(const VehicleParams& params) : params_(params) {
  const Vec6 m = params_.totalMassDiagonal();
  for (int i = 0; i < 6; ++i) {
    if (!(m(i) > 0.0) || !std::isfinite(m(i)))
      throw std::invalid_argument("MpcModel: total mass diagonal entry " + std::to_string(i) +
                                  " must be positive and finite, got " + std::to_string(m(i)));
  }
  m_inv_ = m.cwiseInverse();
}

// (4.2): ṗ = R(Θ) v, Θ̇ = J(Θ) ω, ν̇ = M⁻¹ (T f − D_L ν − g(Θ)).
Vec12 MpcModel::f(const Vec12& x, const Vec8& u) const {
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  const Vec6 nu = x.segment<6>(idx::kLin);
  Vec12 dx;
  dx.segment<3>(idx::kPos) = rotation(rpy) * x.segment<3>(idx::kLin);
  dx.segment<3>(idx::kAtt) = eulerRateMatrix(rpy) * x.segment<3>(idx::kAng);
  const Vec6 tau = params_.tcm * u - params_.linear_damping.cwiseProduct(nu) -
                   restoringWrench(params_, rpy);
  dx.segment<6>(idx::kLin) = m_inv_.cwiseProduct(tau);
  return dx;
}

void MpcModel::jacobians(const Vec12& x, const Vec8& /*u*/, Mat12* A, Mat12x8* B) const {
  if (A) {
    const Vec3 rpy = x.segment<3>(idx::kAtt);
    const Vec3 v_body = x.segment<3>(idx::kLin);
    const Vec3 w_body = x.segment<3>(idx::kAng);
    Mat3 dR[3];
    rotationDerivatives(rpy, dR);
    Mat3 dJ[2];
    eulerRateDerivatives(rpy, dJ);
    A->setZero();
    for (int a = 0; a < 3; ++a) {
      // ∂(R v)/∂Θ_a = (∂R/∂Θ_a) v
      A->block<3, 1>(idx::kPos, idx::kAtt + a) = dR[a] * v_body;
      // ∂ν̇/∂Θ_a = −M⁻¹ ∂g/∂Θ_a
      A->block<6, 1>(idx::kLin, idx::kAtt + a) =
          -m_inv_.cwiseProduct(restoringFromRotation(params_, dR[a]));
    }
    for (int a = 0; a < 2; ++a) A->block<3, 1>(idx::kAtt, idx::kAtt + a) = dJ[a] * w_body;
    A->block<3, 3>(idx::kPos, idx::kLin) = rotation(rpy);
    A->block<3, 3>(idx::kAtt, idx::kAng) = eulerRateMatrix(rpy);
    for (int i = 0; i < 6; ++i)
      (*A)(idx::kLin + i, idx::kLin + i) = -m_inv_(i) * params_.linear_damping(i);
  }
  if (B) {
    B->setZero();
    B->block<6, 8>(idx::kLin, 0) = m_inv_.asDiagonal() * params_.tcm;
  }
}

void MpcModel::hessianContracted(const Vec12& x, const Vec8& /*u*/, const Vec12& lambda,
                                 Mat12* Hxx) const {
  if (!Hxx) return;
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  const Vec3 v_body = x.segment<3>(idx::kLin);
  const Vec3 w_body = x.segment<3>(idx::kAng);
  const Vec3 l_pos = lambda.segment<3>(idx::kPos);
  const Vec3 l_att = lambda.segment<3>(idx::kAtt);
  // Multiplier of the velocity rows scaled by −M⁻¹: λ_νᵀ ν̇ = −(M⁻¹λ_ν)ᵀ g(Θ) + (terms linear in x).
  const Vec6 l_nu = -m_inv_.cwiseProduct(lambda.segment<6>(idx::kLin));

  Mat3 dR[3];
  rotationDerivatives(rpy, dR);
  Mat3 d2R[3][3];
  rotationSecondDerivatives(rpy, d2R);
  Mat3 dJ[2];
  eulerRateDerivatives(rpy, dJ);
  Mat3 d2J[3];
  eulerRateSecondDerivatives(rpy, d2J);

  Hxx->setZero();
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b) {
      double h = l_pos.dot(d2R[a][b] * v_body) +
                 l_nu.dot(restoringFromRotation(params_, d2R[a][b]));
      if (a < 2 && b < 2) h += l_att.dot(d2J[a + b] * w_body);
      (*Hxx)(idx::kAtt + a, idx::kAtt + b) = h;
      (*Hxx)(idx::kAtt + b, idx::kAtt + a) = h;
    }
    // ∂²(λ_pᵀ R v)/∂Θ_a∂v = (∂R/∂Θ_a)ᵀ λ_p
    const Vec3 hv = dR[a].transpose() * l_pos;
    Hxx->block<1, 3>(idx::kAtt + a, idx::kLin) = hv.transpose();
    Hxx->block<3, 1>(idx::kLin, idx::kAtt + a) = hv;
  }
  for (int a = 0; a < 2; ++a) {
    // ∂²(λ_Θᵀ J ω)/∂Θ_a∂ω = (∂J/∂Θ_a)ᵀ λ_Θ
    const Vec3 hw = dJ[a].transpose() * l_att;
    Hxx->block<1, 3>(idx::kAtt + a, idx::kAng) = hw.transpose();
    Hxx->block<3, 1>(idx::kAng, idx::kAtt + a) = hw;
  }
}

DiscreteModel::DiscreteModel(const MpcModel& model, double dt, Integrator method)
    : model_(model), dt_(dt), method_(method) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("DiscreteModel: dt must be positive and finite, got " +
                                std::to_string(dt));
}

// (4.4): x⁺ = x + dt f(x, u), or the classic four-stage Runge-Kutta step.
Vec12 DiscreteModel::step(const Vec12& x, const Vec8& u) const {
  if (method_ == Integrator::kEuler) return x + dt_ * model_.f(x, u);
  const Vec12 k1 = model_.f(x, u);
  const Vec12 k2 = model_.f(x + 0.5 * dt_ * k1, u);
  const Vec12 k3 = model_.f(x + 0.5 * dt_ * k2, u);
  const Vec12 k4 = model_.f(x + dt_ * k3, u);
  return x + (dt_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

namespace {

// Stage data of one RK4 step: s_j, A_j = ∂f/∂x(s_j), and dS_j = ∂s_j/∂(x, u) (12×20).
struct Rk4Stages {
  Vec12 s[4];
  Mat12 A[4];
  Eigen::Matrix<double, 12, 20> dS[4];
  Eigen::Matrix<double, 12, 20> dK[4];  ///< ∂k_j/∂(x, u) = [A_j B] [dS_j; 0 I]
};

// dK = A dS for the block structure of MpcModel::jacobians (4.2): the p rows depend on Θ, v; the
// Θ rows on Θ, ω; the ν rows on Θ and (diagonally) on ν. Small lazy products: Eigen would send a
// dense 12×12 · 12×20 product through its GEMM path, which costs more than the flops.
void applyStateJacobian(const Mat12& A, const Eigen::Matrix<double, 12, 20>& dS,
                        Eigen::Matrix<double, 12, 20>* dK) {
  const auto S_att = dS.middleRows<3>(idx::kAtt);
  dK->middleRows<3>(idx::kPos) =
      A.block<3, 3>(idx::kPos, idx::kAtt).lazyProduct(S_att) +
      A.block<3, 3>(idx::kPos, idx::kLin).lazyProduct(dS.middleRows<3>(idx::kLin));
  dK->middleRows<3>(idx::kAtt) =
      A.block<3, 3>(idx::kAtt, idx::kAtt).lazyProduct(S_att) +
      A.block<3, 3>(idx::kAtt, idx::kAng).lazyProduct(dS.middleRows<3>(idx::kAng));
  dK->middleRows<6>(idx::kLin) =
      A.block<6, 3>(idx::kLin, idx::kAtt).lazyProduct(S_att) +
      A.block<6, 6>(idx::kLin, idx::kLin).diagonal().asDiagonal() * dS.middleRows<6>(idx::kLin);
}

void computeStages(const MpcModel& model, double dt, const Vec12& x, const Vec8& u,
                   Rk4Stages* st) {
  Mat12x8 B;  // ∂f/∂u is constant (f linear in u)
  model.jacobians(x, u, nullptr, &B);
  const double c[4] = {0.0, 0.5 * dt, 0.5 * dt, dt};
  Vec12 k_prev = Vec12::Zero();
  for (int j = 0; j < 4; ++j) {
    st->s[j] = x + c[j] * k_prev;
    if (j == 0) {
      st->dS[j].setZero();
      st->dS[j].leftCols<12>().setIdentity();
    } else {
      st->dS[j] = c[j] * st->dK[j - 1];
      st->dS[j].leftCols<12>() += Mat12::Identity();
    }
    model.jacobians(st->s[j], u, &st->A[j], nullptr);
    applyStateJacobian(st->A[j], st->dS[j], &st->dK[j]);
    st->dK[j].rightCols<8>() += B;
    k_prev = model.f(st->s[j], u);
  }
}

}  // namespace

void DiscreteModel::jacobians(const Vec12& x, const Vec8& u, Mat12* Ax, Mat12x8* Bu) const {
  if (!Ax && !Bu) return;
  if (method_ == Integrator::kEuler) {
    Mat12 A;
    Mat12x8 B;
    model_.jacobians(x, u, &A, &B);
    if (Ax) *Ax = Mat12::Identity() + dt_ * A;
    if (Bu) *Bu = dt_ * B;
    return;
  }
  Rk4Stages st;
  computeStages(model_, dt_, x, u, &st);
  const Eigen::Matrix<double, 12, 20> dK =
      st.dK[0] + 2.0 * st.dK[1] + 2.0 * st.dK[2] + st.dK[3];
  if (Ax) *Ax = Mat12::Identity() + (dt_ / 6.0) * dK.leftCols<12>();
  if (Bu) *Bu = (dt_ / 6.0) * dK.rightCols<8>();
}

void DiscreteModel::hessianContracted(const Vec12& x, const Vec8& u, const Vec12& lambda,
                                      Mat12* Hxx, Mat12x8* Hxu,
                                      Eigen::Matrix<double, 8, 8>* Huu) const {
  if (method_ == Integrator::kEuler) {
    if (Hxx) {
      model_.hessianContracted(x, u, lambda, Hxx);
      *Hxx *= dt_;
    }
    if (Hxu) Hxu->setZero();
    if (Huu) Huu->setZero();
    return;
  }
  // Second-order adjoint of λᵀΦ through the stages k_j = f(s_j, u):
  //   λᵀΦ = λᵀx + (dt/6) λᵀ(k1 + 2k2 + 2k3 + k4), s_{j+1} = x + c_{j+1} k_j.
  // Backward pass: k̄_4 = (dt/6)λ, k̄_j = w_j (dt/6) λ + c_{j+1} A_{j+1}ᵀ k̄_{j+1}.
  // Then H = Σ_j dS_jᵀ ∇²_ss(k̄_jᵀ f)(s_j, u) dS_j (f is linear in u, so only the ss block of its
  // Hessian is nonzero; dS_j = ∂s_j/∂(x,u) carries the x-u coupling).
  Rk4Stages st;
  computeStages(model_, dt_, x, u, &st);
  const double w[4] = {1.0, 2.0, 2.0, 1.0};
  const double c[4] = {0.0, 0.5 * dt_, 0.5 * dt_, dt_};
  Vec12 kbar[4];
  kbar[3] = (dt_ / 6.0) * lambda;
  for (int j = 2; j >= 0; --j)
    kbar[j] = w[j] * (dt_ / 6.0) * lambda + c[j + 1] * (st.A[j + 1].transpose() * kbar[j + 1]);
  // The model Hessian has no position rows/columns and no v–v, v–ω, ω–ω blocks (see
  // MpcModel::hessianContracted), so dSᵀ Hs dS = Sθᵀ Hθθ Sθ + Sθᵀ G + Gᵀ Sθ with
  // G = Hθv Sv + Hθω Sω: a tenth of the flops of the dense triple product.
  Eigen::Matrix<double, 20, 20> H = Eigen::Matrix<double, 20, 20>::Zero();
  for (int j = 0; j < 4; ++j) {
    Mat12 Hs;
    model_.hessianContracted(st.s[j], u, kbar[j], &Hs);
    const auto S_att = st.dS[j].middleRows<3>(idx::kAtt);
    const Eigen::Matrix<double, 3, 20> G =
        (0.5 * Hs.block<3, 3>(idx::kAtt, idx::kAtt)).lazyProduct(S_att) +
        Hs.block<3, 3>(idx::kAtt, idx::kLin).lazyProduct(st.dS[j].middleRows<3>(idx::kLin)) +
        Hs.block<3, 3>(idx::kAtt, idx::kAng).lazyProduct(st.dS[j].middleRows<3>(idx::kAng));
    const Eigen::Matrix<double, 20, 20> P = S_att.transpose().lazyProduct(G);
    H += P + P.transpose();
  }
  if (Hxx) *Hxx = 0.5 * (H.topLeftCorner<12, 12>() + H.topLeftCorner<12, 12>().transpose());
  if (Hxu) *Hxu = 0.5 * (H.topRightCorner<12, 8>() + H.bottomLeftCorner<8, 12>().transpose());
  if (Huu) *Huu = 0.5 * (H.bottomRightCorner<8, 8>() + H.bottomRightCorner<8, 8>().transpose());
}

}  // namespace auv_docking
