#include "auv_docking/sim/camera_localization.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "auv_docking/common/config_error.h"
#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/sim/camera_renderer.h"
#include "auv_docking/sim/vehicle_frames.h"
#include "auv_docking/vision/tag_detector.h"

namespace auv_docking {

namespace {

constexpr double kEps = 1e-9;

/** The EKF of the settings, its own errors (std::invalid_argument) as ConfigErrors. */
DsEkfSettings checkedEstimator(const LocalizationSettings& s) {
  validate(s);
  return s.config.estimator;
}

}  // namespace

const char* toString(LocalizationMode mode) {
  return mode == LocalizationMode::kCamera ? "camera" : "truth";
}

LocalizationMode localizationModeFromName(const std::string& name, const std::string& key) {
  if (name == "truth") return LocalizationMode::kTruth;
  if (name == "camera") return LocalizationMode::kCamera;
  throw ConfigError(key + ": must be truth or camera, got '" + name + "'");
}

void validate(const LocalizationSettings& s) {
  const CameraSettings& c = s.config.camera;
  if (!(std::isfinite(c.rate) && c.rate > 0.0)) {
    throw ConfigError("localization.camera.rate: must be a finite number > 0, got " +
                      formatNumber(c.rate));
  }
  if (!(std::isfinite(s.odometry_position_sigma) && s.odometry_position_sigma >= 0.0 &&
        std::isfinite(s.odometry_attitude_sigma) && s.odometry_attitude_sigma >= 0.0)) {
    throw ConfigError("localization.odometry_position_sigma/odometry_attitude_sigma: must be finite "
                      "numbers >= 0, got " + formatNumber(s.odometry_position_sigma) + " / " +
                      formatNumber(s.odometry_attitude_sigma));
  }
  if (!(std::isfinite(c.latency) && c.latency >= 0.0)) {
    throw ConfigError("localization.camera.latency: must be a finite number >= 0, got " +
                      formatNumber(c.latency));
  }
  if (c.width < 1 || c.height < 1) {
    throw ConfigError("localization.camera.width/height: must be >= 1, got " +
                      std::to_string(c.width) + " x " + std::to_string(c.height));
  }
  for (const auto& b : s.blackouts) {
    if (!(std::isfinite(b.first) && std::isfinite(b.second) && b.first <= b.second)) {
      throw ConfigError("localization.blackouts: each must be a finite [from, to) with from <= to, "
                        "got [" + formatNumber(b.first) + ", " + formatNumber(b.second) + ")");
    }
  }
  try {
    validate(s.config.estimator);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("localization.estimator.") + e.what());
  }
}

double LocalizationMetrics::detectionRate() const {
  return frames > 0 ? static_cast<double>(frames_detected) / frames
                    : std::numeric_limits<double>::quiet_NaN();
}

CameraLocalization::CameraLocalization(const LocalizationSettings& settings,
                                       const VehicleConfig& auv, double control_period)
    : settings_(settings),
      auv_(auv),
      control_period_(control_period),
      ekf_(checkedEstimator(settings)),
      odometry_(settings.config.estimator.odometry_window),
      search_(settings.config.search, auv.docking.dockedPoseInDs()),
      acoustic_(settings.config.acoustic_fix, settings.seed) {
  const PinholeCamera camera =
      pinholeFromFov(auv.camera, settings.config.camera.width, settings.config.camera.height);
  try {
    renderer_ = std::make_unique<CameraRenderer>(camera, settings.config.camera.rendering,
                                                 settings.config.tags, settings.seed);
    detector_ = std::make_unique<TagDetector>(settings.config.detector, settings.config.tags.family);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("localization: ") + e.what());
  }
}

CameraLocalization::~CameraLocalization() = default;

bool CameraLocalization::blackedOut(double t) const {
  for (const auto& b : settings_.blackouts) {
    if (t >= b.first - kEps && t < b.second - kEps) return true;
  }
  return false;
}

