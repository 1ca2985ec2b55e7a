#pragma once
// Strict YAML → struct reading: every required key must be present, of the right type and size and
// in range; every key present must be known. Each failure throws ConfigError naming the full key
// path and the offending value. No silent defaults for required values.
#include <yaml-cpp/yaml.h>

#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "auv_docking/common/config_error.h"
#include "auv_docking/common/format_number.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

/** A view of one YAML map that records which keys were read. finish() throws on any key that was
 *  never read (an unknown key, e.g. a typo in a weight name). */
class YamlMap {
 public:
  /** `path` is the dotted prefix used in messages, e.g. "mpc" or "vehicle.auv" ("" for a file's
   *  top level). `file`, if given, is named with the line of each error. A null node is an empty
   *  map; any other non-map node throws. Duplicate keys throw. */
  YamlMap(const YAML::Node& node, std::string path, std::string file = "");

  bool has(const std::string& key) const;
  /** The keys of the map, in file order (for maps whose keys are names the user chooses). */
  std::vector<std::string> keys() const;
  const std::string& path() const { return path_; }
  std::string keyPath(const std::string& key) const;

  double getDouble(const std::string& key);
  /** Required double with a closed range [lo, hi]. */
  double getDouble(const std::string& key, double lo, double hi);
  /** Required number strictly greater than zero and at most hi (NaN fails). */
  double getPositive(const std::string& key,
                     double hi = std::numeric_limits<double>::infinity());
  /** Required integer (any int); its range is the caller's to check. */
  int getInt(const std::string& key);
  int getInt(const std::string& key, int lo, int hi);
  bool getBool(const std::string& key);
  std::string getString(const std::string& key);
  /** Required string that must be one of `choices`. */
  std::string getChoice(const std::string& key, const std::vector<std::string>& choices);
  /** Required fixed-size list of finite doubles, each within [lo, hi]. */
  Eigen::VectorXd getVector(const std::string& key, int size, double lo, double hi);
  /** Required rows × cols matrix given as a list of rows, each entry finite and within [lo, hi]. */
  Eigen::MatrixXd getMatrix(const std::string& key, int rows, int cols,
                            double lo = -std::numeric_limits<double>::infinity(),
                            double hi = std::numeric_limits<double>::infinity());
  /** Nested map. */
  YamlMap getMap(const std::string& key);

  /** Optional variants: return the fallback only when the key is absent (documented optional
   *  keys); a present but bad value still throws. */
  double getDoubleOr(const std::string& key, double fallback, double lo, double hi);
  int getIntOr(const std::string& key, int fallback, int lo, int hi);
  bool getBoolOr(const std::string& key, bool fallback);

  /** Throw ConfigError for every key present but never read. */
  void finish() const;

  /** Throw ConfigError "<path.key>: <what> (<file>:<line>)" for a check the getters cannot express
   *  (e.g. thrust_min < thrust_max). `key` may end in an index, e.g. "inertia[1]". */
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  /** " (<file>:<line>)" of a key below this map, given as a dotted path relative to it (e.g.
   *  "constraints.attitude.max_roll_deg", "weights.q_diag[3]"), for errors found after the
   *  reading (range checks on the filled struct); " (<file>)" when the key is not in the file. */
  std::string locate(const std::string& dotted_key) const;

 private:
  /** The value of a required key (marks it used); throws if absent. */
  YAML::Node lookup(const std::string& key);
  /** " (file:line)" of a node, or of this map when the node has no position. */
  std::string where(const YAML::Node& at) const;
  YAML::Node node_;
  std::string path_;
  std::string file_;
  std::set<std::string> used_;
};

/** Load a YAML file, turning parse errors into ConfigError naming the file. */
YAML::Node loadYamlFile(const std::string& file);

/** parse(map) of the one top-level key `section` of a YAML file (e.g. "mpc" of config/mpc.yaml);
 *  any other top-level key is an error. */
template <typename Parse>
auto loadYamlSection(const std::string& file, const std::string& section, Parse parse) {
  YamlMap root(loadYamlFile(file), "", file);
  auto value = parse(root.getMap(section));
  root.finish();
  return value;
}

/** Render a YAML node compactly for error messages (flow style, long values shortened). */
std::string describe(const YAML::Node& node);

}  // namespace auv_docking
