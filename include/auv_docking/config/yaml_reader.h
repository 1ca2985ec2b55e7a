#pragma once
// Strict YAML → struct reading: every required key must be present, of the right type and size and
// in range; every key present must be known. Each failure throws ConfigError naming the full key
// path and the offending value. No silent defaults for required values.
#include <yaml-cpp/yaml.h>

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "auv_docking/config/config_error.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

/** A view of one YAML map that records which keys were read. finish() throws on any key that was
 *  never read (an unknown key, e.g. a typo in a weight name). */
class YamlMap {
 public:
  /** `path` is the dotted prefix used in messages, e.g. "mpc" or "vehicle.auv". */
  YamlMap(const YAML::Node& node, std::string path);

  bool has(const std::string& key) const;
  const std::string& path() const { return path_; }
  std::string keyPath(const std::string& key) const;

  double getDouble(const std::string& key);
  /** Required double with a closed range [lo, hi]. */
  double getDouble(const std::string& key, double lo, double hi);
  int getInt(const std::string& key, int lo, int hi);
  bool getBool(const std::string& key);
  std::string getString(const std::string& key);
  /** Required string that must be one of `choices`. */
  std::string getChoice(const std::string& key, const std::vector<std::string>& choices);
  /** Required fixed-size list of finite doubles, each within [lo, hi]. */
  Eigen::VectorXd getVector(const std::string& key, int size, double lo, double hi);
  /** Required rows × cols matrix given as a list of rows. */
  Eigen::MatrixXd getMatrix(const std::string& key, int rows, int cols);
  /** Nested map. */
  YamlMap getMap(const std::string& key);

  /** Optional variants: return the fallback only when the key is absent (documented optional
   *  keys); a present but bad value still throws. */
  double getDoubleOr(const std::string& key, double fallback, double lo, double hi);
  int getIntOr(const std::string& key, int fallback, int lo, int hi);
  bool getBoolOr(const std::string& key, bool fallback);

  /** Throw ConfigError for every key present but never read. */
  void finish() const;

 private:
  const YAML::Node& node(const std::string& key);
  YAML::Node node_;
  std::string path_;
  std::set<std::string> used_;
};

/** Load a YAML file, turning parse errors into ConfigError naming the file. */
YAML::Node loadYamlFile(const std::string& file);

/** Render a YAML node compactly for error messages. */
std::string describe(const YAML::Node& node);

}  // namespace auv_docking
