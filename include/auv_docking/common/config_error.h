#pragma once
#include <stdexcept>
#include <string>

namespace auv_docking {

/** A configuration value that is missing, mistyped, of the wrong size, out of range or unknown.
 *  what() names the full key and the value, e.g. "mpc.horizon: must be a positive integer, got -1". */
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace auv_docking
