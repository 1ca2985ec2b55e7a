#pragma once
// The DS state from the AUV camera in the in-process closed loop (docs/camera.md#closed-loop):
// `localization: camera` of runEpisode (closed_loop.h). At the camera's rate the simulator's
// camera renders the tags from the TRUE poses, the detector finds them and solves the DS pose
// in the camera frame, and that pose becomes a world-frame observation through the camera pose
// of the AUV's odometry sample at the exposure (noisy, as the controller sees it). The
// observation is stamped at the exposure and delivered to the Kalman filter (DsStateEkf) after
// camera.latency, which fuses it at its stamp. The controller's DS state is the filter's at the
// measurement time the controller uses; when the filter is stale the controller holds station
// instead (EpisodeController::holdAt).
//
// Figures per episode (LocalizationMetrics): frames, frames with a detection, the longest
// dropout, the estimate's error against the truth, detection time per frame, stale periods.
#include <deque>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/estimation/ds_state_ekf.h"
#include "auv_docking/estimation/odometry_history.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/hold_reference.h"
#include "auv_docking/model/types.h"
#include "auv_docking/vision/localization_config.h"

namespace auv_docking {

class CameraRenderer;
class TagDetector;

/** Where the controller's DS state comes from. */
enum class LocalizationMode {
  /** The DS's odometry sample (the simulator's truth plus the odometry noise and delay). */
  kTruth,
  /** The camera chain and the DS state estimator (this file). */
  kCamera,
};
const char* toString(LocalizationMode mode);
/** "truth" or "camera"; anything else is a ConfigError naming `key` and the value. */
LocalizationMode localizationModeFromName(const std::string& name,
                                          const std::string& key = "localization");

struct LocalizationSettings {
  LocalizationMode mode = LocalizationMode::kTruth;
  /** config/camera.yaml (loadLocalizationConfig); used with kCamera only. */
  LocalizationConfig config;
  /** Seed of the rendered images' sensor noise (the same seed and poses give the same images). */
  unsigned seed = 1;
  /** Exposure intervals [from, to) [s] in which the camera sees nothing (the lens covered, the
   *  water opaque): those frames are counted, without a detection, and not rendered. */
  std::vector<std::pair<double, double>> blackouts;
  /** σ of the AUV odometry's position [m] and Euler angles [rad] (per axis), which the camera's
   *  pose in the world inherits: each observation's covariance gains σ_p² + (σ_Θ r)² per
   *  position axis (r the range to the DS) and σ_Θ² per Euler angle. runEpisode sets them from
   *  EpisodeSettings::noise. */
  double odometry_position_sigma = 0.0;
  double odometry_attitude_sigma = 0.0;
};

/** Throws ConfigError naming the first bad field (localization.*) and its value. */
void validate(const LocalizationSettings& settings);

/** Fuse one camera observation into the filter, as the in-process loop and the ROS estimator
 *  node both do: an observation that the gate rejects while the estimate is stale means the
 *  filter lost the DS and the camera found it again (re-acquisition), so the filter starts over
 *  from it (*reinitialised true). Returns the filter's verdict on the observation. */
ObservationResult fuseCameraObservation(DsStateEkf* ekf, const DsPoseObservation& z,
                                        bool* reinitialised);

struct LocalizationMetrics {
  /** Frames exposed, and of them those with a pose of the DS (at least one layout tag found). */
  int frames = 0;
  int frames_detected = 0;
  /** Poses the filter accepted / rejected (gate, too old); re-initialisations after a rejection
   *  while stale (re-acquisition). */
  int observations_accepted = 0;
  int observations_rejected = 0;
  int reinitialisations = 0;
  /** Poses that came with the planar ambiguity's alternative, and those of them fused from the
   *  alternative (choosePlanarBranch). */
  int poses_with_alternative = 0;
  int alternative_poses = 0;
  /** The longest time between consecutive frames with a detection (from the episode's start
   *  to the first, and from the last to the episode's end, included) [s]. */
  double longest_dropout = 0.0;
  /** Estimate (what the controller received) against the truth at its stamp, over the control
   *  periods before the first docking that had an estimate: RMS position [m] and attitude
   *  (rotation angle) [rad] error; and of the last such period (at docking; NaN if not docked). */
  double position_error_rms = std::numeric_limits<double>::quiet_NaN();
  double attitude_error_rms = std::numeric_limits<double>::quiet_NaN();
  double position_error_at_docking = std::numeric_limits<double>::quiet_NaN();
  double attitude_error_at_docking = std::numeric_limits<double>::quiet_NaN();
  /** Control periods with an estimate whose error entered the RMS. */
  int error_samples = 0;
  /** Detection time of each rendered frame [ms] (render time excluded). */
  std::vector<double> detection_ms;
  /** The first measurement stamp at which the controller had an estimate (NaN: never): until
   *  then it held station, acquiring. */
  double acquisition_time = std::numeric_limits<double>::quiet_NaN();
  /** Stale periods: after the acquisition, runs of consecutive control periods in which the
   *  estimate was stale and the controller held station; the longest run [s]. */
  int stale_periods = 0;
  double longest_stale = 0.0;
  /** Control periods held for want of an estimate, acquisition included; of them those whose
   *  search flew to an acoustic fix's viewpoint (−1: not counted, JSON null). */
  int hold_control_periods = 0;
  int acoustic_search_periods = 0;
  /** Acoustic fixes delivered (docs/camera.md#acoustic-fix). */
  int acoustic_fixes = 0;
  /** Time from image to command [ms], per frame whose pose reached an MPC command: from the
   *  exposure to the first control period after its pose was fused whose estimate was fresh
   *  (frames fused during a hold reach no MPC command and are not counted). In-process this is
   *  simulated time (camera.latency and the wait for the next control period); through ROS the
   *  wall time from the image's publication to the simulator's receipt of that command. */
  std::vector<double> image_to_command_ms;
  /** Detection rate frames_detected / frames (NaN without frames). */
  double detectionRate() const;
};

/** A fix of the DS: where it was at `stamp` [s] (world frame) and its heading [rad]. */
struct DsFix {
  double stamp = 0.0;
  Vec3 position = Vec3::Zero();
  double yaw = 0.0;
};

/** The simulated acoustic fixes of the DS (docs/camera.md#acoustic-fix): at k / rate the true
 *  DS position and heading plus seeded Gaussian noise, delivered `latency` later. The in-process
 *  loop (CameraLocalization) and simulator_node both draw them from here. */
class AcousticFixSource {
 public:
  AcousticFixSource(const AcousticFixSettings& settings, unsigned seed);
  /** One instant t with the DS's true state: take a fix if one is due; true when a fix was
   *  delivered at or before t that is newer than the last one delivered. */
  bool sample(double t, const Vec12& x_ds_true);
  /** The newest fix delivered by the last sample() (nullptr: none yet, or fixes off). */
  const DsFix* newest() const { return has_newest_ ? &newest_ : nullptr; }

