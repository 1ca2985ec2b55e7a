// UnderwaterSimulator (docs/model.md) against a high-accuracy RK4 integration of the same full
// Fossen model, plus the physical facts: added-mass stability, saturation, lag, energy, buoyancy.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <thread>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/fossen_model.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/sim/simulator.h"

namespace auv_docking {
namespace {

constexpr double kDeg = M_PI / 180.0;

Vec12 stateAt(const Vec3& p, const Vec3& rpy, const Vec3& v = Vec3::Zero(), const Vec3& w = Vec3::Zero()) {
  Vec12 x;
  x << p, rpy, v, w;
  return x;
}

double ramp(double t, double t0, double t1) { return t <= t0 ? 0.0 : t >= t1 ? 1.0 : (t - t0) / (t1 - t0); }
double window(double t, double t0, double t1) { return (t >= t0 && t < t1) ? 1.0 : 0.0; }

// A 10 s schedule of steps and ramps on different thrusters, exciting all six DOF.
Vec8 thrustSchedule(double t) {
  Vec8 f = Vec8::Zero();
  f(0) = 20.0 * window(t, 0.5, 4.0);
  f(1) = 30.0 * ramp(t, 1.0, 3.0) * window(t, 0.0, 6.0);
  f(2) = -15.0 * window(t, 2.0, 7.0);
  f(3) = 12.0 * ramp(t, 6.0, 9.0);
  f(4) = -10.0 * window(t, 5.0, 9.0) + 8.0 * window(t, 0.2, 2.5);
  f(5) = 25.0 * window(t, 3.0, 5.0);
  f(6) = 18.0 * ramp(t, 0.0, 4.0) * window(t, 0.0, 8.0);
  f(7) = -20.0 * ramp(t, 4.5, 6.0);
  return f;
}

Vec6 dsWrenchSchedule(double t) {
  Vec6 w = Vec6::Zero();
  w << -1.0, 4.0, 0.0, 0.0, 0.0, 1.0;
  w *= window(t, 0.0, 1.5);                 // the lateral scenario's wrench
  w(2) = -5.0 * window(t, 1.0, 6.0) + 3.0 * ramp(t, 6.0, 8.0);  // vertical push
  w(3) = 0.3 * window(t, 2.0, 3.0);
  w(4) = -0.2 * window(t, 4.0, 5.5);
  return w;
}

// RK4 of ẋ = FossenModel::stateDerivative with a body wrench held (zero-order) over each `hold`
// interval, like the simulator's commands.
Vec12 integrateReference(const FossenModel& model, Vec12 x, double duration, double dt, double hold,
                         const std::function<Vec6(double, const Vec12&)>& tau_body, const Vec3& current,
                         const std::function<void(double, const Vec12&)>& observe) {
  const long n_hold = std::lround(duration / hold);
  const long sub = std::lround(hold / dt);
  for (long k = 0; k < n_hold; ++k) {
    const double t_k = k * hold;
    // The wrench is held for the interval; a world wrench is rotated with the state, so the
    // callback gets the state.
    auto f = [&](const Vec12& xs) { return model.stateDerivative(xs, tau_body(t_k, xs), current); };
    for (long s = 0; s < sub; ++s) {
      const Vec12 k1 = f(x);
      const Vec12 k2 = f(x + 0.5 * dt * k1);
      const Vec12 k3 = f(x + 0.5 * dt * k2);
      const Vec12 k4 = f(x + dt * k3);
      x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    observe((k + 1) * hold, x);
  }
  return x;
}

struct Errors {
  double position = 0.0;  // [m]
  double attitude = 0.0;  // [rad]
  double linear_velocity = 0.0;
  double angular_velocity = 0.0;
  void add(const Vec12& sim, const Vec12& ref) {
    position = std::max(position, (sim.head<3>() - ref.head<3>()).norm());
    attitude = std::max(attitude, rotationAngleBetween(rotation(sim.segment<3>(3)), rotation(ref.segment<3>(3))));
    linear_velocity = std::max(linear_velocity, (sim.segment<3>(6) - ref.segment<3>(6)).norm());
    angular_velocity = std::max(angular_velocity, (sim.segment<3>(9) - ref.segment<3>(9)).norm());
  }
};

VehicleConfig defaultConfig() { return VehicleConfig{}; }

// The AUV under the thrust schedule with a nonzero current, both vehicles, against RK4 (1e-4 s).
Errors compareAuv(const VehicleConfig& cfg, const SimSettings& settings, double* travelled) {
  const Vec3 current(0.15, -0.10, 0.05);
  const Vec12 x0 = stateAt(Vec3(3.5, 0.4, -2.3), Vec3(0.05, -0.03, M_PI - 0.1), Vec3(0.1, 0.0, 0.0));
  const Vec12 x_ds0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  UnderwaterSimulator sim(settings, cfg, cfg, x0, x_ds0);
  sim.setCurrent(current);
  const double hold = 0.01;  // control period
  const FossenModel model(cfg.params);
  std::vector<Vec12> ref_states;
  integrateReference(
      model, x0, 10.0, 1e-4, hold, [&](double t, const Vec12&) -> Vec6 { return cfg.params.tcm * thrustSchedule(t); },
      current, [&](double, const Vec12& x) { ref_states.push_back(x); });
  Errors e;
  for (size_t k = 0; k < ref_states.size(); ++k) {
    sim.setThrustCommand(thrustSchedule(k * hold));
    sim.advance(hold);
    e.add(sim.auvState(), ref_states[k]);
  }
  EXPECT_NEAR(sim.time(), 10.0, 1e-9);
  if (travelled) *travelled = (ref_states.back().head<3>() - x0.head<3>()).norm();
  return e;
}

TEST(UnderwaterSimulator, AuvMatchesRk4OfFullModelWithCurrent) {
  double travelled = 0.0;
  const Errors e = compareAuv(defaultConfig(), SimSettings{}, &travelled);
  std::cout << "[sim] AUV vs RK4: position " << e.position * 1e3 << " mm, attitude " << e.attitude / kDeg
            << " deg, v " << e.linear_velocity << " m/s, w " << e.angular_velocity << " rad/s (travelled "
            << travelled << " m)\n";
  EXPECT_GT(travelled, 1.0);  // the schedule really moves the vehicle
  EXPECT_LT(e.position, 1e-3);
  EXPECT_LT(e.attitude, 0.1 * kDeg);
}

TEST(UnderwaterSimulator, AuvMatchesRk4WithOffsetCogCobAndAsymmetricInertia) {
  // General parameters: r_g ≠ 0 (the ODE body sits at the COG, the state at the body origin),
  // r_b above r_g (righting moment), W ≠ B, unequal inertias (gyroscopic terms matter).
  VehicleConfig cfg;
  cfg.params.r_g = Vec3(0.01, -0.015, -0.02);
  cfg.params.r_b = Vec3(0.0, 0.0, 0.02);
  cfg.params.buoyancy = cfg.params.weight + 2.0;
  cfg.params.inertia = Vec3(0.16, 0.26, 0.33);
  const Errors e = compareAuv(cfg, SimSettings{}, nullptr);
  std::cout << "[sim] AUV (r_g, r_b, W!=B, asym. inertia) vs RK4: position " << e.position * 1e3 << " mm, attitude "
            << e.attitude / kDeg << " deg\n";
  EXPECT_LT(e.position, 1e-3);
  EXPECT_LT(e.attitude, 0.1 * kDeg);
}

// With a thruster lag the applied thrust is the exact first-order response to the held commands;
// the reference integrates f(t) = f_cmd + (f_k − f_cmd) e^{−(t − t_k)/T} inside every RK4 stage.
TEST(UnderwaterSimulator, LaggedThrustersMatchRk4OfTheLaggedModel) {
  VehicleConfig cfg;
  const double T_lag = 0.15;
  cfg.params.thruster_time_constant = T_lag;
  const Vec3 current(0.05, 0.1, 0.0);
  const Vec12 x0 = stateAt(Vec3(3.5, 0.4, -2.3), Vec3(0.0, 0.0, M_PI));
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, stateAt(Vec3(0, 0, -2), Vec3::Zero()));
  sim.setCurrent(current);
  const FossenModel model(cfg.params);
  const double hold = 0.02, dt = 1e-4;
  Vec12 x = x0;
  Vec8 f_k = Vec8::Zero();
  Errors e;
  for (int k = 0; k < 500; ++k) {
    const Vec8 cmd = thrustSchedule(k * hold);
    auto deriv = [&](const Vec12& xs, double tau_t) {
      const Vec8 f = cmd + (f_k - cmd) * std::exp(-tau_t / T_lag);
      return model.stateDerivative(xs, cfg.params.tcm * f, current);
    };
    for (int j = 0; j < static_cast<int>(std::lround(hold / dt)); ++j) {
      const double s0 = j * dt;
      const Vec12 k1 = deriv(x, s0);
      const Vec12 k2 = deriv(x + 0.5 * dt * k1, s0 + 0.5 * dt);
      const Vec12 k3 = deriv(x + 0.5 * dt * k2, s0 + 0.5 * dt);
      const Vec12 k4 = deriv(x + dt * k3, s0 + dt);
      x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    f_k = cmd + (f_k - cmd) * std::exp(-hold / T_lag);
    sim.setThrustCommand(cmd);
    sim.advance(hold);
    ASSERT_LT((sim.appliedThrust() - f_k).cwiseAbs().maxCoeff(), 1e-9);
    e.add(sim.auvState(), x);
  }
  std::cout << "[sim] lagged AUV vs RK4: position " << e.position * 1e3 << " mm, attitude " << e.attitude / kDeg << " deg\n";
  EXPECT_LT(e.position, 1e-3);
  EXPECT_LT(e.attitude, 0.1 * kDeg);
}

// Halving the step divides the error by ~4 with Heun (second order) and by ~2 with ODE's plain
// semi-implicit Euler (first order).
TEST(UnderwaterSimulator, ConvergenceOrderOfBothIntegrators) {
  for (SimIntegrator integrator : {SimIntegrator::kHeun, SimIntegrator::kSemiImplicitEuler}) {
    const bool heun = integrator == SimIntegrator::kHeun;
    SCOPED_TRACE(heun ? "Heun" : "semi-implicit Euler");
    SimSettings coarse, fine;
    coarse.integrator = fine.integrator = integrator;
    coarse.step = 0.002;
    fine.step = 0.001;
    const Errors e_coarse = compareAuv(defaultConfig(), coarse, nullptr);
    const Errors e_fine = compareAuv(defaultConfig(), fine, nullptr);
    const double ratio = e_coarse.position / e_fine.position;
    std::cout << "[sim] " << (heun ? "Heun" : "semi-implicit Euler") << ": position error " << e_coarse.position * 1e3
              << " mm at 2 ms, " << e_fine.position * 1e3 << " mm at 1 ms (ratio " << ratio << "), attitude "
              << e_fine.attitude / kDeg << " deg at 1 ms\n";
    if (heun) {
      EXPECT_GT(ratio, 3.5);
      EXPECT_LT(ratio, 4.5);
    } else {
      EXPECT_GT(ratio, 1.8);
      EXPECT_LT(ratio, 2.2);
      EXPECT_LT(e_fine.position, 2e-2);  // still a consistent scheme, just first order
    }
  }
}

TEST(UnderwaterSimulator, DsUnderDisturbanceWrenchMatchesRk4) {
  const VehicleConfig cfg = defaultConfig();
  const Vec3 current(-0.1, 0.2, 0.0);
  const Vec12 x_ds0 = stateAt(Vec3(0, 0, -2), Vec3(0.0, 0.0, 0.3));
  // The AUV starts at rest relative to the water (moving with the current).
  const Vec3 auv_rpy(0.0, 0.0, M_PI);
  const Vec12 x_auv0 = stateAt(Vec3(3.5, 0.4, -2.3), auv_rpy, rotation(auv_rpy).transpose() * current);
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x_auv0, x_ds0);
  sim.setCurrent(current);
  const double hold = 0.01;
  const FossenModel model(cfg.params);
  std::vector<Vec12> ref;
  // The world wrench is rotated into the body frame with the state at the start of each
  // simulator step; over a 1e-4 s RK4 sub-step we rotate with the current state (the difference
  // is far below the tolerance).
  integrateReference(
      model, x_ds0, 10.0, 1e-4, hold,
      [&](double t, const Vec12& x) -> Vec6 {
        const Mat3 R = rotation(x.segment<3>(3));
        const Vec6 w = dsWrenchSchedule(t);
        Vec6 tau;
        tau << R.transpose() * w.head<3>(), R.transpose() * w.tail<3>();
        return tau;
      },
      current, [&](double, const Vec12& x) { ref.push_back(x); });
  Errors e;
  for (size_t k = 0; k < ref.size(); ++k) {
    sim.setDsDisturbance(dsWrenchSchedule(k * hold));
    sim.advance(hold);
    e.add(sim.dsState(), ref[k]);
  }
  std::cout << "[sim] DS vs RK4: position " << e.position * 1e3 << " mm, attitude " << e.attitude / kDeg << " deg\n";
  EXPECT_GT((ref.back().head<3>() - x_ds0.head<3>()).norm(), 1.0);
  EXPECT_LT(e.position, 1e-3);
  EXPECT_LT(e.attitude, 0.1 * kDeg);
  // The AUV, with no thrust and at rest in the water, drifted with the current only.
  const Vec12 x_auv = sim.auvState();
  const Vec3 v_world = rotation(x_auv.segment<3>(3)) * x_auv.segment<3>(6);
  EXPECT_LT((v_world - current).norm(), 1e-9);
  EXPECT_LT((x_auv.head<3>() - (x_auv0.head<3>() + 10.0 * current)).norm(), 1e-9);
  EXPECT_LT(rotationAngleBetween(rotation(x_auv.segment<3>(3)), rotation(auv_rpy)), 1e-9);
}

// Heave step on an upright AUV with added mass > rigid mass (14.6 vs 11.5 kg): no oscillation, the
// heave velocity rises monotonically to the analytic terminal value D_L w + D_Q w² = Z.
TEST(UnderwaterSimulator, HeaveStepWithAddedMassLargerThanRigidMassIsStableAndMonotone) {
  const VehicleConfig cfg = defaultConfig();
  const VehicleParams& p = cfg.params;
  ASSERT_GT(p.added_mass(2), p.mass);
  const double Z = 40.0;
  Vec6 tau;
  tau << 0, 0, Z, 0, 0, 0;
  // Thrusts producing a pure heave force (least squares on the 6×8 TCM).
  const Vec8 f = p.tcm.completeOrthogonalDecomposition().solve(tau);
  ASSERT_LT((p.tcm * f - tau).norm(), 1e-9);
  ASSERT_LT(f.cwiseAbs().maxCoeff(), p.thrust_max);
  const double w_terminal =
      (-p.linear_damping(2) + std::sqrt(p.linear_damping(2) * p.linear_damping(2) + 4.0 * p.quadratic_damping(2) * Z)) /
      (2.0 * p.quadratic_damping(2));

  for (double step : {0.001, 0.01, 0.05}) {
   for (SimIntegrator integrator : {SimIntegrator::kHeun, SimIntegrator::kSemiImplicitEuler}) {
    const bool heun = integrator == SimIntegrator::kHeun;
    SCOPED_TRACE("step " + std::to_string(step) + (heun ? " Heun" : " semi-implicit Euler"));
    SimSettings s;
    s.step = step;
    s.integrator = integrator;
    const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
    UnderwaterSimulator sim(s, cfg, cfg, x0, x0);
    sim.setThrustCommand(f);
    sim.advance(step);
    // The first (Heun) step uses the acceleration with m + Z_ẇ, not m alone: the added mass is
    // inside ν̇ at the current state, not a one-step-late force.
    const double M_z = p.mass + p.added_mass(2);
    const double a0 = Z / M_z;
    const double w_pred = step * a0;
    const double a1 = (Z - p.linear_damping(2) * w_pred - p.quadratic_damping(2) * w_pred * w_pred) / M_z;
    EXPECT_NEAR(sim.auvState()(8), heun ? 0.5 * step * (a0 + a1) : step * a0, 1e-12);
    EXPECT_LT(sim.auvState()(8), 0.6 * step * Z / p.mass);
    double w_prev = sim.auvState()(8);
    for (int k = 0; k < static_cast<int>(std::lround(20.0 / step)); ++k) {
      sim.advance(step);
      const double w = sim.auvState()(8);
      ASSERT_GE(w, w_prev - 1e-12) << "heave velocity decreased at t = " << sim.time();
      ASSERT_LE(w, w_terminal + 1e-9) << "overshoot at t = " << sim.time();
      w_prev = w;
    }
    EXPECT_NEAR(w_prev, w_terminal, 1e-6);
    const Vec12 x = sim.auvState();
    EXPECT_LT(x.segment<3>(3).norm(), 1e-9);  // pure heave: no rotation
    EXPECT_LT(x.segment<2>(6).norm(), 1e-9);
   }
  }
}

TEST(UnderwaterSimulator, SaturatesCommandsToTheThrustBounds) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  UnderwaterSimulator sim_bound(SimSettings{}, cfg, cfg, x0, x0);
  Vec8 f = Vec8::Zero();
  f(0) = 100.0;
  f(5) = -100.0;
  f(6) = 10.0;
  sim.setThrustCommand(f);
  EXPECT_DOUBLE_EQ(sim.appliedThrust()(0), 40.0);
  EXPECT_DOUBLE_EQ(sim.appliedThrust()(5), -40.0);
  EXPECT_DOUBLE_EQ(sim.appliedThrust()(6), 10.0);
  Vec8 f_bound = f;
  f_bound(0) = 40.0;
  f_bound(5) = -40.0;
  sim_bound.setThrustCommand(f_bound);
  sim.advance(2.0);
  sim_bound.advance(2.0);
  EXPECT_LT((sim.auvState() - sim_bound.auvState()).norm(), 1e-12);  // 100 N moved it like 40 N
  EXPECT_GT(sim.auvState().head<3>().norm(), 0.1);
}

TEST(UnderwaterSimulator, FirstOrderThrusterLagReaches63PercentAfterOneTimeConstant) {
  VehicleConfig cfg;
  cfg.params.thruster_time_constant = 0.2;
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  Vec8 f = Vec8::Constant(20.0);
  f(3) = -100.0;  // saturated first, then lagged
  sim.setThrustCommand(f);
  EXPECT_DOUBLE_EQ(sim.appliedThrust()(0), 0.0);
  sim.advance(0.2);
  const double frac = 1.0 - std::exp(-1.0);
  EXPECT_NEAR(sim.appliedThrust()(0), 20.0 * frac, 1e-9);
  EXPECT_NEAR(sim.appliedThrust()(3), -40.0 * frac, 1e-9);
  EXPECT_NEAR(frac, 0.632, 1e-3);
  // The result does not depend on the step (exact discretisation): 0.2 s in 7 ms steps.
  SimSettings coarse;
  coarse.step = 0.007;
  UnderwaterSimulator sim2(coarse, cfg, cfg, x0, x0);
  sim2.setThrustCommand(f);
  sim2.advance(0.2);
  EXPECT_NEAR(sim2.appliedThrust()(0), 20.0 * frac, 1e-9);
  sim.advance(2.0);
  EXPECT_NEAR(sim.appliedThrust()(0), 20.0, 20.0 * std::exp(-11.0) + 1e-9);
}

// thrustImpulse() is ∫ f dt of the applied thrust: a held command's impulse without lag, the
// lagged response's exact integral f_c (t − T (1 − e^{−t/T})) with it; the difference of two
// readings over their gap is the mean thrust in between (the offset-free MPC's feedback).
TEST(UnderwaterSimulator, ThrustImpulseIsTheIntegralOfTheAppliedThrust) {
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  VehicleConfig cfg;
  {
    UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
    sim.setThrustCommand(Vec8::Constant(10.0));
    sim.advance(0.013);  // the command changes part-way into a 20 ms period
    const Vec8 i0 = sim.thrustImpulse();
    EXPECT_NEAR(i0(0), 0.13, 1e-12);
    sim.setThrustCommand(Vec8::Constant(-100.0));  // saturated to −40 N
    sim.advance(0.007);
    EXPECT_NEAR(sim.thrustImpulse()(5), 0.13 - 40.0 * 0.007, 1e-12);
    EXPECT_NEAR((sim.thrustImpulse()(2) - 0.0) / 0.02, (10.0 * 0.013 - 40.0 * 0.007) / 0.02, 1e-9);
    sim.reset(x0, x0);
    EXPECT_EQ(sim.thrustImpulse().norm(), 0.0);
  }
  cfg.params.thruster_time_constant = 0.2;
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  sim.setThrustCommand(Vec8::Constant(20.0));
  sim.advance(0.3);
  const double T = 0.2, t = 0.3;
  EXPECT_NEAR(sim.thrustImpulse()(7), 20.0 * (t - T * (1.0 - std::exp(-t / T))), 1e-9);
}

// With zero input, zero current and g = 0, the kinetic energy ½ νᵀ M ν (M = M_RB + M_A) decays:
// C_RB and C_A are skew-symmetric, so dE/dt = −νᵀ D(ν) ν < 0.
TEST(UnderwaterSimulator, EnergyDecaysWithZeroInput) {
  const VehicleConfig cfg = defaultConfig();
  const FossenModel model(cfg.params);
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3(0.2, -0.1, 0.5), Vec3(0.5, -0.3, 0.2), Vec3(0.8, -0.6, 1.0));
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  auto energy = [&](const Vec12& x) {
    const Vec6 nu = x.segment<6>(6);
    return 0.5 * nu.dot(model.massMatrix() * nu);
  };
  const double e0 = energy(sim.auvState());
  double e_prev = e0;
  for (int k = 0; k < 2000; ++k) {
    sim.advance(0.01);
    const double e = energy(sim.auvState());
    ASSERT_LT(e, e_prev) << "energy rose at t = " << sim.time();
    e_prev = e;
    ASSERT_LT((sim.dsState() - sim.auvState()).norm(), 1e-12);  // the DS is the same vehicle
  }
  EXPECT_LT(e_prev, 0.01 * e0);
}

