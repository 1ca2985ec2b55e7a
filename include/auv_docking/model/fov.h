#pragma once
// Camera field-of-view pyramids and the co-visibility constraints (SPEC §5, thesis (4.6)-(4.9)).
#include <array>

#include "auv_docking/model/kinematics.h"

namespace auv_docking {

struct CameraParams {
  /** Camera (pyramid apex) in the body frame [m]; it looks along body +x. */
  Vec3 position_in_body = Vec3(0.25, 0.0, 0.0);
  /** Horizontal half aperture α [rad] (IMX322: 80° full). */
  double half_angle_horizontal = 40.0 * M_PI / 180.0;
  /** Vertical half aperture β [rad] (IMX322: 64° full). */
  double half_angle_vertical = 32.0 * M_PI / 180.0;
};

/** The pyramid in the body frame: apex v0 and base vertices v1..v4 at unit depth (4.6), and the
 *  four lateral-plane normals (4.7), normalised to unit length, pointing outward. */
struct FovPyramidBody {
  Vec3 apex;
  std::array<Vec3, 4> vertices;
  std::array<Vec3, 4> normals;
};
FovPyramidBody fovPyramidInBody(const CameraParams& camera);

/** The pyramid moved to the world frame (4.8) for a vehicle at `body_in_world`. */
struct FovPyramid {
  Vec3 apex;
  std::array<Vec3, 4> vertices;  ///< base vertices at unit depth along the optical axis
  std::array<Vec3, 4> normals;   ///< unit, outward
};
FovPyramid fovPyramid(const Pose& body_in_world, const CameraParams& camera);

/** (4.9): n_k · (p − v0) for k = 1..4; the point is inside when all four are ≤ 0. Since the
 *  normals are unit, each value is the signed distance to plane k [m]. */
Eigen::Vector4d fovPlaneValues(const FovPyramid& pyramid, const Vec3& p);
/** True when p lies inside (or on) all four half spaces. */
bool insideFov(const FovPyramid& pyramid, const Vec3& p);
/** Signed margin: min_k −n_k·(p − v0) [m]; > 0 strictly inside, < 0 outside. */
double fovMargin(const FovPyramid& pyramid, const Vec3& p);
/** How far outside the pyramid p lies, as an angle [rad]: the largest angle between the line of
 *  sight d = p − v0 and a lateral plane it is outside of, max_k asin(n_k·d / |d|) (n_k unit,
 *  outward), and 0 when p is inside (or at the apex). Beside the pyramid, outside one plane only,
 *  it is the angle the line of sight must turn to re-enter the FOV (e.g. the azimuth beyond α);
 *  outside two planes (past a corner) it is a lower bound of that angle. It never exceeds 90°,
 *  which it reaches for a point straight behind a lateral plane. */
double fovExcessAngle(const FovPyramid& pyramid, const Vec3& p);

/** The AUV-FOV constraint as a function of the observing vehicle's (p, Θ), with the observed point
 *  q fixed: h_k = n_kᵇ · (R(Θ)ᵀ (q − p) − c), c the camera position in the body frame. Fills the
 *  four values h, the 4×6 Jacobian w.r.t. (p, Θ) and, if mu is given, the contracted Hessian
 *  H = Σ_k μ_k ∇²h_k (6×6, symmetric) w.r.t. (p, Θ). Pointers may be null. */
void fovConstraintOnObserver(const Vec3& p, const Vec3& rpy, const Vec3& q,
                             const FovPyramidBody& pyramid_body, Eigen::Vector4d* h,
                             Eigen::Matrix<double, 4, 6>* dh, const Eigen::Vector4d* mu,
                             Mat6* H);

}  // namespace auv_docking
