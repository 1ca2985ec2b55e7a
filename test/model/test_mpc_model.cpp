// The MPC prediction model (4.2), its discretisations (4.4) and their analytic derivatives.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <random>
#include <stdexcept>

#include "auv_docking/model/kinematics.h"
#include "auv_docking/model/mpc_model.h"

namespace auv_docking {
namespace {

using Mat20 = Eigen::Matrix<double, 20, 20>;
using Vec20 = Eigen::Matrix<double, 20, 1>;

std::mt19937& rng() {
  static std::mt19937 gen(4242);
  return gen;
}
double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }

// Parameters with W ≠ B and both centres off the origin, so g(Θ) and all its derivatives are live.
VehicleParams randomParams() {
  VehicleParams p;
  p.weight = uniform(100.0, 125.0);
  p.buoyancy = uniform(100.0, 125.0);
  for (int i = 0; i < 3; ++i) {
    p.r_g(i) = uniform(-0.05, 0.05);
    p.r_b(i) = uniform(-0.05, 0.05);
  }
  return p;
}
Vec12 randomState(double max_pitch = 1.3) {
  Vec12 x;
  for (int i = 0; i < 3; ++i) x(i) = uniform(-5, 5);
  x(3) = uniform(-M_PI, M_PI);
  x(4) = uniform(-max_pitch, max_pitch);
  x(5) = uniform(-M_PI, M_PI);
  for (int i = 6; i < 12; ++i) x(i) = uniform(-2, 2);
  return x;
}
Vec8 randomInput() {
  Vec8 u;
  for (int i = 0; i < 8; ++i) u(i) = uniform(-40, 40);
  return u;
}
Vec12 randomMultiplier() {
  Vec12 l;
  for (int i = 0; i < 12; ++i) l(i) = uniform(-1, 1);
  return l;
}

// ‖A − B‖_max relative to the size of A (floor 1, so exact zeros compare absolutely).
template <typename M1, typename M2>
double relativeError(const M1& analytic, const M2& fd) {
  return (analytic - fd).cwiseAbs().maxCoeff() / std::max(1.0, analytic.cwiseAbs().maxCoeff());
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3e", v);
  return buf;
}

constexpr int kSamples = 1000;
constexpr double kFdStep = 1e-6;
constexpr double kTol = 1e-6;

TEST(RestoringWrench, MatchesFossenZDownFormula) {
  // Fossen 2011 eq. 4.6 ((2.7) of the thesis) is written for NED (z down). This package is z-up;
  // the two are related by P = diag(1, −1, −1) on world and body vectors, which maps the Euler
  // angles (φ, θ, ψ) → (φ, −θ, −ψ), the centres r → P r and the wrench → blockdiag(P, P) g.
  const Mat3 P = Vec3(1, -1, -1).asDiagonal();
  for (int n = 0; n < kSamples; ++n) {
    const VehicleParams params = randomParams();
    const Vec3 rpy(uniform(-M_PI, M_PI), uniform(-1.5, 1.5), uniform(-M_PI, M_PI));
    const double W = params.weight, B = params.buoyancy;
    const Vec3 rg = P * params.r_g, rb = P * params.r_b;  // NED body frame
    const double f = rpy(0), t = -rpy(1);
    const double sf = std::sin(f), cf = std::cos(f), st = std::sin(t), ct = std::cos(t);
    Vec6 g_ned;
    g_ned << (W - B) * st, -(W - B) * ct * sf, -(W - B) * ct * cf,
        -(rg(1) * W - rb(1) * B) * ct * cf + (rg(2) * W - rb(2) * B) * ct * sf,
        (rg(2) * W - rb(2) * B) * st + (rg(0) * W - rb(0) * B) * ct * cf,
        -(rg(0) * W - rb(0) * B) * ct * sf - (rg(1) * W - rb(1) * B) * st;
    Vec6 expected;
    expected << P * g_ned.head<3>(), P * g_ned.tail<3>();
    const Vec6 g = restoringWrench(params, rpy);
    EXPECT_LT((g - expected).cwiseAbs().maxCoeff(), 1e-11);
  }
}

TEST(RestoringWrench, UprightHeavyVehicleIsPulledDown) {
  VehicleParams params;
  params.weight = 120.0;
  params.buoyancy = 110.0;
  // g sits on the left of (2.5): a net downward force in z-up shows as g_z = W − B > 0.
  const Vec6 g = restoringWrench(params, Vec3(0.0, 0.0, 1.234));
  EXPECT_NEAR(g(2), 10.0, 1e-12);
  EXPECT_LT(g.head<2>().norm() + g.tail<3>().norm(), 1e-12);
  // Yaw never changes g (gravity is along world z).
  params.r_g = Vec3(0.01, -0.02, -0.03);
  params.r_b = Vec3(-0.01, 0.02, 0.04);
  const Vec6 g1 = restoringWrench(params, Vec3(0.3, -0.2, 0.0));
  const Vec6 g2 = restoringWrench(params, Vec3(0.3, -0.2, 2.5));
  EXPECT_LT((g1 - g2).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(MpcModel, DerivativeIsEquation42) {
  const VehicleParams params = randomParams();
  const MpcModel model(params, thesisModel());
  const Vec6 Minv = params.totalMassDiagonal().cwiseInverse();
  for (int n = 0; n < 100; ++n) {
    const Vec12 x = randomState();
    const Vec8 u = randomInput();
    const Vec12 dx = model.f(x, u);
    const Vec3 rpy = x.segment<3>(3);
    EXPECT_LT((dx.head<3>() - rotation(rpy) * x.segment<3>(6)).norm(), 1e-12);
    EXPECT_LT((dx.segment<3>(3) - eulerRateMatrix(rpy) * x.segment<3>(9)).norm(), 1e-12);
    const Vec6 nu_dot = Minv.cwiseProduct(params.tcm * u -
                                          params.linear_damping.cwiseProduct(x.tail<6>()) -
                                          restoringWrench(params, rpy));
    EXPECT_LT((dx.tail<6>() - nu_dot).norm(), 1e-12);
  }
}

// Every derivative test runs on both prediction models.
class MpcModelKinds : public ::testing::TestWithParam<ModelKind> {
 protected:
  MpcModelOptions options() const {
    return GetParam() == ModelKind::kThesis ? thesisModel() : fossenModel(0.05);
  }
};
INSTANTIATE_TEST_SUITE_P(BothModels, MpcModelKinds,
                         ::testing::Values(ModelKind::kThesis, ModelKind::kFossen),
                         [](const ::testing::TestParamInfo<ModelKind>& info) {
                           return std::string(toString(info.param));
                         });

TEST_P(MpcModelKinds, JacobiansMatchCentralDifferences) {
  double worst_A = 0.0, worst_B = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const MpcModel model(randomParams(), options());
    const Vec12 x = randomState();
    const Vec8 u = randomInput();
    Mat12 A;
    Mat12x8 B;
    model.jacobians(x, u, &A, &B);
    Mat12 A_fd;
    Mat12x8 B_fd;
    for (int j = 0; j < 12; ++j) {
      Vec12 e = Vec12::Zero();
      e(j) = kFdStep;
      A_fd.col(j) = (model.f(x + e, u) - model.f(x - e, u)) / (2 * kFdStep);
    }
    for (int j = 0; j < 8; ++j) {
      Vec8 e = Vec8::Zero();
      e(j) = kFdStep;
      B_fd.col(j) = (model.f(x, u + e) - model.f(x, u - e)) / (2 * kFdStep);
    }
    worst_A = std::max(worst_A, relativeError(A, A_fd));
    worst_B = std::max(worst_B, relativeError(B, B_fd));
  }
  ::testing::Test::RecordProperty("worst_rel_err_A", sci(worst_A));
  ::testing::Test::RecordProperty("worst_rel_err_B", sci(worst_B));
  EXPECT_LT(worst_A, kTol);
  EXPECT_LT(worst_B, kTol);
}

TEST_P(MpcModelKinds, ContractedHessianMatchesDifferencedJacobian) {
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const MpcModel model(randomParams(), options());
    const Vec12 x = randomState();
    const Vec8 u = randomInput();
    const Vec12 lambda = randomMultiplier();
    Mat12 H;
    model.hessianContracted(x, u, lambda, &H);
    EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-14);
    Mat12 H_fd;
    for (int j = 0; j < 12; ++j) {
      Vec12 e = Vec12::Zero();
      e(j) = kFdStep;
      Mat12 Ap, Am;
      model.jacobians(x + e, u, &Ap, nullptr);
      model.jacobians(x - e, u, &Am, nullptr);
      H_fd.col(j) = (Ap - Am).transpose() * lambda / (2 * kFdStep);  // ∂(Aᵀλ)/∂x_j
    }
    worst = std::max(worst, relativeError(H, H_fd));
  }
  ::testing::Test::RecordProperty("worst_rel_err_Hxx", sci(worst));
  EXPECT_LT(worst, kTol);
}