TEST(UnderwaterSimulator, NeutrallyBuoyantVehicleAtRestStaysAtRest) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x_auv0 = stateAt(Vec3(3.5, 0.4, -2.3), Vec3(0.1, -0.2, M_PI));
  const Vec12 x_ds0 = stateAt(Vec3(0, 0, -2), Vec3(0.0, 0.0, -0.4));
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x_auv0, x_ds0);
  sim.advance(10.0);
  EXPECT_NEAR(sim.time(), 10.0, 1e-9);
  EXPECT_LT((sim.auvState() - x_auv0).norm(), 1e-12);
  EXPECT_LT((sim.dsState() - x_ds0).norm(), 1e-12);
}

TEST(UnderwaterSimulator, BuoyancyAboveGravityRightsARolledVehicle) {
  VehicleConfig cfg;
  cfg.params.r_b = Vec3(0.0, 0.0, 0.02);  // COB 2 cm above the COG (z up)
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3(0.4, 0.0, 0.0));
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  double max_late = 0.0;
  for (int k = 0; k < 3000; ++k) {
    sim.advance(0.01);
    if (sim.time() > 25.0) max_late = std::max(max_late, std::abs(sim.auvState()(3)));
  }
  EXPECT_LT(max_late, 0.05);  // the righting moment brought the roll back from 0.4 rad
  EXPECT_LT(std::abs(sim.auvState()(4)), 1e-9);
}

