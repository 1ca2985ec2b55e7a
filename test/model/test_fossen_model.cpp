// The simulator's full Fossen model (2.5): mass matrix, Coriolis terms, damping, current.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "auv_docking/model/fossen_model.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/model/mpc_model.h"

namespace auv_docking {
namespace {

std::mt19937& rng() {
  static std::mt19937 gen(777);
  return gen;
}
double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }
Vec3 randomVec3(double a) { return Vec3(uniform(-a, a), uniform(-a, a), uniform(-a, a)); }
Vec6 randomVec6(double a) {
  Vec6 v;
  v << randomVec3(a), randomVec3(a);
  return v;
}
VehicleParams randomParams() {
  VehicleParams p;
  p.weight = uniform(100.0, 125.0);
  p.buoyancy = uniform(100.0, 125.0);
  p.r_g = randomVec3(0.05);
  p.r_b = randomVec3(0.05);
  return p;
}
Vec12 randomState() {
  Vec12 x;
  x << randomVec3(5), uniform(-M_PI, M_PI), uniform(-1.3, 1.3), uniform(-M_PI, M_PI),
      randomVec6(2);
  return x;
}
Mat3 skew(const Vec3& a) {
  Mat3 S;
  S << 0.0, -a(2), a(1), a(2), 0.0, -a(0), -a(1), a(0), 0.0;
  return S;
}

TEST(FossenModel, MassMatrixHasCogCoupling) {
  // r_g = 0: M = diag(M_RB) + diag(M_A), Table 5.1.
  const FossenModel plain{VehicleParams()};
  Vec6 expected_diag;
  expected_diag << 17.0, 24.2, 26.1, 0.28, 0.28, 0.28;
  EXPECT_LT((plain.massMatrix() - Mat6(expected_diag.asDiagonal())).cwiseAbs().maxCoeff(), 1e-12);

  for (int n = 0; n < 100; ++n) {
    const VehicleParams p = randomParams();
    const FossenModel model(p);
    const Mat6& M = model.massMatrix();
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(Eigen::LLT<Mat6>(M).info(), Eigen::Success);  // positive definite
    // Fossen 2011 eq. 3.44: off-diagonal blocks ∓ m S(r_g); I_b = I_g − m S(r_g)².
    EXPECT_LT((M.topRightCorner<3, 3>() + p.mass * skew(p.r_g)).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((M.bottomLeftCorner<3, 3>() - p.mass * skew(p.r_g)).cwiseAbs().maxCoeff(), 1e-14);
    const Mat3 I_b = Mat3(p.inertia.asDiagonal()) - p.mass * skew(p.r_g) * skew(p.r_g);
    EXPECT_LT((M.bottomRightCorner<3, 3>() - I_b -
               Mat3(p.added_mass.tail<3>().asDiagonal()))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
  }
}

TEST(FossenModel, AccelerationMatchesMatrixForm) {
  // acceleration() uses cross products; it must equal (2.5) written with the C matrices.
  for (int n = 0; n < 1000; ++n) {
    const VehicleParams p = randomParams();
    const FossenModel model(p);
    const Vec12 x = randomState();
    const Vec6 tau = randomVec6(50);
    const Vec3 current = randomVec3(1.0);
    const Vec3 vc_body = rotation(x.segment<3>(3)).transpose() * current;
    Vec6 nu_r = x.tail<6>();
    nu_r.head<3>() -= vc_body;
    const Vec6 rhs = tau - model.coriolisRigidBody(nu_r) * nu_r -
                     model.coriolisAddedMass(nu_r) * nu_r - model.dampingWrench(nu_r) -
                     restoringWrench(p, x.segment<3>(3));
    Vec6 expected = model.massMatrix().ldlt().solve(rhs);
    expected.head<3>() -= x.segment<3>(9).cross(vc_body);
    const Vec6 a = model.acceleration(x, tau, current);
    EXPECT_LT((a - expected).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, expected.norm()));
  }
}

TEST(FossenModel, RigidBodyTermsAreNewtonEulerAtOffsetCog) {
  // Independent check of M_RB and C_RB with r_g ≠ 0 (no added mass, damping or restoring):
  // the COG acceleration (body-frame derivative) is a_g = v̇ + ω̇×r_g + ω×(v + ω×r_g), and
  // m a_g = f, I_g ω̇ + ω × I_g ω = m_o − r_g × f, with (f, m_o) the wrench at the body origin.
  for (int n = 0; n < 1000; ++n) {
    VehicleParams p = randomParams();
    p.added_mass.setZero();
    p.linear_damping.setZero();
    p.quadratic_damping.setZero();
    p.weight = p.buoyancy = 0.0;
    p.inertia = Vec3(uniform(0.1, 0.3), uniform(0.1, 0.3), uniform(0.1, 0.3));
    const FossenModel model(p);
    const Vec12 x = randomState();
    const Vec6 tau = randomVec6(50);
    const Vec6 a = model.acceleration(x, tau, Vec3::Zero());
    const Vec3 v = x.segment<3>(6), w = x.segment<3>(9);
    const Vec3 v_dot = a.head<3>(), w_dot = a.tail<3>();
    const Vec3 a_g = v_dot + w_dot.cross(p.r_g) + w.cross(v + w.cross(p.r_g));
    const Vec3 f = tau.head<3>(), m_o = tau.tail<3>();
    EXPECT_LT((p.mass * a_g - f).norm(), 1e-10 * std::max(1.0, f.norm()));
    const Vec3 I_g_w = p.inertia.cwiseProduct(w);
    const Vec3 euler = p.inertia.cwiseProduct(w_dot) + w.cross(I_g_w);
    EXPECT_LT((euler - (m_o - p.r_g.cross(f))).norm(), 1e-10 * std::max(1.0, m_o.norm()));
  }
}

TEST(FossenModel, AgreesWithMpcModelAtRest) {
  // At rest (ν = 0) with no quadratic damping and the body origin at the COG, (2.5) reduces to the
  // MPC model's ν̇ = M⁻¹(T f − g(Θ)), at any attitude and with W ≠ B, r_b ≠ 0.
  for (int n = 0; n < 200; ++n) {
    VehicleParams p = randomParams();
    p.r_g.setZero();
    const FossenModel fossen(p);
    const MpcModel mpc(p, thesisModel());
    Vec12 x = randomState();
    x.tail<6>().setZero();
    Vec8 u;
    for (int i = 0; i < 8; ++i) u(i) = uniform(-40, 40);
    const Vec12 dx_fossen = fossen.stateDerivative(x, p.tcm * u, Vec3::Zero());
    const Vec12 dx_mpc = mpc.f(x, u);
    EXPECT_LT((dx_fossen - dx_mpc).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(FossenModel, StateDerivativeKinematics) {
  const FossenModel model(randomParams());
  for (int n = 0; n < 100; ++n) {
    const Vec12 x = randomState();
    const Vec6 tau = randomVec6(20);
    const Vec3 current = randomVec3(0.5);
    const Vec12 dx = model.stateDerivative(x, tau, current);
    EXPECT_LT((dx.head<3>() - rotation(x.segment<3>(3)) * x.segment<3>(6)).norm(), 1e-12);
    EXPECT_LT((dx.segment<3>(3) - eulerRateMatrix(x.segment<3>(3)) * x.segment<3>(9)).norm(), 1e-12);
    EXPECT_LT((dx.tail<6>() - model.acceleration(x, tau, current)).norm(), 1e-12);
  }
}

TEST(FossenModel, DampingIsLinearPlusQuadratic) {
  const FossenModel model{VehicleParams()};
  Vec6 nu;
  nu << 1.0, -0.5, 0.2, 0.0, 2.0, -1.0;
  const Vec6 d = model.dampingWrench(nu);
  EXPECT_NEAR(d(0), 4.03 + 18.18, 1e-12);
  EXPECT_NEAR(d(1), -0.5 * 6.22 - 0.25 * 21.66, 1e-12);
  EXPECT_NEAR(d(2), 0.2 * 5.18 + 0.04 * 36.99, 1e-12);
  EXPECT_NEAR(d(3), 0.0, 1e-15);
  EXPECT_NEAR(d(4), 2.0 * 0.07 + 4.0 * 1.55, 1e-12);
  EXPECT_NEAR(d(5), -0.07 - 1.55, 1e-12);
  // Damping always opposes the motion.
  for (int n = 0; n < 1000; ++n) {
    const Vec6 v = randomVec6(3);
    EXPECT_GT(v.dot(model.dampingWrench(v)), 0.0);
  }
}

TEST(FossenModel, VehicleMovingWithTheWaterFeelsNoForce) {
  // ν_r = 0: a neutral vehicle drifting with a constant current, not rotating, keeps its state.
  // Rotating too (isotropic inertia, r_g = 0), its world velocity R v stays the current's.
  const FossenModel model{VehicleParams()};
  for (int n = 0; n < 200; ++n) {
    const Vec3 current = randomVec3(1.0);
    Vec12 x = randomState();
    x.segment<3>(6) = rotation(x.segment<3>(3)).transpose() * current;
    x.segment<3>(9).setZero();
    EXPECT_LT(model.acceleration(x, Vec6::Zero(), current).norm(), 1e-12);
    x.segment<3>(9) = randomVec3(1.0);
    const Vec6 a = model.acceleration(x, Vec6::Zero(), current);
    const Mat3 R = rotation(x.segment<3>(3));
    // d/dt (R v) = R (ω × v + v̇)
    const Vec3 world_accel = R * (x.segment<3>(9).cross(x.segment<3>(6)) + a.head<3>());
    EXPECT_LT(world_accel.norm(), 1e-12);
  }
}

TEST(FossenModel, ReleasedVehicleDriftsWithCurrent) {
  // A neutral vehicle released at rest in a 0.5 m/s current is dragged up to the current speed.
  const FossenModel model{VehicleParams()};
  const Vec3 current(0.4, -0.3, 0.0);
  Vec12 x = Vec12::Zero();
  x(5) = 0.7;  // yawed, so the body-frame current has both x and y components
  const double dt = 0.01;
  auto f = [&](const Vec12& s) { return model.stateDerivative(s, Vec6::Zero(), current); };
  for (int i = 0; i < 6000; ++i) {  // 60 s, RK4
    const Vec12 k1 = f(x), k2 = f(x + 0.5 * dt * k1), k3 = f(x + 0.5 * dt * k2), k4 = f(x + dt * k3);
    x += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const Vec3 v_world = rotation(x.segment<3>(3)) * x.segment<3>(6);
  EXPECT_LT((v_world - current).norm(), 1e-3);
  EXPECT_GT(x.head<2>().dot(current.head<2>()), 0.0);  // it moved downstream
}

TEST(FossenModel, RejectsInvalidParameters) {
  VehicleParams p;
  p.mass = 0.0;
  EXPECT_THROW(FossenModel{p}, std::invalid_argument);
  p = VehicleParams();
  p.linear_damping(3) = -0.07;  // the UUV Simulator sign convention, SPEC §3 forbids it
  EXPECT_THROW(FossenModel{p}, std::invalid_argument);
  p = VehicleParams();
  p.quadratic_damping(0) = std::nan("");
  EXPECT_THROW(FossenModel{p}, std::invalid_argument);
}

}  // namespace
}  // namespace auv_docking
