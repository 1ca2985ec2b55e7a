#pragma once
// Scenario files (config/scenarios/*.yaml, docs/scenarios.md): initial states, the DS disturbance
// profile, the scenario's MPC overrides of config/mpc.yaml and the run's end conditions. Shared by
// the simulator, disturbance and MPC nodes so that all three read one file the same way. ROS-free.
// The loader of the files is loaders/scenario_loader.h.
#include <optional>
#include <string>

#include "auv_docking/model/disturbance.h"
#include "auv_docking/model/types.h"
#include "auv_docking/model/vehicle_params.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {

/** The scenario's overrides of config/mpc.yaml; an unset field keeps the mpc.yaml value. */
struct MpcOverrides {
  /** Prediction horizon ph [steps]. */
  std::optional<int> horizon;
  /** Control horizon ch [steps]. */
  std::optional<int> control_horizon;
  /** MPC time step = control period [s]. */
  std::optional<double> dt;
  /** Dynamic goal (DS prediction) on/off. */
  std::optional<bool> predict;
  /** DS-FOV constraint on/off. */
  std::optional<bool> ds_fov;
  /** AUV-FOV constraint on/off. */
  std::optional<bool> auv_fov;
  /** Soft (L1-penalised) FOV constraints on/off. */
  std::optional<bool> soft;
  /** DS predictor used when predicting: "free_drift" or "disturbance_aware". */
  std::optional<std::string> predictor;
  /** Wall-clock budget per solve [ms]. */
  std::optional<double> time_budget_ms;
};

/** How a run ends and how the simulator paces it. */
struct RunSettings {
  /** Simulated time after which the run ends undocked [s]. */
  double timeout = 20.0;
  /** Simulated time the run continues after the first docking [s]. */
  double settle_time = 1.0;
};

struct ScenarioConfig {
  /** Scenario name (static, vertical, lateral, ...). */
  std::string name;
  /** Initial AUV 12-state [p (world), Θ, v (body), ω (body)]. */
  Vec12 x_auv0 = Vec12::Zero();
  /** Initial DS 12-state. */
  Vec12 x_ds0 = Vec12::Zero();
  /** Disturbance acting on the DS. */
  DisturbanceSettings disturbance;
  /** MPC settings of this scenario, over config/mpc.yaml. */
  MpcOverrides mpc;
  /** End conditions. */
  RunSettings run;
  /** Contacts between the hulls, probe and funnel, and the latch (SimSettings::physical_docking);
   *  false keeps the contact-free simulation. Required in a scenario file. */
  bool physical_docking = false;
  /** Plant mismatch of the simulated vehicles (both AUV and DS); the MPC keeps the nominal
   *  model. Optional `plant:` map with added_mass_factor, damping_factor and inertia_factor, each
   *  optional with default 1 and, when given, a finite number > 0. */
  PlantMismatch plant;
};

/** Apply the set overrides to `settings` and re-validate (throws ConfigError naming `what`). */
void applyMpcOverrides(const MpcOverrides& overrides, MpcSettings* settings);

/** The overrides that are set, each with the same range check as validateMpcSettings's, named
 *  `prefix` + key (e.g. "scenario.mpc.horizon"); throws ConfigError. */
void validateMpcOverrides(const MpcOverrides& overrides, const std::string& prefix);

/** A 12-state from its parts. */
Vec12 makeState(const Vec3& position, const Vec3& rpy, const Vec3& linear_velocity_body,
                const Vec3& angular_velocity_body);

}  // namespace auv_docking
