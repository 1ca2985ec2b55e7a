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

struct LocalizationConfig {
  CameraSettings camera;
  TagLayout tags;
  DetectorSettings detector;
  DsEkfSettings estimator;
};

/** Parse the file's top-level map (keys camera, tags, detector, estimator). */
LocalizationConfig parseLocalizationConfig(YamlMap map);
/** Load config/camera.yaml (or another file of the same shape). Throws ConfigError. */
LocalizationConfig loadLocalizationConfig(const std::string& file);

}  // namespace auv_docking
