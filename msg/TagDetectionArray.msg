# The AprilTags found in one camera image (tag_detector_node), stamped with the image's exposure.
Header header
# Decoded tags, by increasing id; corners[8 i .. 8 i + 7] are tag i's four corners of the black
# square (x0, y0, ..., x3, y3) [px], libapriltag's order; one decision margin and Hamming
# distance per tag.
int32[] ids
float64[] corners
float64[] decision_margins
int32[] hamming
# Wall time of the detection of this image [ms] (image conversion and pose solve excluded).
float64 detection_ms
# A DS pose was solved from the tags of the layout (then on ds/camera_pose): its RMS corner
# reprojection error [px] and the range to the DS origin [m].
bool pose_valid
float64 reprojection_rms
float64 range
# The layout's tags in that pose (4 corners each).
int32 pose_tags
# The planar ambiguity's other pose (docs/camera.md#detector), when the corners allow one
# (has_alternative): the DS in the camera frame, its covariance (as on ds/camera_pose) and its
# RMS corner reprojection error [px]. ds_estimator_node chooses which of the two it fuses.
bool has_alternative
geometry_msgs/Pose alternative_pose
float64[36] alternative_covariance
float64 alternative_reprojection_rms
