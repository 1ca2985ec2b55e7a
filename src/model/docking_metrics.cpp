#include "auv_docking/model/docking_metrics.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace auv_docking {

Vec3 bodyPointVelocityInWorld(const Vec12& x, const Vec3& point_in_body) {
  const Vec3 v = x.segment<3>(idx::kLin);
  const Vec3 w = x.segment<3>(idx::kAng);
  return rotation(x.segment<3>(idx::kAtt)) * (v + w.cross(point_in_body));
}

DockingMetrics dockingMetrics(const Vec12& x_auv, const Vec12& x_ds, const DockingGeometry& g) {
  DockingMetrics m;
  m.connector_error = connectorError(x_auv, x_ds, g);
  m.docked = isDocked(x_auv, x_ds, g);
  const Vec3 p_ac = bodyPointInWorld(x_auv, g.auv_connector_in_auv.p);
  const Vec3 p_dc = bodyPointInWorld(x_ds, g.ds_connector_in_ds.p);
  m.connector_distance = (p_ac - p_dc).norm();
  // Attitude error against the docked pose: R_dp = R_ds R_dp^ds (3.1).
  const Mat3 R_world_dp = rotation(x_ds.segment<3>(idx::kAtt)) * g.dockedPoseInDs().R();
  m.attitude_error = rotationAngleBetween(rotation(x_auv.segment<3>(idx::kAtt)), R_world_dp);
  m.relative_speed = (bodyPointVelocityInWorld(x_auv, g.auv_connector_in_auv.p) -
                      bodyPointVelocityInWorld(x_ds, g.ds_connector_in_ds.p))
                         .norm();
  return m;
}

CoVisibility coVisibility(const Vec12& x_auv, const Vec12& x_ds, const CameraParams& auv_camera,
                          const CameraParams& ds_camera) {
  const FovPyramid auv_pyramid = fovPyramid(poseOf(x_auv), auv_camera);
  const FovPyramid ds_pyramid = fovPyramid(poseOf(x_ds), ds_camera);
  const Vec3 p_auv = x_auv.segment<3>(idx::kPos), p_ds = x_ds.segment<3>(idx::kPos);
  CoVisibility c;
  c.auv_camera_sees_ds = insideFov(auv_pyramid, p_ds);
  c.ds_camera_sees_auv = insideFov(ds_pyramid, p_auv);
  c.excess_auv_camera = fovExcessAngle(auv_pyramid, p_ds);
  c.excess_ds_camera = fovExcessAngle(ds_pyramid, p_auv);
  c.margin_auv_camera = fovMargin(auv_pyramid, p_ds);
  c.margin_ds_camera = fovMargin(ds_pyramid, p_auv);
  return c;
}

DockingMetricsTracker::DockingMetricsTracker(const DockingGeometry& geometry,
                                             const CameraParams& auv_camera,
                                             const CameraParams& ds_camera, double settle_window)
    : geometry_(geometry), auv_camera_(auv_camera), ds_camera_(ds_camera) {
  if (!(std::isfinite(settle_window) && settle_window >= 0.0)) {
    std::ostringstream os;
    os << "settle_window: must be a finite time >= 0 [s], got " << settle_window;
    throw std::invalid_argument(os.str());
  }
  fovPyramidInBody(auv_camera);  // throws for a bad camera, naming the field
  fovPyramidInBody(ds_camera);
  m_.settle_window = settle_window;
}

DockingMetrics DockingMetricsTracker::add(double t, const Vec12& x_auv, const Vec12& x_ds) {
  const DockingMetrics now = dockingMetrics(x_auv, x_ds, geometry_);
  if (now.docked && !m_.docked) {
    m_.docked = true;
    m_.docking_time = t;
    m_.at_docking = now;
    m_.settle_max_connector_distance = 0.0;
  }
  if (!m_.docked) {
    const CoVisibility c = coVisibility(x_auv, x_ds, auv_camera_, ds_camera_);
    ++m_.pre_docking_samples;
    if (!c.auv_camera_sees_ds) ++m_.fov_exit_samples_auv_camera;
    if (!c.ds_camera_sees_auv) ++m_.fov_exit_samples_ds_camera;
    if (!c.auv_camera_sees_ds || !c.ds_camera_sees_auv) ++m_.fov_exit_samples_either;
    const double n = static_cast<double>(m_.pre_docking_samples);
    m_.fov_exit_share_auv_camera = m_.fov_exit_samples_auv_camera / n;
    m_.fov_exit_share_ds_camera = m_.fov_exit_samples_ds_camera / n;
    m_.fov_worst_excess_auv_camera = std::max(m_.fov_worst_excess_auv_camera, c.excess_auv_camera);
    m_.fov_worst_excess_ds_camera = std::max(m_.fov_worst_excess_ds_camera, c.excess_ds_camera);
    m_.fov_worst_distance_outside = std::max(
        {m_.fov_worst_distance_outside, -c.margin_auv_camera, -c.margin_ds_camera});
    m_.peak_roll = std::max(m_.peak_roll, std::abs(wrapAngle(x_auv(idx::kAtt))));
    m_.peak_pitch = std::max(m_.peak_pitch, std::abs(wrapAngle(x_auv(idx::kAtt + 1))));
    return now;
  }
  const double window_end = m_.docking_time + m_.settle_window;
  if (t <= window_end + 1e-9) {
    ++m_.settle_samples;
    sq_position_ += now.connector_distance * now.connector_distance;
    sq_attitude_ += now.attitude_error * now.attitude_error;
    if (now.docked) ++settle_docked_;
    const double n = static_cast<double>(m_.settle_samples);
    m_.settle_position_rms = std::sqrt(sq_position_ / n);
    m_.settle_attitude_rms = std::sqrt(sq_attitude_ / n);
    m_.settle_docked_fraction = settle_docked_ / n;
    m_.settle_max_connector_distance =
        std::max(m_.settle_max_connector_distance, now.connector_distance);
  }
  if (t >= window_end - 1e-9) settled_ = true;
  return now;
}

}  // namespace auv_docking
