// The DS state estimator (estimation/ds_state_ekf.h): consistency against its own model, the
// gate, dropouts, delayed measurements and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "auv_docking/estimation/ds_state_ekf.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {
namespace {

constexpr double kPeriod = 0.1;  // the camera's default rate, 10 Hz [s]

/** χ²_p(n) by the Wilson–Hilferty approximation (accurate to a fraction of a percent for n ≥ 50). */
double chi2Quantile(double n, double z) {
  const double a = 2.0 / (9.0 * n);
  return n * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

Mat6 measurementCovariance() {
  Vec6 sigma;
  sigma << 0.02, 0.02, 0.03, 0.01, 0.01, 0.015;
  return sigma.cwiseAbs2().asDiagonal();
}

/** The filter's own model: s = [p, Θ, ṗ, Θ̇], white-noise accelerations, exact discretisation. */
struct TruthModel {
  DsEkfSettings settings;
  std::mt19937 rng;
  Vec12 s;

  TruthModel(const DsEkfSettings& set, unsigned seed, const Vec6& pose) : settings(set), rng(seed) {
    std::normal_distribution<double> n(0.0, 1.0);
    s.head<6>() = pose;
    for (int i = 0; i < 3; ++i) s(6 + i) = settings.initial_velocity_sigma * n(rng);
    for (int i = 0; i < 3; ++i) s(9 + i) = settings.initial_angular_rate_sigma * n(rng);
  }
  void step(double h) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < 6; ++i) {
      const double q = i < 3 ? settings.accel_noise_linear : settings.accel_noise_angular;
      Eigen::Matrix2d Q;
      Q << q * h * h * h / 3.0, q * h * h / 2.0, q * h * h / 2.0, q * h;
      const Eigen::Vector2d w = Q.llt().matrixL() * Eigen::Vector2d(n(rng), n(rng));
      s(i) += h * s(6 + i) + w(0);
      s(6 + i) += w(1);
    }
  }
  DsPoseObservation observe(double stamp, const Mat6& R) {
    std::normal_distribution<double> n(0.0, 1.0);
    Vec6 e;
    for (int i = 0; i < 6; ++i) e(i) = n(rng);
    const Vec6 z = s.head<6>() + R.llt().matrixL() * e;
    DsPoseObservation obs;
    obs.stamp = stamp;
    obs.pose = Pose(z.head<3>(), Vec3(wrapAngle(z(3)), z(4), wrapAngle(z(5))));
    obs.covariance = R;
    return obs;
  }
};

Vec12 stateError(const Vec12& truth, const Vec12& estimate) {
  Vec12 e = truth - estimate;
  for (int i = 3; i < 6; ++i) e(i) = wrapAngle(e(i));
  return e;
}

DsEkfSettings testSettings() {
  DsEkfSettings s;
  s.initial_velocity_sigma = 0.1;
  s.initial_angular_rate_sigma = 0.05;
  return s;
}

TEST(DsStateEkf, NeesStaysWithinItsChiSquareBoundsOverASeededRun) {
  // M independent runs of the filter's own model, yaw starting near π so that the Euler angles
  // wrap. At each step the run-averaged NEES of the 12-state is χ²_{12M}/M for a consistent
  // filter; its two-sided 95 % band must hold at (nearly) every step, and the mean over the run
  // must be 12 within the band of the whole run.
  const DsEkfSettings settings = testSettings();
  constexpr int kRuns = 50;
  constexpr int kSteps = 200;
  const Mat6 R = measurementCovariance();
  std::vector<double> nees(kSteps, 0.0);
  for (int run = 0; run < kRuns; ++run) {
    Vec6 pose;
    pose << 3.0, 0.5, -2.0, 0.05, -0.02, M_PI - 0.05;
    TruthModel truth(settings, 1000 + run, pose);
    DsStateEkf ekf(settings);
    for (int k = 0; k < kSteps; ++k) {
      const double t = k * kPeriod;
      if (k > 0) truth.step(kPeriod);
      ekf.addObservation(truth.observe(t, R));
      const Vec12 e = stateError(truth.s, ekf.filterState(t));
      nees[k] += e.dot(ekf.covariance(t).ldlt().solve(e)) / kRuns;
    }
  }
  const double lo = chi2Quantile(12.0 * kRuns, -1.96) / kRuns;
  const double hi = chi2Quantile(12.0 * kRuns, 1.96) / kRuns;
  int inside = 0;
  double mean = 0.0;
  for (double v : nees) {
    inside += (v >= lo && v <= hi);
    mean += v / kSteps;
  }
  // Steps are correlated, so the count is not binomial; 90 % leaves room for that.
  EXPECT_GE(inside, 0.9 * kSteps) << "band [" << lo << ", " << hi << "], mean NEES " << mean;
  EXPECT_NEAR(mean, 12.0, hi - 12.0) << "mean NEES over the run";
}

