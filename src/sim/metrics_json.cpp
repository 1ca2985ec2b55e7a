#include "auv_docking/sim/metrics_json.h"

#include <cmath>

#include "auv_docking/model/statistics.h"

namespace auv_docking {

namespace {

using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / M_PI;

Json num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

}  // namespace

void addGroundTruthJson(Json& j, const RunMetrics& m, const GroundTruthJsonKeys& keys) {
  j[keys.violations] = m.fov_exit_samples_either;
  j["fov_samples_before_docking"] = m.pre_docking_samples;
  j["fov_exit_samples_auv_camera"] = m.fov_exit_samples_auv_camera;
  j["fov_exit_share_auv_camera"] = num(m.fov_exit_share_auv_camera);
  j["fov_exit_samples_ds_camera"] = m.fov_exit_samples_ds_camera;
  j["fov_exit_share_ds_camera"] = num(m.fov_exit_share_ds_camera);
  j["fov_worst_excess_deg_auv_camera"] = num(kDeg * m.fov_worst_excess_auv_camera);
  j["fov_worst_excess_deg_ds_camera"] = num(kDeg * m.fov_worst_excess_ds_camera);
  if (keys.worst_distance_outside) {
    j["fov_worst_distance_outside_m"] = num(m.fov_worst_distance_outside);
  }
  j["peak_roll_deg"] = num(kDeg * m.peak_roll);
  j["peak_pitch_deg"] = num(kDeg * m.peak_pitch);
}

Json localizationJson(const LocalizationMetrics& c) {
  Json j;
  j["frames"] = c.frames;
  j["frames_detected"] = c.frames_detected;
  j["detection_rate"] = num(c.detectionRate());
  j["longest_dropout_s"] = num(c.longest_dropout);
  j["position_error_rms_m"] = num(c.position_error_rms);
  j["attitude_error_rms_rad"] = num(c.attitude_error_rms);
  j["position_error_at_docking_m"] = num(c.position_error_at_docking);
  j["attitude_error_at_docking_rad"] = num(c.attitude_error_at_docking);
  j["detection_ms_median"] = num(quantile(c.detection_ms, 0.5));
  j["detection_ms_p99"] = num(quantile(c.detection_ms, 0.99));
  j["image_to_command_ms_median"] = num(quantile(c.image_to_command_ms, 0.5));
  j["image_to_command_ms_max"] = num(maxOf(c.image_to_command_ms));
  j["acquisition_time_s"] = num(c.acquisition_time);
  j["stale_periods"] = c.stale_periods;
  j["stale_control_periods"] = c.hold_control_periods;
  j["acoustic_fixes"] = c.acoustic_fixes;
  j["acoustic_search_periods"] =
      c.acoustic_search_periods >= 0 ? Json(c.acoustic_search_periods) : Json(nullptr);
  j["longest_stale_s"] = num(c.longest_stale);
  j["observations_accepted"] = c.observations_accepted;
  j["observations_rejected"] = c.observations_rejected;
  j["reinitialisations"] = c.reinitialisations;
  j["poses_with_alternative"] = c.poses_with_alternative;
  j["alternative_poses"] = c.alternative_poses;
  return j;
}

}  // namespace auv_docking
