#include "auv_docking/model/mpc_model.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "auv_docking/model/fossen_model.h"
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

const char* toString(ModelKind kind) {
  switch (kind) {
    case ModelKind::kFossen:
      return "fossen";
    case ModelKind::kThesis:
      return "thesis";
  }
  return "unknown";
}

namespace {

// ψ(ν) = ν √(ν² + δ²) and its first two derivatives:
//   ψ' = (2ν² + δ²)/s,  ψ'' = ν (2ν² + 3δ²)/s³,  s = √(ν² + δ²).
struct Smoothed {
  double psi, d1, d2;
};
Smoothed smoothedSquare(double v, double delta) {
  const double s2 = v * v + delta * delta;
  const double s = std::sqrt(s2);
  return {v * s, (2.0 * v * v + delta * delta) / s, v * (2.0 * v * v + 3.0 * delta * delta) / (s2 * s)};
}

}  // namespace

MpcModel::MpcModel(const VehicleParams& params, const MpcModelOptions& options)
    : params_(params), options_(options) {
  if (options_.kind == ModelKind::kThesis) {
    const Vec6 m = params_.totalMassDiagonal();
    for (int i = 0; i < 6; ++i) {
      if (!(m(i) > 0.0) || !std::isfinite(m(i)))
        throw std::invalid_argument("MpcModel: total mass diagonal entry " + std::to_string(i) +
                                    " must be positive and finite, got " + std::to_string(m(i)));
    }
    m_inv_ = m.cwiseInverse();
    M_ = Mat6(m.asDiagonal());
    M_inv_ = Mat6(m_inv_.asDiagonal());
  } else {
    if (!(options_.damping_smoothing > 0.0) || !std::isfinite(options_.damping_smoothing))
      throw std::invalid_argument("MpcModel: damping_smoothing must be positive and finite, got " +
                                  std::to_string(options_.damping_smoothing));
    M_ = fossenMassMatrix(params_);
    Eigen::LDLT<Mat6> ldlt(M_);
    if (!M_.allFinite() || ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
        ldlt.vectorD().minCoeff() <= 0.0)
      throw std::invalid_argument("MpcModel: the mass matrix M_RB + M_A must be positive definite");
    M_inv_ = ldlt.solve(Mat6::Identity());
    M_inv_ = 0.5 * (M_inv_ + M_inv_.transpose());
    m_inv_ = M_inv_.diagonal();
  }
  minv_tcm_ = M_inv_ * params_.tcm;
}

void MpcModel::setWrenchOffset(const Vec6& tau_hat_body) {
  if (!tau_hat_body.allFinite())
    throw std::invalid_argument("MpcModel::setWrenchOffset: the wrench must be finite");
  if (options_.kind == ModelKind::kThesis && !tau_hat_body.isZero(0.0))
    throw std::invalid_argument("MpcModel::setWrenchOffset: the thesis model (4.2) has no wrench offset");
  tau_hat_ = tau_hat_body;
}

// fossen: ν̇ = M⁻¹ (T f + τ − c(ν) − D_L ν − D_Q ψ(ν) − g(Θ));  thesis (4.2): M⁻¹ (T f + τ − D_L ν − g(Θ)).
Vec6 MpcModel::velocityRate(const Vec12& x, const Vec8& u, const Vec6& tau_extra,
                            Mat6* d_nu) const {
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  const Vec6 nu = x.segment<6>(idx::kLin);
  Vec6 rhs = params_.tcm * u + tau_extra - params_.linear_damping.cwiseProduct(nu) -
             restoringWrench(params_, rpy);
  if (options_.kind == ModelKind::kThesis) {
    if (d_nu) *d_nu = Mat6((-m_inv_.cwiseProduct(params_.linear_damping)).asDiagonal());
    return m_inv_.cwiseProduct(rhs);
  }
  rhs -= coriolisWrench(params_, nu);
  Vec6 dpsi;
  for (int i = 0; i < 6; ++i) {
    const Smoothed q = smoothedSquare(nu(i), options_.damping_smoothing);
    rhs(i) -= params_.quadratic_damping(i) * q.psi;
    dpsi(i) = q.d1;
  }
  if (d_nu) {
    Mat6 dn = coriolisJacobian(params_, nu);
    dn.diagonal() += params_.linear_damping + params_.quadratic_damping.cwiseProduct(dpsi);
    *d_nu = -M_inv_ * dn;
  }
  return M_inv_ * rhs;
}

Vec12 MpcModel::f(const Vec12& x, const Vec8& u) const { return f(x, u, tau_hat_); }

Vec12 MpcModel::f(const Vec12& x, const Vec8& u, const Vec6& tau_extra_body) const {
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  Vec12 dx;
  dx.segment<3>(idx::kPos) = rotation(rpy) * x.segment<3>(idx::kLin);
  dx.segment<3>(idx::kAtt) = eulerRateMatrix(rpy) * x.segment<3>(idx::kAng);
  dx.segment<6>(idx::kLin) = velocityRate(x, u, tau_extra_body, nullptr);
  return dx;
}

