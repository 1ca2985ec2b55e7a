// Docked pose, DP state, docking criterion and reference-angle unwrapping
// (docs/model.md#docked-pose, thesis (3.1), §6.1).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "auv_docking/model/docking.h"

namespace auv_docking {
namespace {

Mat3 skewOf(const Vec3& w) {
  Mat3 S;
  S << 0, -w(2), w(1), w(2), 0, -w(0), -w(1), w(0), 0;
  return S;
}

Vec3 veeOf(const Mat3& S) { return Vec3(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)) / 2; }

// Exact rotation exponential (Rodrigues).
Mat3 expSo3(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-300) return Mat3::Identity();
  const Mat3 K = skewOf(phi / a);
  return Mat3::Identity() + std::sin(a) * K + (1 - std::cos(a)) * K * K;
}

Vec12 stateOf(const Vec3& p, const Vec3& rpy, const Vec3& v, const Vec3& w) {
  Vec12 x;
  x << p, rpy, v, w;
  return x;
}

TEST(DockedPose, DefaultGeometryGivesOneMetreAheadTurnedHalfway) {
  const DockingGeometry geometry;
  const Pose dp = geometry.dockedPoseInDs();
  EXPECT_NEAR(dp.p(0), 1.0, 1e-12);
  EXPECT_NEAR(dp.p(1), 0.0, 1e-12);
  EXPECT_NEAR(dp.p(2), 0.0, 1e-12);
  // Compare rotations, not raw yaw: π and −π are the same attitude.
  const Mat3 expected = rotation(Vec3(0, 0, M_PI));
  EXPECT_LT((dp.R() - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(rotationAngleBetween(dp.R(), expected), 0.0, 1e-7);
  EXPECT_NEAR(std::abs(wrapAngle(dp.rpy(2))), M_PI, 1e-12);
}

TEST(DockedPose, ConnectorsCoincideAtTheDockedPose) {
  // For an arbitrary DS pose, an AUV placed at the DP has its connector on the DS connector, with
  // the connector frames turned by η_ac^dc.
  const DockingGeometry geometry;
  const Pose dp_in_ds = geometry.dockedPoseInDs();
  const Pose ds_in_world(Vec3(1.0, -2.0, -3.0), Vec3(0.2, -0.3, 2.5));
  const Pose auv_in_world = compose(ds_in_world, dp_in_ds);
  const Pose ac_in_world = compose(auv_in_world, geometry.auv_connector_in_auv);
  const Pose dc_in_world = compose(ds_in_world, geometry.ds_connector_in_ds);
  EXPECT_LT((ac_in_world.p - dc_in_world.p).norm(), 1e-12);
  const Mat3 R_dc_ac = dc_in_world.R().transpose() * ac_in_world.R();
  EXPECT_LT((R_dc_ac - geometry.auv_connector_in_ds_connector.R()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(DockedPose, PoseOfAndBodyPoint) {
  const Vec12 x = stateOf(Vec3(1, 2, 3), Vec3(0.1, 0.2, 0.3), Vec3(9, 9, 9), Vec3(9, 9, 9));
  const Pose pose = poseOf(x);
  EXPECT_EQ(pose.p, Vec3(1, 2, 3));
  EXPECT_EQ(pose.rpy, Vec3(0.1, 0.2, 0.3));
  const Vec3 point(0.5, 0.2, -0.1);
  EXPECT_LT((bodyPointInWorld(x, point) - (pose.p + pose.R() * point)).norm(), 1e-15);
}

TEST(DockedPoseState, StaticDsPoseAndZeroVelocity) {
  const DockingGeometry geometry;
  const Pose dp_in_ds = geometry.dockedPoseInDs();
  // DS at rest at (0, 0, −2), yaw 0 (default start, docs/scenarios.md#start-states): the DP is 1 m
  // ahead, turned by π.
  const Vec12 x_ds = stateOf(Vec3(0, 0, -2), Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
  const Vec12 x_dp = dockedPoseState(x_ds, dp_in_ds);
  EXPECT_LT((x_dp.head<3>() - Vec3(1, 0, -2)).norm(), 1e-12);
  EXPECT_NEAR(rotationAngleBetween(rotation(x_dp.segment<3>(3)), rotation(Vec3(0, 0, M_PI))), 0.0, 1e-7);
  EXPECT_LT(x_dp.tail<6>().norm(), 1e-15);
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(x_dp(3 + a), -M_PI);
    EXPECT_LE(x_dp(3 + a), M_PI);
  }
}

TEST(DockedPoseState, PureYawRateMovesTheDpSideways) {
  // DS spinning at ω_z = 1 rad/s: the DP, 1 m ahead, moves at 1 m/s towards DS +y, which is the
  // DP's −y (it faces backwards), and spins at ω_z = 1 (yaw rate is unchanged by a π yaw).
  const Pose dp_in_ds = DockingGeometry().dockedPoseInDs();
  const Vec12 x_ds = stateOf(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3(0, 0, 1));
  const Vec12 x_dp = dockedPoseState(x_ds, dp_in_ds);
  EXPECT_LT((x_dp.segment<3>(6) - Vec3(0, -1, 0)).norm(), 1e-12);
  EXPECT_LT((x_dp.segment<3>(9) - Vec3(0, 0, 1)).norm(), 1e-12);
}

// Finite differences of the DP pose along a moving, rotating DS trajectory: the DS pose is
// integrated exactly for body velocities that change with time (piecewise-constant over a tiny
// step, exact exponential per step), and the DP velocities of dockedPoseState are compared with
// R_dpᵀ dp_dp/dt and vee(R_dpᵀ dR_dp/dt).
TEST(DockedPoseState, VelocitiesMatchFiniteDifferencesAlongMovingDsTrajectory) {
  DockingGeometry geometry;
  // A non-default, fully 3-D DP offset so that every term of (3.1) is exercised.
  geometry.ds_connector_in_ds = Pose(Vec3(0.4, -0.3, 0.15), Vec3(0.2, -0.1, 2.8));
  for (const Pose& dp_in_ds : {DockingGeometry().dockedPoseInDs(), geometry.dockedPoseInDs()}) {
    auto v_of = [](double t) { return Vec3(0.6 + 0.2 * std::sin(t), -0.3 + 0.1 * t, 0.25 * std::cos(2 * t)); };
    auto w_of = [](double t) { return Vec3(0.4 * std::cos(t), -0.3 + 0.2 * std::sin(3 * t), 0.9); };

    const double dt = 1e-5;  // integration step
    const int n_steps = 300000;  // 3 s of motion
    Vec3 p_ds(0.5, -1.0, -2.0);
    Mat3 R_ds = rotation(Vec3(0.3, -0.2, 3.0));
    std::vector<double> times;
    std::vector<Vec3> p_dp;
    std::vector<Mat3> R_dp;
    std::vector<Vec12> x_dp;
    const int sample_every = 50000;
    const double h_fd = 1e-3;  // finite-difference half step
    const int fd_offset = static_cast<int>(std::lround(h_fd / dt));
    std::vector<int> wanted;  // triples (t − h, t, t + h)
    for (int centre = sample_every; centre + fd_offset <= n_steps; centre += sample_every)
      for (int i : {centre - fd_offset, centre, centre + fd_offset}) wanted.push_back(i);
    size_t next = 0;
    for (int i = 0; i <= n_steps; ++i) {
      const double t = i * dt;
      if (next < wanted.size() && i == wanted[next]) {
        ++next;
        const Vec12 x_ds = stateOf(p_ds, eulerFromRotation(R_ds), v_of(t), w_of(t));
        const Vec12 x = dockedPoseState(x_ds, dp_in_ds);
        times.push_back(t);
        p_dp.push_back(x.head<3>());
        R_dp.push_back(rotation(x.segment<3>(3)));
        x_dp.push_back(x);
        // The DP pose is the DS pose composed with η_dp^ds.
        EXPECT_LT((x.head<3>() - (p_ds + R_ds * dp_in_ds.p)).norm(), 1e-12);
        EXPECT_LT((R_dp.back() - R_ds * dp_in_ds.R()).cwiseAbs().maxCoeff(), 1e-12);
      }
      // Midpoint-in-time, exact-per-step integration of ṗ = R v, Ṙ = R [ω]×.
      const double tm = t + 0.5 * dt;
      const Mat3 R_half = R_ds * expSo3(0.5 * dt * w_of(tm));
      p_ds += dt * R_half * v_of(tm);
      R_ds = R_ds * expSo3(dt * w_of(tm));
    }
    // Triples (t − h, t, t + h) in order.
    ASSERT_EQ(times.size() % 3, 0u);
    ASSERT_GE(times.size(), 12u);
    for (size_t j = 0; j + 2 < times.size(); j += 3) {
      ASSERT_NEAR(times[j + 2] - times[j], 2 * h_fd, 1e-9);
      const double two_h = times[j + 2] - times[j];
      const Vec3 dp_dt = (p_dp[j + 2] - p_dp[j]) / two_h;
      const Mat3 dR_dt = (R_dp[j + 2] - R_dp[j]) / two_h;
      const Mat3& R = R_dp[j + 1];
      const Vec3 v_fd = R.transpose() * dp_dt;
      const Vec3 w_fd = veeOf(R.transpose() * dR_dt);
      const Vec12& x = x_dp[j + 1];
      // Central differences: O(h²) ≈ 1e-6 with these accelerations.
      EXPECT_LT((x.segment<3>(6) - v_fd).norm(), 5e-6) << "t = " << times[j + 1];
      EXPECT_LT((x.segment<3>(9) - w_fd).norm(), 5e-6) << "t = " << times[j + 1];
      // The velocities are not trivially small.
      EXPECT_GT(x.segment<3>(6).norm(), 0.3);
      EXPECT_GT(x.segment<3>(9).norm(), 0.5);
    }
  }
}

TEST(Docking, DockedExactlyAtTheDockedPose) {
  const DockingGeometry geometry;
  const Pose dp_in_ds = geometry.dockedPoseInDs();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec12 x_ds = stateOf(Vec3(u(rng), u(rng), u(rng) - 2), Vec3(0.3 * u(rng), 0.3 * u(rng), M_PI * u(rng)),
                               Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)));
    const Vec12 x_auv = dockedPoseState(x_ds, dp_in_ds);
    EXPECT_LT(connectorError(x_auv, x_ds, geometry).maxCoeff(), 1e-12);
    EXPECT_TRUE(isDocked(x_auv, x_ds, geometry));
  }
}

TEST(Docking, NotDockedFiveCentimetresOffInOneAxis) {
  const DockingGeometry geometry;
  const Pose dp_in_ds = geometry.dockedPoseInDs();
  const Vec12 x_ds = stateOf(Vec3(0, 0, -2), Vec3(0, 0, 0.4), Vec3::Zero(), Vec3::Zero());
  const Vec12 x_dp = dockedPoseState(x_ds, dp_in_ds);
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      Vec12 x_auv = x_dp;
      x_auv(axis) += sign * 0.05;  // 5 cm along a world axis
      const Vec3 e = connectorError(x_auv, x_ds, geometry);
      EXPECT_NEAR(e(axis), 0.05, 1e-12);
      EXPECT_NEAR(e.sum(), 0.05, 1e-12);
      EXPECT_FALSE(isDocked(x_auv, x_ds, geometry)) << "axis " << axis;
      x_auv(axis) = x_dp(axis) + sign * 0.03;  // 3 cm: within 4 cm
      EXPECT_TRUE(isDocked(x_auv, x_ds, geometry)) << "axis " << axis;
    }
  }
  // 3 cm on every axis at once is still docked (the criterion is per axis, thesis §6.1).
  Vec12 x_auv = x_dp;
  x_auv.head<3>() += Vec3(0.03, -0.03, 0.03);
  EXPECT_TRUE(isDocked(x_auv, x_ds, geometry));
  // A pure rotation about the AUV centre moves the connector (0.54 m away) off.
  x_auv = x_dp;
  x_auv(5) += 0.2;
  EXPECT_FALSE(isDocked(x_auv, x_ds, geometry));
}

