// config/bluerov2_heavy.yaml: the shipped file equals docs/model.md, and each kind of bad vehicle
// file is rejected with a message naming the key path and the value. Bad files are the shipped file
// with one edit (so they follow it when it changes), or small fixtures in test/config/data/.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "auv_docking/config/vehicle_config.h"

namespace auv_docking {
namespace {

const std::string kRoot = AUV_DOCKING_SOURCE_DIR;
const std::string kShipped = kRoot + "/config/bluerov2_heavy.yaml";
const std::string kData = kRoot + "/test/config/data/";

std::string readText(const std::string& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/** The shipped file with `from` replaced by `to` (which must occur exactly once), written to a
 *  temporary file whose path is returned. */
std::string editedShipped(const std::string& from, const std::string& to, const std::string& name) {
  std::string text = readText(kShipped);
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the shipped file";
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' is not unique";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const std::string file = ::testing::TempDir() + "vehicle_" + name + ".yaml";
  std::ofstream(file) << text;
  return file;
}

std::string loadError(const std::string& file) {
  try {
    loadVehicleConfig(file);
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-ConfigError: " << e.what();
    return "";
  }
  ADD_FAILURE() << file << " loaded without error";
  return "";
}

/** Error of the shipped file with one edit. */
std::string editError(const std::string& from, const std::string& to, const std::string& name) {
  return loadError(editedShipped(from, to, name));
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(VehicleConfig, ShippedFileEqualsSpecTable51) {
  const VehicleConfig c = loadVehicleConfig(kShipped);
  const VehicleParams& p = c.params;
  EXPECT_DOUBLE_EQ(p.mass, 11.5);
  EXPECT_EQ(p.inertia, Vec3(0.16, 0.16, 0.16));
  EXPECT_EQ(p.added_mass, (Vec6() << 5.5, 12.7, 14.6, 0.12, 0.12, 0.12).finished());
  // Positive damping (docs/decisions.md#vehicle-model).
  EXPECT_EQ(p.linear_damping, (Vec6() << 4.03, 6.22, 5.18, 0.07, 0.07, 0.07).finished());
  EXPECT_EQ(p.quadratic_damping, (Vec6() << 18.18, 21.66, 36.99, 1.55, 1.55, 1.55).finished());
  // Neutral buoyancy W = B = m g, COB at COG: g(Θ) = 0 (docs/model.md).
  EXPECT_NEAR(p.weight, 11.5 * 9.81, 1e-9);
  EXPECT_DOUBLE_EQ(p.buoyancy, p.weight);
  EXPECT_EQ(p.r_g, Vec3::Zero());
  EXPECT_EQ(p.r_b, Vec3::Zero());
  // The DS's own ballast: its centre of buoyancy above its COG, and only the DS's dynamics see it.
  EXPECT_EQ(c.station_r_b, Vec3(0.0, 0.0, 0.02));
  EXPECT_EQ(stationParams(c).r_b, Vec3(0.0, 0.0, 0.02));
  EXPECT_EQ(stationParams(c).mass, p.mass);
  EXPECT_DOUBLE_EQ(p.thrust_min, -40.0);
  EXPECT_DOUBLE_EQ(p.thrust_max, 40.0);
  EXPECT_DOUBLE_EQ(p.thruster_time_constant, 0.0);
  // Total mass in heave: added mass larger than the rigid body (STYLE: the simulator must cope).
  EXPECT_NEAR(p.totalMassDiagonal()(2), 26.1, 1e-12);
}

TEST(VehicleConfig, ShippedTcmEqualsSpec51) {
  const Mat6x8 T = loadVehicleConfig(kShipped).params.tcm;
  Mat6x8 expected;
  expected << 0.866, 0.866, -0.866, -0.866, 0.0, 0.0, 0.0, 0.0,  //
      -0.500, 0.500, 0.499, -0.499, 0.0, 0.0, 0.0, 0.0,            //
      0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0,                      //
      -0.0145, 0.0145, 0.0145, -0.0145, -0.213, 0.223, -0.213, 0.223,  //
      -0.025, -0.025, 0.025, 0.025, -0.124, -0.124, 0.116, 0.116,      //
      -0.162, 0.153, -0.157, 0.166, 0.0, 0.0, 0.0, 0.0;
  EXPECT_EQ(T, expected);
  // Physical facts: each thruster pushes along a unit direction (horizontal ones at ±30° from x),
  // and the eight of them span all six DOF, leaving the 2-D null space of docs/ocp.md.
  for (int j = 0; j < 8; ++j) EXPECT_NEAR(T.col(j).head<3>().norm(), 1.0, 2e-3) << "thruster " << j;
  for (int j = 0; j < 4; ++j)
    EXPECT_NEAR(std::abs(std::atan2(T(1, j), T(0, j))), j < 2 ? M_PI / 6 : 5 * M_PI / 6, 2e-3);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(T);
  EXPECT_EQ(lu.rank(), 6);
}

TEST(VehicleConfig, ShippedCameraAndDockingEqualSpec) {
  const VehicleConfig c = loadVehicleConfig(kShipped);
  EXPECT_EQ(c.camera.position_in_body, Vec3(0.25, 0.0, 0.0));
  EXPECT_NEAR(c.camera.half_angle_horizontal, 40.0 * M_PI / 180.0, 1e-15);
  EXPECT_NEAR(c.camera.half_angle_vertical, 32.0 * M_PI / 180.0, 1e-15);
  const DockingGeometry& d = c.docking;
  const auto expectPose = [](const Pose& pose, const Vec6& eta) {
    EXPECT_NEAR((pose.toVec6() - eta).norm(), 0.0, 1e-15) << pose.toVec6().transpose();
  };
  expectPose(d.auv_connector_in_auv, (Vec6() << 0.5, 0.2, 0, 0, 0, M_PI).finished());
  expectPose(d.ds_connector_in_ds, (Vec6() << 0.5, -0.2, 0, 0, 0, M_PI).finished());
  expectPose(d.auv_connector_in_ds_connector, (Vec6() << 0, 0, 0, 0, 0, M_PI).finished());
  EXPECT_DOUBLE_EQ(d.dock_tolerance, 0.04);
  // docs/model.md#docked-pose: the loaded connectors put the docked pose at (1, 0, 0, 0, 0, π) in
  // the DS frame.
  const Pose dp = d.dockedPoseInDs();
  EXPECT_NEAR((dp.p - Vec3(1.0, 0.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(rotationAngleBetween(dp.R(), rotation(Vec3(0.0, 0.0, M_PI))), 0.0, 1e-9);
}

TEST(VehicleConfig, ShippedFileEqualsTheStructDefaults) {
  // The in-class defaults of VehicleParams, CameraParams and DockingGeometry are the same
  // documented values, so code that default-constructs them agrees with the file.
  const VehicleConfig c = loadVehicleConfig(kShipped);
  const VehicleParams p;
  EXPECT_EQ(c.params.added_mass, p.added_mass);
  EXPECT_EQ(c.params.linear_damping, p.linear_damping);
  EXPECT_EQ(c.params.quadratic_damping, p.quadratic_damping);
  EXPECT_EQ(c.params.tcm, p.tcm);
  EXPECT_NEAR(c.params.weight, p.weight, 1e-12);
  EXPECT_NEAR(c.camera.half_angle_vertical, CameraParams().half_angle_vertical, 1e-15);
}

// --- physical docking: collision shapes, contact, latch --------------------------------------

TEST(VehicleConfig, ShippedCollisionEqualsTheStructDefaults) {
  const CollisionConfig c = loadVehicleConfig(kShipped).collision;
  const CollisionConfig d;
  EXPECT_EQ(c.geometry.hull_size, Vec3(0.46, 0.58, 0.25));  // BlueROV2 Heavy
  EXPECT_EQ(c.geometry.hull_size, d.geometry.hull_size);
  EXPECT_EQ(c.geometry.hull_center, d.geometry.hull_center);
  EXPECT_DOUBLE_EQ(c.geometry.probe_radius, d.geometry.probe_radius);
  EXPECT_DOUBLE_EQ(c.geometry.receptacle.mouth_radius, d.geometry.receptacle.mouth_radius);
  EXPECT_DOUBLE_EQ(c.geometry.receptacle.throat_radius, d.geometry.receptacle.throat_radius);
  EXPECT_DOUBLE_EQ(c.geometry.receptacle.length, d.geometry.receptacle.length);
  EXPECT_DOUBLE_EQ(c.geometry.receptacle.wall_thickness, d.geometry.receptacle.wall_thickness);
  EXPECT_EQ(c.geometry.receptacle.segments, d.geometry.receptacle.segments);
  EXPECT_DOUBLE_EQ(c.geometry.receptacle.seat_width, d.geometry.receptacle.seat_width);
  EXPECT_DOUBLE_EQ(c.contact.friction, d.contact.friction);
  EXPECT_DOUBLE_EQ(c.contact.restitution, d.contact.restitution);
  EXPECT_DOUBLE_EQ(c.contact.restitution_min_speed, d.contact.restitution_min_speed);
  EXPECT_DOUBLE_EQ(c.contact.stiffness, d.contact.stiffness);
  EXPECT_DOUBLE_EQ(c.contact.damping, d.contact.damping);
  EXPECT_DOUBLE_EQ(c.latch.radius, 0.015);
  EXPECT_DOUBLE_EQ(c.latch.speed, d.latch.speed);
  EXPECT_NEAR(c.latch.angle, d.latch.angle, 1e-15);
}

TEST(VehicleConfigErrors, CollisionValuesAreCheckedAndNamed) {
  std::string msg = editError("    probe_radius: 0.015\n", "    probe_radius: 0.03\n", "fat_probe");
  EXPECT_TRUE(contains(msg, "vehicle.collision.probe_radius")) << msg;
  EXPECT_TRUE(contains(msg, "0.03")) << msg;
  EXPECT_TRUE(contains(msg, "throat")) << msg;

  msg = editError("      throat_radius: 0.02\n", "      throat_radius: 0.2\n", "wide_throat");
  EXPECT_TRUE(contains(msg, "vehicle.collision.receptacle.throat_radius")) << msg;
  EXPECT_TRUE(contains(msg, "0.2")) << msg;

  // A latch sphere smaller than the play of a seated probe could never catch it off the axis.
  msg = editError("      radius: 0.015\n", "      radius: 0.01\n", "small_latch");
  EXPECT_TRUE(contains(msg, "vehicle.collision.latch.radius")) << msg;
  EXPECT_TRUE(contains(msg, "play at the seat")) << msg;
  EXPECT_TRUE(contains(msg, "0.01")) << msg;

  msg = editError("      segments: 16\n", "      segments: 3\n", "few_staves");
  EXPECT_TRUE(contains(msg, "vehicle.collision.receptacle.segments")) << msg;
  EXPECT_TRUE(contains(msg, "3")) << msg;

  msg = editError("      restitution: 0.3\n", "      restitution: 1.2\n", "superelastic");
  EXPECT_TRUE(contains(msg, "vehicle.collision.contact.restitution")) << msg;
  EXPECT_TRUE(contains(msg, "1.2")) << msg;

  msg = editError("      angle_deg: 10.0\n", "      angle_deg: -5\n", "latch_angle");
  EXPECT_TRUE(contains(msg, "vehicle.collision.latch.angle_deg")) << msg;
  EXPECT_TRUE(contains(msg, "-5")) << msg;

  msg = editError("      speed: 0.3\n", "      speed: 0.3\n      sped: 0.3\n", "latch_typo");
  EXPECT_TRUE(contains(msg, "vehicle.collision.latch.sped")) << msg;
}

TEST(VehicleConfigErrors, ConnectorInsideTheHullIsNamed) {
  // The hull grows to enclose the AUV connector: the probe cannot stand out of it.
  const std::string msg =
      editError("    hull_size: [0.46, 0.58, 0.25]\n", "    hull_size: [1.2, 0.58, 0.25]\n", "long_hull");
  EXPECT_TRUE(contains(msg, "vehicle.collision")) << msg;
  EXPECT_TRUE(contains(msg, "auv_connector_in_auv")) << msg;
}

// --- one test per kind of error ------------------------------------------------------------

TEST(VehicleConfigErrors, MissingKey) {
  const std::string msg = editError("  mass: 11.5\n", "", "missing_mass");
  EXPECT_TRUE(contains(msg, "vehicle.mass: required key is missing")) << msg;
}

TEST(VehicleConfigErrors, MisspeltRequiredKeyIsReportedMissingWithTheTypo) {
  const std::string msg = editError("  buoyancy: 112.815", "  bouyancy: 112.815", "bouyancy");
  EXPECT_TRUE(contains(msg, "vehicle.buoyancy: required key is missing")) << msg;
  EXPECT_TRUE(contains(msg, "'bouyancy'")) << msg;
}

TEST(VehicleConfigErrors, WrongTypeStringForNumber) {
  const std::string msg = editError("  weight: 112.815", "  weight: heavy", "weight_string");
  EXPECT_TRUE(contains(msg, "vehicle.weight: expected a number, got heavy")) << msg;
}

TEST(VehicleConfigErrors, WrongTypeMapForList) {
  const std::string msg =
      editError("  r_b: [0.0, 0.0, 0.0]", "  r_b: {x: 0, y: 0, z: 0.01}", "r_b_map");
  EXPECT_TRUE(contains(msg, "vehicle.r_b: expected a list of 3 numbers, got {x: 0, y: 0, z: 0.01}"))
      << msg;
}

TEST(VehicleConfigErrors, StationCentreOfBuoyancy) {
  std::string msg = editError("    r_b: [0.0, 0.0, 0.02]", "    r_b: [0.0, 0.0, .nan]", "station_nan");
  EXPECT_TRUE(contains(msg, "vehicle.station.r_b")) << msg;
  EXPECT_TRUE(contains(msg, "nan")) << msg;
  msg = editError("    r_b: [0.0, 0.0, 0.02]", "    r_b: [0.0, 0.02]", "station_short");
  EXPECT_TRUE(contains(msg, "vehicle.station.r_b")) << msg;
  msg = editError("  station:\n", "  ballast:\n", "station_missing");
  EXPECT_TRUE(contains(msg, "station")) << msg;
}

TEST(VehicleConfigErrors, WrongSize) {
  const std::string msg = editError("linear_damping: [4.03, 6.22, 5.18, 0.07, 0.07, 0.07]",
                                    "linear_damping: [4.03, 6.22]", "short_damping");
  EXPECT_EQ(msg.rfind("vehicle.linear_damping: expected a list of 6 numbers, got [4.03, 6.22]", 0),
            0u)
      << msg;
}

TEST(VehicleConfigErrors, WrongSizeTcmRow) {
  const std::string msg =
      editError("    - [-0.025,  -0.025,   0.025,   0.025,  -0.124, -0.124,   0.116,  0.116]\n",
                "    - [-0.025,  -0.025,   0.025,   0.025]\n", "tcm_row");
  EXPECT_TRUE(contains(msg, "vehicle.tcm[4]: expected a list of 8 numbers")) << msg;
  EXPECT_TRUE(contains(msg, "got [-0.025, -0.025, 0.025, 0.025]")) << msg;
}

TEST(VehicleConfigErrors, RankDeficientTcmIsNamed) {
  // A zero row: no thruster makes a heave force, T Tᵀ is singular.
  std::string msg =
      editError("    - [ 0.000,   0.000,   0.000,   0.000,   1.000,  1.000,   1.000,  1.000]\n",
                "    - [ 0.000,   0.000,   0.000,   0.000,   0.000,  0.000,   0.000,  0.000]\n", "tcm_zero_row");
  EXPECT_TRUE(contains(msg, "vehicle.tcm: must have rank 6")) << msg;
  EXPECT_TRUE(contains(msg, "got rank 5")) << msg;
  // Two equal rows (surge written twice, sway missing).
  msg = editError("    - [-0.500,   0.500,   0.499,  -0.499,   0.000,  0.000,   0.000,  0.000]\n",
                  "    - [ 0.866,   0.866,  -0.866,  -0.866,   0.000,  0.000,   0.000,  0.000]\n", "tcm_twice");
  EXPECT_TRUE(contains(msg, "got rank 5")) << msg;
}

TEST(VehicleConfigErrors, OutOfRangeNegativeDampingAsPrintedInTable51) {
  const std::string file = kData + "uuv_simulator_damping.yaml";
  const std::string msg = loadError(file);
  EXPECT_TRUE(contains(msg, "vehicle.linear_damping[0]: must be >= 0, got -4.03")) << msg;
  EXPECT_TRUE(contains(msg, "docs/model.md")) << msg;
  EXPECT_TRUE(contains(msg, file + ":7")) << msg;
}

TEST(VehicleConfigErrors, OutOfRangeMass) {
  const std::string msg = editError("  mass: 11.5\n", "  mass: 0\n", "zero_mass");
  EXPECT_TRUE(contains(msg, "vehicle.mass: must be > 0, got 0")) << msg;
}

TEST(VehicleConfigErrors, OutOfRangeInertiaElement) {
  const std::string msg =
      editError("  inertia: [0.16, 0.16, 0.16]", "  inertia: [0.16, -0.16, 0.16]", "inertia");
  EXPECT_TRUE(contains(msg, "vehicle.inertia[1]: must be > 0, got -0.16")) << msg;
}

TEST(VehicleConfigErrors, OutOfRangeThrustBoundsCrossed) {
  const std::string msg = editError("  thrust_max: 40.0", "  thrust_max: -50.0", "thrust_bounds");
  EXPECT_TRUE(contains(msg, "vehicle.thrust_max: must be greater than thrust_min (-40), got -50"))
      << msg;
}

TEST(VehicleConfigErrors, OutOfRangeZeroThrustInfeasible) {
  const std::string msg = editError("  thrust_min: -40.0", "  thrust_min: 5.0", "thrust_min_pos");
  EXPECT_TRUE(contains(msg, "vehicle.thrust_min: must be <= 0")) << msg;
  EXPECT_TRUE(contains(msg, "got 5")) << msg;
}

TEST(VehicleConfigErrors, OutOfRangeThrusterTimeConstant) {
  const std::string msg =
      editError("  thruster_time_constant: 0.0", "  thruster_time_constant: -0.1", "lag");
  EXPECT_TRUE(contains(msg, "vehicle.thruster_time_constant: must be in [0, 10], got -0.1")) << msg;
}

TEST(VehicleConfigErrors, UnknownKey) {
  const std::string msg =
      editError("  mass: 11.5\n", "  mass: 11.5\n  dampnig: 4.03\n", "unknown_dampnig");
  EXPECT_EQ(msg.rfind("vehicle.dampnig: unknown key", 0), 0u) << msg;
}

TEST(VehicleConfigErrors, UnknownTopLevelKey) {
  const std::string msg = editError("vehicle:\n", "mpc_horizon: 25\nvehicle:\n", "unknown_top");
  EXPECT_EQ(msg.rfind("mpc_horizon: unknown key", 0), 0u) << msg;
}

TEST(VehicleConfigErrors, NonFiniteValue) {
  std::string msg = editError("  mass: 11.5\n", "  mass: .nan\n", "nan_mass");
  EXPECT_TRUE(contains(msg, "vehicle.mass: must be a finite number, got .nan")) << msg;
  msg = editError("  inertia: [0.16, 0.16, 0.16]", "  inertia: [0.16, .inf, 0.16]", "inf_inertia");
  EXPECT_TRUE(contains(msg, "vehicle.inertia[1]: must be a finite number, got .inf")) << msg;
  msg = editError("thrust_max: 40.0", "thrust_max: .inf", "inf_thrust");
  EXPECT_TRUE(contains(msg, "vehicle.thrust_max: must be a finite number, got .inf")) << msg;
}

TEST(VehicleConfigErrors, UnparsableFile) {
  const std::string file = kData + "unparsable.yaml";
  const std::string msg = loadError(file);
  EXPECT_EQ(msg.rfind(file + ":5:", 0), 0u) << msg;
  EXPECT_TRUE(contains(msg, "YAML parse error")) << msg;
}

TEST(VehicleConfigErrors, EmptyFile) {
  const std::string msg = loadError(kData + "empty.yaml");
  EXPECT_TRUE(contains(msg, "vehicle: required key is missing")) << msg;
}

TEST(VehicleConfigErrors, DuplicateKey) {
  const std::string file = kData + "duplicate_key.yaml";
  const std::string msg = loadError(file);
  EXPECT_TRUE(contains(msg, "vehicle.mass: duplicate key")) << msg;
  EXPECT_TRUE(contains(msg, file + ":5")) << msg;
}

TEST(VehicleConfigErrors, NestedKeysReportTheFullPath) {
  std::string msg = editError("half_angle_horizontal_deg: 40.0", "half_angle_horizontal_deg: 95",
                              "wide_camera");
  EXPECT_TRUE(contains(msg, "vehicle.camera.half_angle_horizontal_deg: must be in (0, 90) degrees, "
                            "got 95"))
      << msg;
  msg = editError("    dock_tolerance: 0.04", "    dock_tolerance: 0.04\n    tolerance: 0.1",
                  "docking_unknown");
  EXPECT_TRUE(contains(msg, "vehicle.docking.tolerance: unknown key (did you mean "
                            "'dock_tolerance'?)"))
      << msg;
  msg = editError("    position: [0.25, 0.0, 0.0]", "    position: [0.25, 0.0]", "camera_pos");
  EXPECT_TRUE(contains(msg, "vehicle.camera.position: expected a list of 3 numbers, got [0.25, 0.0]"))
      << msg;
  msg = editError("ds_connector_in_ds: [0.5, -0.2, 0.0, 0.0, 0.0, 3.141592653589793]",
                  "ds_connector_in_ds: [0.5, -0.2, 0.0, 0.0, 0.0, 180]", "connector_deg");
  EXPECT_TRUE(contains(msg, "vehicle.docking.ds_connector_in_ds[5]: angles are in radians")) << msg;
  EXPECT_TRUE(contains(msg, "got 180")) << msg;
}

TEST(VehicleConfigErrors, MessagesNameTheFileAndLine) {
  const std::string file = editedShipped("  mass: 11.5\n", "  mass: -1\n", "line_of_mass");
  const std::string msg = loadError(file);
  // The mass line of the shipped file.
  const std::string text = readText(kShipped);
  const std::size_t line =
      std::count(text.begin(), text.begin() + text.find("  mass: 11.5"), '\n') + 1;
  EXPECT_TRUE(contains(msg, "(" + file + ":" + std::to_string(line) + ")")) << msg;
}

TEST(VehicleConfig, NonzeroRestoringParametersLoad) {
  // (2.7) must be usable with W ≠ B and r_g, r_b ≠ 0 (docs/model.md): the loader accepts them.
  const std::string file = editedShipped("  r_g: [0.0, 0.0, 0.0]", "  r_g: [0.0, 0.0, -0.02]",
                                         "nonzero_rg");
  const VehicleConfig c = loadVehicleConfig(file);
  EXPECT_EQ(c.params.r_g, Vec3(0.0, 0.0, -0.02));
}

}  // namespace
}  // namespace auv_docking