// The DS takes its centre of buoyancy from station_r_b (stationParams), the AUV from params. In a
// steady current the unballasted station (COB at the COG) keeps pitching (the Munk moment of its
// unequal added masses), the ballasted one stays near level; the AUV, with the AUV's r_b, is not
// righted when the station is.
TEST(UnderwaterSimulator, BallastedStationHoldsItsAttitudeInACurrentWhereAnUnballastedOneTurns) {
  auto peak_ds_tilt = [](const VehicleConfig& cfg, double* auv_roll_end) {
    const Vec3 current(0.2, -0.03, 0.0);
    // The DS at rest, slightly pitched, as the campaign's current starts on it: while the water
    // moves past it the Munk moment grows the pitch.
    const Vec12 x_ds0 = stateAt(Vec3(0, 0, -2), Vec3(0.0, 0.03, 0.0));
    const Vec12 x_auv0 = stateAt(Vec3(3.5, 0.4, -2.3), Vec3(0.2, 0.0, M_PI));
    UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x_auv0, x_ds0);
    sim.setCurrent(current);
    double peak = 0.0;
    for (int k = 0; k < 1000; ++k) {
      sim.advance(0.02);
      const Vec12 x = sim.dsState();
      peak = std::max({peak, std::abs(x(3)), std::abs(x(4))});
    }
    *auv_roll_end = sim.auvState()(3);
    return peak;
  };
  VehicleConfig unballasted;  // station_r_b = r_g = 0
  VehicleConfig ballasted;
  ballasted.station_r_b = Vec3(0.0, 0.0, 0.02);
  double auv_roll_a = 0.0, auv_roll_b = 0.0;
  const double free_peak = peak_ds_tilt(unballasted, &auv_roll_a);
  const double ballasted_peak = peak_ds_tilt(ballasted, &auv_roll_b);
  EXPECT_GT(free_peak, 12.0 * kDeg) << "the unballasted station turns in the current";
  EXPECT_LT(ballasted_peak, 3.0 * kDeg) << "the righting moment holds it near level";
  // The AUV has no righting moment in either run: its roll is not brought back.
  EXPECT_GT(std::abs(auv_roll_b), 0.1);
  EXPECT_NEAR(auv_roll_a, auv_roll_b, 1e-9);
}

