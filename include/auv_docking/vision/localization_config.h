#pragma once
// config/camera.yaml: the AUV camera's image, the tags on the DS, the detector and the DS state
// estimator (docs/camera.md). Strict like every file of the package: each key is required, an
// unknown key, a bad value, a missing tag layout or an unknown tag family is a ConfigError naming
// the key and the value.
#include <cmath>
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
  /** With an acoustic fix (AcousticFixSettings): fly at up to
   *  `transit_speed` [m/s] to the viewpoint `view_distance` [m] out from the docked pose along
   *  the approach axis (the newer of the fix's and the camera's DS position, the fix's heading),
   *  facing the DS; but stay (facing it) while inside the cone of
   *  half-angle `view_cone` [rad] about that axis and nearer than the viewpoint, where the tags
   *  face the camera already. */
  double view_distance = 1.0;
  double transit_speed = 0.4;
  double view_cone = 30.0 * M_PI / 180.0;
};

/** A coarse fix of the DS's position and heading from outside the camera (docs/camera.md#
 *  acoustic-fix): a USBL on the towing vessel and the DS's compass, sent to the AUV over the
 *  acoustic modem. Only the search uses it; the filter never fuses it. */
struct AcousticFixSettings {
  bool enabled = true;
  /** Fixes per second [Hz], and their age on arrival [s]. */
  double rate = 1.0;
  double latency = 0.5;
  /** σ of the position per axis [m] and of the heading [rad]. */
  double position_sigma = 0.25;
  double yaw_sigma = 5.0 * M_PI / 180.0;
};

struct LocalizationConfig {
  CameraSettings camera;
  TagLayout tags;
  DetectorSettings detector;
  DsEkfSettings estimator;
  SearchSettings search;
  AcousticFixSettings acoustic_fix;
};

/** Parse the file's top-level map (keys camera, tags, detector, estimator, search,
 *  acoustic_fix). */
LocalizationConfig parseLocalizationConfig(YamlMap map);
/** Load config/camera.yaml (or another file of the same shape). Throws ConfigError. */
LocalizationConfig loadLocalizationConfig(const std::string& file);

}  // namespace auv_docking
