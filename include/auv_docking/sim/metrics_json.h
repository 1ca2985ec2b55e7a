#pragma once
// The run metrics of model/docking_metrics.h as JSON, written alike by every runner (the ROS run
// recorder, evaluate, montecarlo). The model library stays free of JSON; nlohmann-json is
// header-only.
#include <nlohmann/json.hpp>

#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/sim/camera_localization.h"

namespace auv_docking {

/** The keys that differ between the runners' files (each keeps the names its readers know). */
struct GroundTruthJsonKeys {
  /** Key of the count of samples with the other vehicle outside either camera's pyramid. */
  const char* violations = "fov_violation_samples";
  /** Also write fov_worst_distance_outside_m (after the worst excess angles). */
  bool worst_distance_outside = false;
};

/** Add to `j` the ground truth before the first docking: the co-visibility samples and shares per
 *  camera, the worst excess angles [deg], and the AUV's peak roll and pitch [deg]. Numbers that are
 *  not finite are written as null (JSON has no NaN). */
void addGroundTruthJson(nlohmann::ordered_json& j, const RunMetrics& m,
                        const GroundTruthJsonKeys& keys = GroundTruthJsonKeys());

/** The camera localization's figures of a run (LocalizationMetrics), as the in-process campaign
 *  and the ROS run recorder both write them: frames, frames_detected, detection_rate,
 *  longest_dropout_s, the estimate's errors (RMS and at docking), detection time median and
 *  p99, acquisition, stale periods, and the filter's verdicts. */
nlohmann::ordered_json localizationJson(const LocalizationMetrics& c);

}  // namespace auv_docking