TEST(UnderwaterSimulator, HeavyVehicleSinksAtTheTerminalVelocity) {
  VehicleConfig cfg;
  cfg.params.buoyancy = cfg.params.weight - 5.0;
  const VehicleParams& p = cfg.params;
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  sim.advance(20.0);
  const double w_terminal = (-p.linear_damping(2) + std::sqrt(std::pow(p.linear_damping(2), 2) + 4.0 * p.quadratic_damping(2) * 5.0)) /
                            (2.0 * p.quadratic_damping(2));
  EXPECT_NEAR(sim.auvState()(8), -w_terminal, 1e-6);
  EXPECT_LT(sim.auvState()(2), -2.5);
}

TEST(UnderwaterSimulator, AdvanceHandlesRemaindersExactly) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  UnderwaterSimulator a(SimSettings{}, cfg, cfg, x0, x0);
  UnderwaterSimulator b(SimSettings{}, cfg, cfg, x0, x0);
  Vec8 f = Vec8::Constant(10.0);
  a.setThrustCommand(f);
  b.setThrustCommand(f);
  for (int k = 0; k < 300; ++k) a.advance(0.0033);
  b.advance(0.99);
  EXPECT_NEAR(a.time(), 0.99, 1e-12);
  EXPECT_NEAR(b.time(), 0.99, 1e-12);
  EXPECT_LT((a.auvState() - b.auvState()).head<3>().norm(), 1e-5);
}

