#include "auv_docking/mpc/ipopt_clock.h"

#include <dlfcn.h>
#include <sys/resource.h>
#include <time.h>

#include <atomic>
#include <stdexcept>

#include <IpUtils.hpp>

namespace auv_docking {
namespace {

std::atomic<int> g_clock{static_cast<int>(IpoptClock::kIpopt)};
std::atomic<std::int64_t> g_calls{0};

double wallSeconds() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// What Ipopt 3.11's own CpuTime()/SysTime() return (IpUtils.cpp), for a process in which
// libipopt's definitions cannot be found.
double rusageSeconds(bool system) {
  rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  const timeval& t = system ? usage.ru_stime : usage.ru_utime;
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

using ClockFn = Ipopt::Number (*)();

/** libipopt's own definition of `symbol` (the next one after this library), or null. */
ClockFn ipoptsOwn(const char* symbol) {
  return reinterpret_cast<ClockFn>(dlsym(RTLD_NEXT, symbol));
}

Ipopt::Number ipoptCpuTime() {
  static const ClockFn own = ipoptsOwn("_ZN5Ipopt7CpuTimeEv");
  return own != nullptr ? own() : rusageSeconds(false);
}

Ipopt::Number ipoptSysTime() {
  static const ClockFn own = ipoptsOwn("_ZN5Ipopt7SysTimeEv");
  return own != nullptr ? own() : rusageSeconds(true);
}

}  // namespace

void setIpoptClock(IpoptClock clock) { g_clock.store(static_cast<int>(clock), std::memory_order_relaxed); }

IpoptClock ipoptClock() { return static_cast<IpoptClock>(g_clock.load(std::memory_order_relaxed)); }

IpoptClock ipoptClockFromName(const std::string& name) {
  if (name == "wall") return IpoptClock::kWall;
  if (name == "process") return IpoptClock::kIpopt;
  throw std::invalid_argument("ipopt_clock: must be wall or process, got '" + name + "'");
}

std::int64_t ipoptClockCalls() { return g_calls.load(std::memory_order_relaxed); }

}  // namespace auv_docking

namespace Ipopt {

// These take the place of libipopt's definitions (see ipopt_clock.h).
Number CpuTime() {
  auv_docking::g_calls.fetch_add(1, std::memory_order_relaxed);
  return auv_docking::ipoptClock() == auv_docking::IpoptClock::kWall ? auv_docking::wallSeconds()
                                                                     : auv_docking::ipoptCpuTime();
}

Number SysTime() {
  auv_docking::g_calls.fetch_add(1, std::memory_order_relaxed);
  return auv_docking::ipoptClock() == auv_docking::IpoptClock::kWall ? 0.0
                                                                     : auv_docking::ipoptSysTime();
}

}  // namespace Ipopt
