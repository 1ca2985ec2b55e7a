// DS motion predictors (docs/ocp.md#ds-prediction). The DS is simulated with the FULL
// Fossen model (2.5) under the scenario disturbances (docs/scenarios.md), so that the predictors'
// MPC model (4.2) is imperfect, as it is against a real DS.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "auv_docking/common/config_error.h"
#include "auv_docking/estimation/ds_predictor.h"
#include "auv_docking/model/disturbance.h"
#include "auv_docking/model/fossen_model.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {
namespace {

constexpr double kDt = 0.02;  // MPC step and odometry period of the thesis's ph = 25 runs [s]

PredictorSettings settingsOf(PredictorType type) {
  PredictorSettings s;
  s.type = type;
  return s;
}

Vec12 dsAtRest() {
  Vec12 x = Vec12::Zero();
  x(idx::kPos + 2) = -2.0;
  return x;
}

/** A DS trajectory sampled every kDt. */
struct DsRun {
  std::vector<double> t;
  std::vector<Vec12> x;
};

/** The DS under a disturbance profile, integrated with the full Fossen model by RK4 at kDt / 4,
 *  the profile updated at every sub-step. */
DsRun simulateDs(const DisturbanceSettings& ds, double duration, const Vec12& x0 = dsAtRest()) {
  const FossenModel model{VehicleParams{}};
  DisturbanceProfile profile(ds);
  const int sub = 4;
  const double h = kDt / sub;
  DsRun run;
  Vec12 x = x0;
  const int n = static_cast<int>(std::lround(duration / kDt));
  for (int k = 0; k <= n; ++k) {
    run.t.push_back(k * kDt);
    run.x.push_back(x);
    for (int s = 0; s < sub; ++s) {
      profile.update(k * kDt + s * h, x);
      const Vec6 w = profile.wrench();
      const Vec3 c = profile.current();
      auto f = [&](const Vec12& xs) {
        const Mat3 R = rotation(xs.segment<3>(idx::kAtt));
        Vec6 tau_body;
        tau_body << R.transpose() * w.head<3>(), R.transpose() * w.tail<3>();
        return model.stateDerivative(xs, tau_body, c);
      };
      const Vec12 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2),
                  k4 = f(x + h * k3);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  return run;
}

/** Odometry noise: σ on position [m] and on linear and angular velocity [m/s, rad/s]. */
struct Noise {
  double position = 0.0;
  double velocity = 0.0;
  unsigned seed = 3;
};

struct PredictionErrors {
  double mean_25 = 0.0;  ///< mean DS position error over steps 1..25 (0.5 s), mean over instants [m]
  double mean_50 = 0.0;  ///< the same over steps 1..50 (1 s) [m]
  double max_wrench_force = 0.0;  ///< largest |estimated force| seen during the run [N]
  int instants = 0;
  std::vector<Vec6> wrenches;     ///< the estimate after each sample
};

/** Feed the run's (possibly noisy) odometry to the predictor at 50 Hz, and every `stride` samples
 *  after `t_first` compare its 50-step prediction from the measured state with the true future. */
PredictionErrors evaluate(DsPredictor& predictor, const DsRun& run, const Noise& noise = Noise(),
                          double t_first = 1.0, int stride = 5) {
  std::mt19937 rng(noise.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  PredictionErrors e;
  const int ph = 50;
  for (size_t k = 0; k < run.t.size(); ++k) {
    Vec12 x_meas = run.x[k];
    for (int i = 0; i < 3; ++i) x_meas(idx::kPos + i) += noise.position * n01(rng);
    for (int i = 0; i < 6; ++i) x_meas(idx::kLin + i) += noise.velocity * n01(rng);
    predictor.observe(run.t[k], x_meas);
    e.max_wrench_force = std::max(e.max_wrench_force, predictor.estimatedWrench().head<3>().norm());
    e.wrenches.push_back(predictor.estimatedWrench());
    if (run.t[k] < t_first - 1e-9 || k % stride != 0 || k + ph >= run.t.size()) continue;
    const Eigen::MatrixXd P = predictor.predict(x_meas, ph, kDt);
    double sum25 = 0.0, sum50 = 0.0;
    for (int j = 1; j <= ph; ++j) {
      const double err = (P.col(j - 1).head<3>() - run.x[k + j].head<3>()).norm();
      if (j <= 25) sum25 += err;
      sum50 += err;
    }
    e.mean_25 += sum25 / 25.0;
    e.mean_50 += sum50 / ph;
    ++e.instants;
  }
  e.mean_25 /= e.instants;
  e.mean_50 /= e.instants;
  return e;
}

void report(const char* name, const PredictionErrors& e) {
  std::printf("[ measured ] %-40s mean position error 25 steps %.4f m, 50 steps %.4f m (%d instants)\n",
              name, e.mean_25, e.mean_50, e.instants);
}

const MpcModel& dsModel() {
  static const MpcModel model{VehicleParams{}, thesisModel()};
  return model;
}

// --- names and settings ---------------------------------------------------------------------

TEST(DsPredictor, NamesRoundTripAndBadNameNamesTheValue) {
  for (auto type : {PredictorType::kFixed, PredictorType::kFreeDrift,
                    PredictorType::kDisturbanceAware})
    EXPECT_EQ(predictorFromString(toString(type)), type);
  try {
    predictorFromString("freedrift");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("freedrift"), std::string::npos) << e.what();
  }
}

TEST(DsPredictor, BadSettingsAreConfigErrorsNamingTheKey) {
  auto expectError = [](PredictorSettings s, const std::string& key) {
    try {
      makePredictor(s, dsModel());
      ADD_FAILURE() << "expected ConfigError for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  PredictorSettings s;
  s.substeps = 0;
  expectError(s, "predictor.substeps");
  s = PredictorSettings();
  s.estimation_window = -0.5;
  expectError(s, "predictor.estimation_window");
  s = PredictorSettings();
  s.estimation_regularisation = -1.0;
  expectError(s, "predictor.estimation_regularisation");
  s = PredictorSettings();
  s.min_estimation_span = -1.0;
  expectError(s, "predictor.min_estimation_span");
  s = PredictorSettings();
  s.max_sample_gap = 0.0;
  expectError(s, "predictor.max_sample_gap");
}

// --- the three predictors on exact cases -----------------------------------------------------

TEST(DsPredictor, FixedRepeatsTheCurrentState) {
  auto p = makePredictor(settingsOf(PredictorType::kFixed), dsModel());
  Vec12 x = Vec12::LinSpaced(0.1, 1.2);
  const Eigen::MatrixXd P = p->predict(x, 25, kDt);
  ASSERT_EQ(P.rows(), 12);
  ASSERT_EQ(P.cols(), 25);
  for (int j = 0; j < 25; ++j) EXPECT_TRUE(P.col(j).isApprox(x));
  EXPECT_EQ(p->predict(x, 0, kDt).cols(), 0);
  EXPECT_THROW(p->predict(x, 5, 0.0), std::invalid_argument);
}

TEST(DsPredictor, FreeDriftDecaysLikeTheLinearDampingExponential) {
  // Pure surge with zero thrust: v(t) = v0 e^{−t D/M}, x(t) = v0 (M/D)(1 − e^{−t D/M}) (4.2).
  auto p = makePredictor(settingsOf(PredictorType::kFreeDrift), dsModel());
  Vec12 x = dsAtRest();
  x(idx::kLin) = 0.3;
  const Eigen::MatrixXd P = p->predict(x, 50, kDt);
  const double M = 11.5 + 5.5, D = 4.03;
  for (int j = 1; j <= 50; ++j) {
    const double t = j * kDt;
    EXPECT_NEAR(P(idx::kLin, j - 1), 0.3 * std::exp(-t * D / M), 1e-9);
    EXPECT_NEAR(P(idx::kPos, j - 1), 0.3 * M / D * (1.0 - std::exp(-t * D / M)), 1e-9);
    EXPECT_NEAR(P(idx::kPos + 2, j - 1), -2.0, 1e-12);
  }
}

TEST(DsPredictor, SubstepsConvergeToTheSameTrajectory) {
  PredictorSettings s = settingsOf(PredictorType::kFreeDrift);
  Vec12 x = dsAtRest();
  x.segment<6>(idx::kLin) << 0.2, -0.1, 0.3, 0.5, -0.4, 1.5;  // tumbling: nonlinear kinematics
  auto p1 = makePredictor(s, dsModel());
  s.substeps = 8;
  auto p8 = makePredictor(s, dsModel());
  const Eigen::MatrixXd P1 = p1->predict(x, 50, 0.1), P8 = p8->predict(x, 50, 0.1);
  EXPECT_LT((P1 - P8).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT((P1 - P8).cwiseAbs().maxCoeff(), 0.0);
}

TEST(DsPredictor, AllPredictorsKeepAnUndisturbedDsWhereItIs) {
  const DsRun run = simulateDs(DisturbanceSettings{}, 3.0);
  for (auto type : {PredictorType::kFixed, PredictorType::kFreeDrift,
                    PredictorType::kDisturbanceAware}) {
    auto p = makePredictor(settingsOf(type), dsModel());
    const PredictionErrors e = evaluate(*p, run);
    EXPECT_LT(e.mean_50, 1e-9) << toString(type);
    EXPECT_LT(e.max_wrench_force, 1e-9) << toString(type);
  }
}

TEST(DsPredictor, DisturbanceAwareRecoversAConstantWrenchOnItsOwnModel) {
  // The DS simulated with the MPC model itself, pushed by a constant world wrench while it yaws:
  // the estimate must be that wrench, and the prediction exact to the integration error.
  const MpcModel& model = dsModel();
  Vec6 w_world;
  w_world << 1.5, -2.0, 3.0, 0.0, 0.0, 0.4;
  const Vec6 m_inv = model.params().totalMassDiagonal().cwiseInverse();
  auto f = [&](const Vec12& xs) {
    Vec12 dx = model.f(xs, Vec8::Zero());
    const Mat3 R = rotation(xs.segment<3>(idx::kAtt));
    Vec6 tau;
    tau << R.transpose() * w_world.head<3>(), R.transpose() * w_world.tail<3>();
    dx.segment<6>(idx::kLin) += m_inv.cwiseProduct(tau);
    return dx;
  };
  auto rk4 = [&](const Vec12& x, double h) {
    const Vec12 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    return Vec12(x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
  };
  auto p = makePredictor(settingsOf(PredictorType::kDisturbanceAware), dsModel());
  Vec12 x = dsAtRest();
  std::vector<Vec12> xs;
  for (int k = 0; k <= 150; ++k) {
    xs.push_back(x);
    for (int s = 0; s < 10; ++s) x = rk4(x, kDt / 10);
  }
  for (int k = 0; k <= 100; ++k) p->observe(k * kDt, xs[k]);
  // Yaw rate ≈ 1 rad/s by now: a body-frame fit would be wrong by tens of degrees.
  ASSERT_GT(xs[100](idx::kAng + 2), 0.5);
  EXPECT_LT((p->estimatedWrench() - w_world).norm(), 0.01) << p->estimatedWrench().transpose();
  const Eigen::MatrixXd P = p->predict(xs[100], 50, kDt);
  for (int j = 1; j <= 50; ++j)
    EXPECT_LT((P.col(j - 1).head<3>() - xs[100 + j].head<3>()).norm(), 1e-3) << "step " << j;
}

TEST(DsPredictor, DisturbanceAwareFallsBackToFreeDriftWithoutHistory) {
  auto aware = makePredictor(settingsOf(PredictorType::kDisturbanceAware), dsModel());
  auto drift = makePredictor(settingsOf(PredictorType::kFreeDrift), dsModel());
  Vec12 x = dsAtRest();
  x(idx::kLin + 2) = -0.3;
  EXPECT_TRUE(aware->predict(x, 25, kDt).isApprox(drift->predict(x, 25, kDt)));  // no sample
  aware->observe(0.0, x);
  EXPECT_TRUE(aware->estimatedWrench().isZero(0.0));  // one sample
  Vec12 x1 = x;
  x1(idx::kLin + 2) = -0.2;
  aware->observe(0.02, x1);
  // Two samples but 0.02 s < min_estimation_span: a 1-step finite difference would amplify
  // velocity noise by M/h ≈ 1300; still free drift.
  EXPECT_TRUE(aware->estimatedWrench().isZero(0.0));
  EXPECT_TRUE(aware->predict(x1, 25, kDt).isApprox(drift->predict(x1, 25, kDt)));
}

TEST(DsPredictor, DisturbanceAwareSkipsTimeGapsAndRestartsWhenTimeGoesBack) {
  // A steady 3 N downward push seen through the MPC model: the DS at its terminal heave speed.
  const double D = 5.18, F = 3.0;
  auto sample = [&](double t) {
    Vec12 x = dsAtRest();
    x(idx::kLin + 2) = -F / D;
    x(idx::kPos + 2) = -2.0 - F / D * t;
    return x;
  };
  auto p = makePredictor(settingsOf(PredictorType::kDisturbanceAware), dsModel());
  for (int k = 0; k <= 30; ++k) p->observe(k * kDt, sample(k * kDt));
  EXPECT_NEAR(p->estimatedWrench()(2), -F, 1e-5);
  // A 2 s dropout, with the DS at rest after it: the pair across the gap must not be used (it
  // would read as a 0.6 m/s change over 2 s), and until min_estimation_span of new history there
  // is no estimate at all.
  Vec12 rest = dsAtRest();
  p->observe(2.6, rest);
  EXPECT_TRUE(p->estimatedWrench().isZero(0.0));
  for (int k = 1; k <= 15; ++k) p->observe(2.6 + k * kDt, rest);
  EXPECT_NEAR(p->estimatedWrench().norm(), 0.0, 1e-12);
  // Time going back (a restarted simulation) drops the old history.
  for (int k = 0; k <= 30; ++k) p->observe(k * kDt, sample(k * kDt));
  EXPECT_NEAR(p->estimatedWrench()(2), -F, 1e-5);
  p->reset();
  EXPECT_TRUE(p->estimatedWrench().isZero(0.0));
  // A window shorter than min_estimation_span still gives an estimate once it is full.
  PredictorSettings short_window = settingsOf(PredictorType::kDisturbanceAware);
  short_window.estimation_window = 0.1;
  auto q = makePredictor(short_window, dsModel());
  for (int k = 0; k <= 5; ++k) q->observe(k * kDt, sample(k * kDt));
  EXPECT_NEAR(q->estimatedWrench()(2), -F, 1e-5);
  // Non-finite samples are ignored.
  for (int k = 0; k <= 30; ++k) p->observe(k * kDt, sample(k * kDt));
  Vec12 bad = sample(0.62);
  bad(idx::kLin) = std::nan("");
  p->observe(0.62, bad);
  EXPECT_NEAR(p->estimatedWrench()(2), -F, 1e-5);
  EXPECT_TRUE(p->predict(sample(0.6), 50, kDt).allFinite());
}

// --- the key comparison: disturbance-aware against the thesis's free drift -------------------

TEST(DsPredictor, DisturbanceAwareBeatsFreeDriftOnTheVerticalOscillation) {
  DisturbanceSettings ds;
  ds.type = DisturbanceType::kVerticalOscillation;
  const DsRun run = simulateDs(ds, 40.0);  // > 2 full oscillations, 5 force reversals
  auto aware = makePredictor(settingsOf(PredictorType::kDisturbanceAware), dsModel());
  auto drift = makePredictor(settingsOf(PredictorType::kFreeDrift), dsModel());
  auto fixed = makePredictor(settingsOf(PredictorType::kFixed), dsModel());
  const PredictionErrors ea = evaluate(*aware, run), ed = evaluate(*drift, run),
                         ef = evaluate(*fixed, run);
  report("vertical: fixed", ef);
  report("vertical: free_drift", ed);
  report("vertical: disturbance_aware", ea);
  EXPECT_GT(ea.instants, 300);
  EXPECT_LT(ed.mean_25, ef.mean_25);  // the thesis's finding: prediction helps
  EXPECT_LT(ea.mean_25, 0.5 * ed.mean_25);
  EXPECT_LT(ea.mean_50, 0.5 * ed.mean_50);
}

TEST(DsPredictor, DisturbanceAwareBeatsFreeDriftOnTheLateralPush) {
  DisturbanceSettings ds;
  ds.type = DisturbanceType::kLateralRotation;
  const DsRun run = simulateDs(ds, 8.0);
  auto aware = makePredictor(settingsOf(PredictorType::kDisturbanceAware), dsModel());
  auto drift = makePredictor(settingsOf(PredictorType::kFreeDrift), dsModel());
  // From t = 0.5 s (the window is full) to the end: the push, its end and the coast.
  const PredictionErrors ea = evaluate(*aware, run, Noise(), 0.5, 2),
                         ed = evaluate(*drift, run, Noise(), 0.5, 2);
  report("lateral: free_drift", ed);
  report("lateral: disturbance_aware", ea);
  EXPECT_LT(ea.mean_25, 0.8 * ed.mean_25);
  EXPECT_LT(ea.mean_50, 0.8 * ed.mean_50);
  // Predictions made during the push (0.5–1.0 s, horizons reaching 1.5–2.0 s), by far.
  const DsRun push = simulateDs(ds, 2.0);
  aware->reset();
  const PredictionErrors pa = evaluate(*aware, push, Noise(), 0.5, 1),
                         pd = evaluate(*drift, push, Noise(), 0.5, 1);
  report("lateral push (0.5-1 s): free_drift", pd);
  report("lateral push (0.5-1 s): disturbance_aware", pa);
  EXPECT_LT(pa.mean_25, 0.5 * pd.mean_25);
  EXPECT_LT(pa.mean_50, 0.5 * pd.mean_50);
}

TEST(DsPredictor, DisturbanceAwareBeatsFreeDriftInACurrentAndInWaves) {
  // Beyond the thesis (docs/scenarios.md): a Gauss–Markov current carries the DS along (free drift
  // predicts it stops within M/D_L ≈ 4 s), and a sinusoidal wave force pushes it around.
  for (DisturbanceType type : {DisturbanceType::kCurrent, DisturbanceType::kWave}) {
    DisturbanceSettings ds;
    ds.type = type;
    ds.seed = 11;
    const DsRun run = simulateDs(ds, 30.0);
    auto aware = makePredictor(settingsOf(PredictorType::kDisturbanceAware), dsModel());
    auto drift = makePredictor(settingsOf(PredictorType::kFreeDrift), dsModel());
    const PredictionErrors ea = evaluate(*aware, run), ed = evaluate(*drift, run);
    report((std::string(toString(type)) + ": free_drift").c_str(), ed);
    report((std::string(toString(type)) + ": disturbance_aware").c_str(), ea);
    // A wave force changes within the horizon, which a constant wrench (the window's average,
    // i.e. the force of ≈ 0.25 s ago) cannot follow: a smaller margin at 50 steps there.
    const double margin_50 = type == DisturbanceType::kWave ? 0.7 : 0.5;
    EXPECT_LT(ea.mean_25, 0.5 * ed.mean_25) << toString(type);
    EXPECT_LT(ea.mean_50, margin_50 * ed.mean_50) << toString(type);
  }
}

TEST(DsPredictor, OdometryNoiseDoesNotBlowUpTheEstimate) {
  // σ = 1 cm on position and 1 cm/s (rad/s) on velocity. The window's telescoping least squares
  // sees velocity noise only through its end samples: force noise ≈ √2 σ M / T ≈ 0.7 N in heave.
  DisturbanceSettings ds;
  ds.type = DisturbanceType::kVerticalOscillation;
  const DsRun run = simulateDs(ds, 40.0);
  Noise noise;
  noise.position = 0.01;
  noise.velocity = 0.01;
  auto aware = makePredictor(settingsOf(PredictorType::kDisturbanceAware), dsModel());
  auto drift = makePredictor(settingsOf(PredictorType::kFreeDrift), dsModel());
  const PredictionErrors clean = evaluate(*aware, run);
  aware->reset();
  const PredictionErrors ea = evaluate(*aware, run, noise), ed = evaluate(*drift, run, noise);
  report("vertical, noisy odometry: free_drift", ed);
  report("vertical, noisy odometry: disturbance_aware", ea);
  // Estimate noise: RMS deviation from the noise-free estimate, once the window is full.
  double sum_f = 0.0, sum_m = 0.0;
  int n = 0;
  for (size_t k = 50; k < ea.wrenches.size(); ++k, ++n) {
    sum_f += (ea.wrenches[k] - clean.wrenches[k]).head<3>().squaredNorm();
    sum_m += (ea.wrenches[k] - clean.wrenches[k]).tail<3>().squaredNorm();
  }
  const double rms_f = std::sqrt(sum_f / n), rms_m = std::sqrt(sum_m / n);
  std::printf("[ measured ] wrench estimate noise: force %.3f N rms, torque %.4f N·m rms\n", rms_f,
              rms_m);
  // Expected √(Σ_axes (√2 σ M_i / T)²) ≈ 1.0 N for the force, 0.011 N·m for the torque.
  EXPECT_LT(rms_f, 1.5);
  EXPECT_LT(rms_m, 0.02);
  // The true effective wrench through the MPC model never exceeds 5 N + damping at 0.3 m/s.
  EXPECT_LT(ea.max_wrench_force, 8.0);
  // Both predictions start from the noisy state, so both carry its error (≈ 1.6 cm mean norm of a
  // σ = 1 cm 3-D position error, plus 1 cm/s integrated); the estimate must not add to it beyond
  // what it removes.
  EXPECT_LT(ea.mean_25, ed.mean_25);
  EXPECT_LT(ea.mean_50, ed.mean_50);
  // And at rest, noise alone gives a small wrench and a prediction that stays within the noise.
  const DsRun still = simulateDs(DisturbanceSettings{}, 20.0);
  aware->reset();
  const PredictionErrors es = evaluate(*aware, still, noise);
  report("at rest, noisy odometry: disturbance_aware", es);
  EXPECT_LT(es.max_wrench_force, 4.0);
  EXPECT_LT(es.mean_50, 0.03);
}

}  // namespace
}  // namespace auv_docking