TEST(UnderwaterSimulator, FramesPutTheConnectorsTogetherAtTheDockedPose) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x_ds = stateAt(Vec3(1.0, -2.0, -3.0), Vec3(0.1, -0.05, 0.7));
  const Vec12 x_dp = dockedPoseState(x_ds, cfg.docking.dockedPoseInDs());
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x_dp, x_ds);
  const VehicleFrames auv = sim.auvFrames(), ds = sim.dsFrames();
  EXPECT_LT((auv.connector.p - ds.connector.p).norm(), 1e-9);
  // Coincident connectors, rotated π in yaw (η_ac^dc).
  const Mat3 R_dc_ac = ds.connector.R().transpose() * auv.connector.R();
  EXPECT_LT((R_dc_ac - rotation(Vec3(0, 0, M_PI))).norm(), 1e-9);
  EXPECT_LT((auv.camera.p - bodyPointInWorld(sim.auvState(), cfg.camera.position_in_body)).norm(), 1e-12);
  EXPECT_LT(rotationAngleBetween(auv.camera.R(), auv.body.R()), 1e-12);
  EXPECT_TRUE(isDocked(sim.auvState(), sim.dsState(), cfg.docking));
}

TEST(UnderwaterSimulator, ResetRestoresTheInitialConditions) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3(0, 0, 1.0));
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  sim.setThrustCommand(Vec8::Constant(15.0));
  sim.setCurrent(Vec3(0.3, 0, 0));
  sim.setDsDisturbance(Vec6::Constant(1.0));
  sim.advance(1.0);
  sim.reset(x0, x0);
  EXPECT_EQ(sim.time(), 0.0);
  EXPECT_EQ(sim.appliedThrust().norm(), 0.0);
  sim.advance(1.0);
  EXPECT_LT((sim.auvState() - x0).norm(), 1e-12);
  EXPECT_LT((sim.dsState() - x0).norm(), 1e-12);
}

