#pragma once
// Small helpers shared by the command-line tools in src/tools/ (not part of the library).

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace auv_docking {
namespace tools {

/** The project root: "." when run from it (config/mpc.yaml is there), else the source tree this
 *  tool was built from. */
inline std::string defaultRoot() {
  if (std::ifstream("config/mpc.yaml").good()) return ".";
  std::string here = __FILE__;
  const std::size_t slash = here.rfind("/src/tools/");
  if (slash != std::string::npos) return here.substr(0, slash);
  return ".";
}

/** Linear-interpolated quantile q in [0, 1]; NaN for an empty sample. */
inline double quantileOf(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos)), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

inline double maxOf(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
}

/** A JSON number (null when not finite) with `precision` significant digits. */
inline std::string jnum(double v, int precision) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

}  // namespace tools
}  // namespace auv_docking
