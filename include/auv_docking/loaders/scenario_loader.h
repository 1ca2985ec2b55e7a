#pragma once
// The strict loader of scenario files (config/scenarios/*.yaml, docs/scenarios.md; the structs are
// mpc/scenario.h) and of a run's MPC settings: config/mpc.yaml with a scenario's overrides.
#include <string>

#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/model/disturbance.h"
#include "auv_docking/mpc/mpc_settings.h"
#include "auv_docking/mpc/scenario.h"

namespace auv_docking {

/** Parse the map below a scenario file's top-level `scenario:` key. Throws ConfigError. */
ScenarioConfig parseScenario(YamlMap map);
/** Load a scenario file (root key `scenario`). Throws ConfigError naming the file, key and value. */
ScenarioConfig loadScenario(const std::string& file);

/** Parse a `disturbance:` map: `type` (none | vertical | lateral | current | wave) is required,
 *  every other key is optional with the DisturbanceSettings default (thesis chapter 6 values). */
DisturbanceSettings parseDisturbanceSettings(YamlMap map);

/** Parse a `plant:` map (keys added_mass_factor, damping_factor, inertia_factor; absent ones are
 *  1, unknown ones and values that are not finite and > 0 throw, naming the key and value). */
PlantMismatch parsePlantMismatch(YamlMap map);

/** Parse an `mpc:` override map (keys of MpcOverrides; unknown keys throw). */
MpcOverrides parseMpcOverrides(YamlMap map);

/** config/mpc.yaml, then the scenario's overrides (if a scenario file is given); a scenario
 *  without physical_docking also sets approach_corridor.insertion_depth to 0 (no seat). */
MpcSettings loadRunMpcSettings(const std::string& mpc_file, const std::string& scenario_file);

}  // namespace auv_docking
