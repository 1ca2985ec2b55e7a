#pragma once
#include <string>

#include "auv_docking/config/yaml_reader.h"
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

/** Parse a vehicle map (keys as in config/bluerov2_heavy.yaml) under the message prefix `path`. */
VehicleConfig parseVehicleConfig(YamlMap map);
/** Load config/bluerov2_heavy.yaml (or another file of the same shape). Throws ConfigError. */
VehicleConfig loadVehicleConfig(const std::string& file);

}  // namespace auv_docking
