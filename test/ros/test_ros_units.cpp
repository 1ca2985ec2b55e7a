// Unit tests of the SIL layer's ROS-free logic and message conversions (no master needed):
// scenario files, docking metrics, the run recorder, odometry/thrust/pyramid conversions.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "auv_docking/config/config_error.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/ros/conversions.h"
#include "auv_docking/ros/run_recorder.h"
#include "auv_docking/mpc/scenario.h"

namespace auv_docking {
namespace {

const std::string kRoot = AUV_DOCKING_SOURCE_DIR;

Vec12 state(double x, double y, double z, double roll, double pitch, double yaw) {
  Vec12 s = Vec12::Zero();
  s << x, y, z, roll, pitch, yaw, 0, 0, 0, 0, 0, 0;
  return s;
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Scenario, FilesCarrySpecDefaults) {
  for (const std::string name : {"static", "vertical", "lateral"}) {
    const ScenarioConfig c = loadScenario(kRoot + "/config/scenarios/" + name + ".yaml");
    EXPECT_EQ(c.name, name);
    // SPEC §7: DS at rest at (0, 0, −2), yaw 0; AUV at rest at (3.5, 0.4, −2.3), yaw π.
    EXPECT_TRUE(c.x_ds0.isApprox(state(0, 0, -2, 0, 0, 0))) << name;
    EXPECT_TRUE(c.x_auv0.isApprox(state(3.5, 0.4, -2.3, 0, 0, M_PI))) << name;
    // Every constraint on, ph = 25, ch = 15, dt = 0.02, prediction on.
    EXPECT_EQ(*c.mpc.horizon, 25);
    EXPECT_EQ(*c.mpc.control_horizon, 15);
    EXPECT_DOUBLE_EQ(*c.mpc.dt, 0.02);
    EXPECT_TRUE(*c.mpc.predict && *c.mpc.ds_fov && *c.mpc.auv_fov);
    EXPECT_FALSE(c.physical_docking) << name;  // contact-free until the MPC approaches on the axis
  }
  const ScenarioConfig v = loadScenario(kRoot + "/config/scenarios/vertical.yaml");
  EXPECT_EQ(v.disturbance.type, DisturbanceType::kVerticalOscillation);
  EXPECT_DOUBLE_EQ(v.disturbance.vertical_force, 5.0);
  EXPECT_DOUBLE_EQ(v.disturbance.vertical_travel, 2.0);
  const ScenarioConfig l = loadScenario(kRoot + "/config/scenarios/lateral.yaml");
  EXPECT_EQ(l.disturbance.type, DisturbanceType::kLateralRotation);
  EXPECT_TRUE(l.disturbance.lateral_wrench.isApprox((Vec6() << -1, 4, 0, 0, 0, 1).finished()));
  EXPECT_DOUBLE_EQ(l.disturbance.lateral_duration, 1.5);
  EXPECT_EQ(loadScenario(kRoot + "/config/scenarios/static.yaml").disturbance.type,
            DisturbanceType::kNone);
}

TEST(Scenario, StartsInsideBothFovs) {
  // SPEC §7: the AUV starts facing the DS, inside both FOVs.
  const ScenarioConfig c = loadScenario(kRoot + "/config/scenarios/static.yaml");
  const CameraParams camera;
  EXPECT_GT(fovMargin(fovPyramid(poseOf(c.x_ds0), camera), c.x_auv0.head<3>()), 0.0);
  EXPECT_GT(fovMargin(fovPyramid(poseOf(c.x_auv0), camera), c.x_ds0.head<3>()), 0.0);
}

std::string scenarioText(const std::string& replace_from = "", const std::string& replace_to = "") {
  std::string text = readFile(kRoot + "/config/scenarios/vertical.yaml");
  if (!replace_from.empty()) {
    const size_t at = text.find(replace_from);
    EXPECT_NE(at, std::string::npos) << replace_from;
    text.replace(at, replace_from.size(), replace_to);
  }
  return text;
}

void expectConfigError(const std::string& text, const std::vector<std::string>& needles) {
  const std::string path = writeTemp("scenario_bad.yaml", text);
  try {
    loadScenario(path);
    FAIL() << "no ConfigError; expected one naming " << needles[0];
  } catch (const ConfigError& e) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
}

TEST(Scenario, BadValuesNameTheKey) {
  expectConfigError(scenarioText("    position: [3.5", "    positon: [3.5"), {"scenario.auv.position", "positon"});
  expectConfigError(scenarioText("type: vertical", "type: vertikal"), {"scenario.disturbance.type", "vertikal"});
  expectConfigError(scenarioText("horizon: 25", "horizon: -3"), {"scenario.mpc.horizon", "-3"});
  expectConfigError(scenarioText("predict: true", "predikt: true"), {"scenario.mpc.predikt", "unknown key"});
  expectConfigError(scenarioText("timeout: 20.0", "timeout: .nan"), {"scenario.run.timeout"});
  expectConfigError(scenarioText("physical_docking: false", "physical_docking: maybe"),
                    {"scenario.physical_docking", "maybe"});
  expectConfigError(scenarioText("  physical_docking: false\n", ""),
                    {"scenario.physical_docking", "missing"});
  expectConfigError(scenarioText("vertical_force: 5.0", "vertical_force: -5.0"),
                    {"scenario.disturbance.vertical_force", "-5"});
  expectConfigError(scenarioText("rpy: [0.0, 0.0, 3.14", "rpy: [0.0, 1.5707, 3.14"),
                    {"scenario.auv.rpy", "pitch"});
}

TEST(Scenario, DisturbanceParametersAreRequiredForTheirProfileOnly) {
  // The vertical profile's force is required: no silent default.
  expectConfigError(scenarioText("    vertical_force: 5.0\n", ""),
                    {"scenario.disturbance.vertical_force"});
  // A key of another profile (here the lateral push's duration) is rejected, with its value.
  expectConfigError(scenarioText("    vertical_travel: 2.0",
                                 "    vertical_travel: 2.0\n    lateral_duration: 1.5"),
                    {"scenario.disturbance.lateral_duration", "unknown key", "1.5"});
}

TEST(Scenario, OverridesApplyAndRevalidate) {
  MpcSettings s;
  MpcOverrides o;
  o.horizon = 40;
  o.predict = false;
  o.auv_fov = false;
  applyMpcOverrides(o, &s);
  EXPECT_EQ(s.horizon, 40);
  EXPECT_FALSE(s.predict);
  EXPECT_FALSE(s.auv_fov);
  EXPECT_TRUE(s.ds_fov);  // untouched
  MpcOverrides bad;
  bad.control_horizon = 60;  // > ph
  EXPECT_THROW(applyMpcOverrides(bad, &s), ConfigError);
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

TEST(RunRecorder, QuantilesInterpolate) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 50.5);
  EXPECT_DOUBLE_EQ(quantile(v, 0.9), 90.1);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 100.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
}

TEST(RunRecorder, DockingCountersAndFiles) {
  VehicleConfig vc;
  RunRecorder rec(vc, "static", true);
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  const Vec12 x_dp = dockedPoseState(x_ds, vc.docking.dockedPoseInDs());
  Vec12 far = x_dp;
  far(0) += 1.0;
  rec.addSample(0.0, far, x_ds, Vec8::Zero(), Vec8::Zero());
  EXPECT_FALSE(rec.docked());
  // Behind the DS camera: a DS-FOV violation.
  rec.addSample(0.02, state(-2, 0, -2, 0, 0, 0), x_ds, Vec8::Zero(), Vec8::Zero());
  rec.addSample(0.04, x_dp, x_ds, Vec8::Constant(1.0), Vec8::Constant(1.0));
  rec.addSample(0.06, far, x_ds, Vec8::Zero(), Vec8::Zero());
  EXPECT_TRUE(rec.docked());
  EXPECT_DOUBLE_EQ(rec.dockingTime(), 0.04);  // the first time, not the last
  EXPECT_EQ(rec.fovViolations(), 1);
  rec.addCommand(Vec8::Constant(39.0));
  Vec8 over = Vec8::Zero();
  over(3) = 40.5;
  rec.addCommand(over);
  EXPECT_EQ(rec.thrustBoundViolations(), 1);
  rec.addNanCommand();
  rec.addSolve(5.0, false);
  rec.addSolve(25.0, true);
  EXPECT_EQ(rec.deadlineMisses(), 1);

  const std::string file = ::testing::TempDir() + "run_result.json";
  std::string error;
  ASSERT_TRUE(rec.write(file, "settled", 0.0, 1.5, &error)) << error;
  const std::string json = readFile(file);
  for (const char* key : {"\"docked\": true", "\"docking_time_s\": 0.04", "\"connector_error_m\": ",
                          "\"attitude_error_rad\"", "\"relative_speed_mps\": 0",
                          "\"solve_ms\": {\"median\": 15", "\"p90\"", "\"p99\"", "\"max\": 25",
                          "\"deadline_misses\": 1", "\"thrust_bound_violations\": 1",
                          "\"nan_commands\": 1", "\"fov_violations\": 1",
                          "\"end_reason\": \"settled\"",
                          // after the first docking at 0.04 s: docked, then 1 m off: half the time
                          "\"docked_fraction\": 0.5", "\"max_connector_error_m\": 1"}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " not in\n" << json;
  }
  EXPECT_EQ(RunRecorder::csvPathFor(file), ::testing::TempDir() + "run_result.csv");
  const std::string csv = readFile(RunRecorder::csvPathFor(file));
  EXPECT_EQ(csv.rfind("t,auv_x,auv_y,auv_z,auv_roll", 0), 0u);
  EXPECT_NE(csv.find("dp_yaw"), std::string::npos);
  EXPECT_NE(csv.find("thrust_8"), std::string::npos);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // header + 4 periods
}

TEST(RunRecorder, PhysicalDockingFieldsAndColumns) {
  VehicleConfig vc;
  RunRecorder rec(vc, "static", true);
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  const Vec12 x_dp = dockedPoseState(x_ds, vc.docking.dockedPoseInDs());
  ContactReport k;
  rec.setContactReport(k);
  rec.addSample(0.0, x_dp, x_ds, Vec8::Zero(), Vec8::Zero());
  k.in_contact = true;
  k.contact_episodes = 2;
  k.impact_speed = 0.25;
  k.peak_contact_force = 120.0;
  k.first_contact_time = 0.01;
  rec.setContactReport(k);
  rec.addSample(0.02, x_dp, x_ds, Vec8::Zero(), Vec8::Zero());
  k.in_contact = false;
  k.latched = true;
  k.latch_time = 0.03;
  k.latch_speed = 0.1;
  rec.setContactReport(k);
  rec.addSample(0.04, x_dp, x_ds, Vec8::Zero(), Vec8::Zero());
  const std::string file = ::testing::TempDir() + "run_physical.json";
  std::string error;
  ASSERT_TRUE(rec.write(file, "settled", 0.0, 1.0, &error)) << error;
  const std::string json = readFile(file);
  for (const char* key : {"\"physical_docking\": {\"latched\": true", "\"latch_time_s\": 0.03",
                          "\"latch_speed_mps\": 0.1", "\"impact_speed_mps\": 0.25",
                          "\"peak_contact_force_n\": 120", "\"contact_episodes\": 2",
                          "\"latch_trips\": 0", "\"first_contact_time_s\": 0.01",
                          "\"docked\": true"}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " not in\n" << json;
  }
  const std::string csv = readFile(RunRecorder::csvPathFor(file));
  EXPECT_NE(csv.find(",docked,contact,latched\n"), std::string::npos);
  // The three periods end in docked, contact, latched: 1,0,0 / 1,1,0 / 1,0,1.
  EXPECT_NE(csv.find(",1,0,0\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",1,1,0\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",1,0,1\n"), std::string::npos) << csv;

  // Without physical docking the field is null.
  RunRecorder off(vc, "static", true);
  off.addSample(0.0, x_dp, x_ds, Vec8::Zero(), Vec8::Zero());
  EXPECT_NE(off.resultJson("settled", 0.0, 1.0).find("\"physical_docking\": null"), std::string::npos);
}

TEST(Conversions, PhysicalDockingMessageFollowsTheVehicles) {
  const VehicleConfig vc;
  const Vec12 x_ds = state(1.0, 2.0, -2.0, 0, 0, 0.3);
  const Vec12 x_auv = dockedPoseState(x_ds, vc.docking.dockedPoseInDs());
  ContactReport k;
  k.latched = true;
  k.latch_time = 2.5;
  std::vector<ContactPoint> pts(1);
  pts[0].position = Vec3(1.0, 2.0, -2.0);
  pts[0].normal_force = 7.0;
  const PhysicalDocking m = physicalDockingToMsg(vc, vc, x_auv, x_ds, k, pts, ros::Time(1.0), "world");
  EXPECT_EQ(m.header.frame_id, "world");
  EXPECT_TRUE(m.latched);
  EXPECT_DOUBLE_EQ(m.latch_time, 2.5);
  ASSERT_EQ(m.contact_points.size(), 1u);
  EXPECT_DOUBLE_EQ(m.contact_forces[0], 7.0);
  const int staves = vc.collision.geometry.receptacle.segments;
  ASSERT_EQ(static_cast<int>(m.receptacle_boxes.size()), staves + 1);
  ASSERT_EQ(m.receptacle_box_sizes.size(), m.receptacle_boxes.size());
  // Docked: the probe's tip (end centre + radius toward the DS) is the DS connector in the world.
  const Vec3 p_dc = bodyPointInWorld(x_ds, vc.docking.ds_connector_in_ds.p);
  const Vec3 end(m.probe_end.x, m.probe_end.y, m.probe_end.z);
  const Vec3 start(m.probe_start.x, m.probe_start.y, m.probe_start.z);
  EXPECT_NEAR((end + m.probe_radius * (end - start).normalized() - p_dc).norm(), 0.0, 1e-9);
  // The seat (last box) ends at the DS connector: its centre is half its length behind it along
  // the DS's x axis.
  const geometry_msgs::Pose& seat = m.receptacle_boxes.back();
  const Vec3 seat_c(seat.position.x, seat.position.y, seat.position.z);
  const Vec3 x_axis = rotation(x_ds.segment<3>(3)).col(0);
  EXPECT_NEAR((seat_c + 0.5 * m.receptacle_box_sizes.back().x * x_axis - p_dc).norm(), 0.0, 1e-9);
}

TEST(RunRecorder, MissedPeriodsCarryTheirAnswerTimingAndSlips) {
  VehicleConfig vc;
  RunRecorder rec(vc, "static", true);
  rec.setTiming(0.02, 20.0);
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  for (int k = 0; k < 4; ++k) rec.addSample(0.02 * k, x_ds, x_ds, Vec8::Zero(), Vec8::Zero());
  RunRecorder::AnswerTiming on_time{0.02, 3.0, 0.2, 2.6, 2.4, 0.2};
  RunRecorder::AnswerTiming late{0.04, 23.5, 0.3, 22.9, 12.1, 0.3};
  for (int k = 0; k < 5; ++k) rec.addSteal(0.02 * k, k < 3 ? 1.0 : 1.01);  // 10 ms from 0.06 s
  rec.addAnswer(on_time);
  rec.addMissedPeriod(0.04);
  rec.addClockSlip(0.047, 0.008);  // inside the missed period [0.04, 0.06)
  rec.addClockSlip(0.061, 0.006);  // in the next one
  rec.addAnswer(late);             // the late answer arrives after the miss was counted
  rec.addMissedPeriod(0.06);       // never answered
  // A slow answer covered by a slip: not a deadline miss on the simulator's clock, but late.
  rec.addAnswer({0.08, 31.0, 0.2, 30.5, 30.2, 0.3});
  const std::string json = rec.resultJson("settled", 1.0, 1.0);
  for (const char* key :
       {"\"deadline_misses\": 2",
        "{\"t\": 0.04, \"answer_ms\": 23.5, \"to_node_ms\": 0.3, \"node_ms\": 22.9, "
        "\"solve_ms\": 12.1, \"from_node_ms\": 0.3, \"clock_slip_ms\": 8, \"steal_ms_around\": 10, "
        "\"missed\": true}",
        "{\"t\": 0.06, \"answer_ms\": null, \"clock_slip_ms\": 6, \"steal_ms_around\": 10, "
        "\"missed\": true}",
        "\"cpu_steal_ms\": 10",
        // The 23.5 ms answer is over the 20 ms wall deadline: a late answer (the on-time one not).
        "\"late_answers\": 2", "\"late_answer_detail\": [{\"t\": 0.04, \"answer_ms\": 23.5",
        "{\"t\": 0.08, \"answer_ms\": 31, \"to_node_ms\": 0.2, \"node_ms\": 30.5",
        "\"answer_ms\": {\"total\": {\"median\": 23.5", "\"count\": 3}"}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " not in\n" << json;
  }
}

TEST(Conversions, OdometryRoundTrip) {
  Vec12 x;
  x << 1.0, -2.0, -3.0, 0.1, -0.3, 3.1, 0.4, -0.1, 0.2, 0.01, 0.02, -0.3;
  const nav_msgs::Odometry o = stateToOdometry(x, ros::Time(1.5), "world", "auv/base_link");
  EXPECT_EQ(o.child_frame_id, "auv/base_link");
  // REP-105: the twist is in the child (body) frame, i.e. the state's v and ω unchanged.
  EXPECT_DOUBLE_EQ(o.twist.twist.linear.x, 0.4);
  EXPECT_DOUBLE_EQ(o.twist.twist.angular.z, -0.3);
  Vec12 back;
  std::string why;
  ASSERT_TRUE(odometryToState(o, &back, &why)) << why;
  EXPECT_TRUE(back.isApprox(x, 1e-12)) << back.transpose();
}

TEST(Conversions, NonFiniteOdometryIsRejectedNamingTheField) {
  nav_msgs::Odometry o = stateToOdometry(Vec12::Zero(), ros::Time(1.0), "world", "b");
  Vec12 x = Vec12::Constant(7.0);
  std::string why;
  o.twist.twist.angular.y = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(odometryToState(o, &x, &why));
  EXPECT_NE(why.find("twist.angular.y"), std::string::npos) << why;
  EXPECT_TRUE(x.isApprox(Vec12::Constant(7.0)));  // untouched
  o = stateToOdometry(Vec12::Zero(), ros::Time(1.0), "world", "b");
  o.pose.pose.orientation.w = 0.0;
  EXPECT_FALSE(odometryToState(o, &x, &why));
  EXPECT_NE(why.find("orientation"), std::string::npos) << why;
}

TEST(Conversions, ThrustMessages) {
  Vec8 f;
  f << 1, -2, 3, -4, 5, -6, 7, -40;
  Vec8 back;
  std::string why;
  ASSERT_TRUE(msgToThrust(thrustToMsg(f), &back, &why));
  EXPECT_TRUE(back == f);
  std_msgs::Float64MultiArray m = thrustToMsg(f);
  m.data.pop_back();
  EXPECT_FALSE(msgToThrust(m, &back, &why));
  EXPECT_NE(why.find("expected 8"), std::string::npos) << why;
  m = thrustToMsg(f);
  m.data[2] = std::nan("");
  EXPECT_FALSE(msgToThrust(m, &back, &why));
  EXPECT_NE(why.find("thruster 3"), std::string::npos) << why;
}

TEST(Conversions, PyramidMessage) {
  const CameraParams camera;
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  const FovPyramid p = fovPyramid(poseOf(x_ds), camera);
  const VehicleFovPyramid in = pyramidToMsg(p, 3.0, "ds", "auv", Vec3(2.0, 0.0, -2.0));
  EXPECT_DOUBLE_EQ(in.apex.x, 0.25);
  EXPECT_FALSE(in.violated);
  EXPECT_GT(in.margin, 0.0);
  for (int k = 0; k < 4; ++k) {
    // Base vertices at 3 m along the optical axis (world +x here), normals unit and outward.
    EXPECT_NEAR(in.vertices[k].x - in.apex.x, 3.0, 1e-12);
    const Vec3 n(in.normals[k].x, in.normals[k].y, in.normals[k].z);
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
    EXPECT_LT(n.dot(Vec3(1.0, 0.0, 0.0)), 0.0);  // the axis direction is inside every plane
  }
  EXPECT_NEAR(in.vertices[1].y, 3.0 * std::tan(camera.half_angle_horizontal), 1e-12);  // v2 left
  EXPECT_NEAR(in.vertices[0].z + 2.0, 3.0 * std::tan(camera.half_angle_vertical), 1e-12);  // top
  const VehicleFovPyramid behind = pyramidToMsg(p, 3.0, "ds", "auv", Vec3(-1.0, 0.0, -2.0));
  EXPECT_TRUE(behind.violated);
  EXPECT_LT(behind.margin, 0.0);
}

}  // namespace
}  // namespace auv_docking
