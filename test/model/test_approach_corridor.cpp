// The approach corridor of physical docking (model/approach_corridor.h,
// docs/physical_docking.md#approach-corridor): the radius row and the closing-speed row against
// finite differences at random states, the corridor's shape on the shipped geometry, its
// construction errors, the closing-speed row's physics, and the probe's play at the seat.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/approach_corridor.h"
#include "auv_docking/model/collision_geometry.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {
namespace {

VehicleConfig shipped() {
  return loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
}

ApproachCorridor corridorOf(const VehicleConfig& c,
                            ApproachCorridorSettings s = ApproachCorridorSettings()) {
  s.enabled = true;
  return makeApproachCorridor(s, c.docking, c.collision.geometry.receptacle,
                              c.collision.geometry.probe_radius);
}

/** A random scene: the DS's throat and rotation, and the AUV's 12-state, attitudes well away from
 *  small angles (roll and pitch up to ±1.2 rad, yaw anywhere), velocities up to ±1. The AUV is
 *  placed so that its connector is within ~1.5 m of the throat, sometimes close to the axis. */
struct Scene {
  Vec3 throat;
  Mat3 R_ds;
  Vec3 throat_velocity;
  Vec12 x;
};

Scene randomScene(std::mt19937& rng, const ApproachCorridor& c, const Vec3& r) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto vec = [&](double scale) { return Vec3(scale * uni(rng), scale * uni(rng), scale * uni(rng)); };
  Scene s;
  const Vec3 ds_rpy(1.2 * uni(rng), 1.2 * uni(rng), M_PI * uni(rng));
  s.R_ds = rotation(ds_rpy);
  s.throat = vec(3.0);
  s.throat_velocity = vec(0.5);
  s.x.setZero();
  const Vec3 rpy(1.2 * uni(rng), 1.2 * uni(rng), M_PI * uni(rng));
  // Connector offset in the DS frame: along the axis up to 1.5 m, radially either well off the
  // axis or within a few smoothing lengths of it (where ρ's smoothing matters).
  const double radial_scale = uni(rng) > 0.0 ? 0.3 : 5.0 * c.smoothing;
  const Vec3 d(1.5 * uni(rng), radial_scale * uni(rng), radial_scale * uni(rng));
  const Vec3 connector = s.throat + s.R_ds * d;
  s.x.segment<3>(idx::kPos) = connector - rotation(rpy) * r;
  s.x.segment<3>(idx::kAtt) = rpy;
  s.x.segment<3>(idx::kLin) = vec(1.0);
  s.x.segment<3>(idx::kAng) = vec(1.0);
  return s;
}

double radiusRow(const ApproachCorridor& c, const Scene& s, const Vec6& eta, const Vec3& r) {
  double g;
  corridorConstraintOnBodyPoint(c, s.throat, s.R_ds, eta.head<3>(), eta.tail<3>(), r, &g, nullptr,
                                nullptr, nullptr);
  return g;
}

Eigen::Matrix<double, 1, 6> radiusGradient(const ApproachCorridor& c, const Scene& s,
                                           const Vec6& eta, const Vec3& r) {
  Eigen::Matrix<double, 1, 6> dg;
  corridorConstraintOnBodyPoint(c, s.throat, s.R_ds, eta.head<3>(), eta.tail<3>(), r, nullptr,
                                &dg, nullptr, nullptr);
  return dg;
}

double speedRow(const ApproachCorridor& c, const Scene& s, const Vec12& x, const Vec3& r) {
  double g;
  closingSpeedConstraintOnBodyPoint(c, s.throat, s.throat_velocity, s.R_ds, x, r, &g, nullptr,
                                    nullptr, nullptr);
  return g;
}

Eigen::Matrix<double, 1, 12> speedGradient(const ApproachCorridor& c, const Scene& s,
                                           const Vec12& x, const Vec3& r) {
  Eigen::Matrix<double, 1, 12> dg;
  closingSpeedConstraintOnBodyPoint(c, s.throat, s.throat_velocity, s.R_ds, x, r, nullptr, &dg,
                                    nullptr, nullptr);
  return dg;
}