/** A DS drifting at constant velocity, measured every kPeriod without noise beyond R. */
struct SteadyRun {
  DsEkfSettings settings = testSettings();
  DsStateEkf ekf{settings};
  Mat6 R = measurementCovariance();
  std::mt19937 rng{7};
  Vec3 p0 = Vec3(4.0, -1.0, -2.0);
  Vec3 velocity = Vec3(-0.1, 0.05, 0.0);
  Vec3 rpy = Vec3(0.0, 0.0, 0.3);

  Vec3 position(double t) const { return p0 + velocity * t; }
  DsPoseObservation observation(double t) {
    std::normal_distribution<double> n(0.0, 1.0);
    Vec6 e;
    for (int i = 0; i < 6; ++i) e(i) = n(rng);
    const Vec6 noise = R.llt().matrixL() * e;
    DsPoseObservation z;
    z.stamp = t;
    z.pose = Pose(position(t) + noise.head<3>(), rpy + noise.tail<3>());
    z.covariance = R;
    return z;
  }
};

TEST(DsStateEkf, AnOutlierIsRejectedAndLeavesTheStateAlone) {
  SteadyRun run;
  for (int k = 0; k <= 50; ++k) {
    const ObservationResult r = run.ekf.addObservation(run.observation(k * kPeriod));
    EXPECT_NE(r.status, ObservationStatus::kRejectedOutlier) << "step " << k;
  }
  const double t = 5.1;
  const Vec12 before = run.ekf.filterState(t);
  DsPoseObservation wrong = run.observation(t);
  wrong.pose.p += Vec3(0.5, 0.0, 0.0);  // a pose from a misread tag: 25 σ off
  const ObservationResult r = run.ekf.addObservation(wrong);
  EXPECT_EQ(r.status, ObservationStatus::kRejectedOutlier);
  EXPECT_GT(r.nis, run.settings.gate_chi2);
  EXPECT_EQ(run.ekf.rejectedCount(), 1);
  EXPECT_LT((run.ekf.filterState(t) - before).norm(), 1e-12);
  // The next good measurement is taken again.
  EXPECT_EQ(run.ekf.addObservation(run.observation(5.2)).status, ObservationStatus::kAccepted);
}

TEST(DsStateEkf, ADropoutIsBridgedByPredictionAndReportedStale) {
  SteadyRun run;
  run.settings.stale_position_sigma = 10.0;  // stale by age alone here
  run.ekf = DsStateEkf(run.settings);
  for (int k = 0; k <= 50; ++k) run.ekf.addObservation(run.observation(k * kPeriod));
  const double last = 5.0;
  EXPECT_FALSE(run.ekf.stale(last));
  // Three seconds without a measurement: the prediction carries the drift, within 3 σ of its
  // own (growing) covariance at every instant, and the estimate turns stale by age.
  double sigma_before = run.ekf.positionSigma(last);
  for (int k = 1; k <= 30; ++k) {
    const double t = last + 0.1 * k;
    const Mat3 P = run.ekf.covariance(t).topLeftCorner<3, 3>();
    const Vec3 e = run.position(t) - run.ekf.filterState(t).head<3>();
    EXPECT_LT(e.dot(P.ldlt().solve(e)), 3.0 * 3.0 * 3.0) << "t " << t;  // χ²₃ far tail
    EXPECT_GT(run.ekf.positionSigma(t), sigma_before);
    sigma_before = run.ekf.positionSigma(t);
    EXPECT_NEAR(run.ekf.age(t), t - last, 1e-9);
    EXPECT_EQ(run.ekf.stale(t), t - last > run.settings.stale_age) << "t " << t;
  }
  // The DS velocity in the body frame is the world drift rotated into it, within 3 σ of the
  // filter's velocity covariance (χ²₃ far tail).
  const Vec12 x = run.ekf.dsState(last + 3.0);
  const Vec3 ev = rotation(run.rpy) * x.segment<3>(idx::kLin) - run.velocity;
  const Mat3 Pv = run.ekf.covariance(last + 3.0).block<3, 3>(6, 6);
  EXPECT_LT(ev.dot(Pv.ldlt().solve(ev)), 27.0);
  // The position σ keeps growing without measurements: with the σ limit back, the estimate of a
  // long dropout is stale by its covariance even before its age limit.
  DsEkfSettings by_sigma = run.settings;
  by_sigma.stale_position_sigma = 0.1;
  by_sigma.stale_age = 1e6;
  DsStateEkf sigma_ekf(by_sigma);
  for (int k = 0; k <= 50; ++k) sigma_ekf.addObservation(run.observation(k * kPeriod));
  EXPECT_FALSE(sigma_ekf.stale(last));
  EXPECT_TRUE(sigma_ekf.stale(last + 10.0));
  EXPECT_GT(sigma_ekf.positionSigma(last + 10.0), 0.1);
  // Re-acquired: the first measurement after the gap passes the gate and the estimate is fresh.
  const ObservationResult r = run.ekf.addObservation(run.observation(last + 3.1));
  EXPECT_EQ(r.status, ObservationStatus::kAccepted);
  EXPECT_FALSE(run.ekf.stale(last + 3.1));
}

