// Rotations, Euler-rate kinematics and pose composition (docs/model.md#conventions, thesis (2.3),
// (2.4), (2.11)).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "auv_docking/model/kinematics.h"

namespace auv_docking {
namespace {

std::mt19937& rng() {
  static std::mt19937 gen(20230917);
  return gen;
}
double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }
Vec3 randomRpy(double max_pitch = 1.45) {
  return Vec3(uniform(-M_PI, M_PI), uniform(-max_pitch, max_pitch), uniform(-M_PI, M_PI));
}
Pose randomPose() {
  return Pose(Vec3(uniform(-5, 5), uniform(-5, 5), uniform(-5, 5)), randomRpy());
}
// Rotation of a pose as an exact matrix comparison (Euler angles are not unique at the lock).
void expectPoseNear(const Pose& a, const Pose& b, double tol) {
  EXPECT_LT((a.p - b.p).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((a.R() - b.R()).cwiseAbs().maxCoeff(), tol);
}

TEST(Kinematics, RotationIsOrthonormalZyxProduct) {
  for (int n = 0; n < 1000; ++n) {
    const Vec3 rpy = randomRpy(M_PI);
    const Mat3 R = rotation(rpy);
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    const Mat3 R_ref = (Eigen::AngleAxisd(rpy(2), Vec3::UnitZ()) *
                        Eigen::AngleAxisd(rpy(1), Vec3::UnitY()) *
                        Eigen::AngleAxisd(rpy(0), Vec3::UnitX()))
                           .toRotationMatrix();
    EXPECT_LT((R - R_ref).cwiseAbs().maxCoeff(), 1e-14);
  }
  // Body → world: a body-x arrow of a vehicle yawed +90° points along world +y (z-up world).
  const Vec3 fwd = rotation(Vec3(0, 0, M_PI / 2)) * Vec3::UnitX();
  EXPECT_LT((fwd - Vec3::UnitY()).norm(), 1e-15);
  // Positive pitch about body y (left) in a z-up frame tips the nose down.
  const Vec3 nose = rotation(Vec3(0, 0.3, 0)) * Vec3::UnitX();
  EXPECT_NEAR(nose.z(), -std::sin(0.3), 1e-15);
}

TEST(Kinematics, RotationDerivativesMatchCentralDifferences) {
  const double h = 1e-6;
  for (int n = 0; n < 1000; ++n) {
    const Vec3 rpy = randomRpy(M_PI);
    Mat3 dR[3];
    rotationDerivatives(rpy, dR);
    for (int a = 0; a < 3; ++a) {
      Vec3 e = Vec3::Zero();
      e(a) = h;
      const Mat3 fd = (rotation(rpy + e) - rotation(rpy - e)) / (2 * h);
      EXPECT_LT((dR[a] - fd).cwiseAbs().maxCoeff(), 1e-8) << "axis " << a;
    }
  }
}

TEST(Kinematics, RotationSecondDerivativesMatchCentralDifferences) {
  const double h = 1e-6;
  for (int n = 0; n < 1000; ++n) {
    const Vec3 rpy = randomRpy(M_PI);
    Mat3 d2R[3][3];
    rotationSecondDerivatives(rpy, d2R);
    for (int b = 0; b < 3; ++b) {
      Vec3 e = Vec3::Zero();
      e(b) = h;
      Mat3 dRp[3], dRm[3];
      rotationDerivatives(rpy + e, dRp);
      rotationDerivatives(rpy - e, dRm);
      for (int a = 0; a < 3; ++a) {
        const Mat3 fd = (dRp[a] - dRm[a]) / (2 * h);
        EXPECT_LT((d2R[a][b] - fd).cwiseAbs().maxCoeff(), 1e-8) << a << "," << b;
        EXPECT_LT((d2R[a][b] - d2R[b][a]).cwiseAbs().maxCoeff(), 1e-15);
      }
    }
  }
}

TEST(Kinematics, EulerFromRotationRoundTrip) {
  for (int n = 0; n < 1000; ++n) {
    const Vec3 rpy = randomRpy(M_PI / 2 - 1e-3);
    const Vec3 back = eulerFromRotation(rotation(rpy));
    EXPECT_LT((back - rpy).cwiseAbs().maxCoeff(), 1e-10);
  }
  // Angle ranges: φ, ψ in (−π, π], θ in [−π/2, π/2]; ψ = π stays π, not −π.
  const Vec3 at_pi = eulerFromRotation(rotation(Vec3(0.0, 0.0, M_PI)));
  EXPECT_NEAR(at_pi(2), M_PI, 1e-12);
  // A pitch beyond π/2 comes back as the equivalent (φ+π, π−θ, ψ+π) triple, same rotation.
  const Vec3 over = Vec3(0.2, 2.0, -0.4);
  const Vec3 eq = eulerFromRotation(rotation(over));
  EXPECT_LE(std::abs(eq(1)), M_PI / 2);
  EXPECT_LT((rotation(eq) - rotation(over)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Kinematics, EulerFromRotationNearGimbalLock) {
  for (double sign : {1.0, -1.0}) {
    for (double eps : {0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-4}) {
      for (int n = 0; n < 50; ++n) {
        const Vec3 rpy(uniform(-M_PI, M_PI), sign * (M_PI / 2 - eps), uniform(-M_PI, M_PI));
        const Mat3 R = rotation(rpy);
        const Vec3 back = eulerFromRotation(R);
        ASSERT_TRUE(back.allFinite());
        EXPECT_LE(std::abs(back(1)), M_PI / 2 + 1e-15);
        // Only the rotation is defined at the lock (φ ∓ ψ), so compare matrices.
        EXPECT_LT((rotation(back) - R).cwiseAbs().maxCoeff(), 5e-9) << "eps " << eps;
      }
    }
  }
}

TEST(Kinematics, EulerRateMatrixMatchesRotatingBody) {
  // A body spinning at constant body rate ω: R(t) = R0 exp(S(ω) t). The Euler angles extracted
  // along the motion must satisfy Θ̇ = J(Θ) ω (2.11).
  const double h = 1e-5;
  for (int n = 0; n < 1000; ++n) {
    const Vec3 rpy = randomRpy(1.4);
    const Vec3 w(uniform(-2, 2), uniform(-2, 2), uniform(-2, 2));
    const Mat3 R0 = rotation(rpy);
    // exp(S(ω) h) as an angle-axis rotation.
    const Mat3 dRot = Eigen::AngleAxisd(w.norm() * h, w.normalized()).toRotationMatrix();
    const Mat3 Rp = R0 * dRot;
    const Mat3 Rm = R0 * dRot.transpose();
    const Vec3 ep = eulerFromRotation(Rp), em = eulerFromRotation(Rm);
    Vec3 fd;
    for (int i = 0; i < 3; ++i) fd(i) = wrapAngle(ep(i) - em(i)) / (2 * h);
    const Vec3 analytic = eulerRateMatrix(rpy) * w;
    EXPECT_LT((analytic - fd).norm(), 1e-6 * std::max(1.0, analytic.norm()));
  }
}

TEST(Kinematics, EulerRateMatrixFiniteAtSingularity) {
  for (double theta : {M_PI / 2, -M_PI / 2, M_PI / 2 - 1e-12, -M_PI / 2 + 1e-14}) {
    const Mat3 J = eulerRateMatrix(Vec3(0.3, theta, -1.0));
    EXPECT_TRUE(J.allFinite()) << theta;
    // |cos θ| is clamped at 1e-6, so the entries are bounded by about 1e6.
    EXPECT_LE(J.cwiseAbs().maxCoeff(), 1.0000001e6);
    // The φ̇ / ψ̇ rows keep their structure: row 1 (θ̇) is exact regardless of the clamp.
    EXPECT_NEAR(J(1, 1), std::cos(0.3), 1e-15);
    EXPECT_NEAR(J(1, 2), -std::sin(0.3), 1e-15);
  }
  // Away from the clamp it is the exact (2.11).
  const Vec3 rpy(0.4, 0.7, 2.0);
  const double t = std::tan(0.7), c = std::cos(0.7);
  Mat3 J_ref;
  J_ref << 1, std::sin(0.4) * t, std::cos(0.4) * t, 0, std::cos(0.4), -std::sin(0.4), 0,
      std::sin(0.4) / c, std::cos(0.4) / c;
  EXPECT_LT((eulerRateMatrix(rpy) - J_ref).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Kinematics, WrapAngleRange) {
  EXPECT_DOUBLE_EQ(wrapAngle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(wrapAngle(-M_PI), M_PI);
  EXPECT_NEAR(wrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(-3 * M_PI), M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(wrapAngle(0.0), 0.0);
  EXPECT_NEAR(wrapAngle(2 * M_PI + 0.1), 0.1, 1e-12);
  for (int n = 0; n < 10000; ++n) {
    const double a = uniform(-100, 100);
    const double w = wrapAngle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    const double k = (a - w) / (2 * M_PI);
    EXPECT_NEAR(k, std::round(k), 1e-9);
  }
}

TEST(Kinematics, UnwrapNearPicksNearestBranch) {
  // The DP yaw π next to an AUV yaw of −3.1 becomes π − 2π ≈ −π: a 0.04 rad error, not 6.24.
  EXPECT_NEAR(unwrapNear(M_PI, -3.1), -M_PI, 1e-12);
  EXPECT_NEAR(unwrapNear(-3.1, M_PI), 2 * M_PI - 3.1, 1e-12);
  for (int n = 0; n < 10000; ++n) {
    const double a = uniform(-20, 20), ref = uniform(-20, 20);
    const double r = unwrapNear(a, ref);
    EXPECT_LE(std::abs(r - ref), M_PI + 1e-12);
    const double k = (r - a) / (2 * M_PI);
    EXPECT_NEAR(k, std::round(k), 1e-9);
  }
}

TEST(Kinematics, PoseCompositionIsAGroup) {
  const Pose identity;
  for (int n = 0; n < 1000; ++n) {
    const Pose a = randomPose(), b = randomPose(), c = randomPose();
    expectPoseNear(compose(identity, a), a, 1e-12);
    expectPoseNear(compose(a, identity), a, 1e-12);
    expectPoseNear(compose(a, inverse(a)), identity, 1e-12);
    expectPoseNear(compose(inverse(a), a), identity, 1e-12);
    expectPoseNear(compose(compose(a, b), c), compose(a, compose(b, c)), 1e-11);
    expectPoseNear(inverse(inverse(a)), a, 1e-12);
    // (2.4) agrees with 4×4 homogeneous transforms.
    Eigen::Matrix4d Ta = Eigen::Matrix4d::Identity(), Tb = Eigen::Matrix4d::Identity();
    Ta.topLeftCorner<3, 3>() = a.R();
    Ta.topRightCorner<3, 1>() = a.p;
    Tb.topLeftCorner<3, 3>() = b.R();
    Tb.topRightCorner<3, 1>() = b.p;
    const Eigen::Matrix4d Tab = Ta * Tb;
    const Pose ab = compose(a, b);
    EXPECT_LT((ab.p - Tab.topRightCorner<3, 1>()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((ab.R() - Tab.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Kinematics, PoseCompositionExample) {
  // A frame 1 m ahead of a vehicle at (2, 0, −1) yawed by +90° sits at (2, 1, −1), yaw π/2.
  const Pose vehicle(Vec3(2, 0, -1), Vec3(0, 0, M_PI / 2));
  const Pose ahead(Vec3(1, 0, 0), Vec3::Zero());
  const Pose out = compose(vehicle, ahead);
  EXPECT_LT((out.p - Vec3(2, 1, -1)).norm(), 1e-12);
  EXPECT_NEAR(out.rpy(2), M_PI / 2, 1e-12);
  const Pose inv = inverse(vehicle);
  EXPECT_LT((inv.p - Vec3(0, 2, 1)).norm(), 1e-12);
  EXPECT_NEAR(inv.rpy(2), -M_PI / 2, 1e-12);
}

TEST(Kinematics, RotationAngleBetween) {
  for (int n = 0; n < 1000; ++n) {
    const Mat3 Ra = rotation(randomRpy(M_PI));
    const Vec3 axis = Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).normalized();
    const double angle = uniform(0.0, M_PI);
    const Mat3 Rb = Ra * Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_NEAR(rotationAngleBetween(Ra, Rb), angle, 2e-7);
  }
  // Yaw π and −π are the same attitude: zero error.
  EXPECT_NEAR(rotationAngleBetween(rotation(Vec3(0, 0, M_PI)), rotation(Vec3(0, 0, -M_PI))), 0.0,
              1e-7);
}

}  // namespace
}  // namespace auv_docking
