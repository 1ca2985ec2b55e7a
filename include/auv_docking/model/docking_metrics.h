#pragma once
// The figures of one docking run, computed once for every runner: the ROS run recorder
// (ros/run_recorder.h) and the in-process closed loop (sim/closed_loop.h) both feed their
// ground-truth samples to a DockingMetricsTracker, so that a SIL run, the evaluation grid and the
// Monte Carlo campaign report the same quantities by the same definitions. ROS-free.
//
// Definitions (t_d is the time of the first docking, W the settle window):
//  - Docked (thesis §6.1): every per-axis |Δ| between the AUV and DS connectors in the world
//    frame below the tolerance (4 cm). The docking time is t_d, the first sample that meets it;
//    the connector error, attitude error and relative connector speed are taken at that sample.
//  - Settle window: the samples with t_d ≤ t ≤ t_d + W (both ends included, 1e-9 s slack). Over
//    them: the RMS of the Euclidean connector distance, the RMS of the attitude error (angle of
//    R_auvᵀ R_dp, R_dp = R_ds R_dp^ds (3.1)), the largest connector distance, and the share of
//    the samples that still meet the docking criterion. A run is *settled* once a sample at
//    t ≥ t_d + W has been added; the runners end the run there.
//  - Co-visibility on the ground truth, over the samples before t_d (every sample if the AUV
//    never docks): a sample is an *FOV exit of the AUV camera* when the DS centre is outside the
//    AUV camera pyramid, and of the DS camera when the AUV centre is outside the DS camera
//    pyramid ((4.6)–(4.9), fovPyramid / insideFov). The share is exits / samples before t_d. The
//    worst excess angle is the largest fovExcessAngle (fov.h: the angle between the line of sight
//    and the violated lateral plane, 0 inside) over those samples, per camera.
//  - Peak |roll| and |pitch| of the AUV over the samples before t_d.
// Each runner samples at its own rate (the in-process loop at the odometry rate, the SIL recorder
// once per control period); every figure is defined per sample, so only its resolution differs.
#include <limits>

#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

/** Docking state of an AUV/DS pair at one instant. */
struct DockingMetrics {
  /** Every component of connector_error below the tolerance (thesis §6.1). */
  bool docked = false;
  /** Per-axis |Δ| between the AUV and DS connectors, world frame [m]. */
  Vec3 connector_error = Vec3::Zero();
  /** Euclidean connector distance [m]. */
  double connector_distance = 0.0;
  /** Angle between the AUV attitude and the docked-pose attitude [rad], in [0, π]. */
  double attitude_error = 0.0;
  /** Speed of the AUV connector relative to the DS connector, world frame [m/s]. */
  double relative_speed = 0.0;
};
DockingMetrics dockingMetrics(const Vec12& x_auv, const Vec12& x_ds, const DockingGeometry& geometry);

/** World velocity of a body-fixed point r of a vehicle at state x: R (v + ω × r) [m/s]. */
Vec3 bodyPointVelocityInWorld(const Vec12& x, const Vec3& point_in_body);

/** Co-visibility of an AUV/DS pair at one instant (camera pyramids (4.6)–(4.9)). */
struct CoVisibility {
  /** The DS centre is inside (or on) the AUV camera pyramid. */
  bool auv_camera_sees_ds = true;
  /** The AUV centre is inside (or on) the DS camera pyramid. */
  bool ds_camera_sees_auv = true;
  /** fovExcessAngle of the DS centre w.r.t. the AUV camera pyramid [rad] (0 inside). */
  double excess_auv_camera = 0.0;
  /** fovExcessAngle of the AUV centre w.r.t. the DS camera pyramid [rad] (0 inside). */
  double excess_ds_camera = 0.0;
  /** fovMargin of the DS centre in the AUV camera pyramid [m] (< 0 outside). */
  double margin_auv_camera = 0.0;
  /** fovMargin of the AUV centre in the DS camera pyramid [m] (< 0 outside). */
  double margin_ds_camera = 0.0;
};
CoVisibility coVisibility(const Vec12& x_auv, const Vec12& x_ds, const CameraParams& auv_camera,
                          const CameraParams& ds_camera);

/** The figures of a run so far (definitions in the file comment). */
struct RunMetrics {
  // --- first docking ---
  bool docked = false;
  /** Time of the first docking [s]; −1 if none. */
  double docking_time = -1.0;
  /** Docking state at the first docking (default-constructed if none). */
  DockingMetrics at_docking;

  // --- settle window after the first docking ---
  /** Window length W [s]. */
  double settle_window = 0.0;
  /** Samples in the window so far. */
  int settle_samples = 0;
  /** RMS of the Euclidean connector distance over the window [m] (NaN if not docked). */
  double settle_position_rms = std::numeric_limits<double>::quiet_NaN();
  /** RMS of the attitude error over the window [rad] (NaN if not docked). */
  double settle_attitude_rms = std::numeric_limits<double>::quiet_NaN();
  /** Largest connector distance in the window [m] (NaN if not docked). */
  double settle_max_connector_distance = std::numeric_limits<double>::quiet_NaN();
  /** Share of the window's samples that meet the docking criterion (NaN if not docked). */
  double settle_docked_fraction = std::numeric_limits<double>::quiet_NaN();

  // --- ground truth before the first docking ---
  /** Samples before the first docking (all samples if none). */
  int pre_docking_samples = 0;
  /** Samples with the DS centre outside the AUV camera pyramid. */
  int fov_exit_samples_auv_camera = 0;
  /** Samples with the AUV centre outside the DS camera pyramid. */
  int fov_exit_samples_ds_camera = 0;
  /** Samples with either centre outside the other vehicle's pyramid. */
  int fov_exit_samples_either = 0;
  /** fov_exit_samples_auv_camera / pre_docking_samples (0 without samples). */
  double fov_exit_share_auv_camera = 0.0;
  /** fov_exit_samples_ds_camera / pre_docking_samples (0 without samples). */
  double fov_exit_share_ds_camera = 0.0;
  /** Largest excess angle beyond the AUV camera pyramid [rad] (0: never outside). */
  double fov_worst_excess_auv_camera = 0.0;
  /** Largest excess angle beyond the DS camera pyramid [rad] (0: never outside). */
  double fov_worst_excess_ds_camera = 0.0;
  /** Largest distance of a centre outside the other's pyramid [m] (0: never outside). */
  double fov_worst_distance_outside = 0.0;
  /** Peak |roll| of the AUV [rad]. */
  double peak_roll = 0.0;
  /** Peak |pitch| of the AUV [rad]. */
  double peak_pitch = 0.0;
};

/** Accumulates RunMetrics over a run's ground-truth samples (added in time order). */
class DockingMetricsTracker {
 public:
  /** Throws std::invalid_argument for a negative or non-finite settle window or a bad camera. */
  DockingMetricsTracker(const DockingGeometry& geometry, const CameraParams& auv_camera,
                        const CameraParams& ds_camera, double settle_window);

  /** One ground-truth sample at time t [s]. Returns the instant's docking state. */
  DockingMetrics add(double t, const Vec12& x_auv, const Vec12& x_ds);
  /** Docked, and a sample at or after the end of the settle window has been added. */
  bool settled() const { return settled_; }
  /** The figures so far (every field current after each add). */
  const RunMetrics& metrics() const { return m_; }

 private:
  DockingGeometry geometry_;
  CameraParams auv_camera_;
  CameraParams ds_camera_;
  RunMetrics m_;
  bool settled_ = false;
  double sq_position_ = 0.0;
  double sq_attitude_ = 0.0;
  int settle_docked_ = 0;
};

}  // namespace auv_docking
