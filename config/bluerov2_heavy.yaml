# BlueROV2 Heavy (8 thrusters): the AUV, and the docking station (DS), which is the same vehicle
# with no thrusters (docs/model.md). Loaded by auv_docking::loadVehicleConfig().
#
# Every key is required: a missing, misspelt, mistyped, wrong-sized, non-finite or out-of-range
# value is an error naming the key and the value. There are no silent defaults.
# Units are SI, angles in radians unless the key ends in _deg. Vectors over the six degrees of
# freedom are ordered surge, sway, heave, roll, pitch, yaw. Body frame: x forward, y left, z up.
vehicle:
  # Rigid-body mass m [kg]. Table 5.1 (M_RB), docs/model.md. Must be > 0.
  mass: 11.5
  # Principal moments of inertia about the COG (Ixx, Iyy, Izz) [kg·m²]. Table 5.1 (M_RB). > 0.
  inertia: [0.16, 0.16, 0.16]
  # Diagonal added mass M_A [kg, kg, kg, kg·m², kg·m², kg·m²]. Table 5.1 (from Wu 2018). >= 0.
  added_mass: [5.5, 12.7, 14.6, 0.12, 0.12, 0.12]
  # Diagonal linear damping D_L [N·s/m ×3, N·m·s/rad ×3]. Table 5.1 prints these negative (the
  # UUV Simulator convention); docs/decisions.md#vehicle-model decides on positive D. Must be >= 0.
  linear_damping: [4.03, 6.22, 5.18, 0.07, 0.07, 0.07]
  # Diagonal quadratic damping D_Q [N·s²/m² ×3, N·m·s²/rad² ×3], simulator only (the MPC model
  # (4.2) has none). docs/model.md, from Wu 2018, the thesis's parameter source. Must be >= 0.
  quadratic_damping: [18.18, 21.66, 36.99, 1.55, 1.55, 1.55]
  # Weight W = m·g with g = 9.81 m/s² [N]. Neutral buoyancy, W = B (thesis §5.2,
  # docs/model.md). >= 0.
  weight: 112.815
  # Buoyancy B [N]. Equal to the weight (neutral buoyancy, thesis §5.2, docs/model.md). >= 0.
  buoyancy: 112.815
  # Centre of gravity r_g in the body frame [m]. The body origin is the COG (docs/model.md).
  r_g: [0.0, 0.0, 0.0]
  # Centre of buoyancy r_b in the body frame [m]. At the COG, so g(Θ) = 0 (thesis §5.2,
  # docs/model.md).
  r_b: [0.0, 0.0, 0.0]
  # Thruster configuration matrix T, τ = T f (5.1), docs/model.md: 6 rows (surge [N], sway [N],
  # heave [N], roll [N·m], pitch [N·m], yaw [N·m]) of 8 columns (thrusters 1–8; per newton of
  # thrust, so [1] and [m]). Thrusters 1–4 horizontal at ±30° from x, 5–8 vertical.
  tcm:
    - [ 0.866,   0.866,  -0.866,  -0.866,   0.000,  0.000,   0.000,  0.000]
    - [-0.500,   0.500,   0.499,  -0.499,   0.000,  0.000,   0.000,  0.000]
    - [ 0.000,   0.000,   0.000,   0.000,   1.000,  1.000,   1.000,  1.000]
    - [-0.0145,  0.0145,  0.0145, -0.0145, -0.213,  0.223,  -0.213,  0.223]
    - [-0.025,  -0.025,   0.025,   0.025,  -0.124, -0.124,   0.116,  0.116]
    - [-0.162,   0.153,  -0.157,   0.166,   0.000,  0.000,   0.000,  0.000]
  # Lower thrust bound of every thruster [N]. T200 at 16 V, thesis §6.1 (4.10), docs/model.md.
  # Must be <= 0 (the MPC's first guess, zero thrust, must be feasible) and < thrust_max.
  thrust_min: -40.0
  # Upper thrust bound of every thruster [N]. T200 at 16 V, thesis §6.1 (4.10), docs/model.md. >= 0.
  thrust_max: 40.0
  # First-order thruster lag time constant [s], simulator only; 0 = no lag (docs/model.md).
  # In [0, 10].
  thruster_time_constant: 0.0

  # Camera (FOV pyramid apex) of each vehicle, looking along body +x: Sony IMX322, thesis §6.1,
  # docs/model.md#co-visibility, (4.6)–(4.9).
  camera:
    # Camera position in the body frame [m]. Thesis §6.1: p_c = (0.25, 0, 0).
    position: [0.25, 0.0, 0.0]
    # Horizontal half aperture α [deg]: 80° full horizontal FOV. In (0, 90).
    half_angle_horizontal_deg: 40.0
    # Vertical half aperture β [deg]: 64° full vertical FOV. In (0, 90).
    half_angle_vertical_deg: 32.0

  # Connectors and the docked pose (thesis (3.1), §6.1, docs/model.md#docked-pose). Poses are
  # 6-lists (x, y, z [m], roll, pitch, yaw [rad]); angles in [-2π, 2π].
  docking:
    # AUV connector in the AUV body frame, η_ac^auv.
    auv_connector_in_auv: [0.5, 0.2, 0.0, 0.0, 0.0, 3.141592653589793]
    # DS connector in the DS body frame, η_dc^ds.
    ds_connector_in_ds: [0.5, -0.2, 0.0, 0.0, 0.0, 3.141592653589793]
    # AUV connector relative to the DS connector when docked, η_ac^dc: coincident, π in yaw.
    auv_connector_in_ds_connector: [0.0, 0.0, 0.0, 0.0, 0.0, 3.141592653589793]
    # Docked when the connectors are closer than this on each of x, y and z [m]. Thesis §6.1:
    # 4 cm. In (0, 1].
    dock_tolerance: 0.04

  # Physical docking (beyond the thesis; docs/physical_docking.md): the collision shapes, the
  # contact model and the latch, used by the simulator when a scenario sets
  # physical_docking: true. The AUV uses its hull and probe; the DS its hull, receptacle, contact
  # and latch settings.
  collision:
    # Hull box edge lengths along body x, y, z [m]: BlueROV2 Heavy, about 0.46 × 0.58 × 0.25 m.
    hull_size: [0.46, 0.58, 0.25]
    # Centre of the hull box in the body frame [m].
    hull_center: [0.0, 0.0, 0.0]
    # Radius of the probe [m]: a capsule along body x from the hull face to the AUV connector
    # (docking.auv_connector_in_auv), its rounded tip at the connector. Smaller than
    # receptacle.throat_radius.
    probe_radius: 0.015
    # The funnel at the DS connector (docking.ds_connector_in_ds, the throat); its axis is body x
    # through the connector and it opens away from the hull, toward the approaching AUV.
    receptacle:
      # Inner radius at the mouth [m]. In (throat_radius, 1].
      mouth_radius: 0.12
      # Inner radius at the throat [m]: the probe's clearance is throat_radius − probe_radius.
      # With the cone, it sets the probe's play at the seat, which latch.radius must exceed.
      throat_radius: 0.02
      # Axial length from the throat to the mouth [m]. In (0, 2].
      length: 0.15
      # Wall thickness [m]. In (0, 0.2].
      wall_thickness: 0.01
      # Number of flat staves that make up the cone. Integer in [6, 64].
      segments: 16
      # Edge of the square seat from the hull face to the throat; its face at the DS connector
      # stops the probe [m]. Wider than the throat.
      seat_width: 0.06
    # Contact between the vehicles (ODE contact joints, both bodies pushed).
    contact:
      # Coulomb friction coefficient μ (ODE mu). In [0, 10].
      friction: 0.3
      # Coefficient of restitution (ODE bounce). In [0, 1].
      restitution: 0.3
      # Normal approach speed below which a contact does not bounce (ODE bounce_vel) [m/s].
      restitution_min_speed: 0.01
      # Contact stiffness per metre of penetration [N/m]; with the damping it sets ODE's
      # per-step ERP and CFM (a compliant contact, stable at any step). In (0, 1e9].
      stiffness: 100000.0
      # Contact damping [N·s/m]. In [0, 1e9].
      damping: 200.0
    # The latch at the throat: a fixed joint locks the vehicles when the probe tip (the AUV
    # connector) enters the latch sphere around the DS connector slowly enough and aligned.
    latch:
      # Radius of the latch sphere [m]. In (0, 1], above the probe's play at the seat (how far off
      # the axis a seated probe tip can rest: docs/physical_docking.md#latch).
      radius: 0.015
      # Largest relative speed of the connectors at which the latch catches [m/s]; a faster
      # entry trips past it (no latch until the tip has left the sphere). In (0, 10].
      speed: 0.3
      # Largest attitude error w.r.t. the docked attitude (yaw, pitch and roll together) [deg].
      # In (0, 180].
      angle_deg: 10.0

  # The docking station (DS): this vehicle with no thrusters and its own ballast
  # (docs/model.md#the-docking-station). Everything else of its dynamics is the keys above.
  station:
    # Centre of buoyancy r_b of the DS in its body frame [m], each in [-10, 10]; its centre of
    # gravity is r_g. Above the COG (z > 0, body z up) the DS rights itself in roll and pitch with
    # the moment B·|r_b − r_g|·sin(angle), as a station built to be docked into is ballasted. At
    # the COG it has no stiffness in roll or pitch: a current then pitches it steadily (the Munk
    # moment of its unequal added masses) and a knock tips it over.
    r_b: [0.0, 0.0, 0.02]
