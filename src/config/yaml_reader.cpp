#include "auv_docking/config/yaml_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <utility>

namespace auv_docking {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxDescribed = 72;

bool isQuoted(const YAML::Node& n) { return n.Tag() == "!"; }

/** An unquoted scalar that reads as a double (YAML's .inf / .nan included). */
bool readDouble(const YAML::Node& n, double* out) {
  if (!n.IsScalar() || isQuoted(n)) return false;
  try {
    *out = n.as<double>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

bool readInteger(const YAML::Node& n, long long* out) {
  if (!n.IsScalar() || isQuoted(n)) return false;
  try {
    *out = n.as<long long>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

std::string rangeText(double lo, double hi) {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) return "in [" + formatNumber(lo) + ", " + formatNumber(hi) + "]";
  if (has_lo) return ">= " + formatNumber(lo);
  if (has_hi) return "<= " + formatNumber(hi);
  return "";
}

std::string numbersText(int n) {
  return std::to_string(n) + (n == 1 ? " number" : " numbers");
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/** The candidate closest to `word` if it is close enough to be a typo of it, else "". */
std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 4) + 1;
  for (const auto& c : candidates) {
    // A key that contains the other (e.g. "tolerance" for "dock_tolerance") counts as close.
    const bool nested = std::min(word.size(), c.size()) >= 4 &&
                        (c.find(word) != std::string::npos || word.find(c) != std::string::npos);
    const std::size_t d = nested ? 1 : editDistance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

}  // namespace

std::string describe(const YAML::Node& node) {
  std::string s;
  if (!node.IsDefined()) {
    s = "nothing";
  } else if (node.IsNull()) {
    s = "null";
  } else if (node.IsScalar()) {
    s = isQuoted(node) ? "\"" + node.Scalar() + "\"" : node.Scalar();
  } else if (node.IsSequence()) {
    s = "[";
    for (std::size_t i = 0; i < node.size() && s.size() <= kMaxDescribed; ++i)
      s += (i ? ", " : "") + describe(node[i]);
    s += "]";
  } else if (node.IsMap()) {
    s = "{";
    bool first = true;
    for (const auto& kv : node) {
      if (s.size() > kMaxDescribed) break;
      s += (first ? "" : ", ") + describe(kv.first) + ": " + describe(kv.second);
      first = false;
    }
    s += "}";
  }
  if (s.size() > kMaxDescribed) s = s.substr(0, kMaxDescribed) + "...";
  return s;
}

YAML::Node loadYamlFile(const std::string& file) {
  try {
    return YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ConfigError(file + ": cannot open file");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": YAML parse error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": cannot read YAML: " + e.what());
  }
}

YamlMap::YamlMap(const YAML::Node& node, std::string path, std::string file)
    : path_(std::move(path)), file_(std::move(file)) {
  if (!node.IsDefined() || node.IsNull()) {
    node_ = YAML::Node(YAML::NodeType::Map);
    return;
  }
  node_ = node;
  if (!node.IsMap()) {
    throw ConfigError((path_.empty() ? std::string("top level") : path_) + ": expected a map, got " +
                      describe(node) + where(node));
  }
  std::set<std::string> seen;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar())
      throw ConfigError((path_.empty() ? std::string("top level") : path_) +
                        ": keys must be plain names, got " + describe(kv.first) + where(kv.first));
    const std::string key = kv.first.Scalar();
    if (!seen.insert(key).second)
      throw ConfigError(keyPath(key) + ": duplicate key" + where(kv.first));
  }
}

bool YamlMap::has(const std::string& key) const {
  const YAML::Node& map = node_;
  return map[key].IsDefined();
}

std::vector<std::string> YamlMap::keys() const {
  std::vector<std::string> out;
  for (const auto& kv : node_) out.push_back(kv.first.Scalar());
  return out;
}

std::string YamlMap::keyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string YamlMap::where(const YAML::Node& at) const {
  YAML::Mark mark = at.IsDefined() ? at.Mark() : YAML::Mark::null_mark();
  if (mark.is_null()) mark = node_.Mark();
  if (mark.is_null()) return file_.empty() ? "" : " (" + file_ + ")";
  const std::string line = std::to_string(mark.line + 1);
  return file_.empty() ? " (line " + line + ")" : " (" + file_ + ":" + line + ")";
}

void YamlMap::fail(const std::string& key, const std::string& what) const {
  const YAML::Node& map = node_;
  YAML::Node at = map[key.substr(0, key.find('['))];
  // "key[i]" or "key[i][j]": point at the element when it exists.
  for (std::size_t open = key.find('['); open != std::string::npos && at.IsSequence();
       open = key.find('[', open + 1)) {
    const std::size_t i = std::strtoul(key.c_str() + open + 1, nullptr, 10);
    if (i >= at.size()) break;
    at = at[i];
  }
  throw ConfigError(keyPath(key) + ": " + what + where(at));
}

std::string YamlMap::locate(const std::string& dotted_key) const {
  // Walk down by copy-constructing each child: assigning one yaml-cpp node to another rebinds
  // the tree it belongs to.
  const std::string not_found = file_.empty() ? "" : " (" + file_ + ")";
  std::vector<YAML::Node> chain{node_};
  std::size_t begin = 0;
  for (;;) {
    const std::size_t dot = dotted_key.find('.', begin);
    const std::string part = dotted_key.substr(begin, dot == std::string::npos ? dot : dot - begin);
    const YAML::Node& here = chain.back();
    if (!here.IsMap()) return not_found;
    const YAML::Node child = here[part.substr(0, part.find('['))];
    if (!child.IsDefined()) return not_found;
    chain.push_back(child);
    for (std::size_t open = part.find('['); open != std::string::npos; open = part.find('[', open + 1)) {
      const YAML::Node& seq = chain.back();
      const std::size_t k = std::strtoul(part.c_str() + open + 1, nullptr, 10);
      if (!seq.IsSequence() || k >= seq.size()) break;
      const YAML::Node element = seq[k];
      chain.push_back(element);
    }
    if (dot == std::string::npos) return where(chain.back());
    begin = dot + 1;
  }
}

YAML::Node YamlMap::lookup(const std::string& key) {
  used_.insert(key);
  const YAML::Node& map = node_;
  YAML::Node value = map[key];
  if (value.IsDefined()) return value;
  std::vector<std::string> unread;
  for (const auto& kv : node_) {
    if (!used_.count(kv.first.Scalar())) unread.push_back(kv.first.Scalar());
  }
  const std::string typo = closest(key, unread);
  throw ConfigError(keyPath(key) + ": required key is missing" +
                    (typo.empty() ? std::string() : " (is '" + typo + "' a misspelling of it?)") +
                    where(node_));
}

double YamlMap::getDouble(const std::string& key) { return getDouble(key, -kInf, kInf); }

double YamlMap::getDouble(const std::string& key, double lo, double hi) {
  const YAML::Node n = lookup(key);
  double v = 0.0;
  if (!readDouble(n, &v)) fail(key, "expected a number, got " + describe(n));
  if (!std::isfinite(v)) fail(key, "must be a finite number, got " + describe(n));
  if (v < lo || v > hi) fail(key, "must be " + rangeText(lo, hi) + ", got " + describe(n));
  return v;
}

double YamlMap::getPositive(const std::string& key, double hi) {
  const double v = getDouble(key);
  if (!(v > 0.0) || v > hi)
    fail(key, "must be > 0" + (std::isfinite(hi) ? " and <= " + formatNumber(hi) : "") + ", got " +
                  formatNumber(v));
  return v;
}

int YamlMap::getInt(const std::string& key) {
  const YAML::Node n = lookup(key);
  long long v = 0;
  if (!readInteger(n, &v) || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    fail(key, "expected an integer, got " + describe(n));
  return static_cast<int>(v);
}

int YamlMap::getInt(const std::string& key, int lo, int hi) {
  const YAML::Node n = lookup(key);
  long long v = 0;
  if (!readInteger(n, &v) || v < lo || v > hi)
    fail(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "], got " + describe(n));
  return static_cast<int>(v);
}

bool YamlMap::getBool(const std::string& key) {
  const YAML::Node n = lookup(key);
  bool v = false;
  bool ok = n.IsScalar() && !isQuoted(n);
  if (ok) {
    try {
      v = n.as<bool>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok) fail(key, "expected true or false, got " + describe(n));
  return v;
}

std::string YamlMap::getString(const std::string& key) {
  const YAML::Node n = lookup(key);
  if (!n.IsScalar()) fail(key, "expected a string, got " + describe(n));
  return n.Scalar();
}

std::string YamlMap::getChoice(const std::string& key, const std::vector<std::string>& choices) {
  const std::string v = getString(key);
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string list;
    for (std::size_t i = 0; i < choices.size(); ++i) list += (i ? ", " : "") + choices[i];
    fail(key, "must be one of [" + list + "], got '" + v + "'");
  }
  return v;
}

Eigen::VectorXd YamlMap::getVector(const std::string& key, int size, double lo, double hi) {
  const YAML::Node n = lookup(key);
  if (!n.IsSequence() || static_cast<int>(n.size()) != size)
    fail(key, "expected a list of " + numbersText(size) + ", got " + describe(n));
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    const YAML::Node e = n[i];
    const std::string at = keyPath(key) + "[" + std::to_string(i) + "]";
    if (!readDouble(e, &v(i)))
      throw ConfigError(at + ": expected a number, got " + describe(e) + where(e));
    if (!std::isfinite(v(i)))
      throw ConfigError(at + ": must be a finite number, got " + describe(e) + where(e));
    if (v(i) < lo || v(i) > hi)
      throw ConfigError(at + ": must be " + rangeText(lo, hi) + ", got " + describe(e) + where(e));
  }
  return v;
}

Eigen::MatrixXd YamlMap::getMatrix(const std::string& key, int rows, int cols, double lo,
                                   double hi) {
  const YAML::Node n = lookup(key);
  const std::string shape = std::to_string(rows) + " rows of " + numbersText(cols);
  if (!n.IsSequence() || static_cast<int>(n.size()) != rows)
    fail(key, "expected a list of " + shape + ", got " + describe(n));
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    const YAML::Node row = n[r];
    const std::string row_at = keyPath(key) + "[" + std::to_string(r) + "]";
    if (!row.IsSequence() || static_cast<int>(row.size()) != cols)
      throw ConfigError(row_at + ": expected a list of " + numbersText(cols) + " (row " +
                        std::to_string(r + 1) + " of " + std::to_string(rows) + "), got " +
                        describe(row) + where(row));
    for (int c = 0; c < cols; ++c) {
      const YAML::Node e = row[c];
      const std::string at = row_at + "[" + std::to_string(c) + "]";
      double v = 0.0;
      if (!readDouble(e, &v))
        throw ConfigError(at + ": expected a number, got " + describe(e) + where(e));
      if (!std::isfinite(v))
        throw ConfigError(at + ": must be a finite number, got " + describe(e) + where(e));
      if (v < lo || v > hi)
        throw ConfigError(at + ": must be " + rangeText(lo, hi) + ", got " + describe(e) +
                          where(e));
      m(r, c) = v;
    }
  }
  return m;
}

YamlMap YamlMap::getMap(const std::string& key) {
  const YAML::Node n = lookup(key);
  if (!n.IsMap()) fail(key, "expected a map, got " + describe(n));
  return YamlMap(n, keyPath(key), file_);
}

double YamlMap::getDoubleOr(const std::string& key, double fallback, double lo, double hi) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return getDouble(key, lo, hi);
}

int YamlMap::getIntOr(const std::string& key, int fallback, int lo, int hi) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return getInt(key, lo, hi);
}

bool YamlMap::getBoolOr(const std::string& key, bool fallback) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return getBool(key);
}

void YamlMap::finish() const {
  const std::vector<std::string> known(used_.begin(), used_.end());
  std::string message;
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (used_.count(key)) continue;
    const std::string hint = closest(key, known);
    if (!message.empty()) message += "; ";
    message += keyPath(key) + ": unknown key" +
               (hint.empty() ? std::string() : " (did you mean '" + hint + "'?)") +
               ", got " + describe(kv.second) +
               where(kv.first);
  }
  if (!message.empty()) throw ConfigError(message);
}

}  // namespace auv_docking
