#pragma once
// The vehicle as the controller and the simulator see it: dynamics, camera, docking geometry and
// collision shapes. Filled from the vehicle file (config/bluerov2_heavy.yaml) by
// loadVehicleConfig (config/vehicle_config.h); the model library itself reads no files.
#include "auv_docking/model/collision_geometry.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/vehicle_params.h"

namespace auv_docking {

/** Everything in config/bluerov2_heavy.yaml. */
struct VehicleConfig {
  VehicleParams params;
  CameraParams camera;
  DockingGeometry docking;
  /** Collision shapes, contact and latch of physical docking. */
  CollisionConfig collision;
};

}  // namespace auv_docking
