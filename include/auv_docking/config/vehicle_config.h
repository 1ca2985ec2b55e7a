#pragma once
// Reading the vehicle file (config/bluerov2_heavy.yaml) into VehicleConfig (model/vehicle_config.h).
#include <string>

#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/model/vehicle_config.h"

namespace auv_docking {

/** Parse a vehicle map (keys as in config/bluerov2_heavy.yaml) under the message prefix `path`. */
VehicleConfig parseVehicleConfig(YamlMap map);
/** Load config/bluerov2_heavy.yaml (or another file of the same shape). Throws ConfigError. */
VehicleConfig loadVehicleConfig(const std::string& file);

}  // namespace auv_docking
