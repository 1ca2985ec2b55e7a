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
  /** The docking station's centre of buoyancy in its body frame [m]. The DS is this vehicle with
   *  no thrusters and its own ballast (docs/model.md#the-docking-station): everything else of its
   *  dynamics is `params`. */
  Vec3 station_r_b = Vec3::Zero();
};

/** The DS's dynamics: the vehicle's, with the station's centre of buoyancy (VehicleConfig::
 *  station_r_b). Every model of the DS (the simulator's plant, the MPC's DS predictor, the model
 *  plant) takes its parameters from here. */
inline VehicleParams stationParams(const VehicleConfig& ds) {
  VehicleParams p = ds.params;
  p.r_b = ds.station_r_b;
  return p;
}

}  // namespace auv_docking