constexpr double kStep = 1e-6;

TEST(ApproachCorridorRows, RadiusRowDerivativesMatchFiniteDifferences) {
  const VehicleConfig veh = shipped();
  const ApproachCorridor c = corridorOf(veh);
  const Vec3 r = veh.docking.auv_connector_in_auv.p;  // (0.5, 0.2, 0)
  ASSERT_EQ(r, Vec3(0.5, 0.2, 0.0));
  std::mt19937 rng(11);
  int near_axis = 0;
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const Scene s = randomScene(rng, c, r);
    const Vec6 eta = s.x.head<6>();
    // Value and offset: g = √(ρ² + δ²) − δ − f(d_x) with d from corridorOffset.
    double g;
    Eigen::Matrix<double, 1, 6> dg;
    const double mu = 0.3 + 2.0 * (trial % 5) - 4.0 * (trial % 2);  // both signs, and scaling
    Mat6 H;
    corridorConstraintOnBodyPoint(c, s.throat, s.R_ds, eta.head<3>(), eta.tail<3>(), r, &g, &dg,
                                  &mu, &H);
    const Pose ds(s.throat - s.R_ds * c.throat_in_ds, eulerFromRotation(s.R_ds));
    const Vec3 d = corridorOffset(c, ds, bodyPointInWorld(s.x, r));
    const double rho = std::hypot(d(1), d(2));
    if (rho < 5.0 * c.smoothing) ++near_axis;
    EXPECT_NEAR(g, std::sqrt(rho * rho + c.smoothing * c.smoothing) - c.smoothing - c.radius(d(0)),
                1e-12);
    // Gradient: central differences of the value.
    Eigen::Matrix<double, 1, 6> fd;
    for (int j = 0; j < 6; ++j) {
      Vec6 ep = eta, em = eta;
      ep(j) += kStep;
      em(j) -= kStep;
      fd(j) = (radiusRow(c, s, ep, r) - radiusRow(c, s, em, r)) / (2 * kStep);
    }
    EXPECT_LT((dg - fd).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, dg.cwiseAbs().maxCoeff()))
        << "analytic " << dg << "\nfd " << fd;
    // Hessian: central differences of the gradient, times the multiplier.
    Mat6 H_fd;
    for (int j = 0; j < 6; ++j) {
      Vec6 ep = eta, em = eta;
      ep(j) += kStep;
      em(j) -= kStep;
      H_fd.col(j) = mu * (radiusGradient(c, s, ep, r) - radiusGradient(c, s, em, r)).transpose() /
                    (2 * kStep);
    }
    EXPECT_LT((H - H_fd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, H.cwiseAbs().maxCoeff()))
        << "mu " << mu << "\nanalytic\n" << H << "\nfd\n" << H_fd;
    // Symmetric up to rounding (Ipopt reads its lower triangle).
    EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-13 * std::max(1.0, H.cwiseAbs().maxCoeff()));
    // d is linear in p, but g is not linear in d: the p–p block is μ A ∇²_d g Aᵀ, not zero
    // (its −2b on the axis direction alone keeps it nonzero).
    EXPECT_GT((H.topLeftCorner<3, 3>().cwiseAbs().maxCoeff()), 0.5 * std::abs(mu) * c.curvature);
    // Without the multiplier nothing is filled but what was asked for; μ = 0 gives zero.
    const double zero = 0.0;
    Mat6 H0 = Mat6::Constant(7.0);
    corridorConstraintOnBodyPoint(c, s.throat, s.R_ds, eta.head<3>(), eta.tail<3>(), r, nullptr,
                                  nullptr, &zero, &H0);
    EXPECT_EQ(H0.cwiseAbs().maxCoeff(), 0.0);
  }
  EXPECT_GT(near_axis, 20) << "the scenes should test the smoothing near the axis";
}

