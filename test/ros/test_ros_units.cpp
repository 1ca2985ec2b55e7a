// Unit tests of the SIL layer's ROS-free logic and message conversions (no master needed):
// scenario files, docking metrics, the run recorder, odometry/thrust/pyramid conversions.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <algorithm>

#include <nlohmann/json.hpp>

#include "auv_docking/common/config_error.h"
#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/ros/camera_ros.h"
#include "auv_docking/ros/conversions.h"
#include "auv_docking/ros/run_recorder.h"
#include "auv_docking/sim/closed_loop.h"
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
    // Default start (docs/scenarios.md#start-states): DS at rest at (0, 0, −2), yaw 0; AUV at rest
    // at (3.5, 0.4, −2.3), yaw π.
    EXPECT_TRUE(c.x_ds0.isApprox(state(0, 0, -2, 0, 0, 0))) << name;
    EXPECT_TRUE(c.x_auv0.isApprox(state(3.5, 0.4, -2.3, 0, 0, M_PI))) << name;
    // Every constraint on, ph = 25, ch = 15, dt = 0.02, prediction on.
    EXPECT_EQ(*c.mpc.horizon, 25);
    EXPECT_EQ(*c.mpc.control_horizon, 15);
    EXPECT_DOUBLE_EQ(*c.mpc.dt, 0.02);
    EXPECT_TRUE(*c.mpc.predict && *c.mpc.ds_fov && *c.mpc.auv_fov);
    EXPECT_TRUE(c.physical_docking) << name;  // contacts, funnel and latch (docs/physical_docking.md)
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
  // docs/scenarios.md#start-states: the AUV starts facing the DS, inside both FOVs.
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
  expectConfigError(scenarioText("physical_docking: true", "physical_docking: maybe"),
                    {"scenario.physical_docking", "maybe"});
  expectConfigError(scenarioText("  physical_docking: true\n", ""),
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

TEST(Scenario, PlantMismatchFactorsParseAndDefaultToTheNominalPlant) {
  // The shipped scenarios run the nominal plant.
  for (const std::string name : {"static", "vertical", "lateral"}) {
    const ScenarioConfig c = loadScenario(kRoot + "/config/scenarios/" + name + ".yaml");
    EXPECT_TRUE(c.plant.isNominal()) << name;
  }
  const std::string path = writeTemp(
      "scenario_plant.yaml", scenarioText("    damping_factor: 1.0", "    damping_factor: 1.25"));
  const ScenarioConfig c = loadScenario(path);
  EXPECT_DOUBLE_EQ(c.plant.damping, 1.25);
  EXPECT_DOUBLE_EQ(c.plant.added_mass, 1.0);
  EXPECT_DOUBLE_EQ(c.plant.inertia, 1.0);
  // A key left out is 1; the whole map left out is the nominal plant.
  auto erase = [](std::string text, const std::string& from, const std::string& through) {
    const size_t a = text.find(from);
    const size_t b = text.find(through);
    EXPECT_NE(a, std::string::npos) << from;
    EXPECT_NE(b, std::string::npos) << through;
    if (a != std::string::npos && b != std::string::npos) text.erase(a, b + through.size() - a);
    return text;
  };
  const std::string no_inertia =
      erase(scenarioText("added_mass_factor: 1.0", "added_mass_factor: 0.8"),
            "    inertia_factor: 1.0\n", "    inertia_factor: 1.0\n");
  const ScenarioConfig p = loadScenario(writeTemp("scenario_plant_partial.yaml", no_inertia));
  EXPECT_DOUBLE_EQ(p.plant.added_mass, 0.8);
  EXPECT_DOUBLE_EQ(p.plant.inertia, 1.0);
  const std::string no_plant = erase(scenarioText(), "  plant:\n", "    inertia_factor: 1.0\n");
  EXPECT_TRUE(loadScenario(writeTemp("scenario_no_plant.yaml", no_plant)).plant.isNominal());
}

TEST(Scenario, BadPlantMismatchFactorsNameTheKeyAndValue) {
  expectConfigError(scenarioText("damping_factor: 1.0", "damping_factor: -0.5"),
                    {"scenario.plant.damping_factor", "-0.5", "> 0"});
  expectConfigError(scenarioText("inertia_factor: 1.0", "inertia_factor: 0.0"),
                    {"scenario.plant.inertia_factor", "0"});
  expectConfigError(scenarioText("added_mass_factor: 1.0", "added_mass_factor: .nan"),
                    {"scenario.plant.added_mass_factor"});
  expectConfigError(scenarioText("damping_factor: 1.0", "damping_factr: 1.2"),
                    {"scenario.plant.damping_factr", "unknown key"});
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

TEST(RunRecorder, DockingCountersAndFiles) {
  VehicleConfig vc;
  RunRecorder rec(vc, vc, "static", true, 1.0);
  PlantMismatch plant;
  plant.damping = 1.1;
  rec.setPlantMismatch(plant);
  const Vec12 x_ds = state(0, 0, -2, 0, 0, 0);
  const Vec12 x_dp = dockedPoseState(x_ds, vc.docking.dockedPoseInDs());
  Vec12 far = x_dp;
  far(0) += 1.0;
  rec.addSample(0.0, far, x_ds, Vec8::Zero(), Vec8::Zero());
  EXPECT_FALSE(rec.docked());
  // Behind the DS camera (straight behind it): a DS-camera FOV exit; the AUV, yaw 0, still sees
  // the DS ahead of it.
  rec.addSample(0.02, state(-2, 0, -2, 0, 0, 0), x_ds, Vec8::Zero(), Vec8::Zero());
  rec.addSample(0.04, x_dp, x_ds, Vec8::Constant(1.0), Vec8::Constant(1.0));
  // After the first docking: in the settle window, not a co-visibility sample.
  rec.addSample(0.06, far, x_ds, Vec8::Zero(), Vec8::Zero());
  EXPECT_TRUE(rec.docked());
  EXPECT_DOUBLE_EQ(rec.dockingTime(), 0.04);  // the first time, not the last
  EXPECT_EQ(rec.fovViolations(), 1);
  EXPECT_FALSE(rec.settled());  // the 1 s window is not over
  rec.addCommand(Vec8::Constant(39.0));
  Vec8 over = Vec8::Zero();
  over(3) = 40.5;
  rec.addCommand(over);
  EXPECT_EQ(rec.thrustBoundViolations(), 1);
  // A plan beyond the bounds that the MPC node clamped (SolverDiagnostics.plan_bound_violations).
  rec.addPlanBoundViolation();
  EXPECT_EQ(rec.thrustBoundViolations(), 2);
  rec.addNanCommand();
  rec.addStaleCommandPeriod();
  rec.addStaleCommandPeriod();
  EXPECT_EQ(rec.staleCommandPeriods(), 2);
  rec.addSolve(5.0, false);
  rec.addSolve(25.0, true);
  EXPECT_EQ(rec.deadlineMisses(), 1);

  const std::string file = ::testing::TempDir() + "run_result.json";
  std::string error;
  ASSERT_TRUE(rec.write(file, "settled", 0.0, 1.5, &error)) << error;
  const nlohmann::json j = nlohmann::json::parse(readFile(file));
  EXPECT_EQ(j.at("docked"), true);
  EXPECT_DOUBLE_EQ(j.at("docking_time_s").get<double>(), 0.04);
  EXPECT_NEAR(j.at("connector_error_m").get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(j.at("attitude_error_rad").get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(j.at("relative_speed_mps").get<double>(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(j.at("solve_ms").at("median").get<double>(), 15.0);
  EXPECT_DOUBLE_EQ(j.at("solve_ms").at("max").get<double>(), 25.0);
  EXPECT_TRUE(j.at("solve_ms").contains("p90") && j.at("solve_ms").contains("p99"));
  EXPECT_EQ(j.at("deadline_misses"), 1);
  EXPECT_EQ(j.at("thrust_bound_violations"), 2);
  EXPECT_EQ(j.at("nan_commands"), 1);
  EXPECT_EQ(j.at("fov_violations"), 1);
  EXPECT_EQ(j.at("stale_command_periods"), 2);
  EXPECT_EQ(j.at("end_reason"), "settled");
  // Ground truth before the first docking: 2 samples, the second outside the DS camera only,
  // straight behind its apex (the excess angle is then the larger half-angle, α = 40°).
  EXPECT_EQ(j.at("fov_samples_before_docking"), 2);
  EXPECT_EQ(j.at("fov_exit_samples_auv_camera"), 0);
  EXPECT_EQ(j.at("fov_exit_samples_ds_camera"), 1);
  EXPECT_DOUBLE_EQ(j.at("fov_exit_share_auv_camera").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("fov_exit_share_ds_camera").get<double>(), 0.5);
  EXPECT_NEAR(j.at("fov_worst_excess_deg_ds_camera").get<double>(), 40.0, 1e-9);
  EXPECT_DOUBLE_EQ(j.at("fov_worst_excess_deg_auv_camera").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("peak_roll_deg").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("peak_pitch_deg").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("plant_mismatch").at("damping").get<double>(), 1.1);
  EXPECT_DOUBLE_EQ(j.at("plant_mismatch").at("added_mass").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j.at("plant_mismatch").at("inertia").get<double>(), 1.0);
  // The settle window from the first docking at 0.04 s: docked, then 1 m off: half the time.
  EXPECT_DOUBLE_EQ(j.at("after_docking").at("docked_fraction").get<double>(), 0.5);
  EXPECT_NEAR(j.at("after_docking").at("max_connector_error_m").get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j.at("after_docking").at("rms_connector_error_m").get<double>(), std::sqrt(0.5),
              1e-12);
  EXPECT_EQ(j.at("after_docking").at("periods"), 2);
  EXPECT_EQ(RunRecorder::csvPathFor(file), ::testing::TempDir() + "run_result.csv");
  const std::string csv = readFile(RunRecorder::csvPathFor(file));
  EXPECT_EQ(csv.rfind("t,auv_x,auv_y,auv_z,auv_roll", 0), 0u);
  EXPECT_NE(csv.find("dp_yaw"), std::string::npos);
  EXPECT_NE(csv.find("thrust_8"), std::string::npos);
  EXPECT_NE(csv.find("fov_excess_deg_ds_camera"), std::string::npos);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // header + 4 periods
}

TEST(RunRecorder, PhysicalDockingFieldsAndColumns) {
  VehicleConfig vc;
  RunRecorder rec(vc, vc, "static", true, 1.0);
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
  const nlohmann::json j = nlohmann::json::parse(readFile(file));
  const nlohmann::json& p = j.at("physical_docking");
  EXPECT_TRUE(p.at("latched").get<bool>());
  EXPECT_DOUBLE_EQ(p.at("latch_time_s").get<double>(), 0.03);
  EXPECT_DOUBLE_EQ(p.at("latch_speed_mps").get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(p.at("impact_speed_mps").get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(p.at("peak_contact_force_n").get<double>(), 120.0);
  EXPECT_EQ(p.at("contact_episodes"), 2);
  EXPECT_EQ(p.at("latch_trips"), 0);
  EXPECT_DOUBLE_EQ(p.at("first_contact_time_s").get<double>(), 0.01);
  EXPECT_TRUE(j.at("docked").get<bool>());
  const std::string csv = readFile(RunRecorder::csvPathFor(file));
  // The header ends in contact,latched; the three periods in 0,0 / 1,0 / 0,1.
  std::istringstream lines(csv);
  std::string line;
  std::vector<std::string> tails;
  while (std::getline(lines, line)) {
    const std::size_t second_last = line.rfind(',', line.rfind(',') - 1);
    tails.push_back(line.substr(second_last + 1));
  }
  ASSERT_EQ(tails.size(), 4u) << csv;
  EXPECT_EQ(tails[0], "contact,latched");
  EXPECT_EQ(tails[1], "0,0");
  EXPECT_EQ(tails[2], "1,0");
  EXPECT_EQ(tails[3], "0,1");

  // Without physical docking the field is null.
  RunRecorder off(vc, vc, "static", true, 1.0);
  off.addSample(0.0, x_dp, x_ds, Vec8::Zero(), Vec8::Zero());
  EXPECT_TRUE(nlohmann::json::parse(off.resultJson("settled", 0.0, 1.0)).at("physical_docking").is_null());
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

TEST(RunRecorder, ReportsTheSameFiguresAsTheInProcessLoopOnTheSameSamples) {
  // One definition for both runners: the SIL recorder fed the in-process episode's ground-truth
  // samples reports exactly the episode's docking, settle and co-visibility figures.
  const VehicleConfig v;
  const Eigen::Matrix<double, 8, 6> pinv = v.params.tcm.completeOrthogonalDecomposition().pseudoInverse();
  struct Pd : EpisodeController {
    const VehicleConfig& v;
    const Eigen::Matrix<double, 8, 6>& pinv;
    Pd(const VehicleConfig& vc, const Eigen::Matrix<double, 8, 6>& p) : v(vc), pinv(p) {}
    ControlOutput control(double, const Vec12& x, const Vec12& x_ds) override {
      const Vec12 dp = dockedPoseState(x_ds, v.docking.dockedPoseInDs());
      Vec6 e;
      e.head<3>() = rotation(x.segment<3>(3)).transpose() * (dp.head<3>() - x.head<3>());
      for (int a = 0; a < 3; ++a) e(3 + a) = wrapAngle(dp(3 + a) - x(3 + a));
      const Vec6 kp = (Vec6() << 20, 20, 20, 2, 2, 2).finished();
      const Vec6 kd = (Vec6() << 30, 30, 30, 1.5, 1.5, 1.5).finished();
      ControlOutput out;
      out.command = (pinv * (kp.cwiseProduct(e) - kd.cwiseProduct(x.segment<6>(6))))
                        .cwiseMax(v.params.thrust_min)
                        .cwiseMin(v.params.thrust_max);
      return out;
    }
  } pd(v, pinv);
  EpisodeSettings s;
  s.settle_window = 1.0;
  s.sim.step = 0.002;
  s.record_trajectory = true;
  // Turned 50° away from the DS: AUV-camera exits before the PD turns back and docks.
  const Vec12 x_auv0 = state(3.0, 1.2, -2.0, 0.0, 0.0, M_PI - 50.0 * M_PI / 180.0);
  const Vec12 x_ds0 = state(0, 0, -2, 0, 0, 0);
  const EpisodeResult r = runEpisode(s, v, v, x_auv0, x_ds0, DisturbanceSettings{}, pd);
  ASSERT_TRUE(r.metrics.docked) << r.end_reason;
  ASSERT_GT(r.metrics.fov_exit_samples_auv_camera, 0);
  RunRecorder rec(v, v, "static", false, s.settle_window);
  for (const EpisodeSample& smp : r.trajectory) {
    rec.addSample(smp.t, smp.x_auv, smp.x_ds, smp.command, smp.command);
  }
  EXPECT_TRUE(rec.settled());
  const nlohmann::json j = nlohmann::json::parse(rec.resultJson("settled", 0.0, 0.0));
  const RunMetrics& m = r.metrics;
  constexpr double kDeg = 180.0 / M_PI;
  EXPECT_DOUBLE_EQ(j.at("docking_time_s").get<double>(), m.docking_time);
  EXPECT_DOUBLE_EQ(j.at("connector_error_m").get<double>(), m.at_docking.connector_distance);
  EXPECT_EQ(j.at("fov_exit_samples_auv_camera"), m.fov_exit_samples_auv_camera);
  EXPECT_EQ(j.at("fov_exit_samples_ds_camera"), m.fov_exit_samples_ds_camera);
  EXPECT_DOUBLE_EQ(j.at("fov_exit_share_auv_camera").get<double>(), m.fov_exit_share_auv_camera);
  EXPECT_DOUBLE_EQ(j.at("fov_exit_share_ds_camera").get<double>(), m.fov_exit_share_ds_camera);
  EXPECT_DOUBLE_EQ(j.at("fov_worst_excess_deg_auv_camera").get<double>(),
                   kDeg * m.fov_worst_excess_auv_camera);
  EXPECT_DOUBLE_EQ(j.at("peak_roll_deg").get<double>(), kDeg * m.peak_roll);
  EXPECT_DOUBLE_EQ(j.at("peak_pitch_deg").get<double>(), kDeg * m.peak_pitch);
  EXPECT_DOUBLE_EQ(j.at("after_docking").at("rms_connector_error_m").get<double>(),
                   m.settle_position_rms);
  EXPECT_DOUBLE_EQ(j.at("after_docking").at("rms_attitude_error_rad").get<double>(),
                   m.settle_attitude_rms);
  EXPECT_DOUBLE_EQ(j.at("after_docking").at("docked_fraction").get<double>(),
                   m.settle_docked_fraction);
  EXPECT_EQ(j.at("after_docking").at("periods"), m.settle_samples);
}

TEST(RunRecorder, StringsAreEscapedInTheJson) {
  VehicleConfig vc;
  // A scenario name and a status with quotes, a backslash and a newline stay valid JSON.
  RunRecorder rec(vc, vc, "odd \"name\"\\with\nnewline", false, 1.0);
  rec.addSolve(1.0, false, "status \"x\"");
  const nlohmann::json j = nlohmann::json::parse(rec.resultJson("time\"out", 1.0, 1.0));
  EXPECT_EQ(j.at("scenario"), "odd \"name\"\\with\nnewline");
  EXPECT_EQ(j.at("solve_status").at("status \"x\""), 1);
  EXPECT_EQ(j.at("end_reason"), "time\"out");
  // No samples: no docking, and the figures are null rather than NaN (which JSON cannot hold).
  EXPECT_TRUE(j.at("docking_time_s").is_null());
  EXPECT_TRUE(j.at("after_docking").at("rms_connector_error_m").is_null());
}

TEST(RunRecorder, MissedPeriodsCarryTheirAnswerTimingAndSlips) {
  VehicleConfig vc;
  RunRecorder rec(vc, vc, "static", true, 1.0);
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
  const nlohmann::json j = nlohmann::json::parse(rec.resultJson("settled", 1.0, 1.0));
  EXPECT_EQ(j.at("deadline_misses"), 2);
  const nlohmann::json& misses = j.at("deadline_miss_detail");
  ASSERT_EQ(misses.size(), 2u);
  EXPECT_DOUBLE_EQ(misses[0].at("t").get<double>(), 0.04);
  EXPECT_DOUBLE_EQ(misses[0].at("answer_ms").get<double>(), 23.5);
  EXPECT_DOUBLE_EQ(misses[0].at("to_node_ms").get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(misses[0].at("node_ms").get<double>(), 22.9);
  EXPECT_DOUBLE_EQ(misses[0].at("solve_ms").get<double>(), 12.1);
  EXPECT_DOUBLE_EQ(misses[0].at("from_node_ms").get<double>(), 0.3);
  EXPECT_NEAR(misses[0].at("clock_slip_ms").get<double>(), 8.0, 1e-9);
  EXPECT_NEAR(misses[0].at("steal_ms_around").get<double>(), 10.0, 1e-9);
  EXPECT_EQ(misses[0].at("missed"), true);
  EXPECT_DOUBLE_EQ(misses[1].at("t").get<double>(), 0.06);
  EXPECT_TRUE(misses[1].at("answer_ms").is_null());
  EXPECT_NEAR(misses[1].at("clock_slip_ms").get<double>(), 6.0, 1e-9);
  EXPECT_NEAR(misses[1].at("steal_ms_around").get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(j.at("cpu_steal_ms").get<double>(), 10.0, 1e-9);
  // The 23.5 ms answer is over the 20 ms wall deadline: a late answer (the on-time one not).
  EXPECT_EQ(j.at("late_answers"), 2);
  const nlohmann::json& late_detail = j.at("late_answer_detail");
  ASSERT_EQ(late_detail.size(), 2u);
  EXPECT_DOUBLE_EQ(late_detail[0].at("t").get<double>(), 0.04);
  EXPECT_DOUBLE_EQ(late_detail[0].at("answer_ms").get<double>(), 23.5);
  EXPECT_DOUBLE_EQ(late_detail[1].at("t").get<double>(), 0.08);
  EXPECT_DOUBLE_EQ(late_detail[1].at("answer_ms").get<double>(), 31.0);
  EXPECT_DOUBLE_EQ(late_detail[1].at("node_ms").get<double>(), 30.5);
  EXPECT_EQ(late_detail[1].at("missed"), false);
  EXPECT_DOUBLE_EQ(j.at("answer_ms").at("total").at("median").get<double>(), 23.5);
  EXPECT_EQ(j.at("answer_ms").at("count"), 3);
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
  // A quaternion far from unit is an error naming its norm; within tf2's tolerance it is
  // normalised.
  o.pose.pose.orientation.w = 0.7;
  EXPECT_FALSE(odometryToState(o, &x, &why));
  EXPECT_NE(why.find("has norm 0.7"), std::string::npos) << why;
  o.pose.pose.orientation.w = 1.005;
  EXPECT_TRUE(odometryToState(o, &x, &why)) << why;
  EXPECT_LT(x.segment<3>(3).norm(), 1e-12);
}

TEST(Conversions, ThrustMessages) {
  Vec8 f;
  f << 1, -2, 3, -4, 5, -6, 7, -40;
  Vec8 back;
  std::string why;
  const ThrusterCommand m0 = thrustToMsg(f, ros::Time(12.34));
  EXPECT_EQ(m0.header.stamp, ros::Time(12.34));
  ASSERT_TRUE(msgToThrust(m0, &back, &why));
  EXPECT_TRUE(back == f);
  ThrusterCommand m = m0;
  m.forces[2] = std::nan("");
  back.setConstant(7.0);
  EXPECT_FALSE(msgToThrust(m, &back, &why));
  EXPECT_NE(why.find("thruster 3"), std::string::npos) << why;
  EXPECT_TRUE(back.isApprox(Vec8::Constant(7.0)));  // untouched
  m = m0;
  m.forces[7] = -std::numeric_limits<double>::infinity();
  EXPECT_FALSE(msgToThrust(m, &back, &why));
  EXPECT_NE(why.find("thruster 8"), std::string::npos) << why;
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

// ---------------------------------------------------------------------------------------------
// Camera localization over ROS (ros/camera_ros.h): the messages between the simulator's camera,
// the detector and the estimator carry what the in-process chain passes by value.

TEST(CameraRos, GreyImageRoundTripsAndOtherEncodingsAreRejected) {
  cv::Mat grey(48, 64, CV_8UC1);
  for (int r = 0; r < grey.rows; ++r) {
    for (int c = 0; c < grey.cols; ++c) grey.at<uint8_t>(r, c) = static_cast<uint8_t>((3 * r + 7 * c) % 256);
  }
  const sensor_msgs::Image msg = auv_docking::greyToImageMsg(grey, ros::Time(1.5), "auv/camera_optical");
  EXPECT_EQ(msg.encoding, "mono8");
  EXPECT_EQ(msg.width, 64u);
  EXPECT_EQ(msg.height, 48u);
  cv::Mat back;
  std::string why;
  ASSERT_TRUE(auv_docking::imageMsgToGrey(msg, &back, &why)) << why;
  EXPECT_EQ(cv::norm(grey, back, cv::NORM_INF), 0.0);

  sensor_msgs::Image rgb = msg;
  rgb.encoding = "rgb8";
  EXPECT_FALSE(auv_docking::imageMsgToGrey(rgb, &back, &why));
  EXPECT_NE(why.find("rgb8"), std::string::npos) << why;
  sensor_msgs::Image short_data = msg;
  short_data.data.resize(10);
  EXPECT_FALSE(auv_docking::imageMsgToGrey(short_data, &back, &why));
}

TEST(CameraRos, CameraInfoCarriesThePinholeAndRejectsAZeroSizeOrFocalLength) {
  auv_docking::PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = 381.4;
  cam.fy = 384.1;
  cam.cx = 319.5;
  cam.cy = 239.5;
  const sensor_msgs::CameraInfo info = auv_docking::cameraInfoMsg(cam, ros::Time(2.0), "cam");
  auv_docking::PinholeCamera back;
  std::string why;
  ASSERT_TRUE(auv_docking::cameraFromInfo(info, &back, &why)) << why;
  EXPECT_EQ(back.width, 640);
  EXPECT_EQ(back.height, 480);
  EXPECT_DOUBLE_EQ(back.fx, cam.fx);
  EXPECT_DOUBLE_EQ(back.fy, cam.fy);
  EXPECT_DOUBLE_EQ(back.cx, cam.cx);
  EXPECT_DOUBLE_EQ(back.cy, cam.cy);
  sensor_msgs::CameraInfo zero = info;
  zero.width = 0;
  EXPECT_FALSE(auv_docking::cameraFromInfo(zero, &back, &why));
  EXPECT_NE(why.find("size 0"), std::string::npos) << why;
  sensor_msgs::CameraInfo no_focal = info;
  no_focal.K[0] = 0.0;
  EXPECT_FALSE(auv_docking::cameraFromInfo(no_focal, &back, &why));
  EXPECT_NE(why.find("fx"), std::string::npos) << why;
}

TEST(CameraRos, PoseMeasurementRoundTripsAndABadCovarianceIsRejected) {
  auv_docking::DsPoseMeasurement m;
  m.valid = true;
  m.ds_in_camera = auv_docking::Pose(auv_docking::Vec3(2.0, -0.3, 0.4), auv_docking::Vec3(0.1, -0.2, 2.9));
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Random();
  m.covariance = 1e-4 * (a * a.transpose() + Eigen::Matrix<double, 6, 6>::Identity());
  const auto msg = auv_docking::measurementToMsg(m, ros::Time(3.0), "auv/camera_link");
  auv_docking::DsPoseMeasurement back;
  std::string why;
  ASSERT_TRUE(auv_docking::msgToMeasurement(msg, &back, &why)) << why;
  EXPECT_TRUE(back.valid);
  EXPECT_LT((back.ds_in_camera.p - m.ds_in_camera.p).norm(), 1e-12);
  EXPECT_LT(auv_docking::rotationAngleBetween(back.ds_in_camera.R(), m.ds_in_camera.R()), 1e-9);
  EXPECT_LT((back.covariance - m.covariance).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(back.range, m.ds_in_camera.p.norm(), 1e-12);

  auto indefinite = msg;
  indefinite.pose.covariance[0] = -1.0;
  EXPECT_FALSE(auv_docking::msgToMeasurement(indefinite, &back, &why));
  EXPECT_NE(why.find("positive definite"), std::string::npos) << why;
  auto asymmetric = msg;
  asymmetric.pose.covariance[1] += 1.0;
  EXPECT_FALSE(auv_docking::msgToMeasurement(asymmetric, &back, &why));
  auto nan_pose = msg;
  nan_pose.pose.pose.position.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(auv_docking::msgToMeasurement(nan_pose, &back, &why));
  EXPECT_NE(why.find("pose.position"), std::string::npos) << why;
  auto long_q = msg;
  long_q.pose.pose.orientation.w += 0.5;  // norm about 1.1
  EXPECT_FALSE(auv_docking::msgToMeasurement(long_q, &back, &why));
  EXPECT_NE(why.find("pose.orientation"), std::string::npos) << why;
  EXPECT_NE(why.find("has norm"), std::string::npos) << why;
}

TEST(CameraRos, AnAlternativePoseFromMoreTagsThanTheLayoutHasIsRejectedByName) {
  // The alternative (mirrored) pose of a detection message: its tag count sizes a buffer, so a
  // count outside 1 .. the layout's tags is an error naming the field and the value.
  auv_docking::DsPoseMeasurement m;
  m.valid = true;
  m.ds_in_camera = auv_docking::Pose(auv_docking::Vec3(2.0, -0.3, 0.4), auv_docking::Vec3(0.1, -0.2, 2.9));
  m.covariance = 1e-4 * Eigen::Matrix<double, 6, 6>::Identity();
  const auto pose = auv_docking::measurementToMsg(m, ros::Time(3.0), "auv/camera_link");
  auv_docking::TagDetectionArray msg;
  msg.header = pose.header;
  msg.pose_valid = true;
  msg.has_alternative = true;
  msg.alternative_pose = pose.pose.pose;
  for (int k = 0; k < 36; ++k) msg.alternative_covariance[k] = pose.pose.covariance[k];
  msg.reprojection_rms = 0.4;
  msg.alternative_reprojection_rms = 0.6;
  msg.pose_tags = 3;
  auv_docking::DsPoseMeasurement alt;
  EXPECT_EQ(auv_docking::alternativePoseRejection(msg, 6, &alt), "");
  EXPECT_LT((alt.ds_in_camera.p - m.ds_in_camera.p).norm(), 1e-12);
  for (int tags : {0, -4, 7, 2147483647}) {
    auto bad = msg;
    bad.pose_tags = tags;
    const std::string why = auv_docking::alternativePoseRejection(bad, 6, &alt);
    EXPECT_NE(why.find("pose_tags " + std::to_string(tags)), std::string::npos) << why;
  }
  auto nan_rms = msg;
  nan_rms.alternative_reprojection_rms = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(auv_docking::alternativePoseRejection(nan_rms, 6, &alt).find("alternative_reprojection_rms"),
            std::string::npos);
  auto bad_q = msg;
  bad_q.alternative_pose.orientation.x = 5.0;
  EXPECT_NE(auv_docking::alternativePoseRejection(bad_q, 6, &alt).find("alternative_pose: pose.orientation"),
            std::string::npos);
}
