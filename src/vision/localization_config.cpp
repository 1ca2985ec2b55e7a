#include "auv_docking/vision/localization_config.h"

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "auv_docking/vision/tag_family.h"

namespace auv_docking {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

UnderwaterRendering parseRendering(YamlMap map) {
  UnderwaterRendering r;
  r.background = map.getDouble("background", 0.0, 255.0);
  r.tag_white = map.getDouble("tag_white", 0.0, 255.0);
  r.tag_black = map.getDouble("tag_black", 0.0, 255.0);
  if (!(r.tag_white > r.tag_black))
    map.fail("tag_white", "must be above tag_black (" + formatNumber(r.tag_black) + "), got " +
                              formatNumber(r.tag_white));
  r.attenuation = map.getDouble("attenuation", 0.0, 100.0);
  r.blur_sigma = map.getDouble("blur_sigma", 0.0, 50.0);
  r.noise_sigma = map.getDouble("noise_sigma", 0.0, 255.0);
  r.near_clip = map.getPositive("near_clip", 10.0);
  map.finish();
  return r;
}

CameraSettings parseCamera(YamlMap map) {
  CameraSettings c;
  c.width = map.getInt("width", 1, 100000);
  c.height = map.getInt("height", 1, 100000);
  c.rate = map.getPositive("rate", 1000.0);
  c.latency = map.getDouble("latency", 0.0, 10.0);
  c.rendering = parseRendering(map.getMap("rendering"));
  map.finish();
  return c;
}

TagSpec parseTag(YamlMap map, const TagFamily& family) {
  TagSpec tag;
  tag.id = map.getInt("id", 0, family.codes() - 1);
  tag.size = map.getPositive("size", 10.0);
  const Eigen::VectorXd pose = map.getVector("pose", 6, -kInf, kInf);
  for (int i = 3; i < 6; ++i) {
    if (std::abs(pose(i)) > 2.0 * M_PI + 1e-9)
      map.fail("pose[" + std::to_string(i) + "]",
               "angles are in radians and must be in [-2pi, 2pi], got " + formatNumber(pose(i)));
  }
  tag.pose_in_ds = Pose::fromVec6(pose);
  map.finish();
  return tag;
}

TagLayout parseTags(YamlMap map) {
  TagLayout layout;
  layout.family = map.getChoice("family", {"tag36h11"});
  const TagFamily family(layout.family);
  YamlMap tags = map.getMap("layout");
  if (tags.keys().empty()) map.fail("layout", "has no tags; at least one is needed");
  std::set<int> ids;
  for (const std::string& name : tags.keys()) {
    layout.tags.push_back(parseTag(tags.getMap(name), family));
    if (!ids.insert(layout.tags.back().id).second)
      tags.fail(name, "id " + std::to_string(layout.tags.back().id) + " is used by another tag");
  }
  tags.finish();
  map.finish();
  return layout;
}

DetectorSettings parseDetector(YamlMap map) {
  DetectorSettings d;
  d.decimate = map.getDouble("decimate", 1.0, 16.0);
  d.near_decimate = map.getDouble("near_decimate", 1.0, 16.0);
  d.near_range = map.getDouble("near_range", 0.0, 100.0);
  d.window_margin = map.getDouble("window_margin", 0.0, 10000.0);
  d.blur_sigma = map.getDouble("blur_sigma", 0.0, 20.0);
  d.refine_edges = map.getBool("refine_edges");
  d.threads = map.getInt("threads", 1, 64);
  d.max_hamming = map.getInt("max_hamming", 0, 3);
  d.min_decision_margin = map.getDouble("min_decision_margin", 0.0, 1e6);
  d.corner_sigma = map.getPositive("corner_sigma", 100.0);
  d.level_sigma = map.getDouble("level_sigma_deg", 0.0, 90.0) * M_PI / 180.0;
  map.finish();
  return d;
}

DsEkfSettings parseEstimator(YamlMap map) {
  DsEkfSettings e;
  e.accel_noise_linear = map.getPositive("accel_noise_linear");
  e.accel_noise_angular = map.getPositive("accel_noise_angular");
  e.gate_chi2 = map.getPositive("gate_chi2");
  e.buffer_window = map.getDouble("buffer_window", 0.0, 60.0);
  e.stale_age = map.getPositive("stale_age");
  e.stale_position_sigma = map.getPositive("stale_position_sigma");
  e.initial_velocity_sigma = map.getPositive("initial_velocity_sigma");
  e.initial_angular_rate_sigma = map.getPositive("initial_angular_rate_sigma");
  e.odometry_window = map.getDouble("odometry_window", 0.0, 1.0);
  map.finish();
  return e;
}

SearchSettings parseSearch(YamlMap map) {
  SearchSettings s;
  s.enabled = map.getBool("enabled");
  s.standoff = map.getDouble("standoff", 0.0, 100.0);
  s.speed = map.getDouble("speed", 0.0, 2.0);
  s.facing_tolerance = map.getDouble("facing_tolerance_deg", 0.0, 180.0) * M_PI / 180.0;
  s.scan_amplitude = map.getDouble("scan_amplitude_deg", 0.0, 180.0) * M_PI / 180.0;
  s.scan_period = map.getPositive("scan_period", 3600.0);
  s.view_distance = map.getDouble("view_distance", 0.0, 100.0);
  s.transit_speed = map.getDouble("transit_speed", 0.0, 2.0);
  s.view_cone = map.getDouble("view_cone_deg", 0.0, 89.0) * M_PI / 180.0;
  map.finish();
  return s;
}

AcousticFixSettings parseAcousticFix(YamlMap map) {
  AcousticFixSettings a;
  a.enabled = map.getBool("enabled");
  a.rate = map.getPositive("rate", 100.0);
  a.latency = map.getDouble("latency", 0.0, 60.0);
  a.position_sigma = map.getDouble("position_sigma", 0.0, 100.0);
  a.yaw_sigma = map.getDouble("yaw_sigma_deg", 0.0, 180.0) * M_PI / 180.0;
  map.finish();
  return a;
}

}  // namespace

LocalizationConfig parseLocalizationConfig(YamlMap map) {
  LocalizationConfig config;
  config.camera = parseCamera(map.getMap("camera"));
  config.tags = parseTags(map.getMap("tags"));
  config.detector = parseDetector(map.getMap("detector"));
  config.estimator = parseEstimator(map.getMap("estimator"));
  config.search = parseSearch(map.getMap("search"));
  config.acoustic_fix = parseAcousticFix(map.getMap("acoustic_fix"));
  map.finish();
  return config;
}

LocalizationConfig loadLocalizationConfig(const std::string& file) {
  return parseLocalizationConfig(YamlMap(loadYamlFile(file), "", file));
}

}  // namespace auv_docking