TEST(ApproachCorridorRows, ClosingSpeedRowDerivativesMatchFiniteDifferences) {
  const VehicleConfig veh = shipped();
  const ApproachCorridor c = corridorOf(veh);
  const Vec3 r = veh.docking.auv_connector_in_auv.p;
  std::mt19937 rng(12);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const Scene s = randomScene(rng, c, r);
    double g;
    Eigen::Matrix<double, 1, 12> dg;
    const double mu = -1.7 + 0.9 * (trial % 5);
    Mat12 H;
    closingSpeedConstraintOnBodyPoint(c, s.throat, s.throat_velocity, s.R_ds, s.x, r, &g, &dg, &mu,
                                      &H);
    // Value: −aᵀ (ṗ_connector − v_o) − v_t − k d_x, written out with the world velocity of the
    // connector.
    const Vec3 a = s.R_ds.col(0);
    const Mat3 R = rotation(s.x.segment<3>(idx::kAtt));
    const Vec3 v_conn = R * (s.x.segment<3>(idx::kLin) + s.x.segment<3>(idx::kAng).cross(r));
    const double d_x = a.dot(bodyPointInWorld(s.x, r) - s.throat);
    EXPECT_NEAR(g, -a.dot(v_conn - s.throat_velocity) - c.throat_speed - c.speed_gain * d_x, 1e-12);
    Eigen::Matrix<double, 1, 12> fd;
    for (int j = 0; j < 12; ++j) {
      Vec12 xp = s.x, xm = s.x;
      xp(j) += kStep;
      xm(j) -= kStep;
      fd(j) = (speedRow(c, s, xp, r) - speedRow(c, s, xm, r)) / (2 * kStep);
    }
    EXPECT_LT((dg - fd).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, dg.cwiseAbs().maxCoeff()))
        << "analytic " << dg << "\nfd " << fd;
    Mat12 H_fd;
    for (int j = 0; j < 12; ++j) {
      Vec12 xp = s.x, xm = s.x;
      xp(j) += kStep;
      xm(j) -= kStep;
      H_fd.col(j) =
          mu * (speedGradient(c, s, xp, r) - speedGradient(c, s, xm, r)).transpose() / (2 * kStep);
    }
    EXPECT_LT((H - H_fd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, H.cwiseAbs().maxCoeff()))
        << "mu " << mu << "\nanalytic\n" << H << "\nfd\n" << H_fd;
    EXPECT_EQ((H - H.transpose()).cwiseAbs().maxCoeff(), 0.0);
    // Linear in p and in (v, ω): the p rows and columns, and the v–v, ω–ω and v–ω blocks are zero.
    EXPECT_EQ((H.block<3, 12>(idx::kPos, 0).cwiseAbs().maxCoeff()), 0.0);
    EXPECT_EQ((H.block<12, 3>(0, idx::kPos).cwiseAbs().maxCoeff()), 0.0);
    EXPECT_EQ((H.block<6, 6>(idx::kLin, idx::kLin).cwiseAbs().maxCoeff()), 0.0);
    // The Θ–Θ, Θ–v and Θ–ω blocks carry it.
    EXPECT_GT((H.block<3, 3>(idx::kAtt, idx::kLin).cwiseAbs().maxCoeff()), 0.1 * std::abs(mu));
    EXPECT_GT((H.block<3, 3>(idx::kAtt, idx::kAng).cwiseAbs().maxCoeff()), 0.01 * std::abs(mu));
  }
}

// ---- the corridor's shape on the shipped geometry ----