TEST_P(MpcModelKinds, DerivativesFiniteAtPitchSingularity) {
  const MpcModel model(randomParams(), options());
  Vec12 x = randomState();
  x(4) = M_PI / 2;
  Mat12 A;
  Mat12x8 B;
  Mat12 H;
  model.jacobians(x, randomInput(), &A, &B);
  model.hessianContracted(x, randomInput(), randomMultiplier(), &H);
  EXPECT_TRUE(model.f(x, randomInput()).allFinite());
  EXPECT_TRUE(A.allFinite());
  EXPECT_TRUE(B.allFinite());
  EXPECT_TRUE(H.allFinite());
}

TEST(MpcModel, RejectsNonPositiveMass) {
  VehicleParams params;
  params.added_mass(2) = -20.0;  // 11.5 − 20 < 0 in heave
  EXPECT_THROW((MpcModel{params, thesisModel()}), std::invalid_argument);
  EXPECT_THROW(DiscreteModel(MpcModel(VehicleParams(), thesisModel()), 0.0, Integrator::kEuler),
               std::invalid_argument);
  EXPECT_THROW(DiscreteModel(MpcModel(VehicleParams(), thesisModel()), std::nan(""), Integrator::kRk4),
               std::invalid_argument);
}

// ∂Φ/∂(x,u) by central differences of step().
Eigen::Matrix<double, 12, 20> fdStepJacobian(const DiscreteModel& dm, const Vec12& x,
                                             const Vec8& u) {
  Eigen::Matrix<double, 12, 20> J;
  for (int j = 0; j < 20; ++j) {
    Vec12 dx = Vec12::Zero();
    Vec8 du = Vec8::Zero();
    if (j < 12) dx(j) = kFdStep; else du(j - 12) = kFdStep;
    J.col(j) = (dm.step(x + dx, u + du) - dm.step(x - dx, u - du)) / (2 * kFdStep);
  }
  return J;
}

