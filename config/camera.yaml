# The AUV camera's image, the AprilTags on the docking station (DS), the tag detector and the DS
# state estimator (docs/camera.md). Loaded by auv_docking::loadLocalizationConfig().
#
# Every key is required: a missing, misspelt, mistyped or out-of-range value is an error naming
# the key and the value. The camera's pose and field of view are the vehicle file's
# (config/bluerov2_heavy.yaml, vehicle.camera: 80° × 64°); the focal lengths follow from them and
# the image size. Units are SI, angles in radians, images in pixels and 8-bit grey levels.
camera:
  # Image width and height [px]. Integers >= 1.
  width: 640
  height: 480
  # Frame rate [Hz]. In (0, 1000].
  rate: 10.0
  # Time from exposure to the DS pose reaching the estimator [s]; each pose carries its exposure
  # stamp. In [0, 10].
  latency: 0.07
  # The simulator's rendered image only (a real camera ignores this section).
  rendering:
    # Grey level of the water behind the tags. In [0, 255].
    background: 40
    # Grey levels of a tag's white and black cells seen from zero range. In [0, 255], white above
    # black.
    tag_white: 210
    tag_black: 20
    # Contrast loss with range c [1/m]: at range r a tag's levels move toward the background by
    # the factor exp(-c r). In [0, 100].
    attenuation: 0.15
    # Sigma of the Gaussian blur [px]; 0 = none. In [0, 50].
    blur_sigma: 0.6
    # Sigma of the additive Gaussian sensor noise [grey levels]. In [0, 255].
    noise_sigma: 2.0
    # A tag with a corner nearer than this depth along the optical axis is not drawn [m].
    # In (0, 10].
    near_clip: 0.02

# The tags on the DS. Each is a name of your choice with its code id, its size (the edge of its
# black square, whose corners the detector finds; the printed tag with its white border is 10/8
# of it for tag36h11) [m], and its pose in the DS body frame (x, y, z [m], roll, pitch, yaw
# [rad]). A tag's frame has the printed face in its y-z plane and the face's normal along its +x
# (docs/camera.md#tags): the identity attitude faces along the DS's +x, toward the docking AUV.
# The default layout sits on the hull's front face (x = 0.23 m), beside the funnel (which is at
# y = -0.2 m): a large tag for the far range (usable to about 30 times its size) and two small
# ones that stay whole in the image down to the docked pose.
tags:
  # The tag family (libapriltag's name). Only tag36h11.
  family: tag36h11
  layout:
    far:
      id: 0
      size: 0.15
      pose: [0.23, 0.14, 0.0, 0.0, 0.0, 0.0]
    near_upper:
      id: 1
      size: 0.04
      pose: [0.23, 0.0, 0.065, 0.0, 0.0, 0.0]
    near_lower:
      id: 2
      size: 0.04
      pose: [0.23, 0.0, -0.065, 0.0, 0.0, 0.0]

# libapriltag's detector and the pose covariance.
detector:
  # Image decimation of the quad search (quad_decimate). In [1, 16]; 1 = full resolution.
  decimate: 1.0
  # Decimation of a frame whose DS was nearer than near_range [m] in the previous frame's pose:
  # near tags have pixels to spare, and the search's cost falls with the square of the
  # decimation (camera_bench prints the detection time and the detection rate per range). A
  # decimated search that finds no tag is repeated at `decimate`. near_decimate in [1, 16];
  # near_range in [0, 100], 0 = never.
  near_decimate: 2.0
  near_range: 3.5
  # Search window [px], in [0, 10000]: after a frame with tags the next is searched first in
  # their corners' bounding box grown on each side by its own size, at least this much, and in
  # the whole image only if no tag is found there. Far away, where the whole image costs most,
  # the window is a small part of it. 0 = always the whole image.
  window_margin: 40.0
  # Gaussian blur sigma before the quad search [px] (quad_sigma). In [0, 20].
  blur_sigma: 0.0
  # Snap the quad edges to strong gradients (refine_edges).
  refine_edges: true
  # Worker threads. In [1, 64].
  threads: 1
  # Largest number of corrected bit errors accepted. In [0, 3].
  max_hamming: 0
  # Smallest decision margin of an accepted tag (how clearly its bits were read). >= 0.
  min_decision_margin: 20.0
  # Sigma of a detected corner [px]: the pose covariance is corner_sigma^2 (J^T J)^-1, J the
  # corners' pixels' Jacobian w.r.t. the pose. In (0, 100].
  corner_sigma: 0.5
  # Sigma of the DS's roll and pitch [deg], in [0, 90], in the prior that chooses between the
  # two poses of the planar ambiguity (docs/camera.md#detector): of the two, the pose with the
  # smaller sum of its corners' chi-square (reprojection / corner_sigma) and
  # (roll^2 + pitch^2) / level_sigma^2 is fused. The DS is ballasted and floats level. 0: the
  # better-fitting pose always.
  level_sigma_deg: 10.0

