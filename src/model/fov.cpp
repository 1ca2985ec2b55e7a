#include "auv_docking/model/fov.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace auv_docking {

namespace {

void checkCamera(const CameraParams& camera) {
  auto fail = [](const std::string& field, const std::string& expected, double value) {
    std::ostringstream os;
    os << "camera." << field << ": " << expected << ", got " << value;
    throw std::invalid_argument(os.str());
  };
  const double alpha = camera.half_angle_horizontal, beta = camera.half_angle_vertical;
  if (!(std::isfinite(alpha) && alpha > 0.0 && alpha < M_PI / 2))
    fail("half_angle_horizontal", "must be in (0, pi/2) rad", alpha);
  if (!(std::isfinite(beta) && beta > 0.0 && beta < M_PI / 2))
    fail("half_angle_vertical", "must be in (0, pi/2) rad", beta);
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(camera.position_in_body(i)))
      fail("position_in_body[" + std::to_string(i) + "]", "must be finite", camera.position_in_body(i));
}

// (4.7): n_k = (v_k − v0) × (v_{k+1} − v0), k = 1..4 cyclic, normalised. With the vertex order of
// (4.6) (v1 top-right, v2 top-left, v3 bottom-left, v4 bottom-right as seen from the camera, body
// y left, z up) these point out of the pyramid.
std::array<Vec3, 4> lateralNormals(const Vec3& apex, const std::array<Vec3, 4>& vertices) {
  std::array<Vec3, 4> normals;
  for (int k = 0; k < 4; ++k) {
    normals[k] = (vertices[k] - apex).cross(vertices[(k + 1) % 4] - apex).normalized();
  }
  return normals;
}

// cos and sin of (a + kπ/2) for k = 0, 1, 2: the k-th derivative of an elementary rotation by a is
// the rotation by a + kπ/2 on its 2-D block, with the fixed-axis entry 0 for k ≥ 1.
struct ElementaryTrig {
  double c[3];
  double s[3];
  explicit ElementaryTrig(double a) {
    const double ca = std::cos(a), sa = std::sin(a);
    c[0] = ca;  s[0] = sa;
    c[1] = -sa; s[1] = ca;
    c[2] = -ca; s[2] = -sa;
  }
};

// Applies d^k/da^k of the elementary rotation about `Axis` (or its transpose) to v, without forming
// a matrix. The rotating pairs are (y, z) for Rx, (z, x) for Ry and (x, y) for Rz, each a standard
// 2-D rotation, which reproduces R = Rz(ψ) Ry(θ) Rx(φ) of kinematics.cpp.
template <int Axis, int K, bool Transpose>
inline Vec3 applyElementary(const ElementaryTrig& t, const Vec3& v) {
  constexpr int i1 = (Axis + 1) % 3, i2 = (Axis + 2) % 3;
  const double c = t.c[K];
  const double s = Transpose ? -t.s[K] : t.s[K];
  Vec3 out;
  out(Axis) = K == 0 ? v(Axis) : 0.0;
  out(i1) = c * v(i1) - s * v(i2);
  out(i2) = s * v(i1) + c * v(i2);
  return out;
}

}  // namespace

FovPyramidBody fovPyramidInBody(const CameraParams& camera) {
  checkCamera(camera);
  const double ta = std::tan(camera.half_angle_horizontal);
  const double tb = std::tan(camera.half_angle_vertical);
  FovPyramidBody pyramid;
  // (4.6): apex at the camera, base vertices at unit depth along body +x.
  pyramid.apex = camera.position_in_body;
  pyramid.vertices[0] = pyramid.apex + Vec3(1.0, -ta, tb);
  pyramid.vertices[1] = pyramid.apex + Vec3(1.0, ta, tb);
  pyramid.vertices[2] = pyramid.apex + Vec3(1.0, ta, -tb);
  pyramid.vertices[3] = pyramid.apex + Vec3(1.0, -ta, -tb);
  pyramid.normals = lateralNormals(pyramid.apex, pyramid.vertices);
  return pyramid;
}

