// Disturbance profiles (docs/scenarios.md): physical behaviour of the DS under each profile,
// integrated with the full Fossen model (2.5).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/disturbance.h"
#include "auv_docking/model/fossen_model.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {
namespace {

/** The DS of the default start (docs/scenarios.md#start-states) at rest at (0, 0, −2), yaw 0. */
Vec12 dsAtRest() {
  Vec12 x = Vec12::Zero();
  x(idx::kPos + 2) = -2.0;
  return x;
}

/** One RK4 step of the DS under a world-frame wrench and current (zero-order hold over dt). */
Vec12 stepDs(const FossenModel& model, const Vec12& x, const Vec6& wrench_world,
             const Vec3& current_world, double dt) {
  auto f = [&](const Vec12& xs) {
    const Mat3 R = rotation(xs.segment<3>(idx::kAtt));
    Vec6 tau_body;
    tau_body << R.transpose() * wrench_world.head<3>(), R.transpose() * wrench_world.tail<3>();
    return model.stateDerivative(xs, tau_body, current_world);
  };
  const Vec12 k1 = f(x);
  const Vec12 k2 = f(x + 0.5 * dt * k1);
  const Vec12 k3 = f(x + 0.5 * dt * k2);
  const Vec12 k4 = f(x + dt * k3);
  return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

TEST(Disturbance, NamesRoundTripAndBadNameNamesTheValue) {
  for (auto type : {DisturbanceType::kNone, DisturbanceType::kVerticalOscillation,
                    DisturbanceType::kLateralRotation, DisturbanceType::kCurrent,
                    DisturbanceType::kWave}) {
    EXPECT_EQ(disturbanceFromString(toString(type)), type);
  }
  EXPECT_EQ(disturbanceFromString("vertical"), DisturbanceType::kVerticalOscillation);
  try {
    disturbanceFromString("verticle");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("verticle"), std::string::npos) << e.what();
  }
}

TEST(Disturbance, BadSettingsAreConfigErrors) {
  DisturbanceSettings s;
  s.type = DisturbanceType::kVerticalOscillation;
  s.vertical_travel = 0.0;
  EXPECT_THROW(DisturbanceProfile{s}, ConfigError);
  s = DisturbanceSettings();
  s.type = DisturbanceType::kCurrent;
  s.current_time_constant = -1.0;
  try {
    DisturbanceProfile p(s);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("current_time_constant"), std::string::npos) << e.what();
  }
  s = DisturbanceSettings();
  s.type = DisturbanceType::kWave;
  s.wave_period = 0.0;
  EXPECT_THROW(DisturbanceProfile{s}, ConfigError);
}

TEST(Disturbance, NoneIsZero) {
  DisturbanceProfile p(DisturbanceSettings{});
  for (int k = 0; k < 100; ++k) {
    p.update(0.1 * k, dsAtRest());
    EXPECT_TRUE(p.wrench().isZero(0.0));
    EXPECT_TRUE(p.current().isZero(0.0));
  }
}

TEST(Disturbance, VerticalOscillationDescendsTwoMetresThenRisesTwoMetres) {
  DisturbanceSettings s;
  s.type = DisturbanceType::kVerticalOscillation;
  DisturbanceProfile profile(s);
  const FossenModel model{VehicleParams{}};
  const double dt = 0.01;
  Vec12 x = dsAtRest();
  const double z0 = x(2);

  std::vector<double> z_at_flip;   // DS z when the force reversed
  std::vector<double> z_extreme;   // turning points of the DS's own motion
  double last_fz = 0.0, last_vz = 0.0, max_speed = 0.0, max_horizontal = 0.0;
  for (int k = 0; k <= 6000; ++k) {  // 60 s
    const double t = k * dt;
    profile.update(t, x);
    const Vec6 w = profile.wrench();
    EXPECT_NEAR(std::abs(w(2)), 5.0, 1e-12);  // always ±5 N along world z, nothing else
    EXPECT_TRUE(w.head<2>().isZero(0.0) && w.tail<3>().isZero(0.0));
    if (k == 0) {
      EXPECT_LT(w(2), 0.0) << "the thesis starts by pushing the DS down";
    }
    if (k > 0 && w(2) != last_fz) z_at_flip.push_back(x(2));
    last_fz = w(2);
    const double vz_world = (rotation(x.segment<3>(3)) * x.segment<3>(6))(2);
    if (k > 0 && last_vz != 0.0 && vz_world * last_vz < 0.0) z_extreme.push_back(x(2));
    last_vz = vz_world;
    max_speed = std::max(max_speed, std::abs(vz_world));
    max_horizontal = std::max(max_horizontal, x.head<2>().norm());
    x = stepDs(model, x, w, Vec3::Zero(), dt);
  }
  // 5 N against D_L v + D_Q v² gives a terminal speed v = 0.302 m/s: a leg takes ≈ 7 s.
  EXPECT_NEAR(max_speed, 0.302, 0.01);
  ASSERT_GE(z_at_flip.size(), 5u);
  ASSERT_GE(z_extreme.size(), 5u);
  // First reversal after a 2 m descent (to within one step of travel, 0.3 m/s · 0.01 s).
  EXPECT_NEAR(z_at_flip[0], z0 - 2.0, 0.005);
  // The DS's momentum carries it on after each reversal: its turning point lies beyond the flip,
  // by about v²·M/(2·(F + drag)) ≈ 0.1 m, not by metres.
  EXPECT_LT(z_extreme[0], z_at_flip[0]);
  EXPECT_GT(z_extreme[0], z_at_flip[0] - 0.2);
  // Each later reversal comes after a 2 m travel measured from the last turning point, alternately
  // up and down: the DS oscillates over 2 m + overshoot, and reverses every time.
  for (size_t i = 1; i < 5; ++i) {
    const double travel = z_at_flip[i] - z_extreme[i - 1];
    EXPECT_NEAR(std::abs(travel), 2.0, 0.005) << "leg " << i;
    EXPECT_EQ(travel > 0.0, i % 2 == 1) << "legs alternate: up after down";
    EXPECT_NEAR(z_extreme[i], z_at_flip[i], 0.2) << "turns shortly after reversal " << i;
  }
  // A purely vertical push keeps the DS on its vertical line.
  EXPECT_LT(max_horizontal, 1e-9);
}

