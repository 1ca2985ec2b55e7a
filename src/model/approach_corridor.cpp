#include "auv_docking/model/approach_corridor.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace auv_docking {

ApproachCorridor makeApproachCorridor(const ApproachCorridorSettings& settings,
                                      const DockingGeometry& docking,
                                      const ReceptacleGeometry& receptacle, double probe_radius) {
  const double r_m = receptacle.mouth_radius - probe_radius - settings.margin;
  if (!(std::isfinite(r_m) && r_m > 0.0)) {
    std::ostringstream os;
    os << "approach_corridor.margin: must be below mouth_radius - probe_radius = "
       << receptacle.mouth_radius - probe_radius << " m, got " << settings.margin;
    throw std::invalid_argument(os.str());
  }
  // Both throats are checked, so that a bad camera_throat_radius fails with either source.
  const std::pair<const char*, double> throats[] = {
      {"throat_radius", settings.throat_radius},
      {"camera_throat_radius", settings.camera_throat_radius}};
  for (const auto& [key, value] : throats) {
    if (!(std::isfinite(value) && value > 0.0 && value < r_m)) {
      std::ostringstream os;
      os << "approach_corridor." << key << ": must be in (0, " << r_m
         << ") m (the corridor's radius at the funnel's mouth), got " << value;
      throw std::invalid_argument(os.str());
    }
  }
  const double r_t = settings.throat_radius;
  if (!(std::isfinite(settings.throat_speed) && settings.throat_speed > 0.0)) {
    std::ostringstream os;
    os << "approach_corridor.throat_speed: must be finite and > 0, got " << settings.throat_speed;
    throw std::invalid_argument(os.str());
  }
  if (!(std::isfinite(settings.speed_gain) && settings.speed_gain >= 0.0)) {
    std::ostringstream os;
    os << "approach_corridor.speed_gain: must be finite and >= 0, got " << settings.speed_gain;
    throw std::invalid_argument(os.str());
  }
  ApproachCorridor c;
  c.throat_speed = settings.throat_speed;
  c.speed_gain = settings.speed_gain;
  c.throat_in_ds = docking.ds_connector_in_ds.p;
  c.throat_radius = r_t;
  c.curvature = (r_m - r_t) / (receptacle.length * receptacle.length);
  return c;
}

Vec3 corridorOffset(const ApproachCorridor& corridor, const Pose& ds_in_world,
                    const Vec3& point_in_world) {
  const Mat3 A = ds_in_world.R();
  return A.transpose() * (point_in_world - ds_in_world.p) - corridor.throat_in_ds;
}

void corridorConstraintOnBodyPoint(const ApproachCorridor& corridor, const Vec3& throat_world,
                                   const Mat3& ds_rotation, const Vec3& p, const Vec3& rpy,
                                   const Vec3& point_in_body, double* g,
                                   Eigen::Matrix<double, 1, 6>* dg, const double* mu, Mat6* H) {
  // d = Aᵀ (p + R(Θ) r − o); g(d) = √(d_y² + d_z² + δ²) − δ − (r_t + b d_x²).
  const Mat3& A = ds_rotation;
  const Vec3 d = A.transpose() * (p + rotation(rpy) * point_in_body - throat_world);
  const double delta = corridor.smoothing, b = corridor.curvature;
  const double rho = std::sqrt(d(1) * d(1) + d(2) * d(2) + delta * delta);
  if (g) *g = rho - delta - corridor.radius(d(0));
  if (!dg && !(mu && H)) return;

  // ∇_d g and the Jacobian of d w.r.t. (p, Θ): J = Aᵀ [I | ∂R/∂Θ_a r].
  const Vec3 grad_d(-2.0 * b * d(0), d(1) / rho, d(2) / rho);
  Mat3 dR[3];
  rotationDerivatives(rpy, dR);
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>() = A.transpose();
  for (int a = 0; a < 3; ++a) J.col(3 + a) = A.transpose() * (dR[a] * point_in_body);
  if (dg) *dg = grad_d.transpose() * J;

  if (mu && H) {
    // μ (Jᵀ ∇²_d g J + Σ_j (∇_d g)_j ∇² d_j); d is linear in p, so only the Θ–Θ block of the
    // second term is nonzero: ∂²d/∂Θ_a∂Θ_b = Aᵀ (∂²R/∂Θ_a∂Θ_b) r.
    Mat3 Hd = Mat3::Zero();
    Hd(0, 0) = -2.0 * b;
    const double r3 = rho * rho * rho;
    Hd(1, 1) = 1.0 / rho - d(1) * d(1) / r3;
    Hd(2, 2) = 1.0 / rho - d(2) * d(2) / r3;
    Hd(1, 2) = Hd(2, 1) = -d(1) * d(2) / r3;
    Mat6 Hm = J.transpose() * Hd * J;
    Mat3 d2R[3][3];
    rotationSecondDerivatives(rpy, d2R);
    const Vec3 m = A * grad_d;  // (∇_d g)ᵀ Aᵀ = (A ∇_d g)ᵀ
    for (int a = 0; a < 3; ++a) {
      for (int c = 0; c <= a; ++c) {
        const double v = m.dot(d2R[a][c] * point_in_body);
        Hm(3 + a, 3 + c) += v;
        if (c != a) Hm(3 + c, 3 + a) += v;
      }
    }
    *H = (*mu) * Hm;
  }
}