TEST(UnwrapReferenceAngles, YawNearPiNextToAuvNearMinusPi) {
  Eigen::MatrixXd refs = Eigen::MatrixXd::Zero(12, 1);
  refs(5, 0) = M_PI - 0.01;
  unwrapReferenceAngles(Vec3(0, 0, -M_PI + 0.01), refs);
  EXPECT_NEAR(refs(5, 0), -M_PI - 0.01, 1e-12);
  EXPECT_NEAR(refs(5, 0) - (-M_PI + 0.01), -0.02, 1e-12);  // error 0.02, no 2π jump
}

TEST(UnwrapReferenceAngles, SequenceCrossingPiSeveralTimes) {
  // A DS yaw oscillating ±0.5 rad around π (crossing ±π many times) plus a slow drift, with
  // references given as wrapped Euler angles (as dockedPoseState returns them).
  const int n = 200;
  Eigen::MatrixXd refs = Eigen::MatrixXd::Zero(12, n);
  std::vector<double> yaw_true(n), roll_true(n);
  for (int i = 0; i < n; ++i) {
    const double t = 0.05 * i;
    yaw_true[i] = M_PI + 0.6 * std::sin(1.5 * t) + 0.03 * t;  // oscillates across ±π
    roll_true[i] = 0.1 * std::sin(t);
    refs(5, i) = wrapAngle(yaw_true[i]);
    refs(3, i) = wrapAngle(roll_true[i]);
    refs(4, i) = 0.05;
    refs(0, i) = i;  // other rows untouched
    refs(8, i) = -i;
  }
  int crossings = 0;
  for (int i = 1; i < n; ++i) crossings += std::abs(refs(5, i) - refs(5, i - 1)) > M_PI;
  ASSERT_GE(crossings, 3);

  const Vec3 rpy_now(0.0, 0.0, -M_PI + 0.02);  // the AUV's yaw sits just past −π
  const Eigen::MatrixXd before = refs;
  unwrapReferenceAngles(rpy_now, refs);

  // First reference nearest the AUV's yaw, then continuous: each step equals the true increment.
  EXPECT_LE(std::abs(refs(5, 0) - rpy_now(2)), M_PI);
  const double k = std::round((refs(5, 0) - yaw_true[0]) / (2 * M_PI));
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(refs(5, i), yaw_true[i] + 2 * M_PI * k, 1e-9) << i;
    EXPECT_NEAR(refs(3, i), roll_true[i], 1e-12) << i;
    EXPECT_NEAR(refs(4, i), 0.05, 1e-15);
    if (i > 0) {
      EXPECT_LT(std::abs(refs(5, i) - refs(5, i - 1)), 0.2);
    }
    // Same attitude as before, only a 2π shift.
    EXPECT_NEAR(std::remainder(refs(5, i) - before(5, i), 2 * M_PI), 0.0, 1e-9);
  }
  for (int r : {0, 1, 2, 6, 7, 8, 9, 10, 11}) EXPECT_EQ(refs.row(r), before.row(r));
}

TEST(UnwrapReferenceAngles, WorksOnABlockAndRejectsWrongRows) {
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(12, 10);
  big.row(5).setConstant(M_PI - 0.01);
  unwrapReferenceAngles(Vec3(0, 0, -M_PI + 0.01), big.middleCols(2, 3));
  EXPECT_NEAR(big(5, 1), M_PI - 0.01, 1e-15);  // outside the block: untouched
  EXPECT_NEAR(big(5, 2), -M_PI - 0.01, 1e-12);
  EXPECT_NEAR(big(5, 4), -M_PI - 0.01, 1e-12);
  EXPECT_NEAR(big(5, 5), M_PI - 0.01, 1e-15);

  Eigen::MatrixXd wrong = Eigen::MatrixXd::Zero(6, 3);
  EXPECT_THROW(unwrapReferenceAngles(Vec3::Zero(), wrong), std::invalid_argument);
}

}  // namespace
}  // namespace auv_docking
