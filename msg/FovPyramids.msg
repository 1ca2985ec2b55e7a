# The two co-visibility pyramids (docs/model.md#co-visibility): the AUV camera must see the DS
# centre, the DS camera must see the AUV centre. Everything is in header.frame_id ("world").
Header header

# AUV camera pyramid; observed point: the DS centre (the AUV FOV constraint).
auv_docking/VehicleFovPyramid auv
# DS camera pyramid; observed point: the AUV centre (the DS FOV constraint).
auv_docking/VehicleFovPyramid ds
# Whether each constraint is enforced by the MPC in this run.
bool auv_fov_enabled
bool ds_fov_enabled
