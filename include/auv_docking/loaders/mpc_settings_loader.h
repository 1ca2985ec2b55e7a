#pragma once
// The strict loader of the NMPC settings (config/mpc.yaml; the settings are mpc/mpc_settings.h).
#include <string>

#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {

/** Parse an mpc map (keys as in config/mpc.yaml, below its top-level `mpc:`). Every key is
 *  required; unknown keys and bad values throw ConfigError naming the key and the value. */
MpcSettings parseMpcSettings(YamlMap map);
/** Load config/mpc.yaml (or another file of the same shape, root key `mpc`). Throws ConfigError. */
MpcSettings loadMpcSettings(const std::string& file);

}  // namespace auv_docking