void MpcModel::jacobians(const Vec12& x, const Vec8& u, Mat12* A, Mat12x8* B) const {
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
      A->block<6, 1>(idx::kLin, idx::kAtt + a) = -M_inv_ * restoringFromRotation(params_, dR[a]);
    }
    for (int a = 0; a < 2; ++a) A->block<3, 1>(idx::kAtt, idx::kAtt + a) = dJ[a] * w_body;
    A->block<3, 3>(idx::kPos, idx::kLin) = rotation(rpy);
    A->block<3, 3>(idx::kAtt, idx::kAng) = eulerRateMatrix(rpy);
    Mat6 d_nu;
    velocityRate(x, u, tau_hat_, &d_nu);
    A->block<6, 6>(idx::kLin, idx::kLin) = d_nu;
  }
  if (B) {
    B->setZero();
    B->block<6, 8>(idx::kLin, 0) = minv_tcm_;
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
  // λ_νᵀ ν̇ = μᵀ (T f + τ − n(ν) − g(Θ)) with μ = M⁻¹ λ_ν (M symmetric): the velocity rows
  // contribute −μᵀ ∇²g over Θ and −μᵀ ∇²n over ν (n = c(ν) + D_L ν + D_Q ψ(ν)).
  const Vec6 mu = M_inv_ * lambda.segment<6>(idx::kLin);
  const Vec6 l_nu = -mu;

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
  if (options_.kind == ModelKind::kFossen) {
    Mat6 Hnu = -coriolisHessianContracted(params_, mu);
    for (int i = 0; i < 6; ++i) {
      const Smoothed q = smoothedSquare(x(idx::kLin + i), options_.damping_smoothing);
      Hnu(i, i) -= mu(i) * params_.quadratic_damping(i) * q.d2;
    }
    Hxx->block<6, 6>(idx::kLin, idx::kLin) = Hnu;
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

// dK = A dS for the block structure of MpcModel::jacobians: the p rows depend on Θ, v; the
// Θ rows on Θ, ω; the ν rows on Θ and on ν (diagonally for the thesis model, densely for the
// fossen one). Small lazy products: Eigen would send a dense 12×12 · 12×20 product through its
// GEMM path, which costs more than the flops.
void applyStateJacobian(const Mat12& A, const Eigen::Matrix<double, 12, 20>& dS, bool dense_nu,
                        Eigen::Matrix<double, 12, 20>* dK) {
  const auto S_att = dS.middleRows<3>(idx::kAtt);
  dK->middleRows<3>(idx::kPos) =
      A.block<3, 3>(idx::kPos, idx::kAtt).lazyProduct(S_att) +
      A.block<3, 3>(idx::kPos, idx::kLin).lazyProduct(dS.middleRows<3>(idx::kLin));
  dK->middleRows<3>(idx::kAtt) =
      A.block<3, 3>(idx::kAtt, idx::kAtt).lazyProduct(S_att) +
      A.block<3, 3>(idx::kAtt, idx::kAng).lazyProduct(dS.middleRows<3>(idx::kAng));
  if (dense_nu) {
    dK->middleRows<6>(idx::kLin) =
        A.block<6, 3>(idx::kLin, idx::kAtt).lazyProduct(S_att) +
        A.block<6, 6>(idx::kLin, idx::kLin).lazyProduct(dS.middleRows<6>(idx::kLin));
  } else {
    dK->middleRows<6>(idx::kLin) =
        A.block<6, 3>(idx::kLin, idx::kAtt).lazyProduct(S_att) +
        A.block<6, 6>(idx::kLin, idx::kLin).diagonal().asDiagonal() * dS.middleRows<6>(idx::kLin);
  }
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
    applyStateJacobian(st->A[j], st->dS[j], model.kind() == ModelKind::kFossen, &st->dK[j]);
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
  // The model Hessian has no position rows/columns and no Θ–ν coupling beyond Θ–v (from R v)
  // and Θ–ω (from J ω); the thesis model has no ν–ν block, the fossen one a dense one. So
  // dSᵀ Hs dS = Sθᵀ Hθθ Sθ + Sθᵀ G + Gᵀ Sθ (+ Sνᵀ Hνν Sν) with G = Hθv Sv + Hθω Sω: a fraction
  // of the flops of the dense triple product.
  const bool dense_nu = model_.kind() == ModelKind::kFossen;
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
    if (dense_nu) {
      const auto S_nu = st.dS[j].middleRows<6>(idx::kLin);
      const Eigen::Matrix<double, 6, 20> HS = Hs.block<6, 6>(idx::kLin, idx::kLin).lazyProduct(S_nu);
      H += S_nu.transpose().lazyProduct(HS);
    }
  }
  if (Hxx) *Hxx = 0.5 * (H.topLeftCorner<12, 12>() + H.topLeftCorner<12, 12>().transpose());
  if (Hxu) *Hxu = 0.5 * (H.topRightCorner<12, 8>() + H.bottomLeftCorner<8, 12>().transpose());
  if (Huu) *Huu = 0.5 * (H.bottomRightCorner<8, 8>() + H.bottomRightCorner<8, 8>().transpose());
}

}  // namespace auv_docking