TEST(UnderwaterSimulator, RejectsBadInputNamingTheKeyAndValue) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  SimSettings bad;
  bad.step = -0.001;
  try {
    UnderwaterSimulator sim(bad, cfg, cfg, x0, x0);
    FAIL() << "no error for a negative step";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sim.step"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-0.001"), std::string::npos) << e.what();
  }
  VehicleConfig bad_lag;
  bad_lag.params.thruster_time_constant = -1.0;
  EXPECT_THROW(UnderwaterSimulator(SimSettings{}, bad_lag, cfg, x0, x0), ConfigError);
  VehicleConfig bad_mass;
  bad_mass.params.mass = 0.0;
  EXPECT_THROW(UnderwaterSimulator(SimSettings{}, cfg, bad_mass, x0, x0), ConfigError);
  Vec12 x_nan = x0;
  x_nan(4) = std::nan("");
  EXPECT_THROW(UnderwaterSimulator(SimSettings{}, cfg, cfg, x_nan, x0), std::invalid_argument);

  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  Vec8 f = Vec8::Constant(5.0);
  sim.setThrustCommand(f);
  f(2) = std::nan("");
  EXPECT_THROW(sim.setThrustCommand(f), std::invalid_argument);
  EXPECT_TRUE(sim.appliedThrust().allFinite());  // the last good command stays
  EXPECT_DOUBLE_EQ(sim.appliedThrust()(2), 5.0);
  EXPECT_THROW(sim.advance(-1.0), std::invalid_argument);
}

// Pitch exactly at the Euler singularity θ = π/2 (and spinning through it): nothing breaks, the
// kinetic energy still decays, the state stays finite and θ within [−π/2, π/2].
TEST(UnderwaterSimulator, PassesThroughPitchSingularity) {
  const VehicleConfig cfg = defaultConfig();
  const FossenModel model(cfg.params);
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3(0.0, M_PI / 2, 0.0), Vec3(0.3, 0, 0), Vec3(0.0, 1.5, 0.2));
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x0, x0);
  auto energy = [&](const Vec12& x) { return 0.5 * x.segment<6>(6).dot(model.massMatrix() * x.segment<6>(6)); };
  double e_prev = energy(sim.auvState());
  for (int k = 0; k < 500; ++k) {
    sim.advance(0.01);
    const Vec12 x = sim.auvState();
    ASSERT_TRUE(x.allFinite());
    ASSERT_LE(std::abs(x(4)), M_PI / 2 + 1e-12);
    const double e = energy(x);
    ASSERT_LT(e, e_prev);
    e_prev = e;
  }
}

