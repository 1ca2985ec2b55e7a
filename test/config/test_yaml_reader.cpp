// YamlMap: strict typed getters, one test per kind of error; each asserts that the message names
// the full key path and the offending value.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "auv_docking/config/yaml_reader.h"

namespace auv_docking {
namespace {

const std::string kData = std::string(AUV_DOCKING_SOURCE_DIR) + "/test/config/data/";

/** The ConfigError message of f(), or a failure if it does not throw one. */
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-ConfigError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

/** A map at path `path` over the YAML text. */
YamlMap mapOf(const std::string& yaml, const std::string& path) {
  return YamlMap(YAML::Load(yaml), path);
}

TEST(YamlReader, ReadsEveryTypeAndAcceptsACompleteMap) {
  YamlMap m = mapOf(
      "dt: 0.02\nhorizon: 25\nsoft: true\nname: rk4\nmode: dynamic\nv: [1, 2.5, -3]\n"
      "T: [[1, 2], [3, 4], [5, 6]]\nsub: {k: 7}\n",
      "mpc");
  EXPECT_DOUBLE_EQ(m.getDouble("dt", 0.0, 1.0), 0.02);
  EXPECT_EQ(m.getInt("horizon", 1, 500), 25);
  EXPECT_TRUE(m.getBool("soft"));
  EXPECT_EQ(m.getString("name"), "rk4");
  EXPECT_EQ(m.getChoice("mode", {"fixed", "dynamic"}), "dynamic");
  const Eigen::VectorXd v = m.getVector("v", 3, -10.0, 10.0);
  EXPECT_EQ(v, Eigen::Vector3d(1.0, 2.5, -3.0));
  const Eigen::MatrixXd T = m.getMatrix("T", 3, 2);
  ASSERT_EQ(T.rows(), 3);
  ASSERT_EQ(T.cols(), 2);
  EXPECT_EQ(T(2, 0), 5.0);  // row, col: a list of rows
  EXPECT_EQ(T(0, 1), 2.0);
  YamlMap sub = m.getMap("sub");
  EXPECT_EQ(sub.path(), "mpc.sub");
  EXPECT_EQ(sub.getInt("k", 0, 10), 7);
  EXPECT_NO_THROW(sub.finish());
  EXPECT_NO_THROW(m.finish());
}

TEST(YamlReader, LocateGivesTheLineOfANestedKeyAndLeavesTheTreeAsItWas) {
  const YAML::Node root = YAML::Load("a: 1\nsub:\n  inner:\n    x: 2\n  v: [1, 2,\n      3]\n");
  YamlMap m(root, "mpc", "mpc.yaml");
  EXPECT_EQ(m.locate("a"), " (mpc.yaml:1)");
  EXPECT_EQ(m.locate("sub.inner.x"), " (mpc.yaml:4)");
  EXPECT_EQ(m.locate("sub.v[2]"), " (mpc.yaml:6)");
  EXPECT_EQ(m.locate("sub.v[9]"), " (mpc.yaml:5)") << "an index past the end points at the list";
  EXPECT_EQ(m.locate("sub.missing"), " (mpc.yaml)");
  EXPECT_EQ(m.locate("a.b"), " (mpc.yaml)") << "a scalar has no keys";
  // Walking down rebinds nothing: the values read afterwards are the file's.
  EXPECT_EQ(m.getInt("a"), 1);
  YamlMap sub = m.getMap("sub");
  EXPECT_EQ(sub.getMap("inner").getInt("x"), 2);
  EXPECT_EQ(sub.getVector("v", 3, -10, 10)(2), 3.0);
}

TEST(YamlReader, KeysAreListedInFileOrderAndStillMustBeRead) {
  YamlMap m = mapOf("far: {id: 0}\nnear: {id: 1}\nmid: {id: 2}\n", "tags.layout");
  EXPECT_EQ(m.keys(), (std::vector<std::string>{"far", "near", "mid"}));
  m.getMap("far");
  m.getMap("near");
  const std::string msg = errorOf([&] { m.finish(); });
  EXPECT_NE(msg.find("tags.layout.mid: unknown key"), std::string::npos) << msg;
  EXPECT_TRUE(mapOf("", "x").keys().empty());
}

TEST(YamlReader, MissingKeyNamesTheFullPath) {
  YamlMap m = mapOf("dt: 0.02\n", "mpc");
  const std::string msg = errorOf([&] { m.getInt("horizon", 1, 500); });
  EXPECT_NE(msg.find("mpc.horizon: required key is missing"), std::string::npos) << msg;
}

TEST(YamlReader, MissingKeyPointsAtALikelyMisspelling) {
  YamlMap m = mapOf("horizn: 25\n", "mpc");
  const std::string msg = errorOf([&] { m.getInt("horizon", 1, 500); });
  EXPECT_NE(msg.find("mpc.horizon: required key is missing"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'horizn'"), std::string::npos) << msg;
}

TEST(YamlReader, WrongTypeStringWhereNumberExpected) {
  YamlMap m = mapOf("mass: heavy\n", "vehicle");
  const std::string msg = errorOf([&] { m.getDouble("mass", 0.0, 100.0); });
  EXPECT_NE(msg.find("vehicle.mass: expected a number, got heavy"), std::string::npos) << msg;
}

TEST(YamlReader, WrongTypeQuotedNumberIsAString) {
  YamlMap m = mapOf("mass: \"11.5\"\n", "vehicle");
  const std::string msg = errorOf([&] { m.getDouble("mass"); });
  EXPECT_NE(msg.find("vehicle.mass: expected a number, got \"11.5\""), std::string::npos) << msg;
}

TEST(YamlReader, WrongTypeMapWhereListExpected) {
  YamlMap m = mapOf("linear_damping: {surge: 4.03}\n", "vehicle");
  const std::string msg = errorOf([&] { m.getVector("linear_damping", 6, 0.0, 1e3); });
  EXPECT_NE(msg.find("vehicle.linear_damping: expected a list of 6 numbers, got {surge: 4.03}"),
            std::string::npos)
      << msg;
}

TEST(YamlReader, WrongTypeListWhereMapExpected) {
  YamlMap m = mapOf("camera: [0.25, 0, 0]\n", "vehicle");
  const std::string msg = errorOf([&] { m.getMap("camera"); });
  EXPECT_NE(msg.find("vehicle.camera: expected a map, got [0.25, 0, 0]"), std::string::npos)
      << msg;
}

TEST(YamlReader, WrongTypeForBoolAndStringAndNull) {
  YamlMap m = mapOf("soft: maybe\nname: [a, b]\nempty:\n", "mpc");
  std::string msg = errorOf([&] { m.getBool("soft"); });
  EXPECT_NE(msg.find("mpc.soft: expected true or false, got maybe"), std::string::npos) << msg;
  msg = errorOf([&] { m.getString("name"); });
  EXPECT_NE(msg.find("mpc.name: expected a string, got [a, b]"), std::string::npos) << msg;
  msg = errorOf([&] { m.getDouble("empty"); });
  EXPECT_NE(msg.find("mpc.empty: expected a number, got null"), std::string::npos) << msg;
}

TEST(YamlReader, WrongSizeList) {
  YamlMap m = mapOf("linear_damping: [4.03, 6.22]\n", "vehicle");
  const std::string msg = errorOf([&] { m.getVector("linear_damping", 6, 0.0, 1e3); });
  EXPECT_EQ(msg.rfind("vehicle.linear_damping: expected a list of 6 numbers, got [4.03, 6.22]", 0),
            0u)
      << msg;
}

TEST(YamlReader, WrongSizeMatrixRow) {
  YamlMap m = mapOf("tcm: [[1, 2, 3], [4, 5], [7, 8, 9]]\n", "vehicle");
  const std::string msg = errorOf([&] { m.getMatrix("tcm", 3, 3); });
  EXPECT_NE(msg.find("vehicle.tcm[1]: expected a list of 3 numbers"), std::string::npos) << msg;
  EXPECT_NE(msg.find("got [4, 5]"), std::string::npos) << msg;

  YamlMap rows = mapOf("tcm: [[1, 2, 3]]\n", "vehicle");
  const std::string msg_rows = errorOf([&] { rows.getMatrix("tcm", 3, 3); });
  EXPECT_NE(msg_rows.find("vehicle.tcm: expected a list of 3 rows of 3 numbers, got [[1, 2, 3]]"),
            std::string::npos)
      << msg_rows;
}

TEST(YamlReader, OutOfRangeInteger) {
  YamlMap m = mapOf("horizon: -1\nch: 2.5\n", "mpc");
  std::string msg = errorOf([&] { m.getInt("horizon", 1, 500); });
  EXPECT_EQ(msg.rfind("mpc.horizon: must be an integer in [1, 500], got -1", 0), 0u) << msg;
  msg = errorOf([&] { m.getInt("ch", 1, 500); });
  EXPECT_NE(msg.find("mpc.ch: must be an integer in [1, 500], got 2.5"), std::string::npos) << msg;
}

TEST(YamlReader, OutOfRangeDoubleAndVectorElement) {
  YamlMap m = mapOf("dt: 1.5\ndamping: [4.03, -6.22, 5.18]\nbig: 7\n", "mpc");
  std::string msg = errorOf([&] { m.getDouble("dt", 0.001, 1.0); });
  EXPECT_NE(msg.find("mpc.dt: must be in [0.001, 1], got 1.5"), std::string::npos) << msg;
  msg = errorOf([&] { m.getVector("damping", 3, 0.0, std::numeric_limits<double>::infinity()); });
  EXPECT_NE(msg.find("mpc.damping[1]: must be >= 0, got -6.22"), std::string::npos) << msg;
  msg = errorOf([&] { m.getDouble("big", -std::numeric_limits<double>::infinity(), 5.0); });
  EXPECT_NE(msg.find("mpc.big: must be <= 5, got 7"), std::string::npos) << msg;
}

TEST(YamlReader, NonFiniteNumbersAreErrors) {
  YamlMap m = mapOf("a: .nan\nb: .inf\nc: -.inf\nv: [1, .NaN, 3]\nT: [[1, .inf]]\n", "w");
  std::string msg = errorOf([&] { m.getDouble("a"); });
  EXPECT_NE(msg.find("w.a: must be a finite number, got .nan"), std::string::npos) << msg;
  msg = errorOf([&] { m.getDouble("b", -1e9, 1e9); });
  EXPECT_NE(msg.find("w.b: must be a finite number, got .inf"), std::string::npos) << msg;
  msg = errorOf([&] { m.getDoubleOr("c", 0.0, -1e9, 1e9); });
  EXPECT_NE(msg.find("w.c: must be a finite number, got -.inf"), std::string::npos) << msg;
  msg = errorOf([&] { m.getVector("v", 3, -1e9, 1e9); });
  EXPECT_NE(msg.find("w.v[1]: must be a finite number, got .NaN"), std::string::npos) << msg;
  msg = errorOf([&] { m.getMatrix("T", 1, 2); });
  EXPECT_NE(msg.find("w.T[0][1]: must be a finite number, got .inf"), std::string::npos) << msg;
}

TEST(YamlReader, UnknownKeyIsAnError) {
  YamlMap m = mapOf("linear_damping: [1]\ndampnig: 3\n", "vehicle");
  m.getVector("linear_damping", 1, 0.0, 10.0);
  const std::string msg = errorOf([&] { m.finish(); });
  EXPECT_EQ(msg.rfind("vehicle.dampnig: unknown key", 0), 0u) << msg;
  EXPECT_NE(msg.find("got 3"), std::string::npos) << msg;  // the value is named too
}

TEST(YamlReader, UnknownKeySuggestsTheKnownOne) {
  YamlMap m = mapOf("horizon: 25\ninput_weigth: 1e-4\n", "mpc");
  m.getInt("horizon", 1, 500);
  m.getDoubleOr("input_weight", 1e-4, 0.0, 1.0);  // optional, absent: its typo is unknown
  const std::string msg = errorOf([&] { m.finish(); });
  EXPECT_NE(msg.find("mpc.input_weigth: unknown key (did you mean 'input_weight'?)"),
            std::string::npos)
      << msg;
}

TEST(YamlReader, EveryUnknownKeyIsListed) {
  YamlMap m = mapOf("a: 1\nb: 2\nc: 3\n", "top");
  m.getDouble("b");
  const std::string msg = errorOf([&] { m.finish(); });
  EXPECT_NE(msg.find("top.a: unknown key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("top.c: unknown key"), std::string::npos) << msg;
}

TEST(YamlReader, NestedMapsReportTheFullPath) {
  YamlMap root = mapOf("vehicle:\n  camera:\n    fov: {half_angle_deg: abc, extra: 1}\n", "");
  YamlMap vehicle = root.getMap("vehicle");
  YamlMap camera = vehicle.getMap("camera");
  YamlMap fov = camera.getMap("fov");
  EXPECT_EQ(fov.path(), "vehicle.camera.fov");
  std::string msg = errorOf([&] { fov.getDouble("half_angle_deg", 0.0, 90.0); });
  EXPECT_NE(msg.find("vehicle.camera.fov.half_angle_deg: expected a number, got abc"),
            std::string::npos)
      << msg;
  msg = errorOf([&] { fov.finish(); });
  EXPECT_NE(msg.find("vehicle.camera.fov.extra: unknown key"), std::string::npos) << msg;
  msg = errorOf([&] { camera.getDouble("position"); });
  EXPECT_NE(msg.find("vehicle.camera.position: required key is missing"), std::string::npos)
      << msg;
}

TEST(YamlReader, TopLevelKeysHaveNoLeadingDot) {
  YamlMap root = mapOf("vehicle: 3\n", "");
  EXPECT_EQ(root.keyPath("vehicle"), "vehicle");
  const std::string msg = errorOf([&] { root.getMap("vehicle"); });
  EXPECT_EQ(msg.rfind("vehicle: expected a map, got 3", 0), 0u) << msg;
}

TEST(YamlReader, DuplicateKeyIsAnError) {
  const std::string msg = errorOf([&] { mapOf("mass: 1\ninertia: 2\nmass: 3\n", "vehicle"); });
  EXPECT_NE(msg.find("vehicle.mass: duplicate key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
}

TEST(YamlReader, MessagesGiveTheLineOfTheValue) {
  YamlMap m = mapOf("dt: 0.02\n\nhorizon: 0\n", "mpc");
  const std::string msg = errorOf([&] { m.getInt("horizon", 1, 500); });
  EXPECT_NE(msg.find("got 0 (line 3)"), std::string::npos) << msg;
}

TEST(YamlReader, ChoiceMustBeOneOfTheList) {
  YamlMap m = mapOf("integrator: rk45\n", "mpc");
  const std::string msg = errorOf([&] { m.getChoice("integrator", {"euler", "rk4"}); });
  EXPECT_NE(msg.find("mpc.integrator: must be one of [euler, rk4], got 'rk45'"),
            std::string::npos)
      << msg;
}

TEST(YamlReader, OptionalKeysFallBackOnlyWhenAbsent) {
  YamlMap m = mapOf("given: 3\nbad_int: x\nbad_bool: 2\n", "opt");
  EXPECT_DOUBLE_EQ(m.getDoubleOr("absent", 1e-4, 0.0, 1.0), 1e-4);
  EXPECT_EQ(m.getIntOr("absent_int", 5, 1, 10), 5);
  EXPECT_FALSE(m.getBoolOr("absent_bool", false));
  EXPECT_EQ(m.getIntOr("given", 5, 1, 10), 3);
  std::string msg = errorOf([&] { m.getIntOr("bad_int", 5, 1, 10); });
  EXPECT_NE(msg.find("opt.bad_int: must be an integer in [1, 10], got x"), std::string::npos)
      << msg;
  msg = errorOf([&] { m.getBoolOr("bad_bool", true); });
  EXPECT_NE(msg.find("opt.bad_bool: expected true or false, got 2"), std::string::npos) << msg;
}

TEST(YamlReader, FailNamesKeyAndElement) {
  YamlMap m = mapOf("thrust_max: -1\nv: [1, 2,\n    3]\n", "vehicle");
  std::string msg = errorOf([&] { m.fail("thrust_max", "must be greater than thrust_min"); });
  EXPECT_EQ(msg, "vehicle.thrust_max: must be greater than thrust_min (line 1)");
  msg = errorOf([&] { m.fail("v[2]", "must be > 0, got 3"); });
  EXPECT_EQ(msg, "vehicle.v[2]: must be > 0, got 3 (line 3)");
}

TEST(YamlReader, UnparsableFileNamesFileAndLine) {
  const std::string file = kData + "unparsable.yaml";
  const std::string msg = errorOf([&] { loadYamlFile(file); });
  EXPECT_EQ(msg.rfind(file + ":5:", 0), 0u) << msg;
  EXPECT_NE(msg.find("YAML parse error"), std::string::npos) << msg;
}

TEST(YamlReader, MissingFileNamesTheFile) {
  const std::string msg = errorOf([&] { loadYamlFile(kData + "no_such_file.yaml"); });
  EXPECT_NE(msg.find("no_such_file.yaml: cannot open file"), std::string::npos) << msg;
}

TEST(YamlReader, NonMapTopLevelIsAnError) {
  const std::string file = kData + "top_level_list.yaml";
  const std::string msg = errorOf([&] { YamlMap(loadYamlFile(file), "", file); });
  EXPECT_NE(msg.find("top level: expected a map, got [{mass: 11.5}"), std::string::npos) << msg;
  EXPECT_NE(msg.find(file + ":2"), std::string::npos) << msg;
}

TEST(YamlReader, DescribeIsCompactAndShortened) {
  EXPECT_EQ(describe(YAML::Load("{a: [1, 2], b: x}")), "{a: [1, 2], b: x}");
  const std::string longest = describe(YAML::Load(std::string("[") + std::string(300, '1') + "]"));
  EXPECT_LE(longest.size(), 80u);
  EXPECT_EQ(longest.substr(longest.size() - 3), "...");
}

TEST(YamlReader, FormatNumberRoundTrips) {
  EXPECT_EQ(formatNumber(0.1), "0.1");
  EXPECT_EQ(formatNumber(-40.0), "-40");
  EXPECT_EQ(formatNumber(M_PI), "3.141592653589793");
  EXPECT_EQ(std::stod(formatNumber(1.0 / 3.0)), 1.0 / 3.0);
  EXPECT_EQ(formatNumber(std::nan("")), ".nan");
  EXPECT_EQ(formatNumber(-HUGE_VAL), "-.inf");
}

}  // namespace
}  // namespace auv_docking