void CameraLocalization::sample(double t, const Vec12& x_auv_true, const Vec12& x_ds_true,
                                const Vec12& x_auv_odometry) {
  now_ = t;
  odometry_.add(t, x_auv_odometry);
  // Frames at k / rate, exposed at the first odometry instant at or after it.
  const double period = 1.0 / settings_.config.camera.rate;
  if (t >= static_cast<double>(next_frame_) * period - kEps) {
    expose(t, x_auv_true, x_ds_true, x_auv_odometry);
    next_frame_ = static_cast<long>(std::floor(t / period + kEps)) + 1;
  }
  while (!pending_.empty() && pending_.front().deliver_at <= t + kEps) {
    deliver(pending_.front());
    pending_.pop_front();
  }
  if (acoustic_.sample(t, x_ds_true)) ++m_.acoustic_fixes;
}

void CameraLocalization::expose(double t, const Vec12& x_auv_true, const Vec12& x_ds_true,
                                const Vec12& x_auv_odometry) {
  ++m_.frames;
  if (blackedOut(t)) return;
  const Pose cam_true = auvFrames(x_auv_true, auv_.docking, auv_.camera).camera;
  const RenderedImage image = renderer_->render(cam_true, poseOf(x_ds_true));
  const TagDetections found = detector_->detect(image.image);
  m_.detection_ms.push_back(1e3 * found.detection_time);
  const DsPoseMeasurement pose = estimateDsPose(found.tags, settings_.config.tags,
                                                renderer_->camera(),
                                                settings_.config.detector.corner_sigma);
  detector_->setRangeHint(pose.valid ? pose.range : std::numeric_limits<double>::infinity());
  if (!pose.valid) return;
  ++m_.frames_detected;
  const double gap = t - (m_.frames_detected > 1 ? last_detection_t_ : 0.0);
  m_.longest_dropout = std::max(m_.longest_dropout, gap);
  last_detection_t_ = t;
  // The camera's pose as the controller knows it: from the AUV's odometry at the exposure,
  // averaged over the window before it (OdometryHistory).
  Vec12 x_cam_odometry = x_auv_odometry;
  int odometry_samples = 1;
  if (!odometry_.stateAt(t, 1e-9, &x_cam_odometry, &odometry_samples)) odometry_samples = 1;
  const Pose cam_odometry = auvFrames(x_cam_odometry, auv_.docking, auv_.camera).camera;
  Pending p;
  p.deliver_at = t + settings_.config.camera.latency;
  // Of the planar ambiguity's two poses, the one the corners and a level DS make likelier.
  const bool alternative = choosePlanarBranch(pose, cam_odometry, settings_.config.detector.corner_sigma,
                                              settings_.config.detector.level_sigma);
  if (pose.has_alternative) ++m_.poses_with_alternative;
  if (alternative) ++m_.alternative_poses;
  p.pose = dsObservationInWorld(pose, cam_odometry, t, alternative);
  // The camera's pose is the odometry's, not exact: its error enters every observation.
  addCameraPoseError(&p.pose.covariance, pose.range, settings_.odometry_position_sigma,
                     settings_.odometry_attitude_sigma, odometry_samples);
  pending_.push_back(p);
}

ObservationResult fuseCameraObservation(DsStateEkf* ekf, const DsPoseObservation& z,
                                        bool* reinitialised) {
  *reinitialised = false;
  const bool was_stale = ekf->stale(z.stamp);
  ObservationResult r = ekf->addObservation(z);
  if (r.status == ObservationStatus::kRejectedOutlier && was_stale) {
    // Re-acquisition: a stale estimate that rejects what the camera sees again is dropped and
    // the filter starts over from this pose.
    ekf->reset();
    r = ekf->addObservation(z);
    *reinitialised = true;
  }
  return r;
}