# The DS state estimator (a Kalman filter of the DS pose and velocity in the world frame).
estimator:
  # Spectral densities of the white-noise accelerations of the constant-velocity model
  # [m^2/s^3, rad^2/s^3]. > 0. The angular one is the larger: a station pushed into a turn
  # changes its yaw rate, and a filter that follows the rate more slowly let the AUV meet the
  # funnel with its heading behind the station's (the lateral profile's contacts,
  # the camera localization section of results/README.md).
  accel_noise_linear: 0.02
  accel_noise_angular: 0.1
  # Mahalanobis gate: a pose whose normalised innovation squared exceeds this is rejected
  # (chi-square, 6 dof: 22.46 keeps 99.9 % of consistent poses). > 0.
  gate_chi2: 22.46
  # How far back a delayed pose is still fused at its stamp [s]. In [0, 60].
  buffer_window: 1.0
  # The estimate is stale when its last accepted pose is older than stale_age [s] or its
  # position sigma exceeds stale_position_sigma [m]. > 0.
  stale_age: 1.0
  stale_position_sigma: 0.1
  # Sigma of the velocity [m/s] and of the Euler rates [rad/s] at the first pose. > 0.
  initial_velocity_sigma: 0.3
  initial_angular_rate_sigma: 0.3
  # The camera's pose at an exposure, which places each DS pose in the world frame, from the
  # AUV's odometry of this window before the exposure [s]: each sample carried to the exposure
  # with the odometry's velocities, averaged (docs/camera.md#camera-pose). The odometry's own
  # error then enters a DS pose divided by about the square root of the samples' number.
  # In [0, 1]; 0 = the odometry sample of the exposure alone.
  odometry_window: 0.5

# While the DS estimate is stale (no pose yet, or none for stale_age, or its sigma above the
# limit), the controller's stabilising law holds the AUV level instead of flying to a guessed
# pose (docs/camera.md#search). With search on it also looks for the tags: with a DS position
# from an earlier pose it turns to face it and closes in slowly, so that the tags grow in the
# image and the pose sharpens; without one it sweeps its heading to and fro.
search:
  # false: level and brake in place.
  enabled: true
  # Closing in stops this far from the DS position [m], in [0, 100], at this speed [m/s], in
  # [0, 2], and only while facing it within facing_tolerance_deg [deg], in [0, 180].
  standoff: 2.0
  speed: 0.15
  facing_tolerance_deg: 15.0
  # The heading sweep without a DS position: +- scan_amplitude_deg [deg], in [0, 180], about
  # the heading the search began at, one sweep per scan_period [s], in (0, 3600].
  scan_amplitude_deg: 35.0
  scan_period: 10.0
  # With an acoustic fix (acoustic_fix below): face the DS and fly at up to transit_speed
  # [m/s], in [0, 2], to the viewpoint view_distance [m], in [0, 100], out from the docked pose
  # along the approach axis (the DS position of the newer of the fix and the camera's last
  # pose, the fix's heading), where the tags face the camera; inside the cone of half-angle
  # view_cone_deg [deg], in [0, 89], about that axis and nearer than the viewpoint, stay.
  view_distance: 1.0
  transit_speed: 0.4
  view_cone_deg: 30.0

# A coarse fix of the DS from outside the camera (docs/camera.md#acoustic-fix): its position
# (a USBL on the towing vessel) and heading (its compass), sent over the acoustic modem. Only
# the search uses it, to find a DS that has moved or turned its tags away while the camera saw
# nothing; the DS state estimator never fuses it.
acoustic_fix:
  # false: the search knows only the camera's poses.
  enabled: true
  # Fixes per second [Hz], in (0, 100], and their age on arrival [s], in [0, 60].
  rate: 1.0
  latency: 0.5
  # Sigma of the position per axis [m], in [0, 100], and of the heading [deg], in [0, 180].
  position_sigma: 0.25
  yaw_sigma_deg: 5.0
