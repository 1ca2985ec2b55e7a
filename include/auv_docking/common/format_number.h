#pragma once
#include <charconv>
#include <cmath>
#include <string>

namespace auv_docking {

/** Shortest text that reads back as the same double (e.g. "0.1", "-40", "1e-04"); NaN and the
 *  infinities as YAML writes them (".nan", ".inf", "-.inf"). */
inline std::string formatNumber(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, result.ptr);
}

}  // namespace auv_docking