TEST(Disturbance, LateralWrenchActsForTheFirstOneAndAHalfSecondsOnly) {
  DisturbanceSettings s;
  s.type = DisturbanceType::kLateralRotation;
  DisturbanceProfile profile(s);
  const FossenModel model{VehicleParams{}};
  const double dt = 0.01, t_start = 10.0;  // timed from the first update, not from t = 0
  Vec12 x = dsAtRest();
  Vec12 x_at_end = x;
  for (int k = 0; k <= 1000; ++k) {
    const double t_rel = k * dt;
    profile.update(t_start + t_rel, x);
    if (t_rel < 1.5 - 1e-9) {
      EXPECT_TRUE(profile.wrench().isApprox(s.lateral_wrench)) << "t = " << t_rel;
    } else {
      EXPECT_TRUE(profile.wrench().isZero(0.0)) << "t = " << t_rel;
    }
    if (k == 150) x_at_end = x;
    x = stepDs(model, x, profile.wrench(), Vec3::Zero(), dt);
  }
  // While pushed the DS moves along (−1, 4) and yaws positive.
  EXPECT_LT(x_at_end(0), 0.0);
  EXPECT_GT(x_at_end(1), 0.0);
  EXPECT_GT(x_at_end(5), 0.0);
  // Afterwards nothing pushes it: damping brings it to rest (speed after 8.5 s of drift is small),
  // having coasted on. (Its yaw is not monotone: the Munk moment of the sway/surge added-mass
  // asymmetry turns a sideways-moving body.)
  EXPECT_LT(x.segment<6>(6).norm(), 0.2 * x_at_end.segment<6>(6).norm());
  EXPECT_GT(x(1), x_at_end(1));
}

TEST(Disturbance, GaussMarkovCurrentHasStationaryStdDevSigmaAndCorrelationTime) {
  DisturbanceSettings s;
  s.type = DisturbanceType::kCurrent;
  s.current_mean = Vec3(0.2, -0.1, 0.0);
  s.current_time_constant = 20.0;
  s.current_sigma = 0.05;
  s.seed = 7;
  const double dt = 0.5;
  const int n = 400000;  // 200 000 s = 10 000 time constants
  const int lag = static_cast<int>(s.current_time_constant / dt);
  DisturbanceProfile profile(s);
  std::vector<Vec3> c(n);
  for (int k = 0; k < n; ++k) {
    profile.update(k * dt, dsAtRest());
    c[k] = profile.current();
    EXPECT_TRUE(profile.wrench().isZero(0.0));
  }
  for (int axis = 0; axis < 3; ++axis) {
    double mean = 0.0;
    for (const Vec3& v : c) mean += v(axis);
    mean /= n;
    double var = 0.0, cov_lag = 0.0;
    for (int k = 0; k < n; ++k) var += std::pow(c[k](axis) - mean, 2);
    for (int k = 0; k + lag < n; ++k) cov_lag += (c[k](axis) - mean) * (c[k + lag](axis) - mean);
    var /= n;
    cov_lag /= (n - lag);
    // With N_eff ≈ T_total / (2T) = 5000 independent samples: std-dev of the mean ≈ σ/70 and
    // relative std-dev of the variance ≈ 2 %. Tolerances are about 4 standard errors.
    EXPECT_NEAR(mean, s.current_mean(axis), 0.003) << "axis " << axis;
    EXPECT_NEAR(std::sqrt(var), s.current_sigma, 0.05 * s.current_sigma) << "axis " << axis;
    EXPECT_NEAR(cov_lag / var, std::exp(-1.0), 0.05) << "autocorrelation at one time constant";
  }
}