TEST(ApproachCorridorGeometry, ShapeOnTheShippedFunnel) {
  const VehicleConfig veh = shipped();
  const ApproachCorridorSettings settings;  // throat_radius 0.04, margin 0.01
  ASSERT_DOUBLE_EQ(settings.throat_radius, 0.04);
  ASSERT_DOUBLE_EQ(settings.margin, 0.01);
  const ApproachCorridor c = corridorOf(veh, settings);
  const ReceptacleGeometry& rec = veh.collision.geometry.receptacle;
  const double probe_r = veh.collision.geometry.probe_radius;
  const Vec3 r = veh.docking.auv_connector_in_auv.p;
  EXPECT_EQ(c.throat_in_ds, veh.docking.ds_connector_in_ds.p);
  EXPECT_DOUBLE_EQ(c.throat_radius, settings.throat_radius);

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Vec12 x_ds = Vec12::Zero();
    x_ds.segment<3>(idx::kPos) = Vec3(3 * uni(rng), 3 * uni(rng), -2 + uni(rng));
    x_ds.segment<3>(idx::kAtt) = Vec3(0.8 * uni(rng), 0.8 * uni(rng), M_PI * uni(rng));
    const Pose ds = poseOf(x_ds);
    const Vec3 throat = ds.p + ds.R() * c.throat_in_ds;
    // The DS connector is the corridor's origin.
    EXPECT_LT(corridorOffset(c, ds, throat).norm(), 1e-12);
    // The docked AUV: its connector is the DS connector, g = −r_t.
    const Vec12 x_auv = dockedPoseState(x_ds, veh.docking.dockedPoseInDs());
    ASSERT_LT((bodyPointInWorld(x_auv, r) - throat).norm(), 1e-12);
    double g;
    corridorConstraintOnBodyPoint(c, throat, ds.R(), x_auv.segment<3>(idx::kPos),
                                  x_auv.segment<3>(idx::kAtt), r, &g, nullptr, nullptr, nullptr);
    EXPECT_NEAR(g, -settings.throat_radius, 1e-12);
    // The docked AUV moved 1 m back along the funnel axis: its connector is on the axis 1 m
    // out, inside by r_t + b (the corridor's radius there).
    Vec12 back = x_auv;
    back.segment<3>(idx::kPos) += ds.R().col(0);
    EXPECT_NEAR(corridorOffset(c, ds, bodyPointInWorld(back, r)).x(), 1.0, 1e-12);
    corridorConstraintOnBodyPoint(c, throat, ds.R(), back.segment<3>(idx::kPos),
                                  back.segment<3>(idx::kAtt), r, &g, nullptr, nullptr, nullptr);
    EXPECT_LT(g, 0.0);
    EXPECT_NEAR(g, -c.radius(1.0), 1e-12);
    EXPECT_GT(c.radius(1.0), 1.0);  // a start a metre out may be as far off the axis
  }

  // At the mouth's plane the corridor keeps the probe margin inside the rim.
  const double r_m = rec.mouth_radius - probe_r - settings.margin;
  EXPECT_NEAR(c.radius(rec.length), r_m, 1e-12);
  EXPECT_NEAR(c.radius(-rec.length), r_m, 1e-12);
  // The smoothing at the axis widens the zero level set of g by less than δ: at the mouth's
  // plane the row's boundary, ρ with √(ρ² + δ²) − δ = r_m, still clears the rim.
  const double rho_edge = std::sqrt(r_m * r_m + 2.0 * r_m * c.smoothing);
  EXPECT_GT(rho_edge, r_m);
  EXPECT_LT(rho_edge - r_m, c.smoothing);
  EXPECT_LT(rho_edge + probe_r, rec.mouth_radius);

  // Monotone in |d_x|, the same on both sides of the throat.
  double last = c.radius(0.0);
  EXPECT_DOUBLE_EQ(last, settings.throat_radius);
  for (int k = 1; k <= 300; ++k) {
    const double dx = 0.01 * k;
    EXPECT_GT(c.radius(dx), last) << dx;
    EXPECT_DOUBLE_EQ(c.radius(-dx), c.radius(dx));
    last = c.radius(dx);
  }
}

