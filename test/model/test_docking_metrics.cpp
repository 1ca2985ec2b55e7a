// The run figures computed once for every runner (model/docking_metrics.h), the FOV excess angle
// (model/fov.h) and the shared quantile (model/statistics.h).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "auv_docking/model/docking.h"
#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/statistics.h"

namespace auv_docking {
namespace {

constexpr double kDeg = M_PI / 180.0;
const CameraParams kCamera;  // α = 40°, β = 32°

Vec12 state(double x, double y, double z, double roll, double pitch, double yaw) {
  Vec12 s = Vec12::Zero();
  s << x, y, z, roll, pitch, yaw, 0, 0, 0, 0, 0, 0;
  return s;
}

TEST(Statistics, QuantilesInterpolateBetweenOrderStatistics) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 50.5);
  EXPECT_DOUBLE_EQ(quantile(v, 0.9), 90.1);
  EXPECT_DOUBLE_EQ(quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 100.0);
  EXPECT_DOUBLE_EQ(quantile(v, 1.5), 100.0);  // clamped
  EXPECT_DOUBLE_EQ(quantile({3.0}, 0.99), 3.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  EXPECT_DOUBLE_EQ(maxOf({1.0, 7.0, -2.0}), 7.0);
  EXPECT_DOUBLE_EQ(meanOf({1.0, 2.0, 6.0}), 3.0);
  EXPECT_TRUE(std::isnan(maxOf({})));
  EXPECT_TRUE(std::isnan(meanOf({})));
}

TEST(DockingMetrics, AtTheDockedPose) {
  const DockingGeometry g;
  const Vec12 x_ds = state(0.3, -0.2, -2.0, 0.0, 0.0, 0.7);
  const Vec12 x_dp = dockedPoseState(x_ds, g.dockedPoseInDs());
  const DockingMetrics m = dockingMetrics(x_dp, x_ds, g);
  EXPECT_TRUE(m.docked);
  EXPECT_NEAR(m.connector_distance, 0.0, 1e-12);
  EXPECT_NEAR(m.attitude_error, 0.0, 1e-7);
  EXPECT_NEAR(m.relative_speed, 0.0, 1e-12);
  // 5 cm off along world x: not docked (4 cm per axis, thesis §6.1), error reported per axis.
  Vec12 off = x_dp;
  off(0) += 0.05;
  const DockingMetrics m2 = dockingMetrics(off, x_ds, g);
  EXPECT_FALSE(m2.docked);
  EXPECT_NEAR(m2.connector_error(0), 0.05, 1e-12);
  EXPECT_NEAR(m2.connector_distance, 0.05, 1e-12);
  // Yawed by 0.1 rad about the DP: the attitude error is 0.1 rad.
  Vec12 yawed = x_dp;
  yawed(5) += 0.1;
  EXPECT_NEAR(dockingMetrics(yawed, x_ds, g).attitude_error, 0.1, 1e-9);
}

TEST(DockingMetrics, RelativeSpeedOfTheConnectors) {
  const DockingGeometry g;
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  Vec12 x_auv = dockedPoseState(x_ds, g.dockedPoseInDs());
  x_auv(6) = 0.1;  // surge 0.1 m/s in the AUV body frame
  EXPECT_NEAR(dockingMetrics(x_auv, x_ds, g).relative_speed, 0.1, 1e-12);
  // Yaw rate ω of the AUV about its origin moves its connector r = (0.5, 0.2, 0) at |ω × r|.
  x_auv(6) = 0.0;
  x_auv(11) = 0.2;
  EXPECT_NEAR(dockingMetrics(x_auv, x_ds, g).relative_speed, 0.2 * std::hypot(0.5, 0.2), 1e-12);
}

TEST(FovExcessAngle, IsTheAngleBeyondTheHalfAngleBesideThePyramid) {
  // A vehicle at an arbitrary pose: the excess angle is a property of the line of sight in the
  // camera frame, whatever the pose.
  const Pose body(Vec3(1.0, -2.0, -3.0), Vec3(0.2, -0.3, 1.1));
  const FovPyramid pyr = fovPyramid(body, kCamera);
  auto world = [&](const Vec3& direction_in_body, double range) -> Vec3 {
    return body.p + body.R() * (kCamera.position_in_body + range * direction_in_body.normalized());
  };
  const double a = kCamera.half_angle_horizontal, b = kCamera.half_angle_vertical;
  for (double delta : {1.0 * kDeg, 5.0 * kDeg, 20.0 * kDeg}) {
    for (double side : {1.0, -1.0}) {
      // Azimuth α + δ in the camera's horizontal plane: δ beyond the left/right plane.
      const Vec3 h(std::cos(a + delta), side * std::sin(a + delta), 0.0);
      EXPECT_NEAR(fovExcessAngle(pyr, world(h, 2.5)), delta, 1e-9) << delta << " " << side;
      // Elevation β + δ: δ beyond the top/bottom plane.
      const Vec3 v(std::cos(b + delta), 0.0, side * std::sin(b + delta));
      EXPECT_NEAR(fovExcessAngle(pyr, world(v, 0.7)), delta, 1e-9) << delta << " " << side;
    }
  }
  // Inside (on the axis, or just inside an edge) it is 0, and insideFov agrees.
  EXPECT_EQ(fovExcessAngle(pyr, world(Vec3(1, 0, 0), 3.0)), 0.0);
  const Vec3 just_inside(std::cos(a - 1e-3), std::sin(a - 1e-3), 0.0);
  EXPECT_EQ(fovExcessAngle(pyr, world(just_inside, 3.0)), 0.0);
  EXPECT_TRUE(insideFov(pyr, world(just_inside, 3.0)));
  // At the apex: 0 (no line of sight). Straight behind the camera it is bounded by 90° and is
  // the larger half-angle (the plane the line of sight is farthest beyond).
  EXPECT_EQ(fovExcessAngle(pyr, pyr.apex), 0.0);
  EXPECT_NEAR(fovExcessAngle(pyr, world(Vec3(-1, 0, 0), 2.0)), std::max(a, b), 1e-9);
  // Grows monotonically as the point swings out of the pyramid, up to 90° beside the camera.
  double last = 0.0;
  for (double az = a + 1e-3; az <= M_PI / 2 + a; az += 0.05) {
    const double e = fovExcessAngle(pyr, world(Vec3(std::cos(az), std::sin(az), 0.0), 1.0));
    EXPECT_GE(e, last - 1e-12);
    EXPECT_LE(e, M_PI / 2 + 1e-12);
    last = e;
  }
}

TEST(DockingMetricsTracker, FiguresOfASyntheticRunFollowTheirDefinitions) {
  const DockingGeometry g;
  const double W = 0.2;
  DockingMetricsTracker tracker(g, kCamera, kCamera, W);
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  const Vec12 x_dp = dockedPoseState(x_ds, g.dockedPoseInDs());  // (1, 0, -2), yaw π
  std::vector<std::pair<double, Vec12>> run;
  run.push_back({0.0, state(3.0, 0.0, -2.0, 0.05, 0.0, M_PI)});   // both see each other
  run.push_back({0.1, state(3.0, 0.0, -2.0, 0.0, -0.1, M_PI + 60 * kDeg)});  // AUV looks away
  run.push_back({0.2, state(1.5, 2.0, -2.0, -0.08, 0.0, M_PI)});  // beside: both cameras lose it
  Vec12 in1 = x_dp, in2 = x_dp, out = x_dp;
  in2(0) += 0.02;  // still within 4 cm
  out(0) += 0.1;   // no longer docked, still in the window
  out(5) += 0.05;
  run.push_back({0.3, in1});
  run.push_back({0.4, in2});
  run.push_back({0.5, out});
  run.push_back({0.6, state(-3.0, 5.0, 0.0, 0.5, 0.5, 0.0)});  // after the window: ignored

  // Expected, from the per-sample definitions.
  int exits_auv = 0, exits_ds = 0;
  double worst_auv = 0.0, worst_ds = 0.0;
  for (int k = 0; k < 3; ++k) {
    const CoVisibility c = coVisibility(run[k].second, x_ds, kCamera, kCamera);
    exits_auv += !c.auv_camera_sees_ds;
    exits_ds += !c.ds_camera_sees_auv;
    worst_auv = std::max(worst_auv, c.excess_auv_camera);
    worst_ds = std::max(worst_ds, c.excess_ds_camera);
  }
  ASSERT_EQ(exits_auv, 2);  // the scene is what the comments say
  ASSERT_EQ(exits_ds, 1);
  double sq_p = 0.0, sq_a = 0.0, max_p = 0.0;
  for (int k = 3; k < 6; ++k) {
    const DockingMetrics d = dockingMetrics(run[k].second, x_ds, g);
    sq_p += d.connector_distance * d.connector_distance;
    sq_a += d.attitude_error * d.attitude_error;
    max_p = std::max(max_p, d.connector_distance);
  }

  for (const auto& s : run) {
    tracker.add(s.first, s.second, x_ds);
    EXPECT_EQ(tracker.settled(), s.first >= 0.5 - 1e-12) << s.first;
  }
  const RunMetrics& m = tracker.metrics();
  EXPECT_TRUE(m.docked);
  EXPECT_DOUBLE_EQ(m.docking_time, 0.3);
  EXPECT_NEAR(m.at_docking.connector_distance, 0.0, 1e-12);
  EXPECT_EQ(m.pre_docking_samples, 3);
  EXPECT_EQ(m.fov_exit_samples_auv_camera, 2);
  EXPECT_EQ(m.fov_exit_samples_ds_camera, 1);
  EXPECT_EQ(m.fov_exit_samples_either, 2);
  EXPECT_DOUBLE_EQ(m.fov_exit_share_auv_camera, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.fov_exit_share_ds_camera, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.fov_worst_excess_auv_camera, worst_auv);
  EXPECT_DOUBLE_EQ(m.fov_worst_excess_ds_camera, worst_ds);
  // Looking 60° away with the DS ~2 m ahead: some 20° beyond α (the camera is 25 cm forward).
  EXPECT_GT(m.fov_worst_excess_auv_camera, 15.0 * kDeg);
  EXPECT_LT(m.fov_worst_excess_auv_camera, 30.0 * kDeg);
  EXPECT_GT(m.fov_worst_distance_outside, 0.0);
  EXPECT_DOUBLE_EQ(m.peak_roll, 0.08);  // the sample after the window (0.5 rad) is ignored
  EXPECT_DOUBLE_EQ(m.peak_pitch, 0.1);
  EXPECT_EQ(m.settle_samples, 3);  // t_d ≤ t ≤ t_d + W, both ends included
  EXPECT_NEAR(m.settle_position_rms, std::sqrt(sq_p / 3.0), 1e-15);
  EXPECT_NEAR(m.settle_attitude_rms, std::sqrt(sq_a / 3.0), 1e-15);
  EXPECT_NEAR(m.settle_attitude_rms, 0.05 / std::sqrt(3.0), 1e-9);
  EXPECT_DOUBLE_EQ(m.settle_max_connector_distance, max_p);
  EXPECT_DOUBLE_EQ(m.settle_docked_fraction, 2.0 / 3.0);
}

TEST(DockingMetricsTracker, WithoutDockingEverySampleCountsAndTheSettleFiguresAreNan) {
  DockingMetricsTracker tracker(DockingGeometry{}, kCamera, kCamera, 1.0);
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  tracker.add(0.0, state(3.0, 0.0, -2.0, 0.0, 0.0, M_PI), x_ds);
  tracker.add(0.1, state(3.0, 0.0, -2.0, -0.2, 0.3, 0.0), x_ds);  // turned away: AUV camera exit
  const RunMetrics& m = tracker.metrics();
  EXPECT_FALSE(m.docked);
  EXPECT_FALSE(tracker.settled());
  EXPECT_LT(m.docking_time, 0.0);
  EXPECT_EQ(m.pre_docking_samples, 2);
  EXPECT_EQ(m.fov_exit_samples_auv_camera, 1);
  EXPECT_EQ(m.fov_exit_samples_ds_camera, 0);
  EXPECT_DOUBLE_EQ(m.fov_exit_share_auv_camera, 0.5);
  EXPECT_NEAR(m.peak_roll, 0.2, 1e-15);
  EXPECT_NEAR(m.peak_pitch, 0.3, 1e-15);
  EXPECT_TRUE(std::isnan(m.settle_position_rms));
  EXPECT_TRUE(std::isnan(m.settle_attitude_rms));
  EXPECT_TRUE(std::isnan(m.settle_docked_fraction));
  EXPECT_EQ(m.settle_samples, 0);
}

TEST(DockingMetricsTracker, EachCameraUsesItsOwnParameters) {
  // A DS camera twice as wide sees an AUV that the standard one does not.
  CameraParams wide;
  wide.half_angle_horizontal = 70.0 * kDeg;
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  const Vec12 x_auv = state(2.0, 2.5, -2.0, 0.0, 0.0, -2.3);  // ~55° off the DS camera axis
  const CoVisibility narrow_c = coVisibility(x_auv, x_ds, kCamera, kCamera);
  const CoVisibility wide_c = coVisibility(x_auv, x_ds, kCamera, wide);
  EXPECT_FALSE(narrow_c.ds_camera_sees_auv);
  EXPECT_TRUE(wide_c.ds_camera_sees_auv);
  EXPECT_EQ(wide_c.excess_ds_camera, 0.0);
  EXPECT_EQ(narrow_c.auv_camera_sees_ds, wide_c.auv_camera_sees_ds);
}

TEST(DockingMetricsTracker, RejectsABadSettleWindow) {
  EXPECT_THROW(DockingMetricsTracker(DockingGeometry{}, kCamera, kCamera, -1.0),
               std::invalid_argument);
  EXPECT_THROW(DockingMetricsTracker(DockingGeometry{}, kCamera, kCamera, std::nan("")),
               std::invalid_argument);
}

}  // namespace
}  // namespace auv_docking