TEST(Disturbance, GaussMarkovStdDevDoesNotDependOnTheStep) {
  // The exact discretisation keeps the stationary std-dev σ at any step, even dt ≫ T.
  for (double dt : {0.01, 5.0, 100.0}) {
    DisturbanceSettings s;
    s.type = DisturbanceType::kCurrent;
    s.current_mean = Vec3::Zero();
    s.current_time_constant = 2.0;
    s.current_sigma = 0.1;
    DisturbanceProfile profile(s);
    double sum2 = 0.0;
    const int n = 20000;
    const int stride = std::max(1, static_cast<int>(2.0 / dt));  // near-independent draws
    int m = 0;
    for (int k = 0; k < n * stride && m < n; ++k) {
      profile.update(k * dt, dsAtRest());
      if (k % stride == 0) {
        sum2 += profile.current().squaredNorm();
        ++m;
      }
    }
    EXPECT_NEAR(std::sqrt(sum2 / (3.0 * m)), 0.1, 0.005) << "dt = " << dt;
  }
}

TEST(Disturbance, SameSeedSameCurrentDifferentSeedDifferentCurrent) {
  DisturbanceSettings s;
  s.type = DisturbanceType::kCurrent;
  s.seed = 42;
  DisturbanceProfile a(s), b(s);
  s.seed = 43;
  DisturbanceProfile c(s);
  double max_diff_ab = 0.0, max_diff_ac = 0.0;
  for (int k = 0; k < 1000; ++k) {
    a.update(0.02 * k, dsAtRest());
    b.update(0.02 * k, dsAtRest());
    c.update(0.02 * k, dsAtRest());
    max_diff_ab = std::max(max_diff_ab, (a.current() - b.current()).norm());
    max_diff_ac = std::max(max_diff_ac, (a.current() - c.current()).norm());
  }
  EXPECT_EQ(max_diff_ab, 0.0);
  EXPECT_GT(max_diff_ac, 1e-3);
}

TEST(Disturbance, CurrentCarriesTheDsAlongAtItsSpeed) {
  DisturbanceSettings s;
  s.type = DisturbanceType::kCurrent;
  s.current_mean = Vec3(0.2, 0.0, 0.0);
  s.current_sigma = 0.0;  // the constant part alone
  DisturbanceProfile profile(s);
  const FossenModel model{VehicleParams{}};
  Vec12 x = dsAtRest();
  for (int k = 0; k < 3000; ++k) {  // 30 s ≫ M/D_L ≈ 4 s
    profile.update(k * 0.01, x);
    x = stepDs(model, x, profile.wrench(), profile.current(), 0.01);
  }
  EXPECT_NEAR(x(6), 0.2, 1e-3);  // the DS drifts with the water
  EXPECT_NEAR(x(7), 0.0, 1e-9);
}

TEST(Disturbance, WaveForceIsSinusoidalInHeaveAndSurge) {
  DisturbanceSettings s;
  s.type = DisturbanceType::kWave;
  DisturbanceProfile profile(s);
  double max_fz = 0.0, max_fx = 0.0;
  const double dt = 0.01;
  std::vector<Vec6> w;
  for (int k = 0; k < 1200; ++k) {  // two periods
    profile.update(k * dt, dsAtRest());
    w.push_back(profile.wrench());
    max_fz = std::max(max_fz, std::abs(w.back()(2)));
    max_fx = std::max(max_fx, std::abs(w.back()(0)));
    EXPECT_NEAR(std::pow(w.back()(0) / s.wave_surge_amplitude, 2) +
                    std::pow(w.back()(2) / s.wave_heave_amplitude, 2),
                1.0, 1e-9)
        << "surge and heave in quadrature (orbital motion)";
  }
  EXPECT_NEAR(max_fz, s.wave_heave_amplitude, 1e-3);
  EXPECT_NEAR(max_fx, s.wave_surge_amplitude, 1e-3);
  for (int k = 0; k < 600; ++k) EXPECT_TRUE(w[k].isApprox(w[k + 600], 1e-9)) << "period 6 s";
  EXPECT_DOUBLE_EQ(w[0](2), 0.0);
}

}  // namespace
}  // namespace auv_docking
