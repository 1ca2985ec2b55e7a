#include "auv_docking/model/docking.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace auv_docking {

Pose DockingGeometry::dockedPoseInDs() const {
  // η_dp^ds = η_dc^ds ⊗ η_ac^dc ⊗ (η_ac^auv)⁻¹ (thesis (3.1) / (6.1), docs/model.md#docked-pose):
  // the AUV body frame expressed in the DS frame when the two connectors coincide.
  const Pose auv_connector_in_ds = compose(ds_connector_in_ds, auv_connector_in_ds_connector);
  return compose(auv_connector_in_ds, inverse(auv_connector_in_auv));
}

Pose poseOf(const Vec12& x) {
  return Pose(x.segment<3>(idx::kPos), x.segment<3>(idx::kAtt));
}

Vec12 dockedPoseState(const Vec12& x_ds, const Pose& dp_in_ds) {
  const Mat3 R_world_ds = rotation(x_ds.segment<3>(idx::kAtt));
  const Mat3 R_ds_dp = dp_in_ds.R();
  const Vec3& p_dp_in_ds = dp_in_ds.p;
  const Vec3 v_ds = x_ds.segment<3>(idx::kLin);
  const Vec3 w_ds = x_ds.segment<3>(idx::kAng);

  Vec12 x_dp;
  // (3.1), position and attitude: p_dp = p_ds + R_ds p_dp^ds, R_dp = R_ds R_dp^ds.
  x_dp.segment<3>(idx::kPos) = x_ds.segment<3>(idx::kPos) + R_world_ds * p_dp_in_ds;
  x_dp.segment<3>(idx::kAtt) = eulerFromRotation(R_world_ds * R_ds_dp);
  // (3.1), velocities as corrected by the decision in docs/decisions.md#docked-pose, both in the DP
  // frame: the DP is a point rigidly attached to the DS, so its velocity is v_ds + ω_ds × p_dp^ds
  // (DS frame), rotated into the DP frame; the angular velocity is the DS's, rotated into the DP
  // frame.
  x_dp.segment<3>(idx::kLin) = R_ds_dp.transpose() * (v_ds + w_ds.cross(p_dp_in_ds));
  x_dp.segment<3>(idx::kAng) = R_ds_dp.transpose() * w_ds;
  return x_dp;
}

Vec3 bodyPointInWorld(const Vec12& x, const Vec3& point_in_body) {
  return x.segment<3>(idx::kPos) + rotation(x.segment<3>(idx::kAtt)) * point_in_body;
}

Vec3 connectorError(const Vec12& x_auv, const Vec12& x_ds, const DockingGeometry& geometry) {
  const Vec3 p_ac_world = bodyPointInWorld(x_auv, geometry.auv_connector_in_auv.p);
  const Vec3 p_dc_world = bodyPointInWorld(x_ds, geometry.ds_connector_in_ds.p);
  return (p_ac_world - p_dc_world).cwiseAbs();
}

bool isDocked(const Vec12& x_auv, const Vec12& x_ds, const DockingGeometry& geometry) {
  // Thesis §6.1: the connectors are closer than 4 cm on each of x, y and z.
  const Vec3 e = connectorError(x_auv, x_ds, geometry);
  return (e.array() < geometry.dock_tolerance).all();
}

void unwrapReferenceAngles(const Vec3& rpy_now, Eigen::Ref<Eigen::MatrixXd> references) {
  if (references.rows() != kNx) {
    throw std::invalid_argument("unwrapReferenceAngles: references must have " +
                                std::to_string(kNx) + " rows (one 12-state per column), got " +
                                std::to_string(references.rows()));
  }
  // docs/decisions.md#docked-pose / docs/ocp.md: r_1's angles nearest x0's, each r_{i+1}'s nearest
  // r_i's.
  Vec3 previous = rpy_now;
  for (Eigen::Index i = 0; i < references.cols(); ++i) {
    for (int a = 0; a < 3; ++a) {
      double& angle = references(idx::kAtt + a, i);
      angle = unwrapNear(angle, previous(a));
      previous(a) = angle;
    }
  }
}

}  // namespace auv_docking
