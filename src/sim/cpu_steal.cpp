#include "auv_docking/sim/cpu_steal.h"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace auv_docking {

double parseProcStatSteal(const std::string& proc_stat, double ticks_per_second) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(ticks_per_second > 0.0)) return nan;
  std::istringstream in(proc_stat);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string name;
    if (!(fields >> name) || name != "cpu") continue;
    // user nice system idle iowait irq softirq steal ...
    long long v = 0;
    for (int i = 0; i < 8; ++i) {
      if (!(fields >> v) || v < 0) return nan;
    }
    return static_cast<double>(v) / ticks_per_second;
  }
  return nan;
}

double cpuStealSeconds() {
  std::ifstream f("/proc/stat");
  if (!f) return std::numeric_limits<double>::quiet_NaN();
  // The aggregate line comes first; no need to read the per-CPU and interrupt lines.
  std::string first;
  std::getline(f, first);
  return parseProcStatSteal(first, static_cast<double>(sysconf(_SC_CLK_TCK)));
}

}  // namespace auv_docking
