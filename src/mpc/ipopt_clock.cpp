#include "auv_docking/mpc/ipopt_clock.h"

#include <dlfcn.h>
#include <sys/resource.h>
#include <time.h>

#include <atomic>
#include <cstring>

#include <IpUtils.hpp>

namespace auv_docking {
namespace {

std::atomic<int> g_clock{static_cast<int>(IpoptClock::kWall)};
std::atomic<std::int64_t> g_calls{0};

double wallSeconds() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// What Ipopt 3.11's own CpuTime()/SysTime() return (IpUtils.cpp).
double rusageSeconds(bool system) {
  rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  const timeval& t = system ? usage.ru_stime : usage.ru_utime;
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

}  // namespace

void setIpoptClock(IpoptClock clock) { g_clock.store(static_cast<int>(clock), std::memory_order_relaxed); }

IpoptClock ipoptClock() { return static_cast<IpoptClock>(g_clock.load(std::memory_order_relaxed)); }

std::int64_t ipoptClockCalls() { return g_calls.load(std::memory_order_relaxed); }

bool ipoptClockInterposed() {
  // The definition the process resolves for Ipopt::CpuTime (what libipopt's PLT entry binds to)
  // must lie in the same object as this function.
  void* resolved = dlsym(RTLD_DEFAULT, "_ZN5Ipopt7CpuTimeEv");
  Dl_info in_resolved, in_self;
  if (resolved == nullptr || dladdr(resolved, &in_resolved) == 0 ||
      dladdr(reinterpret_cast<void*>(&ipoptClockCalls), &in_self) == 0) {
    return false;
  }
  return in_resolved.dli_fbase == in_self.dli_fbase;
}

}  // namespace auv_docking

namespace Ipopt {

// These replace libipopt's definitions for the whole process (see ipopt_clock.h).
Number CpuTime() {
  auv_docking::g_calls.fetch_add(1, std::memory_order_relaxed);
  return auv_docking::ipoptClock() == auv_docking::IpoptClock::kWall ? auv_docking::wallSeconds()
                                                                     : auv_docking::rusageSeconds(false);
}

Number SysTime() {
  auv_docking::g_calls.fetch_add(1, std::memory_order_relaxed);
  return auv_docking::ipoptClock() == auv_docking::IpoptClock::kWall ? 0.0
                                                                     : auv_docking::rusageSeconds(true);
}

}  // namespace Ipopt
