#include "auv_docking/loaders/scenario_loader.h"

#include <cmath>
#include <limits>

#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/** A vehicle's initial state: `position` (world) [m], `rpy` [rad], `linear_velocity` and
 *  `angular_velocity` (body) [m/s, rad/s]. All four keys are required (docs/scenarios.md: every
 *  value is a parameter of the scenario file). */
Vec12 parseVehicleState(YamlMap map) {
  const Vec3 p = map.getVector("position", 3, -1e4, 1e4);
  const Vec3 rpy = map.getVector("rpy", 3, -2.0 * M_PI, 2.0 * M_PI);
  const Vec3 v = map.getVector("linear_velocity", 3, -10.0, 10.0);
  const Vec3 w = map.getVector("angular_velocity", 3, -10.0, 10.0);
  map.finish();
  if (std::abs(rpy(1)) >= M_PI / 2 - 1e-3) {
    map.fail("rpy", "pitch must be within (-pi/2, pi/2) (ZYX Euler singularity), got " +
                        formatNumber(rpy(1)));
  }
  return makeState(p, rpy, v, w);
}

RunSettings parseRunSettings(YamlMap map) {
  RunSettings run;
  run.timeout = map.getDouble("timeout", 0.1, 3600.0);
  run.settle_time = map.getDouble("settle_time", 0.0, 600.0);
  map.finish();
  return run;
}

}  // namespace

DisturbanceSettings parseDisturbanceSettings(YamlMap map) {
  DisturbanceSettings d;
  const std::string type =
      map.getChoice("type", {"none", "vertical", "lateral", "current", "wave"});
  d.type = disturbanceFromString(type);
  // Each profile's parameters are required for that profile and rejected for the others (a key
  // of another profile is a mistake, not something to ignore): no silent defaults.
  switch (d.type) {
    case DisturbanceType::kNone:
      break;
    case DisturbanceType::kVerticalOscillation:
      // Thesis ch. 6: 5 N down until the DS descended 2 m, then 5 N up until it rose 2 m, repeated.
      d.vertical_force = map.getDouble("vertical_force", 0.0, 1000.0);
      d.vertical_travel = map.getDouble("vertical_travel", 1e-3, 1000.0);
      break;
    case DisturbanceType::kLateralRotation:
      // Thesis ch. 6: Fx = −1 N, Fy = 4 N, Mz = 1 N·m for 1.5 s.
      d.lateral_wrench = map.getVector("lateral_wrench", 6, -1e3, 1e3);
      d.lateral_duration = map.getDouble("lateral_duration", 0.0, 3600.0);
      break;
    case DisturbanceType::kCurrent:
      d.current_mean = map.getVector("current_mean", 3, -5.0, 5.0);
      d.current_time_constant = map.getDouble("current_time_constant", 1e-3, 1e6);
      d.current_sigma = map.getDouble("current_sigma", 0.0, 5.0);
      d.seed = static_cast<unsigned>(
          map.getInt("seed", 0, std::numeric_limits<int>::max()));
      break;
    case DisturbanceType::kWave:
      d.wave_heave_amplitude = map.getDouble("wave_heave_amplitude", 0.0, 1000.0);
      d.wave_surge_amplitude = map.getDouble("wave_surge_amplitude", 0.0, 1000.0);
      d.wave_period = map.getDouble("wave_period", 1e-2, 1e4);
      break;
  }
  map.finish();
  return d;
}

PlantMismatch parsePlantMismatch(YamlMap map) {
  PlantMismatch m;
  auto factor = [&map](const std::string& key) {
    const double f = map.getDoubleOr(key, 1.0, -kInf, kInf);
    if (!(std::isfinite(f) && f > 0.0)) {
      map.fail(key, "must be a finite factor > 0 (1 = nominal plant), got " + formatNumber(f));
    }
    return f;
  };
  m.added_mass = factor("added_mass_factor");
  m.damping = factor("damping_factor");
  m.inertia = factor("inertia_factor");
  map.finish();
  return m;
}

MpcOverrides parseMpcOverrides(YamlMap map) {
  MpcOverrides o;
  if (map.has("horizon")) o.horizon = map.getInt("horizon");
  if (map.has("control_horizon")) o.control_horizon = map.getInt("control_horizon");
  if (map.has("dt")) o.dt = map.getDouble("dt");
  if (map.has("predict")) o.predict = map.getBool("predict");
  if (map.has("ds_fov")) o.ds_fov = map.getBool("ds_fov");
  if (map.has("auv_fov")) o.auv_fov = map.getBool("auv_fov");
  if (map.has("soft")) o.soft = map.getBool("soft");
  if (map.has("predictor")) {
    o.predictor = map.getChoice("predictor", {"free_drift", "disturbance_aware"});
  }
  if (map.has("time_budget_ms")) o.time_budget_ms = map.getDouble("time_budget_ms");
  // Absent keys keep the mpc.yaml value; finish() names any other key (a typo).
  map.finish();
  validateMpcOverrides(o, map.path() + ".");
  return o;
}

ScenarioConfig parseScenario(YamlMap map) {
  ScenarioConfig c;
  c.name = map.getString("name");
  c.x_auv0 = parseVehicleState(map.getMap("auv"));
  c.x_ds0 = parseVehicleState(map.getMap("ds"));
  c.disturbance = parseDisturbanceSettings(map.getMap("disturbance"));
  c.mpc = parseMpcOverrides(map.getMap("mpc"));
  c.run = parseRunSettings(map.getMap("run"));
  c.physical_docking = map.getBool("physical_docking");
  // Optional: without it the plant is the nominal vehicle.
  if (map.has("plant")) c.plant = parsePlantMismatch(map.getMap("plant"));
  map.finish();
  return c;
}

ScenarioConfig loadScenario(const std::string& file) {
  return loadYamlSection(file, "scenario", parseScenario);
}

MpcSettings loadRunMpcSettings(const std::string& mpc_file, const std::string& scenario_file) {
  MpcSettings settings = loadMpcSettings(mpc_file);
  if (!scenario_file.empty()) {
    const ScenarioConfig sc = loadScenario(scenario_file);
    applyMpcOverrides(sc.mpc, &settings);
    // A contact-free plant has no seat to stop the probe: aim at the connector itself
    // (docs/physical_docking.md#insertion).
    if (!sc.physical_docking) settings.approach_corridor.insertion_depth = 0.0;
  }
  return settings;
}

}  // namespace auv_docking
