#pragma once
// World poses of the frames a vehicle carries (body, docking connector, camera), for the ROS node
// (TF, markers) and the in-process campaigns. Built on model/docking.h and model/fov.h. ROS-free.
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"

namespace auv_docking {

struct VehicleFrames {
  /** Body frame in the world, η = (p, Θ). */
  Pose body;
  /** Docking connector frame in the world (η_ac or η_dc composed with the body pose, (2.4)). */
  Pose connector;
  /** Camera frame in the world: at the camera position, axes parallel to the body (looks along
   *  its +x, docs/model.md#co-visibility). */
  Pose camera;
};

/** Frames of a vehicle at 12-state x, with its connector pose and camera in the body frame. */
VehicleFrames vehicleFrames(const Vec12& x, const Pose& connector_in_body, const CameraParams& camera);

/** AUV frames (connector η_ac^auv from the docking geometry). */
VehicleFrames auvFrames(const Vec12& x_auv, const DockingGeometry& docking, const CameraParams& camera);
/** DS frames (connector η_dc^ds from the docking geometry). */
VehicleFrames dsFrames(const Vec12& x_ds, const DockingGeometry& docking, const CameraParams& camera);

}  // namespace auv_docking