// ∇_z (λᵀΦ) from the analytic Jacobians.
Vec20 gradient(const DiscreteModel& dm, const Vec12& x, const Vec8& u, const Vec12& lambda) {
  Mat12 Ax;
  Mat12x8 Bu;
  dm.jacobians(x, u, &Ax, &Bu);
  Vec20 g;
  g << Ax.transpose() * lambda, Bu.transpose() * lambda;
  return g;
}

void checkDiscreteDerivatives(Integrator method, const MpcModelOptions& options) {
  double worst_J = 0.0, worst_H = 0.0, max_hxu = 0.0, max_huu = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const double dt = (n % 2 == 0) ? 0.1 : 0.02;
    const DiscreteModel dm(MpcModel(randomParams(), options), dt, method);
    const Vec12 x = randomState();
    const Vec8 u = randomInput();
    const Vec12 lambda = randomMultiplier();

    Mat12 Ax;
    Mat12x8 Bu;
    dm.jacobians(x, u, &Ax, &Bu);
    Eigen::Matrix<double, 12, 20> J;
    J << Ax, Bu;
    worst_J = std::max(worst_J, relativeError(J, fdStepJacobian(dm, x, u)));

    Mat12 Hxx;
    Mat12x8 Hxu;
    Eigen::Matrix<double, 8, 8> Huu;
    dm.hessianContracted(x, u, lambda, &Hxx, &Hxu, &Huu);
    Mat20 H;
    H << Hxx, Hxu, Hxu.transpose(), Huu;
    EXPECT_LT((Hxx - Hxx.transpose()).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((Huu - Huu.transpose()).cwiseAbs().maxCoeff(), 1e-13);
    Mat20 H_fd;
    for (int j = 0; j < 20; ++j) {
      Vec12 dx = Vec12::Zero();
      Vec8 du = Vec8::Zero();
      if (j < 12) dx(j) = kFdStep; else du(j - 12) = kFdStep;
      H_fd.col(j) = (gradient(dm, x + dx, u + du, lambda) - gradient(dm, x - dx, u - du, lambda)) /
                    (2 * kFdStep);
    }
    worst_H = std::max(worst_H, relativeError(H, H_fd));
    max_hxu = std::max(max_hxu, Hxu.cwiseAbs().maxCoeff());
    max_huu = std::max(max_huu, Huu.cwiseAbs().maxCoeff());
  }
  ::testing::Test::RecordProperty("worst_rel_err_jacobian", sci(worst_J));
  ::testing::Test::RecordProperty("worst_rel_err_hessian", sci(worst_H));
  EXPECT_LT(worst_J, kTol);
  EXPECT_LT(worst_H, kTol);
  if (method == Integrator::kEuler) {
    // x + dt f(x,u) with f linear in u: no x–u or u–u curvature.
    EXPECT_EQ(max_hxu, 0.0);
    EXPECT_EQ(max_huu, 0.0);
  } else {
    // The RK4 stages feed u through f back into s_j, so the cross terms are real.
    EXPECT_GT(max_hxu, 1e-6);
    EXPECT_GT(max_huu, 1e-9);
  }
}

