# Forces of the AUV's eight thrusters [N], in the order and sign convention of the vehicle
# config's thruster allocation (config/bluerov2_heavy.yaml).
#
# On auv/thrust_cmd (mpc_node -> simulator_node) it is the command. header.stamp is the stamp of
# the odometry pair the command was computed from (simulated time when use_sim_time is set), also
# for the zero-thrust commands that mpc_node sends on stale odometry. The command's age,
# (simulator's simulated time - header.stamp), is then the age of the state the command answers,
# measured on the simulator's own clock: it includes the controller's answer time, it does not
# grow while a lockstep simulator waits, and it cannot be skewed by a late /clock at the
# controller. simulator_node zeroes every thrust while the newest command is older than its
# ~command_timeout, and rejects a command stamped ahead of its simulated time (another clock).
#
# On auv/applied_thrust (simulator_node) it is the thrust the simulator applied (after its
# command watchdog, saturation and thruster lag) in the step before header.stamp, the simulated
# time of the control period it is published at.
#
# header.frame_id is not used.
std_msgs/Header header
float64[8] forces
