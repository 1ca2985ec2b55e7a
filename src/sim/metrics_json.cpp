#include "auv_docking/sim/metrics_json.h"

#include <cmath>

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

}  // namespace auv_docking
