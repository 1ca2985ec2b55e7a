# Docking state of the AUV relative to the docking station (docs/model.md#docked-pose,
# docs/scenarios.md), ground truth or as seen by the MPC from odometry. header.frame_id is "world",
# header.stamp the odometry time used.
Header header

# True while the two connectors are closer than the tolerance on each of x, y and z (thesis §6.1).
bool docked
# True once `docked` has been true at least once in this run (there is no latch in the thesis).
bool docked_once
# Time of the first docking since the start of the run [s]; -1 if not docked yet.
float64 docking_time

# Per-axis |Δ| between the AUV and DS connector positions, world frame [m].
geometry_msgs/Vector3 connector_error
# Euclidean norm of the connector offset [m].
float64 connector_distance
# Angle of the rotation between the AUV attitude and the docked-pose attitude [rad], in [0, π].
float64 attitude_error
# Speed of the AUV connector relative to the DS connector, world frame [m/s].
float64 relative_speed

# Time since the start of the run [s].
float64 time

# The controller's mode (mpc/docking_status only; "" on the simulator's ground truth): "mpc" while
# the commands come from the MPC's plans, "degraded" while its stabilising law commands (solves
# keep failing under compute pressure, docs/ocp.md#compute-pressure, or the attitude recovery
# flies the AUV back into its envelope, docs/ocp.md#attitude-recovery), "hold" while the camera's
# DS estimate is stale and the stabilising law holds station (docs/camera.md#ros).
string controller_mode