TEST(DsStateEkf, DelayedMeasurementsAreFusedAtTheirStamps) {
  // The same measurements, once in stamp order and once arriving late and out of order (each
  // delayed 0–0.35 s): the same estimate, since each is re-filtered at its stamp.
  SteadyRun in_order, late;
  std::vector<DsPoseObservation> zs;
  for (int k = 0; k <= 60; ++k) zs.push_back(in_order.observation(k * kPeriod));
  for (const DsPoseObservation& z : zs) in_order.ekf.addObservation(z);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> delay(0.0, 0.35);
  std::vector<std::pair<double, DsPoseObservation>> arrivals;
  // The first one initialises the filter, so it comes on time (nothing is stamped before it).
  for (const DsPoseObservation& z : zs)
    arrivals.push_back({z.stamp + (z.stamp > 0.0 ? delay(rng) : 0.0), z});
  std::stable_sort(arrivals.begin(), arrivals.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  bool out_of_order = false;
  for (std::size_t i = 1; i < arrivals.size(); ++i)
    out_of_order = out_of_order || arrivals[i].second.stamp < arrivals[i - 1].second.stamp;
  ASSERT_TRUE(out_of_order);
  ASSERT_EQ(arrivals.front().second.stamp, 0.0);
  for (const auto& a : arrivals) {
    const ObservationResult r = late.ekf.addObservation(a.second);
    EXPECT_NE(r.status, ObservationStatus::kTooOld);
  }
  const double t = 6.0;
  EXPECT_LT((late.ekf.filterState(t) - in_order.ekf.filterState(t)).norm(), 1e-9);
  EXPECT_LT((late.ekf.covariance(t) - in_order.ekf.covariance(t)).norm(), 1e-12);
  EXPECT_EQ(late.ekf.acceptedCount(), in_order.ekf.acceptedCount());
}

TEST(DsStateEkf, AMeasurementOlderThanTheBufferIsTooOld) {
  SteadyRun run;
  for (int k = 0; k <= 30; ++k) run.ekf.addObservation(run.observation(k * kPeriod));
  // The buffer reaches back buffer_window from the newest stamp (3.0 s).
  EXPECT_EQ(run.ekf.addObservation(run.observation(1.5)).status, ObservationStatus::kTooOld);
  EXPECT_NE(run.ekf.addObservation(run.observation(2.55)).status, ObservationStatus::kTooOld);
}

TEST(DsStateEkf, BadInputIsRefused) {
  DsEkfSettings bad;
  bad.gate_chi2 = -1.0;
  try {
    DsStateEkf ekf(bad);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gate_chi2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
  bad = DsEkfSettings();
  bad.stale_age = std::nan("");
  EXPECT_THROW(DsStateEkf{bad}, std::invalid_argument);

  DsStateEkf ekf{DsEkfSettings()};
  EXPECT_TRUE(ekf.stale(0.0));
  DsPoseObservation z;
  z.pose.p = Vec3(std::nan(""), 0.0, 0.0);
  EXPECT_EQ(ekf.addObservation(z).status, ObservationStatus::kInvalid);
  z.pose.p = Vec3::Zero();
  z.covariance = -Mat6::Identity();
  EXPECT_EQ(ekf.addObservation(z).status, ObservationStatus::kInvalid);
  EXPECT_FALSE(ekf.initialised());
  z.covariance = 1e-4 * Mat6::Identity();
  EXPECT_EQ(ekf.addObservation(z).status, ObservationStatus::kInitialised);
  EXPECT_TRUE(ekf.initialised());
}

}  // namespace
}  // namespace auv_docking
