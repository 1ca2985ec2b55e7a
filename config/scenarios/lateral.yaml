# Scenario "lateral" (docs/scenarios.md). Lateral push with rotation (thesis §6.5): a short world
# wrench on the DS. Loaded by auv_docking::loadScenario() (simulator_node, disturbance_node,
# mpc_node). Every key of auv/ds/run is required; unknown keys are errors. Units SI, angles in
# radians, body frame x forward, y left, z up; world z up.
scenario:
  name: lateral
  # Default start (docs/decisions.md#scenarios): the DS starts at rest at (0, 0, -2), yaw 0.
  ds:
    position: [0.0, 0.0, -2.0]
    rpy: [0.0, 0.0, 0.0]
    linear_velocity: [0.0, 0.0, 0.0]
    angular_velocity: [0.0, 0.0, 0.0]
  # Default start (docs/decisions.md#scenarios): the AUV starts at rest at (3.5, 0.4, -2.3), yaw π,
  # facing the DS, inside both FOVs (the docked pose is (1, 0, -2), yaw π: 2.5 m ahead of it).
  auv:
    position: [3.5, 0.4, -2.3]
    rpy: [0.0, 0.0, 3.141592653589793]
    linear_velocity: [0.0, 0.0, 0.0]
    angular_velocity: [0.0, 0.0, 0.0]
  disturbance:
    # For the first 1.5 s: Fx = -1 N, Fy = 4 N, Mz = 1 N·m in the world frame (thesis §6.5,
    # docs/scenarios.md).
    type: lateral
    # World wrench (Fx, Fy, Fz [N], Mx, My, Mz [N·m]).
    lateral_wrench: [-1.0, 4.0, 0.0, 0.0, 0.0, 1.0]
    # Duration of the push from the start of the run [s].
    lateral_duration: 1.5
  # Plant mismatch (optional map, each key optional, default 1 = the nominal plant): factors on
  # the simulated vehicles' added mass, damping (linear and quadratic) and moments of inertia,
  # both AUV and DS. Only the simulator uses them; the MPC keeps config/bluerov2_heavy.yaml.
  plant:
    added_mass_factor: 1.0
    damping_factor: 1.0
    inertia_factor: 1.0
  # Overrides of config/mpc.yaml for this scenario (any of horizon, control_horizon, dt, predict,
  # ds_fov, auv_fov, soft, predictor, time_budget_ms; absent keys keep the mpc.yaml value). The
  # launch file's predict:= / auv_fov:= override these in turn. Default: every constraint on,
  # ph = 25, ch = 15, dt = 0.02 s (thesis §6.4-6.5), prediction on.
  mpc:
    horizon: 25
    control_horizon: 15
    dt: 0.02
    predict: true
    ds_fov: true
    auv_fov: true
  # Physical docking (docs/physical_docking.md): true makes the hulls, the AUV's probe and the
  # DS's funnel collide (ODE contacts; the DS is pushed when hit) and a latch lock the probe in the
  # throat; a run then ends once latched and settled (or at the timeout), and its result reports
  # the latch beside the thesis's 4 cm criterion. false: the contact-free simulation, where the
  # vehicles pass through each other and a run ends once docked (4 cm) and settled.
  physical_docking: true
  run:
    # Simulated time after which the run ends undocked [s] (the thesis docked within 7.5 s).
    timeout: 20.0
    # Simulated time the run continues after the first docking [s].
    settle_time: 1.0
