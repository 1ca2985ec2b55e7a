#pragma once
// ROS parameters shared by the SIL nodes: the config files of a run and the MPC switches that the
// launch file may override. Bad values throw ConfigError naming the parameter and the value.
#include <ros/node_handle.h>
#include <ros/time.h>

#include <optional>
#include <string>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {

/** Throttle of a log message on the wall clock. roscpp's *_THROTTLE macros use ros::Time: under
 *  use_sim_time they drop every message before simulated time `period`, and in lockstep the
 *  simulated time runs at any pace. */
struct WallThrottle {
  double period;
  double last = -1.0;
  /** Whether a message may be printed now (and then it counts as printed). */
  bool due() {
    const double now = ros::WallTime::now().toSec();
    if (last >= 0.0 && now - last < period) return false;
    last = now;
    return true;
  }
};

/** A required string parameter (a file path); throws ConfigError if unset, empty or not a string. */
std::string requiredStringParam(const ros::NodeHandle& nh, const std::string& name);

/** An optional string parameter: unset → fallback; a string → it; any other type (a number, a
 *  bool: `localization:=true`) throws ConfigError "<ns>/<name>: expected a string, got ...". */
std::string stringParam(const ros::NodeHandle& nh, const std::string& name, const std::string& fallback);

/** An optional bool parameter: unset or "" → nullopt; true/false or "true"/"false" → the value;
 *  anything else throws ConfigError "<ns>/<name>: expected true or false, got ...". */
std::optional<bool> optionalBoolParam(const ros::NodeHandle& nh, const std::string& name);

/** An optional double parameter: unset or "" → fallback; a number within [lo, hi] → it;
 *  anything else throws ConfigError. */
double doubleParam(const ros::NodeHandle& nh, const std::string& name, double fallback, double lo,
                   double hi);

/** MPC settings of the run: ~mpc_config, then the overrides of ~scenario_file (if set), then the
 *  ROS parameters ~predict, ~ds_fov, ~auv_fov, ~soft, ~time_budget_ms (if set). */
MpcSettings loadMpcSettingsFromParams(const ros::NodeHandle& pnh);

/** Real-time memory: unless ~lock_memory is false, lock the process's pages in RAM
 *  (mlockall(MCL_CURRENT | MCL_FUTURE)), so that a control period never waits for a page to be
 *  brought back (a kernel running DAMON with a "pageout" scheme evicts the code pages of an
 *  idle-looking process, and a solve then stalls on page faults; results/README.md). A failure
 *  (no CAP_IPC_LOCK, RLIMIT_MEMLOCK) is a warning, not an error. Returns whether memory is locked. */
bool lockMemoryForRealTime(const ros::NodeHandle& pnh, const char* node);

/** Real-time scheduling: SCHED_FIFO at ~realtime_priority (integer 0-99, default
 *  `default_priority`; 0 = normal scheduling) for every thread of the process, so that the
 *  control loop is not preempted by the other nodes on a 2-core machine. A failure (no
 *  CAP_SYS_NICE) is a warning; a bad value throws ConfigError naming the parameter. Returns the
 *  priority in effect (0 if none). */
int setRealTimePriority(const ros::NodeHandle& pnh, const char* node, int default_priority);

/** ~vehicle_config. */
VehicleConfig loadVehicleConfigFromParams(const ros::NodeHandle& pnh);

}  // namespace auv_docking
