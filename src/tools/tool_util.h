#pragma once
// Small helpers shared by the command-line tools in src/tools/ (not part of the library).

#include <fstream>
#include <string>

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

}  // namespace tools
}  // namespace auv_docking
