// FOV pyramids and the co-visibility constraints (docs/model.md#co-visibility, thesis (4.6)-(4.9),
// Fig. 6.1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"

namespace auv_docking {
namespace {

const CameraParams kCamera;  // IMX322 at (0.25, 0, 0), α = 40°, β = 32°

// A body-frame point at depth `depth` ahead of the camera, offset laterally by (y, z).
Vec3 camPoint(double depth, double y, double z) { return kCamera.position_in_body + Vec3(depth, y, z); }

TEST(FovPyramidBody, VerticesFollowEq46) {
  const FovPyramidBody pyr = fovPyramidInBody(kCamera);
  const double ta = std::tan(40.0 * M_PI / 180), tb = std::tan(32.0 * M_PI / 180);
  EXPECT_EQ(pyr.apex, Vec3(0.25, 0, 0));
  EXPECT_LT((pyr.vertices[0] - Vec3(1.25, -ta, tb)).norm(), 1e-15);
  EXPECT_LT((pyr.vertices[1] - Vec3(1.25, ta, tb)).norm(), 1e-15);
  EXPECT_LT((pyr.vertices[2] - Vec3(1.25, ta, -tb)).norm(), 1e-15);
  EXPECT_LT((pyr.vertices[3] - Vec3(1.25, -ta, -tb)).norm(), 1e-15);
}

TEST(FovPyramidBody, NormalsOfEq47AreUnitOutwardAndPerpendicularToTheFaces) {
  const FovPyramidBody pyr = fovPyramidInBody(kCamera);
  const double ta = std::tan(kCamera.half_angle_horizontal), tb = std::tan(kCamera.half_angle_vertical);
  const Vec3 axis_point = pyr.apex + Vec3(1, 0, 0);  // on the optical axis: inside
  // Expected outward directions: top (+z, tilted back), left (+y), bottom (−z), right (−y).
  const std::array<Vec3, 4> expected = {Vec3(-tb, 0, 1).normalized(), Vec3(-ta, 1, 0).normalized(),
                                        Vec3(-tb, 0, -1).normalized(), Vec3(-ta, -1, 0).normalized()};
  for (int k = 0; k < 4; ++k) {
    // The raw cross product of (4.7), before normalisation, already points outward.
    const Vec3 raw = (pyr.vertices[k] - pyr.apex).cross(pyr.vertices[(k + 1) % 4] - pyr.apex);
    EXPECT_LT(raw.dot(axis_point - pyr.apex), 0.0) << "plane " << k;
    EXPECT_GT(raw.dot(expected[k]), 0.0) << "plane " << k;
    EXPECT_LT((raw.normalized() - pyr.normals[k]).norm(), 1e-15) << "plane " << k;
    EXPECT_NEAR(pyr.normals[k].norm(), 1.0, 1e-15);
    EXPECT_LT((pyr.normals[k] - expected[k]).norm(), 1e-15) << "plane " << k;
    // Perpendicular to both edges of its face; the opposite base vertices lie on the inside.
    EXPECT_NEAR(pyr.normals[k].dot(pyr.vertices[k] - pyr.apex), 0.0, 1e-15);
    EXPECT_NEAR(pyr.normals[k].dot(pyr.vertices[(k + 1) % 4] - pyr.apex), 0.0, 1e-15);
    EXPECT_LT(pyr.normals[k].dot(pyr.vertices[(k + 2) % 4] - pyr.apex), -0.1);
    EXPECT_LT(pyr.normals[k].dot(pyr.vertices[(k + 3) % 4] - pyr.apex), -0.1);
  }
}

TEST(FovPyramidBody, RejectsBadCamera) {
  CameraParams bad;
  bad.half_angle_horizontal = M_PI / 2;
  EXPECT_THROW(fovPyramidInBody(bad), std::invalid_argument);
  bad = CameraParams();
  bad.half_angle_vertical = 0.0;
  EXPECT_THROW(fovPyramidInBody(bad), std::invalid_argument);
  bad = CameraParams();
  bad.half_angle_vertical = std::nan("");
  EXPECT_THROW(fovPyramidInBody(bad), std::invalid_argument);
  bad = CameraParams();
  bad.position_in_body(1) = INFINITY;
  try {
    fovPyramidInBody(bad);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera.position_in_body[1]"), std::string::npos) << e.what();
  }
}

// Test points in the body frame with the expected verdict; `plane` is the plane a point tests
// (−1 for none), `dist` its signed distance to that plane.
struct Probe {
  Vec3 point_in_body;
  bool inside;
};

std::vector<Probe> probes() {
  const double ta = std::tan(kCamera.half_angle_horizontal), tb = std::tan(kCamera.half_angle_vertical);
  const double eps = 1e-3;  // 1 mm
  std::vector<Probe> out;
  for (double depth : {0.05, 0.5, 2.0, 10.0}) {
    out.push_back({camPoint(depth, 0, 0), true});    // optical axis
    out.push_back({camPoint(-depth, 0, 0), false});  // behind the camera
    out.push_back({camPoint(-depth, 0.3 * depth, 0.2 * depth), false});
    // Just beyond / just inside each of the four edges (half-way along the other direction).
    const double y_edge = depth * ta, z_edge = depth * tb;
    for (double s : {-1.0, 1.0}) {
      out.push_back({camPoint(depth, s * (y_edge + eps), 0.5 * s * z_edge), false});  // left / right
      out.push_back({camPoint(depth, s * (y_edge - eps), 0.5 * s * z_edge), true});
      out.push_back({camPoint(depth, -0.5 * s * y_edge, s * (z_edge + eps)), false});  // top / bottom
      out.push_back({camPoint(depth, -0.5 * s * y_edge, s * (z_edge - eps)), true});
    }
    // Just outside a corner, and just inside it.
    out.push_back({camPoint(depth, y_edge + eps, z_edge + eps), false});
    out.push_back({camPoint(depth, y_edge - eps, -(z_edge - eps)), true});
  }
  return out;
}

TEST(FovPyramid, AxisInsideBehindOutsideEdgesInBodyFrame) {
  const FovPyramid pyr = fovPyramid(Pose(), kCamera);
  for (const Probe& probe : probes()) {
    EXPECT_EQ(insideFov(pyr, probe.point_in_body), probe.inside) << probe.point_in_body.transpose();
    EXPECT_EQ(fovMargin(pyr, probe.point_in_body) > 0.0, probe.inside) << probe.point_in_body.transpose();
  }
}

TEST(FovPyramid, SameVerdictsOnRolledPitchedYawedVehicle) {
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Pose> poses = {Pose(Vec3(1, 2, -3), Vec3(0.5, 0, 0)), Pose(Vec3(-1, 0, -2), Vec3(0, 0.6, 0)),
                             Pose(Vec3(0, 0, -2), Vec3(0, 0, M_PI)), Pose(Vec3(3, -1, -5), Vec3(0.7, -0.5, 2.2))};
  for (int i = 0; i < 20; ++i)
    poses.emplace_back(Vec3(5 * u(rng), 5 * u(rng), 5 * u(rng)), Vec3(M_PI * u(rng), 1.5 * u(rng), M_PI * u(rng)));
  for (const Pose& pose : poses) {
    const FovPyramid pyr = fovPyramid(pose, kCamera);
    const Mat3 R = pose.R();
    // (4.8): every vertex moved by the vehicle pose; normals rotated with it.
    EXPECT_LT((pyr.apex - (pose.p + R * body.apex)).norm(), 1e-12);
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((pyr.vertices[k] - (pose.p + R * body.vertices[k])).norm(), 1e-12);
      EXPECT_LT((pyr.normals[k] - R * body.normals[k]).norm(), 1e-12);
      EXPECT_NEAR(pyr.normals[k].norm(), 1.0, 1e-14);
    }
    for (const Probe& probe : probes()) {
      const Vec3 q_world = pose.p + R * probe.point_in_body;
      EXPECT_EQ(insideFov(pyr, q_world), probe.inside)
          << "pose " << pose.toVec6().transpose() << " point " << probe.point_in_body.transpose();
      // Plane values are frame-independent (signed distances).
      const Eigen::Vector4d v_body = fovPlaneValues(fovPyramid(Pose(), kCamera), probe.point_in_body);
      EXPECT_LT((fovPlaneValues(pyr, q_world) - v_body).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST(FovPyramid, MarginIsMinusTheDistanceBeyondAPlane) {
  const Pose pose(Vec3(0.3, -0.7, -2.0), Vec3(0.2, -0.3, 1.1));
  const FovPyramid pyr = fovPyramid(pose, kCamera);
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  const Mat3 R = pose.R();
  for (int k = 0; k < 4; ++k) {
    // The centre line of face k: apex + t (v_k + v_{k+1})/2 direction.
    const Vec3 mid_edge_body = 0.5 * (body.vertices[k] + body.vertices[(k + 1) % 4]) - body.apex;
    const Vec3 on_face_world = pyr.apex + R * (2.0 * mid_edge_body);
    EXPECT_NEAR(fovPlaneValues(pyr, on_face_world)(k), 0.0, 1e-12);
    EXPECT_NEAR(fovMargin(pyr, on_face_world), 0.0, 1e-12);
    for (double d : {0.001, 0.01, 0.1, 0.3}) {
      const Vec3 out = on_face_world + d * pyr.normals[k];
      EXPECT_NEAR(fovPlaneValues(pyr, out)(k), d, 1e-12);
      EXPECT_NEAR(fovMargin(pyr, out), -d, 1e-12) << "plane " << k << " d " << d;
      EXPECT_FALSE(insideFov(pyr, out));
      const Vec3 in = on_face_world - d * pyr.normals[k];
      EXPECT_NEAR(fovPlaneValues(pyr, in)(k), -d, 1e-12);
      EXPECT_GT(fovMargin(pyr, in), 0.0);
      EXPECT_LE(fovMargin(pyr, in), d + 1e-12);  // another plane may be closer
      EXPECT_TRUE(insideFov(pyr, in));
    }
  }
  // On the axis at depth L the margin is the distance to the nearest (vertical, β < α) side plane.
  const double L = 2.0;
  const Vec3 q = pyr.apex + R * Vec3(L, 0, 0);
  EXPECT_NEAR(fovMargin(pyr, q), L * std::sin(kCamera.half_angle_vertical), 1e-12);
}

TEST(FovPyramid, DefaultScenarioStartIsCoVisible) {
  // Default start (docs/scenarios.md#start-states): DS at (0, 0, −2), yaw 0; AUV at (3.5, 0.4,
  // −2.3), yaw π, inside both FOVs.
  const Pose ds(Vec3(0, 0, -2), Vec3::Zero());
  const Pose auv(Vec3(3.5, 0.4, -2.3), Vec3(0, 0, M_PI));
  EXPECT_TRUE(insideFov(fovPyramid(ds, kCamera), auv.p));   // DS FOV
  EXPECT_TRUE(insideFov(fovPyramid(auv, kCamera), ds.p));   // AUV FOV
  // The docked pose itself, 1 m ahead of the DS, is inside the DS FOV too.
  const Pose dp = compose(ds, DockingGeometry().dockedPoseInDs());
  EXPECT_TRUE(insideFov(fovPyramid(ds, kCamera), dp.p));
  // Turned away (yaw 0), the AUV no longer sees the DS.
  EXPECT_FALSE(insideFov(fovPyramid(Pose(auv.p, Vec3::Zero()), kCamera), ds.p));
}

// ---------------------------------------------------------------------------------------------
// The AUV-FOV constraint on the observer's (p, Θ).

struct Config {
  Vec3 p, rpy, q;
  Eigen::Vector4d mu;
};

std::vector<Config> randomConfigs(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Config> out;
  for (int i = 0; i < n; ++i) {
    Config c;
    c.p = Vec3(4 * u(rng), 4 * u(rng), -2 + 2 * u(rng));
    c.rpy = Vec3(M_PI * u(rng), 1.45 * u(rng), M_PI * u(rng));
    c.q = c.p + Vec3(3 * u(rng), 3 * u(rng), 3 * u(rng));
    c.mu = Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)) * 2.0;
    out.push_back(c);
  }
  return out;
}

Eigen::Vector4d hOf(const Vec6& z, const Vec3& q, const FovPyramidBody& body) {
  Eigen::Vector4d h;
  fovConstraintOnObserver(z.head<3>(), z.tail<3>(), q, body, &h, nullptr, nullptr, nullptr);
  return h;
}

Eigen::Matrix<double, 4, 6> dhOf(const Vec6& z, const Vec3& q, const FovPyramidBody& body) {
  Eigen::Matrix<double, 4, 6> dh;
  fovConstraintOnObserver(z.head<3>(), z.tail<3>(), q, body, nullptr, &dh, nullptr, nullptr);
  return dh;
}

bool closeEnough(double analytic, double reference, double rel, double abs_floor) {
  return std::abs(analytic - reference) <= rel * std::max(std::abs(analytic), std::abs(reference)) + abs_floor;
}

TEST(FovConstraintOnObserver, ValuesEqualPlaneValuesOfTheWorldPyramid) {
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  for (const Config& c : randomConfigs(1000, 1)) {
    Eigen::Vector4d h;
    fovConstraintOnObserver(c.p, c.rpy, c.q, body, &h, nullptr, nullptr, nullptr);
    const Eigen::Vector4d ref = fovPlaneValues(fovPyramid(Pose(c.p, c.rpy), kCamera), c.q);
    EXPECT_LT((h - ref).cwiseAbs().maxCoeff(), 1e-13 * (1.0 + (c.q - c.p).norm()));
  }
}

TEST(FovConstraintOnObserver, JacobianMatchesCentralDifferences) {
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  const double step = 1e-6;
  int checked = 0;
  double worst = 0.0;
  for (const Config& c : randomConfigs(1500, 2)) {
    Vec6 z;
    z << c.p, c.rpy;
    const Eigen::Matrix<double, 4, 6> dh = dhOf(z, c.q, body);
    for (int j = 0; j < 6; ++j) {
      Vec6 zp = z, zm = z;
      zp(j) += step;
      zm(j) -= step;
      const Eigen::Vector4d fd = (hOf(zp, c.q, body) - hOf(zm, c.q, body)) / (2 * step);
      for (int k = 0; k < 4; ++k) {
        ASSERT_TRUE(closeEnough(dh(k, j), fd(k), 1e-6, 1e-8))
            << "row " << k << " col " << j << ": analytic " << dh(k, j) << " fd " << fd(k);
        worst = std::max(worst, std::abs(dh(k, j) - fd(k)));
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 1500 * 24);
  EXPECT_LT(worst, 1e-7);
}

TEST(FovConstraintOnObserver, HessianMatchesCentralDifferencesOfTheJacobian) {
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  const double step = 1e-5;
  for (const Config& c : randomConfigs(1500, 3)) {
    Vec6 z;
    z << c.p, c.rpy;
    Mat6 H;
    Eigen::Vector4d h;
    Eigen::Matrix<double, 4, 6> dh;
    fovConstraintOnObserver(c.p, c.rpy, c.q, body, &h, &dh, &c.mu, &H);
    EXPECT_EQ(H, H.transpose());  // exactly symmetric
    EXPECT_TRUE((H.topLeftCorner<3, 3>().isZero(0.0)));  // linear in p
    for (int j = 0; j < 6; ++j) {
      Vec6 zp = z, zm = z;
      zp(j) += step;
      zm(j) -= step;
      const Vec6 gp = dhOf(zp, c.q, body).transpose() * c.mu;
      const Vec6 gm = dhOf(zm, c.q, body).transpose() * c.mu;
      const Vec6 fd = (gp - gm) / (2 * step);
      for (int i = 0; i < 6; ++i) {
        ASSERT_TRUE(closeEnough(H(i, j), fd(i), 1e-6, 1e-8))
            << "H(" << i << "," << j << "): analytic " << H(i, j) << " fd " << fd(i);
      }
    }
  }
}

TEST(FovConstraintOnObserver, HessianMatchesSecondDifferencesOfTheValues) {
  // Independent of the Jacobian: ∂²(μᵀh)/∂z_i∂z_j from values alone (looser, O(eps/h²)).
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  const double s = 1e-4;
  for (const Config& c : randomConfigs(200, 4)) {
    Vec6 z;
    z << c.p, c.rpy;
    Mat6 H;
    fovConstraintOnObserver(c.p, c.rpy, c.q, body, nullptr, nullptr, &c.mu, &H);
    auto f = [&](const Vec6& zz) { return c.mu.dot(hOf(zz, c.q, body)); };
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) {
        Vec6 e_i = Vec6::Zero(), e_j = Vec6::Zero();
        e_i(i) = s;
        e_j(j) = s;
        const double fd = (f(z + e_i + e_j) - f(z + e_i - e_j) - f(z - e_i + e_j) + f(z - e_i - e_j)) / (4 * s * s);
        EXPECT_TRUE(closeEnough(H(i, j), fd, 1e-5, 1e-6)) << "H(" << i << "," << j << ") " << H(i, j) << " vs " << fd;
      }
    }
  }
}

TEST(FovConstraintOnObserver, AgreesWithKinematicsRotationDerivatives) {
  // The vector-applied elementary rotations inside fov.cpp against the matrices of kinematics.h:
  // ∂h_k/∂Θ_a = n_kᵀ (∂R/∂Θ_a)ᵀ (q − p), ∇²_ΘΘ(μᵀh) = (q − p)ᵀ ∂²R/∂Θ_a∂Θ_b m, ∇²_pΘ = −∂R/∂Θ_a m.
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  for (const Config& c : randomConfigs(1000, 5)) {
    Eigen::Matrix<double, 4, 6> dh;
    Mat6 H;
    fovConstraintOnObserver(c.p, c.rpy, c.q, body, nullptr, &dh, &c.mu, &H);
    Mat3 dR[3], d2R[3][3];
    rotationDerivatives(c.rpy, dR);
    rotationSecondDerivatives(c.rpy, d2R);
    const Mat3 R = rotation(c.rpy);
    const Vec3 d = c.q - c.p;
    Vec3 m = Vec3::Zero();
    for (int k = 0; k < 4; ++k) m += c.mu(k) * body.normals[k];
    const double tol = 1e-12 * (1.0 + d.norm()) * (1.0 + c.mu.cwiseAbs().sum());
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((dh.block<1, 3>(k, 0).transpose() + R * body.normals[k]).norm(), 1e-14);
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(dh(k, 3 + a), body.normals[k].dot(dR[a].transpose() * d), tol);
    }
    for (int a = 0; a < 3; ++a) {
      EXPECT_LT((H.block<3, 1>(0, 3 + a) + dR[a] * m).norm(), tol);
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(H(3 + a, 3 + b), d.dot(d2R[a][b] * m), tol);
    }
  }
}

TEST(FovConstraintOnObserver, OutputsAreIndependentOfWhichPointersAreGiven) {
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  const Config c = randomConfigs(1, 6)[0];
  Eigen::Vector4d h_all, h_only;
  Eigen::Matrix<double, 4, 6> dh_all, dh_only;
  Mat6 H_all, H_only;
  fovConstraintOnObserver(c.p, c.rpy, c.q, body, &h_all, &dh_all, &c.mu, &H_all);
  fovConstraintOnObserver(c.p, c.rpy, c.q, body, &h_only, nullptr, nullptr, nullptr);
  fovConstraintOnObserver(c.p, c.rpy, c.q, body, nullptr, &dh_only, nullptr, nullptr);
  fovConstraintOnObserver(c.p, c.rpy, c.q, body, nullptr, nullptr, &c.mu, &H_only);
  EXPECT_EQ(h_all, h_only);
  EXPECT_EQ(dh_all, dh_only);
  EXPECT_EQ(H_all, H_only);
  // mu without H (or H without mu) computes no Hessian and touches nothing.
  Mat6 untouched = Mat6::Constant(7.0);
  fovConstraintOnObserver(c.p, c.rpy, c.q, body, nullptr, nullptr, nullptr, &untouched);
  EXPECT_EQ(untouched, Mat6::Constant(7.0));
  fovConstraintOnObserver(c.p, c.rpy, c.q, body, nullptr, nullptr, &c.mu, nullptr);
}

TEST(FovConstraintOnObserver, SignMatchesVisibility) {
  // DS straight ahead of the AUV camera: all four h < 0; DS behind: all four > 0.
  const FovPyramidBody body = fovPyramidInBody(kCamera);
  const Vec3 p(3.5, 0.4, -2.3), rpy(0.1, -0.2, M_PI);
  const Mat3 R = rotation(rpy);
  Eigen::Vector4d h;
  fovConstraintOnObserver(p, rpy, p + R * Vec3(3, 0, 0), body, &h, nullptr, nullptr, nullptr);
  EXPECT_LT(h.maxCoeff(), 0.0);
  fovConstraintOnObserver(p, rpy, p + R * Vec3(-3, 0, 0), body, &h, nullptr, nullptr, nullptr);
  EXPECT_GT(h.minCoeff(), 0.0);
}

}  // namespace
}  // namespace auv_docking
