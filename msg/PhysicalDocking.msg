# Physical docking state from the simulator (docs/physical_docking.md): the collision shapes of
# the AUV's probe and the DS's receptacle, the contact points of the simulator's last step and the
# latch. Published only when the scenario has physical_docking: true. Everything is in
# header.frame_id ("world").
Header header

# A fixed joint locks the AUV to the DS (the probe is latched in the throat).
bool latched
# Time of the latch since the start of the run [s]; -1 if not latched.
float64 latch_time
# Contact episodes (runs of steps with contact) before the latch.
int32 contact_episodes
# Largest normal approach speed at a contact point before the latch [m/s].
float64 impact_speed
# Largest total contact force between the vehicles in one step before the latch [N].
float64 peak_contact_force

# Contact points of the last step: position, normal (from the DS into the AUV), normal force on
# the AUV [N].
geometry_msgs/Point[] contact_points
geometry_msgs/Vector3[] contact_normals
float64[] contact_forces

# The DS's receptacle as boxes (funnel staves, then the seat): centre pose and edge lengths [m].
geometry_msgs/Pose[] receptacle_boxes
geometry_msgs/Vector3[] receptacle_box_sizes
# The AUV's probe: a capsule between the centres of its end caps, and its radius [m].
geometry_msgs/Point probe_start
geometry_msgs/Point probe_end
float64 probe_radius
