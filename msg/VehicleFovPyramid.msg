# One camera field-of-view pyramid (named VehicleFovPyramid so as not to clash with the core type
# auv_docking::FovPyramid) in the world frame (docs/model.md#co-visibility, thesis (4.6)-(4.9)).
# Self-contained for drawing: the apex, four base vertices at `depth` along the optical axis, and
# the four unit outward normals of the lateral planes (a point p is inside when n_k · (p − apex) ≤ 0
# for all k).

# Name of the observing vehicle: "auv" or "ds".
string vehicle
# Camera position (pyramid apex), world frame [m].
geometry_msgs/Point apex
# Base vertices v1..v4 at `depth` metres along the optical axis, world frame [m], in the order of
# (4.6): v1 top-right, v2 top-left, v3 bottom-left, v4 bottom-right as seen from the camera.
geometry_msgs/Point[4] vertices
# Unit outward normals n1..n4 of the lateral planes, world frame; plane k contains the apex and
# the base edge from vertex k to vertex k+1 (cyclic).
geometry_msgs/Vector3[4] normals
# Depth of the base along the optical axis [m].
float64 depth
# Name of the observed vehicle: the point tested against this pyramid is its body origin.
string observed
# Signed margin of the observed vehicle's centre: min_k −n_k · (p − apex) [m]; < 0 is outside.
float64 margin
# True when the observed vehicle's centre is outside this pyramid (margin < 0).
bool violated
