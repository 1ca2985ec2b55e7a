#pragma once
#include <sstream>
#include <stdexcept>
#include <string>

namespace auv_docking {

/** A configuration value that is missing, mistyped, of the wrong size, out of range or unknown.
 *  what() names the full key and the value, e.g. "mpc.horizon: must be a positive integer, got -1". */
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
};

/** A number as the error messages show it (the stream's default format, e.g. "0.5", "1e-06"). */
inline std::string valueText(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace auv_docking
