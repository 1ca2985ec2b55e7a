// config/camera.yaml and its strict loader (vision/localization_config.h): the shipped file, and
// a clear error naming the key and the value for each kind of bad input.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "auv_docking/common/config_error.h"
#include "auv_docking/vision/localization_config.h"

namespace auv_docking {
namespace {

const std::string kFile = std::string(AUV_DOCKING_SOURCE_DIR) + "/config/camera.yaml";

/** The error of the shipped file after `edit`, or "" if it loads. */
std::string errorAfter(const std::function<void(YAML::Node&)>& edit) {
  YAML::Node root = YAML::Clone(loadYamlFile(kFile));
  edit(root);
  try {
    parseLocalizationConfig(YamlMap(root, ""));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(LocalizationConfig, TheShippedFileLoads) {
  const LocalizationConfig c = loadLocalizationConfig(kFile);
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_EQ(c.camera.height, 480);
  EXPECT_DOUBLE_EQ(c.camera.rate, 10.0);
  EXPECT_EQ(c.tags.family, "tag36h11");
  ASSERT_GE(c.tags.tags.size(), 2u);
  // At least two sizes: one for the far range, one for the near.
  double smallest = 1e9, largest = 0.0;
  for (const TagSpec& t : c.tags.tags) {
    smallest = std::min(smallest, t.size);
    largest = std::max(largest, t.size);
  }
  EXPECT_GT(largest, 2.0 * smallest);
  ASSERT_NE(c.tags.find(0), nullptr);
  EXPECT_EQ(c.tags.find(587), nullptr);
}

TEST(LocalizationConfig, AZeroResolutionNamesTheKey) {
  const std::string e = errorAfter([](YAML::Node& r) { r["camera"]["width"] = 0; });
  EXPECT_TRUE(contains(e, "camera.width")) << e;
  EXPECT_TRUE(contains(e, "got 0")) << e;
  const std::string h = errorAfter([](YAML::Node& r) { r["camera"]["height"] = 0; });
  EXPECT_TRUE(contains(h, "camera.height")) << h;
}

TEST(LocalizationConfig, AMissingTagLayoutNamesTheKey) {
  const std::string e = errorAfter([](YAML::Node& r) { r.remove("tags"); });
  EXPECT_TRUE(contains(e, "tags")) << e;
  EXPECT_TRUE(contains(e, "missing")) << e;
  const std::string layout = errorAfter([](YAML::Node& r) { r["tags"].remove("layout"); });
  EXPECT_TRUE(contains(layout, "tags.layout")) << layout;
  const std::string empty =
      errorAfter([](YAML::Node& r) { r["tags"]["layout"] = YAML::Node(YAML::NodeType::Map); });
  EXPECT_TRUE(contains(empty, "tags.layout")) << empty;
  EXPECT_TRUE(contains(empty, "no tags")) << empty;
}

TEST(LocalizationConfig, AnUnknownTagFamilyNamesTheKeyAndTheValue) {
  const std::string e = errorAfter([](YAML::Node& r) { r["tags"]["family"] = "tag25h9"; });
  EXPECT_TRUE(contains(e, "tags.family")) << e;
  EXPECT_TRUE(contains(e, "tag25h9")) << e;
}

TEST(LocalizationConfig, BadTagsNameTheTag) {
  const std::string id = errorAfter([](YAML::Node& r) { r["tags"]["layout"]["far"]["id"] = 587; });
  EXPECT_TRUE(contains(id, "tags.layout.far.id")) << id;
  EXPECT_TRUE(contains(id, "587")) << id;
  const std::string dup = errorAfter([](YAML::Node& r) { r["tags"]["layout"]["near_lower"]["id"] = 1; });
  EXPECT_TRUE(contains(dup, "tags.layout.near_lower")) << dup;
  const std::string size = errorAfter([](YAML::Node& r) { r["tags"]["layout"]["far"]["size"] = 0.0; });
  EXPECT_TRUE(contains(size, "tags.layout.far.size")) << size;
  const std::string typo =
      errorAfter([](YAML::Node& r) { r["tags"]["layout"]["far"]["sizes"] = 0.1; });
  EXPECT_TRUE(contains(typo, "tags.layout.far.sizes")) << typo;
}

TEST(LocalizationConfig, OtherBadValuesNameTheirKeys) {
  const std::string margin =
      errorAfter([](YAML::Node& r) { r["detector"]["max_hamming"] = 4; });
  EXPECT_TRUE(contains(margin, "detector.max_hamming")) << margin;
  const std::string near =
      errorAfter([](YAML::Node& r) { r["detector"]["near_decimate"] = 0.5; });
  EXPECT_TRUE(contains(near, "detector.near_decimate") && contains(near, "0.5")) << near;
  const std::string near_range =
      errorAfter([](YAML::Node& r) { r["detector"]["near_range"] = -1.0; });
  EXPECT_TRUE(contains(near_range, "detector.near_range")) << near_range;
  const std::string window =
      errorAfter([](YAML::Node& r) { r["detector"]["window_margin"] = -5.0; });
  EXPECT_TRUE(contains(window, "detector.window_margin") && contains(window, "-5")) << window;
  const std::string level =
      errorAfter([](YAML::Node& r) { r["detector"]["level_sigma_deg"] = 90.5; });
  EXPECT_TRUE(contains(level, "detector.level_sigma_deg") && contains(level, "90.5")) << level;
  const std::string no_level = errorAfter([](YAML::Node& r) { r["detector"].remove("level_sigma_deg"); });
  EXPECT_TRUE(contains(no_level, "level_sigma_deg")) << no_level;
  const std::string cone =
      errorAfter([](YAML::Node& r) { r["search"]["view_cone_deg"] = 90.0; });
  EXPECT_TRUE(contains(cone, "search.view_cone_deg") && contains(cone, "90")) << cone;
  const std::string fix_rate =
      errorAfter([](YAML::Node& r) { r["acoustic_fix"]["rate"] = 0.0; });
  EXPECT_TRUE(contains(fix_rate, "acoustic_fix.rate")) << fix_rate;
  const std::string fix_missing = errorAfter([](YAML::Node& r) { r.remove("acoustic_fix"); });
  EXPECT_TRUE(contains(fix_missing, "acoustic_fix")) << fix_missing;
  const std::string speed = errorAfter([](YAML::Node& r) { r["search"]["speed"] = 5.0; });
  EXPECT_TRUE(contains(speed, "search.speed") && contains(speed, "5")) << speed;
  const std::string gate = errorAfter([](YAML::Node& r) { r["estimator"]["gate_chi2"] = -3.0; });
  EXPECT_TRUE(contains(gate, "estimator.gate_chi2")) << gate;
  const std::string levels =
      errorAfter([](YAML::Node& r) { r["camera"]["rendering"]["tag_white"] = 10; });
  EXPECT_TRUE(contains(levels, "camera.rendering.tag_white")) << levels;
  const std::string unknown = errorAfter([](YAML::Node& r) { r["camera"]["fps"] = 10; });
  EXPECT_TRUE(contains(unknown, "camera.fps")) << unknown;
  EXPECT_EQ(errorAfter([](YAML::Node&) {}), "");
}

}  // namespace
}  // namespace auv_docking