TEST(DiscreteModel, EulerDerivativesMatchFiniteDifferences) {
  checkDiscreteDerivatives(Integrator::kEuler, thesisModel());
}

TEST(DiscreteModel, FossenEulerDerivativesMatchFiniteDifferences) {
  checkDiscreteDerivatives(Integrator::kEuler, fossenModel(0.05));
}

TEST(DiscreteModel, FossenRk4DerivativesMatchFiniteDifferences) {
  checkDiscreteDerivatives(Integrator::kRk4, fossenModel(0.05));
}

TEST(DiscreteModel, Rk4DerivativesMatchFiniteDifferences) {
  checkDiscreteDerivatives(Integrator::kRk4, thesisModel());
}

TEST(DiscreteModel, EulerStepIsEquation44) {
  const MpcModel model(randomParams(), thesisModel());
  const DiscreteModel dm(model, 0.1, Integrator::kEuler);
  for (int n = 0; n < 100; ++n) {
    const Vec12 x = randomState();
    const Vec8 u = randomInput();
    EXPECT_LT((dm.step(x, u) - (x + 0.1 * model.f(x, u))).cwiseAbs().maxCoeff(), 1e-14);
  }
}

// Global error after a fixed time T with n steps, against RK4 at a much finer step.
double integrationError(const MpcModel& model, Integrator method, const Vec12& x0, const Vec8& u,
                        double T, int n) {
  const DiscreteModel fine(model, T / 4096, Integrator::kRk4);
  Vec12 x_ref = x0;
  for (int i = 0; i < 4096; ++i) x_ref = fine.step(x_ref, u);
  const DiscreteModel dm(model, T / n, method);
  Vec12 x = x0;
  for (int i = 0; i < n; ++i) x = dm.step(x, u);
  return (x - x_ref).norm();
}

TEST(DiscreteModel, ConvergenceOrders) {
  VehicleParams params;  // slightly heavy, COB above COG: a stable pendulum in roll and pitch
  params.weight = params.buoyancy + 5.0;
  params.r_b = Vec3(0.0, 0.0, 0.02);
  const MpcModel model(params, thesisModel());
  // A manoeuvring state well away from the pitch singularity over the whole second.
  Vec12 x0;
  x0 << 1.0, -2.0, -3.0, 0.3, -0.2, 2.5, 0.8, -0.3, 0.2, 0.5, -0.4, 0.7;
  Vec8 u;
  u << 1.0, -0.5, 0.8, 0.3, -0.4, 0.6, -0.2, 0.3;  // modest thrust: ω stays O(1) rad/s
  const double T = 1.0;
  // Halving dt divides the error by 2 for Euler (order 1) and by 16 for RK4 (order 4).
  const double e_euler_1 = integrationError(model, Integrator::kEuler, x0, u, T, 64);
  const double e_euler_2 = integrationError(model, Integrator::kEuler, x0, u, T, 128);
  const double e_rk4_1 = integrationError(model, Integrator::kRk4, x0, u, T, 25);
  const double e_rk4_2 = integrationError(model, Integrator::kRk4, x0, u, T, 50);
  EXPECT_NEAR(std::log2(e_euler_1 / e_euler_2), 1.0, 0.1);
  EXPECT_NEAR(std::log2(e_rk4_1 / e_rk4_2), 4.0, 0.3);
  // And at the MPC's own dt = 0.02 over 1 s, RK4 is far more accurate than Euler.
  EXPECT_LT(integrationError(model, Integrator::kRk4, x0, u, T, 50),
            1e-4 * integrationError(model, Integrator::kEuler, x0, u, T, 50));
}

}  // namespace
}  // namespace auv_docking