 private:
  AcousticFixSettings s_;
  std::mt19937 rng_;
  long next_ = 0;
  std::deque<std::pair<double, DsFix>> pending_;
  DsFix newest_;
  bool has_newest_ = false;
};

/** The search for the DS's tags while the estimate is stale (docs/camera.md#search): the
 *  stabilising law's reference. With an acoustic fix: fly to the viewpoint on the approach
 *  axis, facing the DS (the DS position of the newer of the fix and the camera's last pose, the
 *  fix's heading). Else with the DS position of the newest accepted camera pose: face it, close
 *  in to the standoff. Else a heading sweep about the heading the search began at. The
 *  in-process loop (CameraLocalization) and mpc_node both run it. */
class AcquisitionSearch {
 public:
  /** `dp_in_ds` the docked pose in the DS frame (DockingGeometry::dockedPoseInDs). */
  explicit AcquisitionSearch(const SearchSettings& settings,
                             const Pose& dp_in_ds = DockingGeometry().dockedPoseInDs())
      : s_(settings), dp_in_ds_(dp_in_ds) {}
  /** The reference at time t [s] for the AUV at x_auv (its odometry), `ds_position` the DS
   *  position of the newest accepted camera pose (nullptr: none). Inactive when search is off. */
  HoldReference reference(double t, const Vec12& x_auv, const Vec3* ds_position);
  /** The same with the camera pose's stamp and the newest acoustic fix (nullptr: none): with a
   *  fix, the viewpoint of the newer DS position at the fix's heading. */
  HoldReference reference(double t, const Vec12& x_auv, const Vec3* ds_position,
                          double ds_position_stamp, const DsFix* acoustic);
  /** The viewpoint of a fix: `view_distance` out from its docked pose along the approach axis
   *  (the docked pose's −x), the fix taken level at its heading. */
  Vec3 viewpoint(const DsFix& fix) const;
  /** The estimate is fresh again: the next search starts over (a new sweep centre). */
  void stop() { searching_ = false; }
  bool searching() const { return searching_; }

