// The fossen prediction model of the MPC (the full (2.5) with smoothed quadratic damping and the
// wrench offset τ̂): its Coriolis terms against the matrix form of Fossen (2011), the plant, the
// Munk moment's sign, passivity, and the smoothed damping at ν = 0. The derivative checks of both
// models are in test_mpc_model.cpp.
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
  static std::mt19937 gen(9871);
  return gen;
}
double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }

VehicleParams offCentreParams() {
  VehicleParams p;
  for (int i = 0; i < 3; ++i) p.r_g(i) = uniform(-0.05, 0.05);
  for (int i = 0; i < 6; ++i) p.added_mass(i) *= uniform(0.5, 1.5);
  return p;
}
Vec6 randomNu(double scale = 1.5) {
  Vec6 nu;
  for (int i = 0; i < 6; ++i) nu(i) = uniform(-scale, scale);
  return nu;
}
Vec12 stateWith(const Vec6& nu, const Vec3& rpy = Vec3::Zero()) {
  Vec12 x = Vec12::Zero();
  x.segment<3>(idx::kAtt) = rpy;
  x.segment<6>(idx::kLin) = nu;
  return x;
}

TEST(FossenMpcModel, CoriolisWrenchIsTheMatrixFormOfFossen2011) {
  // coriolisWrench() is written as cross products; FossenModel's C_RB(ν) (eq. 3.60) and C_A(ν)
  // (eq. 6.54) are the matrices of the text. (C_RB(ν) + C_A(ν)) ν must be the same vector.
  for (int n = 0; n < 500; ++n) {
    const VehicleParams p = offCentreParams();
    const FossenModel plant(p);
    const Vec6 nu = randomNu();
    const Vec6 from_matrices = (plant.coriolisRigidBody(nu) + plant.coriolisAddedMass(nu)) * nu;
    EXPECT_LT((coriolisWrench(p, nu) - from_matrices).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(FossenMpcModel, CoriolisDoesNoWork) {
  // νᵀ (C_RB + C_A) ν = 0 for skew-symmetric C (Fossen 2011, Property 6.x): the terms only
  // exchange energy between the axes.
  for (int n = 0; n < 500; ++n) {
    const VehicleParams p = offCentreParams();
    const Vec6 nu = randomNu();
    EXPECT_NEAR(nu.dot(coriolisWrench(p, nu)), 0.0, 1e-12);
  }
}

TEST(FossenMpcModel, CoriolisJacobianAndHessianMatchDifferences) {
  const double h = 1e-6;
  for (int n = 0; n < 200; ++n) {
    const VehicleParams p = offCentreParams();
    const Vec6 nu = randomNu();
    const Vec6 mu = randomNu(1.0);
    Mat6 J_fd, H_fd;
    for (int j = 0; j < 6; ++j) {
      const Vec6 e = h * Vec6::Unit(j);
      J_fd.col(j) = (coriolisWrench(p, nu + e) - coriolisWrench(p, nu - e)) / (2 * h);
      H_fd.col(j) = (coriolisJacobian(p, nu + e) - coriolisJacobian(p, nu - e)).transpose() * mu /
                    (2 * h);
    }
    EXPECT_LT((coriolisJacobian(p, nu) - J_fd).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT((coriolisHessianContracted(p, mu) - H_fd).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(FossenMpcModel, EqualsThePlantWithoutCurrentAsDeltaVanishes) {
  // With δ → 0, ψ(ν) → |ν| ν and the MPC's fossen model is the simulator's (2.5) without current.
  for (int n = 0; n < 300; ++n) {
    const VehicleParams p = offCentreParams();
    const FossenModel plant(p);
    const MpcModel mpc(p, fossenModel(1e-7));
    Vec12 x = stateWith(randomNu(), Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-3, 3)));
    Vec8 u;
    for (int i = 0; i < 8; ++i) u(i) = uniform(-40, 40);
    const Vec12 d_plant = plant.stateDerivative(x, p.tcm * u, Vec3::Zero());
    const Vec12 d_mpc = mpc.f(x, u);
    EXPECT_LT((d_plant - d_mpc).cwiseAbs().maxCoeff(), 1e-5);
  }
}

TEST(FossenMpcModel, MunkMomentPitchesTheBodyAwayFromTheFlow) {
  // Fossen (2011, §6.4): for a body with A₃₃ > A₁₁ moving with u, w > 0 the added mass gives the
  // Munk moment (A₃₃ − A₁₁) u w in pitch (there written −(Z_ẇ − X_u̇) u w with Z_ẇ = −A₃₃,
  // X_u̇ = −A₁₁, NED; flipping y and z to this package's body frame flips both w and the pitch
  // moment, so the product keeps its form). It is destabilising: it turns the nose away from the
  // velocity vector, growing the angle of attack. Here u, w > 0 means forward and up (body z up),
  // so the nose must go down: a positive pitch rate about body y (left) turns x toward −z.
  VehicleParams p;  // Table 5.1: A₁₁ = 5.5 < A₃₃ = 14.6
  ASSERT_GT(p.added_mass(2), p.added_mass(0));
  const double u = 0.4, w = 0.25;
  Vec6 nu;
  nu << u, 0.0, w, 0.0, 0.0, 0.0;
  const Vec12 x = stateWith(nu);
  const MpcModel fossen(p, fossenModel());
  const double q_dot = fossen.f(x, Vec8::Zero())(idx::kAng + 1);
  EXPECT_GT(q_dot, 0.0);
  // Its size is the textbook moment over the pitch inertia (ω = 0: no pitch damping yet).
  const double expected = (p.added_mass(2) - p.added_mass(0)) * u * w / (p.inertia(1) + p.added_mass(4));
  EXPECT_NEAR(q_dot, expected, 1e-9 * std::abs(expected));
  // The thesis's model (4.2) cannot see it.
  const MpcModel thesis(p, thesisModel());
  EXPECT_EQ(thesis.f(x, Vec8::Zero())(idx::kAng + 1), 0.0);

  // And it grows the angle of attack: integrate a little with no thrust and compare the angle
  // between the body x axis and the velocity, in the world frame.
  const DiscreteModel dm(fossen, 0.001, Integrator::kRk4);
  auto angleOfAttack = [](const Vec12& s) {
    const Mat3 R = rotation(s.segment<3>(idx::kAtt));
    const Vec3 v_world = R * s.segment<3>(idx::kLin);
    const Vec3 x_axis = R.col(0);
    return std::acos(std::min(1.0, x_axis.dot(v_world) / v_world.norm()));
  };
  Vec12 s = x;
  for (int k = 0; k < 200; ++k) s = dm.step(s, Vec8::Zero());
  EXPECT_GT(angleOfAttack(s), angleOfAttack(x) + 1e-3);
}

TEST(FossenMpcModel, KineticEnergyNeverIncreasesWithoutInput) {
  // d/dt ½ νᵀ M ν = νᵀ (−c(ν) − D_L ν − D_Q ψ(ν)) ≤ 0 with g = 0: Coriolis does no work and the
  // smoothed damping is still dissipative (ν ψ(ν) = ν² √(ν² + δ²) ≥ 0).
  for (int n = 0; n < 500; ++n) {
    const VehicleParams p = offCentreParams();
    const MpcModel model(p, fossenModel());
    const Vec12 x = stateWith(randomNu(), Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-3, 3)));
    const Vec6 nu = x.segment<6>(idx::kLin);
    const double power = nu.dot(model.massMatrix() * model.f(x, Vec8::Zero()).segment<6>(idx::kLin));
    EXPECT_LE(power, 1e-12);
  }
}

TEST(FossenMpcModel, SmoothedDampingHasACurvatureAtRest) {
  // At ν = 0 the exact |ν| ν has no second derivative; ψ does: ψ''(0) = 0, ψ'(0) = δ, and the
  // Hessian matches a difference of Jacobians there (δ = 0.01, the default).
  VehicleParams p;
  const MpcModel model(p, fossenModel(0.01));
  const Vec12 x = Vec12::Zero();
  Mat12 A;
  model.jacobians(x, Vec8::Zero(), &A, nullptr);
  for (int i = 0; i < 6; ++i) {
    const double m = model.massMatrix()(i, i);
    EXPECT_NEAR(A(idx::kLin + i, idx::kLin + i),
                -(p.linear_damping(i) + p.quadratic_damping(i) * 0.01) / m, 1e-12);
  }
  Vec12 lambda;
  for (int i = 0; i < 12; ++i) lambda(i) = uniform(-1, 1);
  for (const double v : {0.0, 1e-3, -4e-3, 0.02}) {
    Vec12 xv = Vec12::Zero();
    xv.segment<6>(idx::kLin).setConstant(v);
    Mat12 H;
    model.hessianContracted(xv, Vec8::Zero(), lambda, &H);
    const double h = 1e-7;
    Mat12 H_fd;
    for (int j = 0; j < 12; ++j) {
      Vec12 e = Vec12::Zero();
      e(j) = h;
      Mat12 Ap, Am;
      model.jacobians(xv + e, Vec8::Zero(), &Ap, nullptr);
      model.jacobians(xv - e, Vec8::Zero(), &Am, nullptr);
      H_fd.col(j) = (Ap - Am).transpose() * lambda / (2 * h);
    }
    EXPECT_LT((H - H_fd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, H.cwiseAbs().maxCoeff()))
        << "at nu = " << v;
  }
}

TEST(FossenMpcModel, WrenchOffsetIsAConstantBodyWrench) {
  const VehicleParams p = offCentreParams();
  MpcModel model(p, fossenModel());
  const Vec12 x = stateWith(randomNu(), Vec3(0.2, -0.1, 1.0));
  Vec8 u;
  for (int i = 0; i < 8; ++i) u(i) = uniform(-20, 20);
  const Vec12 f0 = model.f(x, u);
  Mat12 A0;
  model.jacobians(x, u, &A0, nullptr);
  Vec6 tau;
  tau << 1.0, -2.0, 3.0, 0.1, -0.2, 0.3;
  model.setWrenchOffset(tau);
  const Vec12 f1 = model.f(x, u);
  EXPECT_LT((f1.head<6>() - f0.head<6>()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((model.massMatrix() * (f1 - f0).segment<6>(idx::kLin) - tau).cwiseAbs().maxCoeff(), 1e-12);
  Mat12 A1;
  model.jacobians(x, u, &A1, nullptr);
  EXPECT_EQ(A1, A0);  // a constant wrench leaves the derivatives alone
  EXPECT_THROW(model.setWrenchOffset(Vec6::Constant(std::nan(""))), std::invalid_argument);
  MpcModel thesis(p, thesisModel());
  EXPECT_THROW(thesis.setWrenchOffset(tau), std::invalid_argument);
  EXPECT_NO_THROW(thesis.setWrenchOffset(Vec6::Zero()));
}

TEST(FossenMpcModel, RejectsBadSmoothing) {
  EXPECT_THROW(MpcModel(VehicleParams(), fossenModel(0.0)), std::invalid_argument);
  EXPECT_THROW(MpcModel(VehicleParams(), fossenModel(-1.0)), std::invalid_argument);
  EXPECT_THROW(MpcModel(VehicleParams(), fossenModel(std::nan(""))), std::invalid_argument);
}

}  // namespace
}  // namespace auv_docking
