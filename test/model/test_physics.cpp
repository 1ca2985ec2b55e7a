// Physical behaviour of the MPC model (4.2) and the Fossen model (2.5): energy, terminal
// velocities, hydrostatics in the z-up world.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "auv_docking/model/fossen_model.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/model/mpc_model.h"

namespace auv_docking {
namespace {

std::mt19937& rng() {
  static std::mt19937 gen(99);
  return gen;
}
double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }
Vec3 randomVec3(double a) { return Vec3(uniform(-a, a), uniform(-a, a), uniform(-a, a)); }
Vec6 randomVec6(double a) {
  Vec6 v;
  v << randomVec3(a), randomVec3(a);
  return v;
}

// Classic RK4 on the Fossen model with a constant body wrench and current; calls `observe` after
// every step with (t, x).
Vec12 integrateFossen(const FossenModel& model, Vec12 x, const Vec6& tau, const Vec3& current,
                      double dt, double T,
                      const std::function<void(double, const Vec12&)>& observe = nullptr) {
  auto f = [&](const Vec12& s) { return model.stateDerivative(s, tau, current); };
  const int n = static_cast<int>(std::lround(T / dt));
  for (int i = 0; i < n; ++i) {
    const Vec12 k1 = f(x), k2 = f(x + 0.5 * dt * k1), k3 = f(x + 0.5 * dt * k2),
                k4 = f(x + dt * k3);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (observe) observe((i + 1) * dt, x);
  }
  return x;
}

double kineticEnergy(const Mat6& M, const Vec12& x) {
  const Vec6 nu = x.tail<6>();
  return 0.5 * nu.dot(M * nu);
}

TEST(Physics, MpcModelKineticEnergyNeverIncreasesWithoutInput) {
  const MpcModel model{VehicleParams(), thesisModel()};
  const Mat6 M = Mat6(model.params().totalMassDiagonal().asDiagonal());
  for (Integrator method : {Integrator::kEuler, Integrator::kRk4}) {
    const DiscreteModel dm(model, 0.02, method);
    for (int trial = 0; trial < 20; ++trial) {
      Vec12 x;
      x << randomVec3(3), uniform(-1, 1), uniform(-1, 1), uniform(-3, 3), randomVec6(1.5);
      const double E0 = kineticEnergy(M, x);
      double E = E0;
      for (int i = 0; i < 1000; ++i) {  // 20 s
        x = dm.step(x, Vec8::Zero());
        const double E_next = kineticEnergy(M, x);
        ASSERT_LE(E_next, E * (1.0 + 1e-12)) << "step " << i;
        E = E_next;
      }
      // Each velocity decays on its own, with time constant M_i/D_i; the slowest is heave,
      // 26.1/5.18 = 5.04 s, so E(20 s) ≤ E0 e^{−2·20/5.04} ≈ 3.6e-4 E0 (Euler decays faster
      // than exact; RK4 slower by ~1e-11 relative over the run).
      const Vec6 tc = model.params().totalMassDiagonal().cwiseQuotient(model.params().linear_damping);
      EXPECT_LE(E, E0 * std::exp(-2.0 * 20.0 / tc.maxCoeff()) * (1.0 + 1e-6));
    }
  }
}

TEST(Physics, FossenCoriolisDoesNoWork) {
  // d/dt ½ νᵀMν = νᵀ(τ − Cν − D(ν)ν − g) = −νᵀ D(ν) ν for τ = 0, g = 0 (W = B, r_b = r_g), no
  // current: the Coriolis terms drop out exactly. r_g ≠ 0 so the full M_RB coupling is in play.
  for (int n = 0; n < 1000; ++n) {
    VehicleParams p;
    p.r_g = randomVec3(0.05);
    p.r_b = p.r_g;
    const FossenModel model(p);
    Vec12 x;
    x << randomVec3(5), uniform(-M_PI, M_PI), uniform(-1.3, 1.3), uniform(-M_PI, M_PI),
        randomVec6(2);
    const Vec6 nu = x.tail<6>();
    const Vec6 nu_dot = model.acceleration(x, Vec6::Zero(), Vec3::Zero());
    const double power = nu.dot(model.massMatrix() * nu_dot);
    const double dissipated = nu.dot(model.dampingWrench(nu));
    EXPECT_NEAR(power, -dissipated, 1e-10 * std::max(1.0, dissipated));
  }
}

TEST(Physics, FossenKineticEnergyNeverIncreasesWithoutInput) {
  VehicleParams p;
  p.r_g = Vec3(0.01, -0.02, -0.03);
  p.r_b = p.r_g;  // W = B and COB = COG: no restoring wrench
  const FossenModel model(p);
  for (int trial = 0; trial < 20; ++trial) {
    Vec12 x;
    x << randomVec3(3), uniform(-1, 1), uniform(-1, 1), uniform(-3, 3), randomVec6(1.5);
    const double E0 = kineticEnergy(model.massMatrix(), x);
    double E = E0;
    bool increased = false;
    integrateFossen(model, x, Vec6::Zero(), Vec3::Zero(), 0.005, 20.0,
                    [&](double, const Vec12& s) {
                      const double E_next = kineticEnergy(model.massMatrix(), s);
                      if (E_next > E * (1.0 + 1e-12)) increased = true;
                      E = E_next;
                    });
    EXPECT_FALSE(increased) << "trial " << trial;
    EXPECT_LT(E, 1e-3 * E0);
  }
}

TEST(Physics, CoriolisMatricesAreSkewSymmetric) {
  for (int n = 0; n < 1000; ++n) {
    VehicleParams p;
    p.r_g = randomVec3(0.05);
    const FossenModel model(p);
    const Vec6 nu = randomVec6(3);
    const Mat6 C_RB = model.coriolisRigidBody(nu);
    const Mat6 C_A = model.coriolisAddedMass(nu);
    EXPECT_LT((C_RB + C_RB.transpose()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((C_A + C_A.transpose()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(nu.dot(C_RB * nu), 0.0, 1e-12);
    EXPECT_NEAR(nu.dot(C_A * nu), 0.0, 1e-12);
    // And they are not trivially zero: the Coriolis force itself is there.
    EXPECT_GT((C_RB * nu).norm() + (C_A * nu).norm(), 0.0);
  }
}

TEST(Physics, MpcModelSurgeReachesTerminalVelocity) {
  // A pure surge wrench τ = (20 N, 0, …) from thrust T f (5.1); at steady state (4.2) gives
  // D_L,x u = τ_x, u = 20 / 4.03 = 4.9628 m/s.
  const VehicleParams p;
  const MpcModel model(p, thesisModel());
  Vec6 tau = Vec6::Zero();
  tau(0) = 20.0;
  const Vec8 f = p.tcm.completeOrthogonalDecomposition().solve(tau);
  ASSERT_LT((p.tcm * f - tau).norm(), 1e-10);
  ASSERT_LE(f.cwiseAbs().maxCoeff(), p.thrust_max);
  const DiscreteModel dm(model, 0.05, Integrator::kRk4);
  Vec12 x = Vec12::Zero();
  double prev_u = 0.0;
  for (int i = 0; i < 2000; ++i) {  // 100 s ≫ M/D = 17/4.03 = 4.2 s
    x = dm.step(x, f);
    ASSERT_GE(x(6), prev_u - 1e-12);  // monotone approach, no overshoot (first order)
    prev_u = x(6);
  }
  EXPECT_NEAR(x(6), 20.0 / 4.03, 1e-8);
  EXPECT_LT(x.segment<5>(7).norm(), 1e-9);           // no other velocity
  EXPECT_LT(x.segment<3>(3).norm(), 1e-9);           // attitude unchanged
  EXPECT_LT(std::hypot(x(1), x(2)), 1e-7);          // straight line along world x
  EXPECT_NEAR(x(0), 20.0 / 4.03 * (100.0 - 17.0 / 4.03), 1e-5);  // u_∞ (t − τ_time constant)
}

TEST(Physics, FossenSurgeReachesQuadraticTerminalVelocity) {
  // (2.5) in pure surge: D_L u + D_Q u² = τ_x (the Coriolis terms vanish for ν along x).
  const VehicleParams p;
  const FossenModel model(p);
  Vec6 tau = Vec6::Zero();
  tau(0) = 20.0;
  const double dl = p.linear_damping(0), dq = p.quadratic_damping(0);
  const double u_terminal = (-dl + std::sqrt(dl * dl + 4.0 * dq * tau(0))) / (2.0 * dq);
  const Vec12 x = integrateFossen(model, Vec12::Zero(), tau, Vec3::Zero(), 0.01, 60.0);
  EXPECT_NEAR(x(6), u_terminal, 1e-8);
  EXPECT_NEAR(u_terminal, 0.9439, 1e-4);
  // Quadratic damping makes it far slower than the MPC model's linear-only terminal speed.
  EXPECT_LT(x(6), 0.25 * tau(0) / dl);
}

// Closed form of the surge transient m u' = tau - d_l u - d_q u|u| from rest (u >= 0): a Riccati
// equation with the roots u1 > 0 > u2 of d_q u^2 + d_l u - tau = 0, whose solution is
// (u - u1) / (u - u2) = (u1 / u2) e^{-k t}, k = d_q (u1 - u2) / m. Its integral from 0 is
// x(t) = u1 t + ((u1 - u2) / k) ln((1 - r(t)) / (1 - r(0))), r(t) = (u1 / u2) e^{-k t}.
struct SurgeTransient {
  double m, dl, dq, tau;
  double u1() const { return (-dl + std::sqrt(dl * dl + 4.0 * dq * tau)) / (2.0 * dq); }
  double u2() const { return (-dl - std::sqrt(dl * dl + 4.0 * dq * tau)) / (2.0 * dq); }
  double k() const { return dq * (u1() - u2()) / m; }
  double velocity(double t) const {
    const double r = u1() / u2() * std::exp(-k() * t);
    return (u1() - r * u2()) / (1.0 - r);
  }
  double position(double t) const {
    // x = integral of u: with u = u1 + (u1 - u2) r / (1 - r) and r = (u1/u2) e^{-kt},
    // the integral of r / (1 - r) dt is ln((1 - r(t)) / (1 - r(0))) / k.
    const double r0 = u1() / u2(), rt = r0 * std::exp(-k() * t);
    return u1() * t + (u1() - u2()) / k() * std::log((1.0 - rt) / (1.0 - r0));
  }
};

TEST(Physics, FossenSurgeTransientMatchesTheClosedFormSolution) {
  // COG and COB at the origin, W = B: pure surge under a constant surge force stays pure surge,
  // and its velocity and distance follow the Riccati solution above, an independent reference
  // for the model's mass, added mass and both damping terms (a wrong added mass, a missing
  // quadratic term or a factor on either shifts the curve long before the terminal speed).
  VehicleParams p;
  p.r_g = Vec3::Zero();
  p.r_b = Vec3::Zero();
  p.buoyancy = p.weight;
  const FossenModel model(p);
  const SurgeTransient ref{p.mass + p.added_mass(0), p.linear_damping(0), p.quadratic_damping(0), 20.0};
  Vec6 tau = Vec6::Zero();
  tau(0) = ref.tau;
  Vec12 x = Vec12::Zero();
  double t = 0.0;
  for (const double t_next : {0.5, 1.0, 2.0, 4.0, 8.0}) {
    x = integrateFossen(model, x, tau, Vec3::Zero(), 1e-3, t_next - t);
    t = t_next;
    // RK4 at 1 ms on a smooth scalar ODE: far below 1e-8 relative.
    EXPECT_NEAR(x(6), ref.velocity(t), 1e-8 * ref.u1()) << "t = " << t;
    EXPECT_NEAR(x(0), ref.position(t), 1e-8 * ref.u1() * t) << "t = " << t;
    EXPECT_LT(x.segment<5>(7).norm(), 1e-12);
  }
  // The transient is not yet at the terminal speed at 1 s: the check above is not the terminal
  // speed in disguise.
  EXPECT_LT(ref.velocity(1.0), 0.9 * ref.u1());
}

TEST(Physics, MpcModelSurgeTransientMatchesTheExponential) {
  // The MPC model's pure surge is linear: u(t) = u_inf (1 - e^{-t/T}), x(t) = u_inf (t - T (1 -
  // e^{-t/T})), T = M/D_L from the parameters (not from the model's own matrices).
  const VehicleParams p;
  const MpcModel model(p, thesisModel());
  Vec6 tau = Vec6::Zero();
  tau(0) = 20.0;
  const Vec8 f = p.tcm.completeOrthogonalDecomposition().solve(tau);
  const double M = p.mass + p.added_mass(0), D = p.linear_damping(0), u_inf = tau(0) / D, T = M / D;
  const DiscreteModel dm(model, 0.01, Integrator::kRk4);
  Vec12 x = Vec12::Zero();
  for (int i = 1; i <= 500; ++i) {  // 5 s
    x = dm.step(x, f);
    if (i % 100 == 0) {
      const double t = 0.01 * i;
      EXPECT_NEAR(x(6), u_inf * (1.0 - std::exp(-t / T)), 1e-8) << "t = " << t;
      EXPECT_NEAR(x(0), u_inf * (t - T * (1.0 - std::exp(-t / T))), 1e-8) << "t = " << t;
    }
  }
}

TEST(Physics, NeutralBuoyancyWithCobAtCogHasNoRestoringWrench) {
  for (int n = 0; n < 1000; ++n) {
    VehicleParams p;
    p.weight = p.buoyancy = uniform(50, 150);
    p.r_g = (n % 2 == 0) ? Vec3::Zero() : randomVec3(0.1);
    p.r_b = p.r_g;
    const Vec3 rpy(uniform(-M_PI, M_PI), uniform(-M_PI / 2, M_PI / 2), uniform(-M_PI, M_PI));
    EXPECT_LT(restoringWrench(p, rpy).cwiseAbs().maxCoeff(), 1e-12);
  }
  // The defaults (Table 5.1 / docs/model.md): g(Θ) = 0.
  EXPECT_LT(restoringWrench(VehicleParams(), Vec3(0.7, -1.1, 2.0)).norm(), 1e-12);
}

// Peak |angle| of a state component over a time window of a trajectory.
struct Peaks {
  double early = 0.0;  // t ≤ 10 s
  double late = 0.0;   // t ≥ 50 s
};

TEST(Physics, RolledVehicleRightsItself) {
  // B = W, COB 2 cm above the COG (z-up): the buoyancy couple −B h sin φ rolls it back upright.
  VehicleParams p;
  p.r_b = Vec3(0.0, 0.0, 0.02);
  const FossenModel model(p);
  for (double phi0 : {0.6, -0.4, 1.2}) {
    Vec12 x = Vec12::Zero();
    x(3) = phi0;
    // At release the roll acceleration is exactly −B h sin φ₀ / (I_xx + A_roll).
    const double expected = -p.buoyancy * 0.02 * std::sin(phi0) / (0.16 + 0.12);
    EXPECT_NEAR(model.acceleration(x, Vec6::Zero(), Vec3::Zero())(3), expected, 1e-12);
    Peaks peaks;
    const Vec12 end = integrateFossen(model, x, Vec6::Zero(), Vec3::Zero(), 0.01, 60.0,
                                      [&](double t, const Vec12& s) {
                                        if (t <= 10.0) peaks.early = std::max(peaks.early, std::abs(s(3)));
                                        if (t >= 50.0) peaks.late = std::max(peaks.late, std::abs(s(3)));
                                      });
    EXPECT_LT(peaks.late, 0.1 * peaks.early) << "phi0 " << phi0;
    EXPECT_LT(std::abs(end(3)), 0.02);
    EXPECT_LT(std::abs(end(4)), 0.02);  // no pitch induced
  }
}

TEST(Physics, PitchedBuoyantVehicleRightsItself) {
  // B > W (it rises), COG 1 cm below, COB 1 cm above the origin: pitch decays toward 0 while the
  // vehicle ascends (world z increases in z-up).
  VehicleParams p;
  p.buoyancy = 1.02 * p.weight;
  p.r_g = Vec3(0.0, 0.0, -0.01);
  p.r_b = Vec3(0.0, 0.0, 0.01);
  const FossenModel model(p);
  Vec12 x = Vec12::Zero();
  x(4) = 0.5;  // nose down
  EXPECT_LT(model.acceleration(x, Vec6::Zero(), Vec3::Zero())(4), 0.0);
  Peaks peaks;
  const Vec12 end = integrateFossen(model, x, Vec6::Zero(), Vec3::Zero(), 0.01, 60.0,
                                    [&](double t, const Vec12& s) {
                                      if (t <= 10.0) peaks.early = std::max(peaks.early, std::abs(s(4)));
                                      if (t >= 50.0) peaks.late = std::max(peaks.late, std::abs(s(4)));
                                    });
  EXPECT_LT(peaks.late, 0.1 * peaks.early);
  EXPECT_LT(std::abs(end(4)), 0.02);
  EXPECT_GT(end(2), 1.0);  // it floated up
}

TEST(Physics, TopHeavyVehicleCapsizes) {
  // Counter-check of the sign: COB below the COG makes upright unstable; a 0.05 rad roll grows.
  VehicleParams p;
  p.r_b = Vec3(0.0, 0.0, -0.02);
  const FossenModel model(p);
  Vec12 x = Vec12::Zero();
  x(3) = 0.05;
  double max_roll = 0.0;
  integrateFossen(model, x, Vec6::Zero(), Vec3::Zero(), 0.01, 10.0,
                  [&](double, const Vec12& s) { max_roll = std::max(max_roll, std::abs(s(3))); });
  EXPECT_GT(max_roll, 1.0);
}

TEST(Physics, HeavyVehicleSinksInZUp) {
  // W − B = 10 N: g_z = W − B > 0 on the left of (2.5), so the heave force is −10 N in z-up.
  VehicleParams p;
  p.weight = p.buoyancy + 10.0;
  // Fossen model: terminal heave from D_L w + D_Q |w| w = −10.
  const FossenModel fossen(p);
  const double dl = p.linear_damping(2), dq = p.quadratic_damping(2);
  const double w_terminal = -(-dl + std::sqrt(dl * dl + 4.0 * dq * 10.0)) / (2.0 * dq);
  double prev_z = -2.0;
  bool monotone = true;
  Vec12 x0 = Vec12::Zero();
  x0(2) = -2.0;
  const Vec12 end = integrateFossen(fossen, x0, Vec6::Zero(), Vec3::Zero(), 0.01, 30.0,
                                    [&](double, const Vec12& s) {
                                      if (s(2) >= prev_z) monotone = false;
                                      prev_z = s(2);
                                    });
  EXPECT_TRUE(monotone);
  EXPECT_NEAR(end(8), w_terminal, 1e-8);
  EXPECT_LT(end(2), -2.0 + 30.0 * w_terminal * 0.8);
  // MPC model: linear damping only, w = −10 / 5.18.
  const DiscreteModel dm(MpcModel(p, thesisModel()), 0.05, Integrator::kRk4);
  Vec12 x = x0;
  for (int i = 0; i < 2000; ++i) x = dm.step(x, Vec8::Zero());
  EXPECT_NEAR(x(8), -10.0 / 5.18, 1e-8);
  EXPECT_LT(x(2), -100.0);
}

}  // namespace
}  // namespace auv_docking
