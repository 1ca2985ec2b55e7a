#include "auv_docking/sim/vehicle_frames.h"

namespace auv_docking {

VehicleFrames vehicleFrames(const Vec12& x, const Pose& connector_in_body, const CameraParams& camera) {
  VehicleFrames frames;
  frames.body = poseOf(x);
  frames.connector = compose(frames.body, connector_in_body);  // (2.4)
  frames.camera = Pose(bodyPointInWorld(x, camera.position_in_body), frames.body.rpy);
  return frames;
}

VehicleFrames auvFrames(const Vec12& x_auv, const DockingGeometry& docking, const CameraParams& camera) {
  return vehicleFrames(x_auv, docking.auv_connector_in_auv, camera);
}

VehicleFrames dsFrames(const Vec12& x_ds, const DockingGeometry& docking, const CameraParams& camera) {
  return vehicleFrames(x_ds, docking.ds_connector_in_ds, camera);
}

}  // namespace auv_docking
