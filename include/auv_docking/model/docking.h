#pragma once
// Docked pose (DP) geometry (docs/model.md#docked-pose, thesis (3.1), §6.1).
#include "auv_docking/model/kinematics.h"

namespace auv_docking {

struct DockingGeometry {
  /** AUV connector pose in the AUV body frame, η_ac^auv. */
  Pose auv_connector_in_auv = Pose(Vec3(0.5, 0.2, 0.0), Vec3(0.0, 0.0, M_PI));
  /** DS connector pose in the DS body frame, η_dc^ds. */
  Pose ds_connector_in_ds = Pose(Vec3(0.5, -0.2, 0.0), Vec3(0.0, 0.0, M_PI));
  /** AUV connector relative to the DS connector when docked, η_ac^dc (coincident, π in yaw). */
  Pose auv_connector_in_ds_connector = Pose(Vec3::Zero(), Vec3(0.0, 0.0, M_PI));
  /** Per-axis connector distance below which the AUV counts as docked (thesis §6.1) [m]. */
  double dock_tolerance = 0.04;

  /** η_dp^ds = η_dc^ds ⊗ η_ac^dc ⊗ (η_ac^auv)⁻¹; (1, 0, 0, 0, 0, π) for the defaults. */
  Pose dockedPoseInDs() const;
};

/** A vehicle's world pose from its 12-state. */
Pose poseOf(const Vec12& x);

/** DP state (pose in world, velocities in the DP frame) from the DS 12-state
 *  (docs/decisions.md#docked-pose): p_dp = p_ds + R_ds p_dp^ds, R_dp = R_ds R_dp^ds,
 *  ω_dp = (R_dp^ds)ᵀ ω_ds, v_dp = (R_dp^ds)ᵀ (v_ds + ω_ds × p_dp^ds). Euler angles of the result
 *  are in (−π, π]. */
Vec12 dockedPoseState(const Vec12& x_ds, const Pose& dp_in_ds);

/** World position of a connector (or any body-fixed point) of a vehicle at state x. */
Vec3 bodyPointInWorld(const Vec12& x, const Vec3& point_in_body);

/** Per-axis |Δ| between the AUV and DS connectors in the world frame. */
Vec3 connectorError(const Vec12& x_auv, const Vec12& x_ds, const DockingGeometry& geometry);

/** Docked per thesis §6.1: every component of connectorError below dock_tolerance. */
bool isDocked(const Vec12& x_auv, const Vec12& x_ds, const DockingGeometry& geometry);

/** Shift every Euler angle of each reference by 2πk to be nearest the previous one, starting from
 *  the AUV's current attitude, so that an attitude error never shows a 2π jump
 *  (docs/model.md#docked-pose). The references are columns (12 × N) of states; only rows 3..5
 *  change. */
void unwrapReferenceAngles(const Vec3& rpy_now, Eigen::Ref<Eigen::MatrixXd> references);

}  // namespace auv_docking
