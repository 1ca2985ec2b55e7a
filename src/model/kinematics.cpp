#include "auv_docking/model/kinematics.h"

#include <algorithm>
#include <cmath>

namespace auv_docking {

Mat3 rotation(const Vec3& rpy) {
  const double cf = std::cos(rpy(0)), sf = std::sin(rpy(0));
  const double ct = std::cos(rpy(1)), st = std::sin(rpy(1));
  const double cp = std::cos(rpy(2)), sp = std::sin(rpy(2));
  Mat3 R;
  // R = Rz(ψ) Ry(θ) Rx(φ), body → world (Fossen 2011, eq. 2.18).
  R << cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st,  //
      sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf,   //
      -st, ct * sf, ct * cf;
  return R;
}

namespace {
Mat3 rotX(double a) {
  Mat3 m;
  m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return m;
}
Mat3 rotY(double a) {
  Mat3 m;
  m << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return m;
}
Mat3 rotZ(double a) {
  Mat3 m;
  m << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}
// k-th derivative of an elementary rotation: d^k/da^k R(a) = R(a + kπ/2) restricted to the
// rotating 2×2 block (the fixed axis entry becomes 0 for k ≥ 1).
Mat3 dRot(int axis, double a, int k) {
  Mat3 m = axis == 0 ? rotX(a + k * M_PI / 2) : axis == 1 ? rotY(a + k * M_PI / 2) : rotZ(a + k * M_PI / 2);
  if (k > 0) m(axis, axis) = 0.0;
  return m;
}
}  // namespace

void rotationDerivatives(const Vec3& rpy, Mat3 dR[3]) {
  const Mat3 Rx = rotX(rpy(0)), Ry = rotY(rpy(1)), Rz = rotZ(rpy(2));
  dR[0] = Rz * Ry * dRot(0, rpy(0), 1);
  dR[1] = Rz * dRot(1, rpy(1), 1) * Rx;
  dR[2] = dRot(2, rpy(2), 1) * Ry * Rx;
}

void rotationSecondDerivatives(const Vec3& rpy, Mat3 d2R[3][3]) {
  Mat3 E[3][3];  // E[axis][order]
  for (int a = 0; a < 3; ++a)
    for (int k = 0; k < 3; ++k) E[a][k] = dRot(a, rpy(a), k);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      int order[3] = {0, 0, 0};
      order[a] += 1;
      order[b] += 1;
      d2R[a][b] = E[2][order[2]] * E[1][order[1]] * E[0][order[0]];
    }
  }
}

Vec3 eulerFromRotation(const Mat3& R) {
  // θ from atan2, not asin(−R20): asin loses half the digits near ±π/2.
  const double ct = std::hypot(R(0, 0), R(1, 0));
  const double theta = std::atan2(-R(2, 0), ct);
  double phi, psi;
  if (ct > 1e-9) {
    // The atan2 arguments carry absolute rounding errors ~1e-16, so φ, ψ are off by ~1e-16/cos θ,
    // but R(Θ) is off by only ~1e-16: the round trip is exact to rounding down to cos θ = 1e-9.
    phi = std::atan2(R(2, 1), R(2, 2));
    psi = std::atan2(R(1, 0), R(0, 0));
  } else {
    // Gimbal lock: only φ ∓ ψ is defined; put it all in ψ (error O(cos θ) ≤ 1e-9).
    phi = 0.0;
    psi = std::atan2(-R(0, 1), R(1, 1));
  }
  return Vec3(wrapAngle(phi), theta, wrapAngle(psi));
}

Mat3 eulerRateMatrix(const Vec3& rpy) {
  const double cf = std::cos(rpy(0)), sf = std::sin(rpy(0));
  double ct = std::cos(rpy(1));
  const double st = std::sin(rpy(1));
  if (std::abs(ct) < 1e-6) ct = std::copysign(1e-6, ct == 0.0 ? 1.0 : ct);
  const double tt = st / ct;
  Mat3 J;
  // (2.11), Fossen 2011 eq. 2.28.
  J << 1.0, sf * tt, cf * tt,  //
      0.0, cf, -sf,            //
      0.0, sf / ct, cf / ct;
  return J;
}

double wrapAngle(double a) {
  if (!std::isfinite(a)) return a;
  double w = std::remainder(a, 2.0 * M_PI);  // in [−π, π]
  if (w <= -M_PI) w += 2.0 * M_PI;
  return w;
}

double unwrapNear(double a, double ref) { return ref + wrapAngle(a - ref); }

Vec6 Pose::toVec6() const {
  Vec6 v;
  v << p, rpy;
  return v;
}

Pose compose(const Pose& a_b, const Pose& b_c) {
  const Mat3 R_ab = a_b.R();
  return Pose(a_b.p + R_ab * b_c.p, eulerFromRotation(R_ab * b_c.R()));
}

Pose inverse(const Pose& a_b) {
  const Mat3 Rt = a_b.R().transpose();
  return Pose(-Rt * a_b.p, eulerFromRotation(Rt));
}

double rotationAngleBetween(const Mat3& Ra, const Mat3& Rb) {
  const double c = std::clamp(0.5 * ((Ra.transpose() * Rb).trace() - 1.0), -1.0, 1.0);
  return std::acos(c);
}

}  // namespace auv_docking