void CameraLocalization::deliver(const Pending& p) {
  // The planar ambiguity's pose was chosen at the exposure, without the filter
  // (choosePlanarBranch): choosing the one nearer the filter's prediction keeps a filter that
  // started on the wrong branch there.
  bool reinitialised = false;
  const ObservationResult r = fuseCameraObservation(&ekf_, p.pose, &reinitialised);
  if (reinitialised) ++m_.reinitialisations;
  if (r.status == ObservationStatus::kAccepted || r.status == ObservationStatus::kInitialised) {
    ++m_.observations_accepted;
    fused_unused_.push_back(p.pose.stamp);
  } else {
    ++m_.observations_rejected;
  }
}

bool CameraLocalization::estimate(double t_measurement, const Vec12& x_ds_true,
                                  bool before_docking, Vec12* x_ds) {
  if (ekf_.stale(t_measurement)) {
    fused_unused_.clear();  // a hold uses no DS estimate
    ++m_.hold_control_periods;
    if (!acquired_) return false;  // still acquiring: not a stale period
    if (!stale_run_) ++m_.stale_periods;
    stale_run_ = true;
    ++stale_run_periods_;
    m_.longest_stale = std::max(m_.longest_stale, stale_run_periods_ * control_period_);
    return false;
  }
  if (!acquired_) m_.acquisition_time = t_measurement;
  acquired_ = true;
  search_.stop();
  for (double exposure : fused_unused_) m_.image_to_command_ms.push_back(1e3 * (now_ - exposure));
  fused_unused_.clear();
  stale_run_ = false;
  stale_run_periods_ = 0;
  *x_ds = ekf_.dsState(t_measurement);
  if (before_docking) {
    const double e_pos = (x_ds->segment<3>(idx::kPos) - x_ds_true.segment<3>(idx::kPos)).norm();
    const double e_att = rotationAngleBetween(poseOf(*x_ds).R(), poseOf(x_ds_true).R());
    error_sq_pos_ += e_pos * e_pos;
    error_sq_att_ += e_att * e_att;
    ++m_.error_samples;
    m_.position_error_at_docking = e_pos;
    m_.attitude_error_at_docking = e_att;
  }
  return true;
}

AcousticFixSource::AcousticFixSource(const AcousticFixSettings& settings, unsigned seed)
    : s_(settings), rng_(seed ^ 0x5bd1e995u) {}

bool AcousticFixSource::sample(double t, const Vec12& x_ds_true) {
  if (!s_.enabled || !std::isfinite(t)) return false;
  const double period = 1.0 / s_.rate;
  if (t >= static_cast<double>(next_) * period - kEps && x_ds_true.allFinite()) {
    std::normal_distribution<double> n(0.0, 1.0);
    DsFix fix;
    fix.stamp = t;
    fix.position = x_ds_true.segment<3>(idx::kPos);
    for (int i = 0; i < 3; ++i) fix.position(i) += s_.position_sigma * n(rng_);
    fix.yaw = wrapAngle(x_ds_true(idx::kAtt + 2) + s_.yaw_sigma * n(rng_));
    pending_.emplace_back(t + s_.latency, fix);
    next_ = static_cast<long>(std::floor(t / period + kEps)) + 1;
  }
  bool fresh = false;
  while (!pending_.empty() && pending_.front().first <= t + kEps) {
    newest_ = pending_.front().second;
    has_newest_ = fresh = true;
    pending_.pop_front();
  }
  return fresh;
}

Vec3 AcquisitionSearch::viewpoint(const DsFix& fix) const {
  const Mat3 r_ds = rotation(Vec3(0.0, 0.0, fix.yaw));
  const Mat3 r_dp = r_ds * dp_in_ds_.R();
  const Vec3 p_dp = fix.position + r_ds * dp_in_ds_.p;
  return p_dp - s_.view_distance * r_dp.col(0);
}

HoldReference AcquisitionSearch::reference(double t, const Vec12& x_auv, const Vec3* ds_position) {
  return reference(t, x_auv, ds_position, -std::numeric_limits<double>::infinity(), nullptr);
}

