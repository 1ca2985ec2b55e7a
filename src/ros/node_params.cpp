#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/ros/node_params.h"

#include <ros/console.h>
#include <dirent.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <XmlRpcValue.h>

#include <cmath>

#include "auv_docking/common/config_error.h"
#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/mpc/scenario.h"

namespace auv_docking {

bool lockMemoryForRealTime(const ros::NodeHandle& pnh, const char* node) {
  const std::optional<bool> want = optionalBoolParam(pnh, "lock_memory");
  if (want.has_value() && !*want) return false;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    ROS_WARN("%s: could not lock memory (mlockall: %s); page faults may delay control periods "
             "(set %s/lock_memory false to silence this)",
             node, std::strerror(err), pnh.getNamespace().c_str());
    return false;
  }
  return true;
}

int setRealTimePriority(const ros::NodeHandle& pnh, const char* node, int default_priority) {
  int priority = default_priority;
  if (pnh.hasParam("realtime_priority")) {
    XmlRpc::XmlRpcValue v;
    pnh.getParam("realtime_priority", v);
    if (v.getType() != XmlRpc::XmlRpcValue::TypeInt || static_cast<int>(v) < 0 ||
        static_cast<int>(v) > 99) {
      throw ConfigError(pnh.resolveName("realtime_priority") +
                        ": expected an integer in [0, 99] (0 = normal scheduling), got " +
                        v.toXml());
    }
    priority = static_cast<int>(v);
  }
  if (priority <= 0) return 0;
  // Every thread of the process (roscpp's network threads exist already), SCHED_FIFO.
  sched_param sp{};
  sp.sched_priority = priority;
  int failed = 0, err = 0;
  if (DIR* dir = opendir("/proc/self/task")) {
    while (dirent* e = readdir(dir)) {
      if (e->d_name[0] == '.') continue;
      const pid_t tid = static_cast<pid_t>(std::atoi(e->d_name));
      if (sched_setscheduler(tid, SCHED_FIFO, &sp) != 0) {
        ++failed;
        err = errno;
      }
    }
    closedir(dir);
  } else if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    ++failed;
    err = errno;
  }
  if (failed > 0) {
    ROS_WARN("%s: could not set real-time priority %d (sched_setscheduler SCHED_FIFO: %s); other "
             "processes may delay control periods (set %s/realtime_priority 0 to silence this)",
             node, priority, std::strerror(err), pnh.getNamespace().c_str());
    return 0;
  }
  return priority;
}

namespace {

std::string fullName(const ros::NodeHandle& nh, const std::string& name) {
  return nh.resolveName(name);
}

std::string describeParam(XmlRpc::XmlRpcValue& v) {
  std::string s = v.toXml();
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}

}  // namespace

std::string requiredStringParam(const ros::NodeHandle& nh, const std::string& name) {
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(name, v)) {
    throw ConfigError(fullName(nh, name) + ": required ROS parameter is not set");
  }
  if (v.getType() != XmlRpc::XmlRpcValue::TypeString) {
    throw ConfigError(fullName(nh, name) + ": expected a string (a file path), got " +
                      describeParam(v));
  }
  const std::string s = static_cast<std::string>(v);
  if (s.empty()) throw ConfigError(fullName(nh, name) + ": must not be empty");
  return s;
}

std::string stringParam(const ros::NodeHandle& nh, const std::string& name, const std::string& fallback) {
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(name, v)) return fallback;
  if (v.getType() != XmlRpc::XmlRpcValue::TypeString) {
    throw ConfigError(fullName(nh, name) + ": expected a string, got " + describeParam(v));
  }
  return static_cast<std::string>(v);
}

std::optional<bool> optionalBoolParam(const ros::NodeHandle& nh, const std::string& name) {
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(name, v)) return std::nullopt;
  if (v.getType() == XmlRpc::XmlRpcValue::TypeBoolean) return static_cast<bool>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeString) {
    const std::string s = static_cast<std::string>(v);
    if (s.empty()) return std::nullopt;
    if (s == "true" || s == "True") return true;
    if (s == "false" || s == "False") return false;
    throw ConfigError(fullName(nh, name) + ": expected true or false, got '" + s + "'");
  }
  throw ConfigError(fullName(nh, name) + ": expected true or false, got " + describeParam(v));
}

double doubleParam(const ros::NodeHandle& nh, const std::string& name, double fallback, double lo,
                   double hi) {
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(name, v)) return fallback;
  double d = 0.0;
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) {
    d = static_cast<double>(v);
  } else if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) {
    d = static_cast<int>(v);
  } else if (v.getType() == XmlRpc::XmlRpcValue::TypeString &&
             static_cast<std::string>(v).empty()) {
    return fallback;
  } else {
    throw ConfigError(fullName(nh, name) + ": expected a number, got " + describeParam(v));
  }
  if (!std::isfinite(d) || d < lo || d > hi) {
    throw ConfigError(fullName(nh, name) + ": must be in [" + formatNumber(lo) + ", " +
                      formatNumber(hi) + "], got " + formatNumber(d));
  }
  return d;
}

MpcSettings loadMpcSettingsFromParams(const ros::NodeHandle& pnh) {
  const std::string mpc_file = requiredStringParam(pnh, "mpc_config");
  const std::string scenario_file = stringParam(pnh, "scenario_file", "");
  MpcSettings settings = loadRunMpcSettings(mpc_file, scenario_file);
  MpcOverrides o;
  o.predict = optionalBoolParam(pnh, "predict");
  o.ds_fov = optionalBoolParam(pnh, "ds_fov");
  o.auv_fov = optionalBoolParam(pnh, "auv_fov");
  o.soft = optionalBoolParam(pnh, "soft");
  const double budget = doubleParam(pnh, "time_budget_ms", -1.0, 0.0, 1e5);
  if (budget >= 0.0) o.time_budget_ms = budget;
  applyMpcOverrides(o, &settings);
  return settings;
}

VehicleConfig loadVehicleConfigFromParams(const ros::NodeHandle& pnh) {
  return loadVehicleConfig(requiredStringParam(pnh, "vehicle_config"));
}

}  // namespace auv_docking