FovPyramid fovPyramid(const Pose& body_in_world, const CameraParams& camera) {
  const FovPyramidBody body = fovPyramidInBody(camera);
  const Mat3 R_world_body = body_in_world.R();
  FovPyramid pyramid;
  // (4.8): v_n = p + R(Θ) v_n for the apex and every base vertex.
  pyramid.apex = body_in_world.p + R_world_body * body.apex;
  for (int k = 0; k < 4; ++k) pyramid.vertices[k] = body_in_world.p + R_world_body * body.vertices[k];
  // (4.7) on the world vertices, as the thesis orders it (equal to R n_kᵇ up to rounding).
  pyramid.normals = lateralNormals(pyramid.apex, pyramid.vertices);
  return pyramid;
}

Eigen::Vector4d fovPlaneValues(const FovPyramid& pyramid, const Vec3& p) {
  // (4.9): n_k · p ≤ n_k · v0  ⇔  n_k · (p − v0) ≤ 0.
  const Vec3 d = p - pyramid.apex;
  Eigen::Vector4d values;
  for (int k = 0; k < 4; ++k) values(k) = pyramid.normals[k].dot(d);
  return values;
}

bool insideFov(const FovPyramid& pyramid, const Vec3& p) {
  return (fovPlaneValues(pyramid, p).array() <= 0.0).all();
}

double fovMargin(const FovPyramid& pyramid, const Vec3& p) {
  return -fovPlaneValues(pyramid, p).maxCoeff();
}

double fovExcessAngle(const FovPyramid& pyramid, const Vec3& p) {
  const double range = (p - pyramid.apex).norm();
  if (!(range > 0.0)) return 0.0;
  // n_k·d = |d| sin(angle between d and plane k), the plane through the apex (normals unit).
  const double s = fovPlaneValues(pyramid, p).maxCoeff() / range;
  return s > 0.0 ? std::asin(std::min(s, 1.0)) : 0.0;
}