HoldReference AcquisitionSearch::reference(double t, const Vec12& x_auv, const Vec3* ds_position,
                                           double ds_position_stamp, const DsFix* acoustic) {
  HoldReference ref;
  if (!s_.enabled || !x_auv.allFinite() || !std::isfinite(t)) return ref;
  const double yaw = x_auv(idx::kAtt + 2);
  if (!searching_) {
    searching_ = true;
    t0_ = t;
    yaw0_ = yaw;
  }
  ref.active = true;
  const Vec3 p_auv = x_auv.segment<3>(idx::kPos);
  const bool camera_fix = ds_position != nullptr && ds_position->allFinite();
  if (acoustic != nullptr && acoustic->position.allFinite() && std::isfinite(acoustic->yaw)) {
    // The DS position of the newer fix, the heading of the acoustic one (a far camera pose
    // fixes the DS's attitude poorly). Face the DS. Inside the view cone nearer than the
    // viewpoint the tags face the camera already: stay. Else fly to the viewpoint, slowing
    // down over the last 0.5 m.
    DsFix fix = *acoustic;
    if (camera_fix && ds_position_stamp > acoustic->stamp) {
      fix.position = *ds_position;
      fix.stamp = ds_position_stamp;
    }
    ref.acoustic = true;
    const Vec3 d = fix.position - p_auv;
    ref.yaw = std::atan2(d.y(), d.x());
    // The cone's apex is the DS (its tags), its axis the approach axis.
    const Vec3 view = viewpoint(fix);
    const Mat3 r_dp = rotation(Vec3(0.0, 0.0, fix.yaw)) * dp_in_ds_.R();
    const Vec3 axis = -r_dp.col(0);
    const Vec3 a = p_auv - fix.position;
    const double along = a.dot(axis);
    const double off_axis = (a - along * axis).norm();
    if (along > 0.0 && along <= (view - fix.position).dot(axis) &&
        off_axis <= along * std::tan(s_.view_cone)) {
      return ref;
    }
    const Vec3 e = view - p_auv;
    const double dist = e.norm();
    if (dist > 1e-6) ref.velocity_world = s_.transit_speed * std::min(1.0, dist / 0.5) * e / dist;
    return ref;
  }
  if (camera_fix) {
    const Vec3 d = *ds_position - p_auv;
    ref.yaw = std::atan2(d.y(), d.x());
    const double range = d.norm();
    if (range > s_.standoff && std::abs(wrapAngle(yaw - ref.yaw)) <= s_.facing_tolerance) {
      ref.velocity_world = s_.speed * d / range;
    }
    return ref;
  }
  ref.yaw = yaw0_ + s_.scan_amplitude * std::sin(2.0 * M_PI * (t - t0_) / s_.scan_period);
  return ref;
}

HoldReference CameraLocalization::holdReference(double t_measurement, const Vec12& x_auv_measured) {
  const double age = ekf_.age(t_measurement);
  HoldReference ref;
  if (!ekf_.initialised() || !std::isfinite(age)) {
    ref = search_.reference(t_measurement, x_auv_measured, nullptr,
                            -std::numeric_limits<double>::infinity(), acoustic_.newest());
  } else {
    // The position at the newest accepted pose: a stale estimate's prediction beyond it drifts
    // with a velocity nothing has confirmed.
    const Vec3 p = ekf_.filterState(t_measurement - age).head<3>();
    ref = search_.reference(t_measurement, x_auv_measured, &p, t_measurement - age,
                            acoustic_.newest());
  }
  if (ref.acoustic) ++m_.acoustic_search_periods;
  return ref;
}

LocalizationMetrics CameraLocalization::metrics(double end_time, bool docked) const {
  LocalizationMetrics m = m_;
  if (!docked) {
    m.position_error_at_docking = m.attitude_error_at_docking = std::numeric_limits<double>::quiet_NaN();
  }
  const double since = end_time - (m.frames_detected > 0 ? last_detection_t_ : 0.0);
  m.longest_dropout = std::max(m.longest_dropout, since);
  if (m.error_samples > 0) {
    m.position_error_rms = std::sqrt(error_sq_pos_ / m.error_samples);
    m.attitude_error_rms = std::sqrt(error_sq_att_ / m.error_samples);
  }
  return m;
}

}  // namespace auv_docking