TEST(ApproachCorridorGeometry, BadSettingsAreNamedWithTheirValue) {
  const VehicleConfig veh = shipped();
  const double r_m_margin0 = veh.collision.geometry.receptacle.mouth_radius -
                             veh.collision.geometry.probe_radius;  // 0.105
  auto error = [&](const ApproachCorridorSettings& s) -> std::string {
    try {
      corridorOf(veh, s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no error";
  };
  auto expectNamed = [&](const ApproachCorridorSettings& s, const std::string& key,
                         const std::string& value) {
    const std::string e = error(s);
    EXPECT_NE(e.find("approach_corridor." + key), std::string::npos) << e;
    EXPECT_NE(e.find("got " + value), std::string::npos) << e;
  };
  ApproachCorridorSettings s;
  s.throat_radius = 0.12;  // the funnel's mouth radius: wider than the corridor at the mouth
  expectNamed(s, "throat_radius", "0.12");
  // Exactly the corridor's radius at the mouth: b = 0, no trumpet.
  s.throat_radius = veh.collision.geometry.receptacle.mouth_radius -
                    veh.collision.geometry.probe_radius - s.margin;
  expectNamed(s, "throat_radius", "0.095");
  s.throat_radius = 0.0;
  expectNamed(s, "throat_radius", "0");
  s.throat_radius = std::nan("");
  expectNamed(s, "throat_radius", "nan");
  // The camera's throat is checked with the odometry's, whichever the MPC runs with.
  s = ApproachCorridorSettings();
  s.camera_throat_radius = 0.12;
  expectNamed(s, "camera_throat_radius", "0.12");
  s.camera_throat_radius = 0.0;
  expectNamed(s, "camera_throat_radius", "0");
  s.camera_throat_radius = std::nan("");
  expectNamed(s, "camera_throat_radius", "nan");
  s = ApproachCorridorSettings();
  s.margin = 0.2;  // beyond the rim altogether
  expectNamed(s, "margin", "0.2");
  s.margin = r_m_margin0;  // the corridor at the mouth shrinks to nothing
  EXPECT_NE(error(s).find("approach_corridor.margin"), std::string::npos) << error(s);
  s.margin = 0.08;  // r_m = 0.025 below the throat radius 0.04: named by the throat radius
  expectNamed(s, "throat_radius", "0.04");
  EXPECT_NE(error(s).find("0.025"), std::string::npos) << error(s);
  s = ApproachCorridorSettings();
  s.throat_speed = 0.0;
  expectNamed(s, "throat_speed", "0");
  s.throat_speed = -0.1;
  expectNamed(s, "throat_speed", "-0.1");
  s = ApproachCorridorSettings();
  s.speed_gain = -1.0;
  expectNamed(s, "speed_gain", "-1");
  s.speed_gain = INFINITY;
  expectNamed(s, "speed_gain", "inf");
  // The boundaries that are allowed.
  s = ApproachCorridorSettings();
  s.speed_gain = 0.0;
  s.margin = 0.0;
  s.throat_radius = 0.0949;
  EXPECT_EQ(error(s), "no error");
}

// ---- the closing-speed row's physics ----

/** DS at rest at a tilted, yawed pose; the AUV on its docked attitude with its connector on the
 *  funnel axis `distance` out. */
struct AxisScene {
  ApproachCorridor c;
  Vec3 r, throat, a;
  Mat3 R_ds;
  Vec12 x_auv;
};

AxisScene axisScene(double distance) {
  const VehicleConfig veh = shipped();
  AxisScene s;
  s.c = corridorOf(veh);
  s.r = veh.docking.auv_connector_in_auv.p;
  Vec12 x_ds = Vec12::Zero();
  x_ds.segment<3>(idx::kPos) = Vec3(0.3, -0.4, -2.0);
  x_ds.segment<3>(idx::kAtt) = Vec3(0.1, -0.2, 0.7);
  const Pose ds = poseOf(x_ds);
  s.R_ds = ds.R();
  s.a = s.R_ds.col(0);
  s.throat = ds.p + s.R_ds * s.c.throat_in_ds;
  s.x_auv = dockedPoseState(x_ds, veh.docking.dockedPoseInDs());
  s.x_auv.segment<3>(idx::kPos) += distance * s.a;
  return s;
}

double closingRow(const AxisScene& s, const Vec12& x, const Vec3& throat_velocity) {
  double g;
  closingSpeedConstraintOnBodyPoint(s.c, s.throat, throat_velocity, s.R_ds, x, s.r, &g, nullptr,
                                    nullptr, nullptr);
  return g;
}

TEST(ApproachCorridorClosingSpeed, ApproachAlongTheAxis) {
  for (double d : {0.0, 0.3, 1.0, 2.5}) {
    for (double v : {0.0, 0.1, 0.4, -0.2}) {
      AxisScene s = axisScene(d);
      const Mat3 R = rotation(s.x_auv.segment<3>(idx::kAtt));
      ASSERT_NEAR(s.a.dot(bodyPointInWorld(s.x_auv, s.r) - s.throat), d, 1e-12);
      // Moving toward the throat at v (world velocity −v a), no rotation.
      s.x_auv.segment<3>(idx::kLin) = R.transpose() * (-v * s.a);
      const double g = closingRow(s, s.x_auv, Vec3::Zero());
      EXPECT_NEAR(g, v - s.c.throat_speed - s.c.speed_gain * d, 1e-12) << "d " << d << " v " << v;
      // Faster than the allowance v_t + k d is a violation (g > 0), slower is not.
      EXPECT_EQ(g > 0.0, v > s.c.throat_speed + s.c.speed_gain * d);
      // The DS moving with the same velocity: no closing speed.
      EXPECT_NEAR(closingRow(s, s.x_auv, -v * s.a), -s.c.throat_speed - s.c.speed_gain * d, 1e-12);
      // A DS velocity across the axis does not close the distance.
      const Vec3 across = s.R_ds.col(1) * 0.3 + s.R_ds.col(2) * -0.2;
      EXPECT_NEAR(closingRow(s, s.x_auv, across), g, 1e-12);
    }
  }
}

TEST(ApproachCorridorClosingSpeed, YawRateMovesTheOffsetConnector) {
  const double d = 0.5;
  AxisScene s = axisScene(d);
  ASSERT_GT(std::abs(s.r.y()), 0.1);  // the connector is off the AUV's x axis
  const double g0 = closingRow(s, s.x_auv, Vec3::Zero());
  for (double wz : {0.3, -0.8}) {
    Vec12 x = s.x_auv;
    x(idx::kAng + 2) = wz;  // pure body yaw rate
    const double g = closingRow(s, x, Vec3::Zero());
    // ḋ_x from the motion itself: the body rotated by exp([ω]× t), the connector followed in
    // time by central differences.
    const Vec3 p = x.segment<3>(idx::kPos);
    const Mat3 R = rotation(x.segment<3>(idx::kAtt));
    auto dxAt = [&](double t) {
      const Mat3 Rt = R * Eigen::AngleAxisd(wz * t, Vec3::UnitZ()).toRotationMatrix();
      return s.a.dot(p + Rt * s.r - s.throat);
    };
    const double h = 1e-5;
    const double dx_dot = (dxAt(h) - dxAt(-h)) / (2 * h);
    EXPECT_NEAR(g, -dx_dot - s.c.throat_speed - s.c.speed_gain * d, 1e-9) << "wz " << wz;
    // ω × r with r = (0.5, 0.2, 0): the y offset swings the connector along the AUV's x axis,
    // −0.2 ω_z; the AUV's x axis points at the DS (docked yaw π), so ḋ_x = 0.2 ω_z.
    EXPECT_NEAR(g - g0, -s.a.dot(R * Vec3(0, 0, wz).cross(s.r)), 1e-12);
    EXPECT_NEAR(g - g0, -s.r.y() * wz, 0.05 * std::abs(wz));  // the DS is only slightly tilted
  }
}

// ---- the probe's play at the seat ----

TEST(ProbePlayAtSeat, BelowTheShippedLatchRadiusAndGrowingWithTheThroat) {
  const VehicleConfig veh = shipped();
  const double play = probePlayAtSeat(veh.collision.geometry);
  EXPECT_GT(play, 0.0);
  EXPECT_LT(play, veh.collision.latch.radius);
  CollisionGeometry g = veh.collision.geometry;
  double last = -1.0;
  for (double throat : {0.016, 0.02, 0.025, 0.03, 0.04, 0.06}) {
    g.receptacle.throat_radius = throat;
    const double p = probePlayAtSeat(g);
    EXPECT_GT(p, last) << "throat " << throat;
    // The cone opens ahead of the seat: more play than in a cylinder of the throat's radius.
    EXPECT_GT(p, throat - g.probe_radius);
    last = p;
  }
}

TEST(ProbePlayAtSeat, TheSeatedTipJustTouchesTheConeWall) {
  const VehicleConfig veh = shipped();
  for (double throat : {0.02, 0.03, 0.05}) {
    for (double length : {0.1, 0.15, 0.3}) {
      CollisionGeometry g = veh.collision.geometry;
      g.receptacle.throat_radius = throat;
      g.receptacle.length = length;
      const ReceptacleGeometry& rec = g.receptacle;
      const double play = probePlayAtSeat(g);
      // In the plane of the axis (s along it from the throat, radial across): the wall's
      // generator from (0, r_throat) to (L, r_mouth), and the centre of the probe's rounded end,
      // probe_radius ahead of the seat and `play` off the axis. Its distance to the generator
      // is |cross| / |generator|.
      const Eigen::Vector2d w0(0.0, rec.throat_radius), w1(rec.length, rec.mouth_radius);
      const Eigen::Vector2d centre(g.probe_radius, play);
      const Eigen::Vector2d e = w1 - w0, q = centre - w0;
      const double dist = std::abs(e.x() * q.y() - e.y() * q.x()) / e.norm();
      EXPECT_NEAR(dist, g.probe_radius, 1e-9) << "throat " << throat << " length " << length;
      // On the inner side of the wall (radially inside it).
      EXPECT_LT(centre.y(), rec.throat_radius + (rec.mouth_radius - rec.throat_radius) *
                                                    centre.x() / rec.length);
    }
  }
}

// The funnel is built of flat staves whose inner faces are tangent to the cone: toward a stave's
// middle the seated tip's play is the cone's, probePlayAtSeat; toward the joint of two staves
// the polygon is wider, by 1 / cos(π / segments). On the shipped geometry even that is inside the
// latch sphere.
TEST(ProbePlayAtSeat, OnTheStavesOfTheShippedFunnel) {
  const VehicleConfig veh = shipped();
  const CollisionGeometry& g = veh.collision.geometry;
  const ReceptacleGeometry& rec = g.receptacle;
  const std::vector<BoxShape> boxes = receptacleBoxes(g, veh.docking.ds_connector_in_ds.p);
  ASSERT_EQ(static_cast<int>(boxes.size()), rec.segments + 1);  // the staves, then the seat
  const FunnelAxis axis = funnelAxis(g, veh.docking.ds_connector_in_ds.p);
  const Vec3 u = Vec3::UnitY(), w = axis.direction.cross(u);
  // The farthest the rounded end's centre (probe_radius ahead of the seat) can be off the axis in
  // direction φ: the least, over the staves' inner face planes, of the offset at which it is
  // probe_radius from the plane.
  auto playToward = [&](double phi) {
    const Vec3 e = std::cos(phi) * u + std::sin(phi) * w;
    const Vec3 c0 = axis.throat + g.probe_radius * axis.direction;
    double best = INFINITY;
    for (int k = 0; k < rec.segments; ++k) {
      const BoxShape& b = boxes[k];
      const Vec3 m = b.R.col(2);                              // outward normal of the wall
      const Vec3 face = b.center - 0.5 * rec.wall_thickness * m;  // a point of the inner face
      // Distance inside the plane of c0 + ρ e: (face − c0)·m − ρ e·m = probe_radius.
      const double em = e.dot(m);
      if (em <= 1e-12) continue;
      best = std::min(best, ((face - c0).dot(m) - g.probe_radius) / em);
    }
    return best;
  };
  const double play = probePlayAtSeat(g);
  const double joint = play / std::cos(M_PI / rec.segments);
  double largest = 0.0;
  for (int k = 0; k < rec.segments; ++k) {
    const double phi = 2.0 * M_PI * k / rec.segments;
    EXPECT_NEAR(playToward(phi), play, 1e-9) << "stave " << k;
    EXPECT_NEAR(playToward(phi + M_PI / rec.segments), joint, 1e-9) << "joint " << k;
    for (int j = 0; j < 20; ++j) largest = std::max(largest, playToward(phi + 2.0 * M_PI * j / (20.0 * rec.segments)));
  }
  EXPECT_NEAR(largest, joint, 1e-9);
  EXPECT_LT(joint, veh.collision.latch.radius);
}

}  // namespace
}  // namespace auv_docking
