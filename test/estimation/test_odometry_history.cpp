// The camera's pose from the AUV's odometry (estimation/odometry_history.h): the carried samples
// land on the true pose of a moving, turning vehicle, averaging divides the noise by about √n,
// and the window, the gaps and bad input behave.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "auv_docking/estimation/odometry_history.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {
namespace {

constexpr double kPeriod = 0.02;  // the odometry's rate in the campaigns, 50 Hz [s]

/** A vehicle accelerating along a curve while it yaws and pitches: its exact state at t (body
 *  velocities from the world ones, so the kinematics hold exactly). */
Vec12 truthAt(double t) {
  Vec3 p(1.0 + 0.3 * t + 0.2 * t * t, -0.5 + 0.4 * std::sin(1.5 * t), -2.0 + 0.1 * t);
  Vec3 p_dot(0.3 + 0.4 * t, 0.6 * std::cos(1.5 * t), 0.1);
  Vec3 rpy(0.05 * std::sin(2.0 * t), 0.1 + 0.05 * t, 3.0 + 0.4 * t);
  Vec3 rpy_dot(0.1 * std::cos(2.0 * t), 0.05, 0.4);
  Vec12 x;
  x.segment<3>(idx::kPos) = p;
  x.segment<3>(idx::kAtt) = Vec3(rpy(0), rpy(1), wrapAngle(rpy(2)));
  x.segment<3>(idx::kLin) = rotation(rpy).transpose() * p_dot;
  x.segment<3>(idx::kAng) = eulerRateMatrix(rpy).inverse() * rpy_dot;
  return x;
}

/** The exact samples k = 0..last of truthAt, one per odometry period. */
void addTruth(OdometryHistory* h, int last) {
  for (int k = 0; k <= last; ++k) h->add(k * kPeriod, truthAt(k * kPeriod));
}

TEST(OdometryHistory, CarriedSamplesLandOnTheTruePoseOfAMovingVehicle) {
  OdometryHistory h(0.2);
  addTruth(&h, 100);
  Vec12 x;
  int n = 0;
  ASSERT_TRUE(h.stateAt(2.0, 1e-9, &x, &n));
  EXPECT_EQ(n, 11);  // the samples of [1.8, 2.0]
  const Vec12 truth = truthAt(2.0);
  // Trapezoidal carrying over at most 0.2 s: its error is O(h² · jerk) per step, far below a
  // millimetre for this motion.
  EXPECT_LT((x.segment<3>(idx::kPos) - truth.segment<3>(idx::kPos)).norm(), 2e-4);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(wrapAngle(x(idx::kAtt + a) - truth(idx::kAtt + a)), 0.0, 2e-4) << a;
  // Between samples: carried from the newest one before.
  ASSERT_TRUE(h.stateAt(2.01, 0.02, &x, &n));
  EXPECT_LT((x.segment<3>(idx::kPos) - truthAt(2.01).segment<3>(idx::kPos)).norm(), 5e-4);
}

TEST(OdometryHistory, AveragingDividesTheNoiseByTheRootOfTheSamples) {
  // Odometry with the campaign's noise (σ 1 cm, 0.5°, 1 cm/s, 0.5°/s per sample): the pose from
  // the window's 11 samples has about 1/√11 (0.30) of one sample's error, plus the velocities'
  // noise carried over up to 0.2 s (the world velocity R(Θ) ν takes the attitude's noise too).
  // Over 10 s of a moving vehicle the RMS stays between 0.8/√11 and 0.45 of one sample's.
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  const double sp = 0.01, sa = 0.5 * M_PI / 180.0, sv = 0.01, sw = 0.5 * M_PI / 180.0;
  OdometryHistory h(0.2);
  double sq_single = 0.0, sq_mean = 0.0, sq_att = 0.0;
  int queries = 0;
  for (int k = 0; k <= 500; ++k) {
    const double t = k * kPeriod;
    Vec12 y = truthAt(t);
    for (int a = 0; a < 3; ++a) {
      y(idx::kPos + a) += sp * g(rng);
      y(idx::kAtt + a) += sa * g(rng);
      y(idx::kLin + a) += sv * g(rng);
      y(idx::kAng + a) += sw * g(rng);
    }
    h.add(t, y);
    if (k < 20 || k % 5 != 0) continue;
    Vec12 x;
    int n = 0;
    ASSERT_TRUE(h.stateAt(t, 1e-9, &x, &n));
    ASSERT_EQ(n, 11);
    const Vec12 truth = truthAt(t);
    sq_single += (y.segment<3>(idx::kPos) - truth.segment<3>(idx::kPos)).squaredNorm();
    sq_mean += (x.segment<3>(idx::kPos) - truth.segment<3>(idx::kPos)).squaredNorm();
    for (int a = 0; a < 3; ++a) sq_att += std::pow(wrapAngle(x(idx::kAtt + a) - truth(idx::kAtt + a)), 2);
    ++queries;
  }
  const double rms_single = std::sqrt(sq_single / queries / 3.0);
  const double rms_mean = std::sqrt(sq_mean / queries / 3.0);
  const double rms_att = std::sqrt(sq_att / queries / 3.0);
  EXPECT_NEAR(rms_single, sp, 0.15 * sp);
  EXPECT_GT(rms_mean, 0.8 * sp / std::sqrt(11.0));
  EXPECT_LT(rms_mean, 0.45 * sp);
  EXPECT_GT(rms_att, 0.8 * sa / std::sqrt(11.0));
  EXPECT_LT(rms_att, 0.45 * sa);
}

TEST(OdometryHistory, WindowGapsAndOrder) {
  OdometryHistory single(0.0);
  addTruth(&single, 10);
  Vec12 x;
  int n = 0;
  ASSERT_TRUE(single.stateAt(0.2, 1e-9, &x, &n));
  EXPECT_EQ(n, 1);
  EXPECT_TRUE(x.isApprox(truthAt(0.2)));
  // Nothing at or before t, or the newest sample further back than max_gap: no state.
  EXPECT_FALSE(single.stateAt(-0.01, 1.0, &x, &n));
  EXPECT_FALSE(single.stateAt(0.3, 0.05, &x, &n));
  // A query inside the history uses the samples at or before it only.
  OdometryHistory h(0.1, 1.0);
  addTruth(&h, 50);
  ASSERT_TRUE(h.stateAt(0.5, 1e-9, &x, &n));
  EXPECT_EQ(n, 6);
  EXPECT_LT((x.segment<3>(idx::kPos) - truthAt(0.5).segment<3>(idx::kPos)).norm(), 2e-4);
  // Out-of-order, repeated and non-finite samples are ignored.
  Vec12 bad = truthAt(1.0);
  bad(0) = std::nan("");
  h.add(1.02, bad);
  h.add(0.9, truthAt(0.9));
  h.add(1.0, truthAt(5.0));
  ASSERT_TRUE(h.stateAt(1.0, 1e-9, &x, &n));
  EXPECT_LT((x.segment<3>(idx::kPos) - truthAt(1.0).segment<3>(idx::kPos)).norm(), 2e-4);
  h.clear();
  EXPECT_FALSE(h.stateAt(1.0, 1.0, &x, &n));
}

TEST(OdometryHistory, TheCovarianceFallsWithTheSamples) {
  Mat6 one = Mat6::Zero(), eleven = Mat6::Zero();
  addCameraPoseError(&one, 2.0, 0.01, 0.01, 1);
  addCameraPoseError(&eleven, 2.0, 0.01, 0.01, 11);
  EXPECT_NEAR(one(0, 0), 1e-4 + 4e-4, 1e-15);
  EXPECT_NEAR(one(5, 5), 1e-4, 1e-15);
  EXPECT_NEAR(eleven(1, 1), one(1, 1) / 11.0, 1e-15);
  EXPECT_EQ(one(0, 3), 0.0);
}

TEST(OdometryHistory, BadWindowIsAnError) {
  EXPECT_THROW(OdometryHistory(-0.1), std::invalid_argument);
  EXPECT_THROW(OdometryHistory(std::nan("")), std::invalid_argument);
  try {
    OdometryHistory bad(-1.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("odometry_window"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos);
  }
}

}  // namespace
}  // namespace auv_docking