void closingSpeedConstraintOnBodyPoint(const ApproachCorridor& corridor, const Vec3& throat_world,
                                       const Vec3& throat_velocity_world, const Mat3& ds_rotation,
                                       const Vec12& x, const Vec3& point_in_body, double* g,
                                       Eigen::Matrix<double, 1, 12>* dg, const double* mu,
                                       Mat12* H) {
  // a = A e_x, the funnel axis in the world; w = v + ω × r, the point's body-frame velocity;
  // g = −aᵀ R w + aᵀ v_o − v_t − k aᵀ (p + R r − o).
  const Vec3 a = ds_rotation.col(0);
  const Vec3 rpy = x.segment<3>(idx::kAtt);
  const Vec3 v = x.segment<3>(idx::kLin), w_ang = x.segment<3>(idx::kAng);
  const Vec3& r = point_in_body;
  const double k = corridor.speed_gain;
  const Mat3 R = rotation(rpy);
  const Vec3 w = v + w_ang.cross(r);
  if (g) {
    const double d_x = a.dot(x.segment<3>(idx::kPos) + R * r - throat_world);
    *g = -a.dot(R * w) + a.dot(throat_velocity_world) - corridor.throat_speed - k * d_x;
  }
  if (!dg && !(mu && H)) return;
  Mat3 dR[3];
  rotationDerivatives(rpy, dR);
  Mat3 r_cross;  // [r]×, so that ω × r = −[r]× ω
  r_cross << 0.0, -r(2), r(1), r(2), 0.0, -r(0), -r(1), r(0), 0.0;
  const Vec3 wk = w + k * r;
  if (dg) {
    dg->setZero();
    dg->segment<3>(idx::kPos) = -k * a.transpose();
    for (int i = 0; i < 3; ++i) (*dg)(idx::kAtt + i) = -a.dot(dR[i] * wk);
    dg->segment<3>(idx::kLin) = -(R.transpose() * a).transpose();
    dg->segment<3>(idx::kAng) = (a.transpose() * R) * r_cross;
  }
  if (mu && H) {
    Mat3 d2R[3][3];
    rotationSecondDerivatives(rpy, d2R);
    H->setZero();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j <= i; ++j) {
        const double val = -(*mu) * a.dot(d2R[i][j] * wk);
        (*H)(idx::kAtt + i, idx::kAtt + j) = val;
        (*H)(idx::kAtt + j, idx::kAtt + i) = val;
      }
      const Eigen::RowVector3d hv = -(*mu) * (a.transpose() * dR[i]);
      const Eigen::RowVector3d hw = (*mu) * (a.transpose() * dR[i]) * r_cross;
      H->block<1, 3>(idx::kAtt + i, idx::kLin) = hv;
      H->block<3, 1>(idx::kLin, idx::kAtt + i) = hv.transpose();
      H->block<1, 3>(idx::kAtt + i, idx::kAng) = hw;
      H->block<3, 1>(idx::kAng, idx::kAtt + i) = hw.transpose();
    }
  }
}

}  // namespace auv_docking