// Simulators in different threads (in-process campaigns) are independent and deterministic.
TEST(UnderwaterSimulator, ThreadsGiveTheSameResultAsSerial) {
  const VehicleConfig cfg = defaultConfig();
  auto run = [&cfg]() {
    UnderwaterSimulator sim(SimSettings{}, cfg, cfg, stateAt(Vec3(3.5, 0.4, -2.3), Vec3(0, 0, M_PI)),
                            stateAt(Vec3(0, 0, -2), Vec3::Zero()));
    sim.setCurrent(Vec3(0.1, 0.05, 0.0));
    for (int k = 0; k < 300; ++k) {
      sim.setThrustCommand(thrustSchedule(k * 0.01));
      sim.setDsDisturbance(dsWrenchSchedule(k * 0.01));
      sim.advance(0.01);
    }
    Eigen::Matrix<double, 24, 1> out;
    out << sim.auvState(), sim.dsState();
    return out;
  };
  const auto serial = run();
  Eigen::Matrix<double, 24, 1> a, b;
  std::thread ta([&] { a = run(); });
  std::thread tb([&] { b = run(); });
  ta.join();
  tb.join();
  EXPECT_EQ((a - serial).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((b - serial).cwiseAbs().maxCoeff(), 0.0);
}

// Prints the simulator's speed (10 s at 1 kHz, both bodies) on a run whose motion is known in
// closed form, and checks the motion: the AUV pushed from rest by a constant surge thrust and
// the DS by a constant surge force (COG and COB at the origin, W = B: pure surge), each follows
// m u' = F - d_l u - d_q u|u|, a Riccati equation. With the roots u1 > 0 > u2 of
// d_q u^2 + d_l u - F = 0 and k = d_q (u1 - u2) / m: u(t) = (u1 - r u2) / (1 - r), r = (u1 / u2)
// e^{-k t}, and x(t) - x(0) = u1 t + ((u1 - u2) / k) ln((1 - r) / (1 - u1 / u2)).
struct SurgeReference {
  double m, dl, dq, force;
  double root(double sign) const { return (-dl + sign * std::sqrt(dl * dl + 4.0 * dq * force)) / (2.0 * dq); }
  double r(double t) const { return root(1) / root(-1) * std::exp(-dq * (root(1) - root(-1)) / m * t); }
  double velocity(double t) const { return (root(1) - r(t) * root(-1)) / (1.0 - r(t)); }
  double distance(double t) const {
    const double k = dq * (root(1) - root(-1)) / m;
    return root(1) * t + (root(1) - root(-1)) / k * std::log((1.0 - r(t)) / (1.0 - r(0.0)));
  }
};

TEST(UnderwaterSimulator, ReportsSpeed) {
  VehicleConfig cfg = defaultConfig();
  cfg.params.r_g = Vec3::Zero();
  cfg.params.r_b = Vec3::Zero();
  cfg.params.buoyancy = cfg.params.weight;
  const VehicleParams& p = cfg.params;
  Vec6 surge = Vec6::Zero();
  surge(0) = 20.0;
  const Vec8 f = p.tcm.completeOrthogonalDecomposition().solve(surge);
  ASSERT_LT((p.tcm * f - surge).norm(), 1e-10);
  ASSERT_LE(f.cwiseAbs().maxCoeff(), p.thrust_max);
  Vec6 ds_push = Vec6::Zero();
  ds_push(0) = 5.0;
  const Vec12 x_auv0 = stateAt(Vec3(3.5, 0.4, -2.3), Vec3::Zero());
  const Vec12 x_ds0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  UnderwaterSimulator sim(SimSettings{}, cfg, cfg, x_auv0, x_ds0);
  const SurgeReference auv{p.mass + p.added_mass(0), p.linear_damping(0), p.quadratic_damping(0), surge(0)};
  const SurgeReference ds{p.mass + p.added_mass(0), p.linear_damping(0), p.quadratic_damping(0), ds_push(0)};
  // Heun's global error is O(h^2): with h = 1 ms and rates k of order 1/s it is about (k h)^2 of
  // the speed, orders below these tolerances; a wrong mass, added mass or damping term, a
  // missing half kick or a thrust applied one step late moves the curve by far more.
  const double tol_speed = 1e-5 * auv.root(1), tol_distance = 1e-5 * auv.root(1);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k <= 1000; ++k) {
    sim.setThrustCommand(f);
    sim.setDsDisturbance(ds_push);
    sim.advance(0.01);
    // Pure surge of this body is an unstable equilibrium: the Munk moment of its unequal surge
    // and sway added masses turns it, so round-off grows in yaw and sway within seconds. The
    // known motion is checked over the first 4 s, while that growth is still below the round-off
    // bound; the run goes on to 10 s for the speed report.
    if (k % 100 == 0 && k <= 400) {
      const double t = 0.01 * k;
      const Vec12 a = sim.auvState(), d = sim.dsState();
      ASSERT_NEAR(a(6), auv.velocity(t), tol_speed) << "AUV surge at t = " << t;
      ASSERT_NEAR(a(0) - x_auv0(0), auv.distance(t), tol_distance * t) << "AUV distance at t = " << t;
      ASSERT_NEAR(d(6), ds.velocity(t), tol_speed) << "DS surge at t = " << t;
      ASSERT_NEAR(d(0) - x_ds0(0), ds.distance(t), tol_distance * t) << "DS distance at t = " << t;
      ASSERT_LT((a.segment<5>(7)).norm() + (d.segment<5>(7)).norm(), 1e-9) << "not pure surge at t = " << t;
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "[sim] 10 s simulated at 1 kHz (AUV + DS) in " << wall * 1e3 << " ms wall, real-time factor "
            << 10.0 / wall << "\n";
  RecordProperty("wall_ms_10s_at_1kHz", std::to_string(wall * 1e3));
  EXPECT_NEAR(sim.time(), 10.0, 1e-9);
  // Not yet at the terminal speed after 1 s: the check is on the transient.
  EXPECT_LT(auv.velocity(1.0), 0.9 * auv.root(1));
}

// Plant mismatch: the factors scale the simulated vehicles (both of them) and nothing else.
TEST(UnderwaterSimulatorPlantMismatch, FactorOneReproducesTheNominalPlantExactly) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x0 = stateAt(Vec3(3.5, 0.4, -2.3), Vec3(0.05, -0.03, M_PI - 0.1), Vec3(0.1, 0.0, 0.0));
  const Vec12 x_ds0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  SimSettings ones;
  ones.plant_mismatch.added_mass = 1.0;
  ones.plant_mismatch.damping = 1.0;
  ones.plant_mismatch.inertia = 1.0;
  UnderwaterSimulator nominal(SimSettings{}, cfg, cfg, x0, x_ds0), unit(ones, cfg, cfg, x0, x_ds0);
  for (int k = 0; k < 500; ++k) {
    for (UnderwaterSimulator* sim : {&nominal, &unit}) {
      sim->setThrustCommand(thrustSchedule(0.01 * k));
      sim->setDsDisturbance(dsWrenchSchedule(0.01 * k));
      sim->advance(0.01);
    }
  }
  EXPECT_EQ(nominal.auvState(), unit.auvState());  // bit for bit
  EXPECT_EQ(nominal.dsState(), unit.dsState());
}

TEST(UnderwaterSimulatorPlantMismatch, MoreDampingGivesTheSlowerTerminalVelocityOfTheScaledModel) {
  // Both vehicles 5 N heavy: each sinks at the w solving (k D_L) w + (k D_Q) w² = 5 N.
  VehicleConfig cfg;
  cfg.params.buoyancy = cfg.params.weight - 5.0;
  const VehicleParams& p = cfg.params;
  auto terminal = [&](double k) {
    const double dl = k * p.linear_damping(2), dq = k * p.quadratic_damping(2);
    return (-dl + std::sqrt(dl * dl + 4.0 * dq * 5.0)) / (2.0 * dq);
  };
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  const Vec12 x_ds0 = stateAt(Vec3(5, 0, -2), Vec3::Zero());
  for (double k : {0.8, 1.0, 1.2}) {
    SimSettings s;
    s.plant_mismatch.damping = k;
    UnderwaterSimulator sim(s, cfg, cfg, x0, x_ds0);
    sim.advance(20.0);
    EXPECT_NEAR(sim.auvState()(8), -terminal(k), 1e-6) << k;
    EXPECT_NEAR(sim.dsState()(8), -terminal(k), 1e-6) << k;  // the DS's plant too
  }
  EXPECT_LT(terminal(1.2), terminal(1.0));
  EXPECT_GT(terminal(0.8), terminal(1.0));
}

TEST(UnderwaterSimulatorPlantMismatch, AddedMassAndInertiaScaleTheInitialAccelerations) {
  // From rest, with no speed yet for the damping, the first 5 ms under a heave force and a yaw
  // moment accelerate at F / (m + k_a M_A,heave) and N / (k_i Izz + k_a M_A,yaw).
  const VehicleConfig cfg = defaultConfig();
  const VehicleParams& p = cfg.params;
  Vec8 f = Vec8::Zero();
  f << -8.0, 8.0, -8.0, 8.0, 5.0, 5.0, 5.0, 5.0;  // yaw moment (rows 0, 1 cancel) and heave
  const Vec6 tau = p.tcm * f;
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  const double dt = 0.005;
  auto accelerations = [&](const PlantMismatch& m) {
    SimSettings s;
    s.plant_mismatch = m;
    UnderwaterSimulator sim(s, cfg, cfg, x0, stateAt(Vec3(5, 0, -2), Vec3::Zero()));
    sim.setThrustCommand(f);
    sim.advance(dt);
    return Vec3(sim.auvState()(8) / dt, sim.auvState()(11) / dt, 0.0);
  };
  for (const PlantMismatch m : {PlantMismatch{}, PlantMismatch{1.2, 1.0, 1.0}, PlantMismatch{1.0, 1.0, 0.8},
                                PlantMismatch{0.8, 1.3, 1.2}}) {
    const Vec3 a = accelerations(m);
    const double heave = tau(2) / (p.mass + m.added_mass * p.added_mass(2));
    const double yaw = tau(5) / (m.inertia * p.inertia(2) + m.added_mass * p.added_mass(5));
    // 2 % covers the damping's and the coupling terms' share over the first 5 ms.
    EXPECT_NEAR(a(0), heave, 0.02 * std::abs(heave)) << m.added_mass << " " << m.inertia;
    EXPECT_NEAR(a(1), yaw, 0.02 * std::abs(yaw)) << m.added_mass << " " << m.inertia;
  }
  // The plant reports the vehicles it simulates: the scaled ones.
  SimSettings s;
  s.plant_mismatch = PlantMismatch{1.2, 0.9, 1.1};
  UnderwaterSimulator sim(s, cfg, cfg, x0, x0);
  EXPECT_TRUE(sim.auvConfig().params.added_mass.isApprox(1.2 * p.added_mass));
  EXPECT_TRUE(sim.dsConfig().params.linear_damping.isApprox(0.9 * p.linear_damping));
  EXPECT_TRUE(sim.dsConfig().params.quadratic_damping.isApprox(0.9 * p.quadratic_damping));
  EXPECT_TRUE(sim.auvConfig().params.inertia.isApprox(1.1 * p.inertia));
  EXPECT_DOUBLE_EQ(sim.auvConfig().params.mass, p.mass);
}

TEST(UnderwaterSimulatorPlantMismatch, BadFactorsNameTheFieldAndTheValue) {
  const VehicleConfig cfg = defaultConfig();
  const Vec12 x0 = stateAt(Vec3(0, 0, -2), Vec3::Zero());
  struct Case {
    PlantMismatch m;
    const char* field;
    const char* value;
  };
  for (const Case& c : {Case{{-0.5, 1.0, 1.0}, "sim.plant_mismatch.added_mass", "-0.5"},
                        Case{{1.0, 0.0, 1.0}, "sim.plant_mismatch.damping", "0"},
                        Case{{1.0, 1.0, std::nan("")}, "sim.plant_mismatch.inertia", "nan"}}) {
    SimSettings s;
    s.plant_mismatch = c.m;
    try {
      UnderwaterSimulator sim(s, cfg, cfg, x0, x0);
      FAIL() << "no error for " << c.field;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.value), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace auv_docking
