#pragma once
// config/camera.yaml: the AUV camera's image, the tags on the DS, the detector and the DS state
// estimator (docs/camera.md). Strict like every file of the package: each key is required, an
// unknown key, a bad value, a missing tag layout or an unknown tag family is a ConfigError naming
// the key and the value.
#include <string>

#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/estimation/ds_state_ekf.h"
#include "auv_docking/vision/camera_settings.h"
#include "auv_docking/vision/tag_detector.h"
#include "auv_docking/vision/tag_layout.h"

namespace auv_docking {

/** What the AUV does while the DS estimate is stale (docs/camera.md#search). */
struct SearchSettings {
  /** false: level and brake in place. */
  bool enabled = true;
  /** With a DS position from an earlier pose: turn to face it and fly toward it at `speed`
   *  [m/s] while farther than `standoff` [m] and facing it within `facing_tolerance` [rad]. */
  double standoff = 2.0;
  double speed = 0.15;
  double facing_tolerance = 0.26;
  /** Without one: sweep the heading sinusoidally by ±scan_amplitude [rad] about the heading the
   *  search began at, with period scan_period [s]. */
  double scan_amplitude = 0.6;
  double scan_period = 10.0;
};

struct LocalizationConfig {
  CameraSettings camera;
  TagLayout tags;
  DetectorSettings detector;
  DsEkfSettings estimator;
  SearchSettings search;
};

/** Parse the file's top-level map (keys camera, tags, detector, estimator, search). */
LocalizationConfig parseLocalizationConfig(YamlMap map);
/** Load config/camera.yaml (or another file of the same shape). Throws ConfigError. */
LocalizationConfig loadLocalizationConfig(const std::string& file);

}  // namespace auv_docking