 private:
  SearchSettings s_;
  Pose dp_in_ds_;
  bool searching_ = false;
  double t0_ = 0.0, yaw0_ = 0.0;
};

class CameraLocalization {
 public:
  /** `auv` gives the camera's pose in the body and its FOV (vehicle.camera); `control_period`
   *  the length of a stale period's control period [s]. Throws ConfigError for bad settings. */
  CameraLocalization(const LocalizationSettings& settings, const VehicleConfig& auv,
                     double control_period);
  ~CameraLocalization();
  CameraLocalization(const CameraLocalization&) = delete;
  CameraLocalization& operator=(const CameraLocalization&) = delete;

  /** One odometry instant t: expose a frame if one is due (rendered from the true states,
   *  turned into a world observation through `x_auv_odometry`, the AUV's odometry sample
   *  stamped t), then fuse every observation delivered by t. */
  void sample(double t, const Vec12& x_auv_true, const Vec12& x_ds_true,
              const Vec12& x_auv_odometry);

  /** The DS state for a controller whose measurements are stamped `t_measurement`: false when
   *  the estimate is stale there (hold station), else true with *x_ds the filter's state at
   *  t_measurement. `x_ds_true` (the truth at that stamp) and `before_docking` feed the error
   *  figures. Call once per control period. */
  bool estimate(double t_measurement, const Vec12& x_ds_true, bool before_docking, Vec12* x_ds);

  /** The figures so far; `end_time` closes the running dropout [s]; without `docked` the
   *  errors at docking are NaN. */
  LocalizationMetrics metrics(double end_time, bool docked) const;
  /** The hold's reference of a control period whose estimate() was false (docs/camera.md#search):
   *  AcquisitionSearch on the DS position of the newest accepted pose and the newest acoustic
   *  fix. */
  HoldReference holdReference(double t_measurement, const Vec12& x_auv_measured);
  const DsStateEkf& filter() const { return ekf_; }

 private:
  struct Pending {
    double deliver_at;
    DsPoseObservation pose;
  };
  void expose(double t, const Vec12& x_auv_true, const Vec12& x_ds_true,
              const Vec12& x_auv_odometry);
  void deliver(const Pending& p);
  bool blackedOut(double t) const;

  LocalizationSettings settings_;
  VehicleConfig auv_;
  double control_period_;
  std::unique_ptr<CameraRenderer> renderer_;
  std::unique_ptr<TagDetector> detector_;
  DsStateEkf ekf_;
  OdometryHistory odometry_;  ///< the AUV's odometry, for the camera's pose at an exposure
  AcquisitionSearch search_;
  AcousticFixSource acoustic_;
  std::deque<Pending> pending_;
  /** Exposure stamps of fused poses not yet used by an MPC command; the newest odometry instant. */
  std::vector<double> fused_unused_;
  double now_ = 0.0;
  long next_frame_ = 0;
  double last_detection_t_ = 0.0;
  bool acquired_ = false;
  bool stale_run_ = false;
  int stale_run_periods_ = 0;
  double error_sq_pos_ = 0.0, error_sq_att_ = 0.0;
  LocalizationMetrics m_;
};

}  // namespace auv_docking
