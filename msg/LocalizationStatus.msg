# The DS state estimator's state at one AUV odometry stamp (ds_estimator_node).
Header header
# The estimate is stale (the newest accepted camera pose older than the estimator's stale_age, or
# its position sigma above stale_position_sigma; true before the first pose): the MPC holds
# station instead of flying to it.
bool stale
# A pose has been fused since the start or the last re-initialisation.
bool initialised
# Age of the newest accepted camera pose [s] (inf before the first) and the estimate's position
# sigma [m] (the largest of its position covariance) at this stamp.
float64 age
float64 position_sigma
# The DS position (world frame) at the newest accepted camera pose, while one exists
# (has_position): a stale estimate's last fix, which the MPC's search turns to
# (docs/camera.md#search).
bool has_position
geometry_msgs/Point position
# Camera poses received, accepted, rejected by the gate, and re-initialisations (a rejection
# while stale: the DS found again).
int32 poses
int32 accepted
int32 rejected
int32 reinitialisations
# Poses fused with the planar ambiguity's other pose at hand (from ds/tag_detections), and
# those of them fused from that other pose (the level prior chose it).
int32 poses_with_alternative
int32 alternative_poses