void fovConstraintOnObserver(const Vec3& p, const Vec3& rpy, const Vec3& q,
                             const FovPyramidBody& pyramid_body, Eigen::Vector4d* h,
                             Eigen::Matrix<double, 4, 6>* dh, const Eigen::Vector4d* mu,
                             Mat6* H) {
  // h_k(p, Θ) = n_kᵇ · (R(Θ)ᵀ (q − p) − c), (4.8)-(4.9) written in the observer's body frame.
  // R = Z Y X with Z = Rz(ψ), Y = Ry(θ), X = Rx(φ); Z_k etc. denote k-th derivatives. Everything
  // is applied to vectors: no matrices are formed and nothing is allocated.
  const ElementaryTrig tx(rpy(0)), ty(rpy(1)), tz(rpy(2));
  const std::array<Vec3, 4>& n = pyramid_body.normals;
  const Vec3& c = pyramid_body.apex;
  const Vec3 d = q - p;

  const Vec3 z0d = applyElementary<2, 0, true>(tz, d);      // Z0ᵀ d
  const Vec3 y0z0d = applyElementary<1, 0, true>(ty, z0d);  // Y0ᵀ Z0ᵀ d

  if (h) {
    const Vec3 q_cam = applyElementary<0, 0, true>(tx, y0z0d) - c;  // Rᵀ (q − p) − c
    for (int k = 0; k < 4; ++k) (*h)(k) = n[k].dot(q_cam);
  }

  Vec3 z1d;
  const bool need_z1d = dh != nullptr || (mu != nullptr && H != nullptr);
  if (need_z1d) z1d = applyElementary<2, 1, true>(tz, d);  // Z1ᵀ d

  if (dh) {
    // ∂h_k/∂p = −(R n_k)ᵀ.
    for (int k = 0; k < 4; ++k) {
      const Vec3 Rn = applyElementary<2, 0, false>(
          tz, applyElementary<1, 0, false>(ty, applyElementary<0, 0, false>(tx, n[k])));
      dh->block<1, 3>(k, 0) = -Rn.transpose();
    }
    // ∂h_k/∂Θ_a = n_k · (∂R/∂Θ_a)ᵀ d.
    const Vec3 w0 = applyElementary<0, 1, true>(tx, y0z0d);
    const Vec3 w1 = applyElementary<0, 0, true>(tx, applyElementary<1, 1, true>(ty, z0d));
    const Vec3 w2 = applyElementary<0, 0, true>(tx, applyElementary<1, 0, true>(ty, z1d));
    for (int k = 0; k < 4; ++k) {
      (*dh)(k, 3) = n[k].dot(w0);
      (*dh)(k, 4) = n[k].dot(w1);
      (*dh)(k, 5) = n[k].dot(w2);
    }
  }

  if (mu && H) {
    // Σ_k μ_k ∇²h_k: h is linear in p and in m = Σ μ_k n_k, so
    //   H_pp = 0, H_pΘa = −(∂R/∂Θ_a) m, H_ΘaΘb = dᵀ (∂²R/∂Θ_a∂Θ_b) m.
    const Vec3 m = (*mu)(0) * n[0] + (*mu)(1) * n[1] + (*mu)(2) * n[2] + (*mu)(3) * n[3];
    const Vec3 x0m = applyElementary<0, 0, false>(tx, m);
    const Vec3 x1m = applyElementary<0, 1, false>(tx, m);
    const Vec3 x2m = applyElementary<0, 2, false>(tx, m);
    const Vec3 y0x0m = applyElementary<1, 0, false>(ty, x0m);
    const Vec3 y0x1m = applyElementary<1, 0, false>(ty, x1m);
    const Vec3 y0x2m = applyElementary<1, 0, false>(ty, x2m);
    const Vec3 y1x0m = applyElementary<1, 1, false>(ty, x0m);
    const Vec3 y1x1m = applyElementary<1, 1, false>(ty, x1m);
    const Vec3 y2x0m = applyElementary<1, 2, false>(ty, x0m);
    const Vec3 z2d = applyElementary<2, 2, true>(tz, d);

    H->setZero();
    const Vec3 hp0 = -applyElementary<2, 0, false>(tz, y0x1m);  // −Z0 Y0 X1 m
    const Vec3 hp1 = -applyElementary<2, 0, false>(tz, y1x0m);  // −Z0 Y1 X0 m
    const Vec3 hp2 = -applyElementary<2, 1, false>(tz, y0x0m);  // −Z1 Y0 X0 m
    H->block<3, 1>(0, 3) = hp0;
    H->block<3, 1>(0, 4) = hp1;
    H->block<3, 1>(0, 5) = hp2;
    H->block<1, 3>(3, 0) = hp0.transpose();
    H->block<1, 3>(4, 0) = hp1.transpose();
    H->block<1, 3>(5, 0) = hp2.transpose();

    const double h00 = z0d.dot(y0x2m);  // dᵀ Z0 Y0 X2 m
    const double h01 = z0d.dot(y1x1m);  // dᵀ Z0 Y1 X1 m
    const double h02 = z1d.dot(y0x1m);  // dᵀ Z1 Y0 X1 m
    const double h11 = z0d.dot(y2x0m);  // dᵀ Z0 Y2 X0 m
    const double h12 = z1d.dot(y1x0m);  // dᵀ Z1 Y1 X0 m
    const double h22 = z2d.dot(y0x0m);  // dᵀ Z2 Y0 X0 m
    (*H)(3, 3) = h00;
    (*H)(3, 4) = (*H)(4, 3) = h01;
    (*H)(3, 5) = (*H)(5, 3) = h02;
    (*H)(4, 4) = h11;
    (*H)(4, 5) = (*H)(5, 4) = h12;
    (*H)(5, 5) = h22;
  }
}

}  // namespace auv_docking
