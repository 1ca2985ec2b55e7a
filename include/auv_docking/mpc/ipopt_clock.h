#pragma once
/**
 * @file ipopt_clock.h
 * @brief An opt-in clock behind Ipopt 3.11's internal timing statistics.
 *
 * Why: Debian's Ipopt 3.11 times ~100 sections of every iteration (each NLP evaluation, each
 * KKT factorisation and solve, the line search, ...) unconditionally, and each start and stop
 * calls Ipopt::CpuTime() and Ipopt::SysTime(), two getrusage(RUSAGE_SELF) system calls. On the
 * docking OCP that is hundreds of system calls per solve, a noticeable share of a solve under a
 * hypervisor (getrusage takes a run-queue lock; results/bench.md, table 4). Ipopt 3.14 (the
 * CasADi comparator's) made this timing optional (option timing_statistics, default no).
 *
 * How: libipopt calls CpuTime() and SysTime() through its PLT, so this library's definitions of
 * the same two functions take their place (ELF symbol interposition: the executables link
 * libauv_docking_mpc before libipopt). Until setIpoptClock() chooses otherwise they forward to
 * libipopt's own definitions, so linking the library changes no clock:
 *  - kIpopt (the default; config/mpc.yaml solver.ipopt_clock: process): libipopt's own
 *    functions (getrusage: user and system CPU time of the process).
 *  - kWall (solver.ipopt_clock: wall): CpuTime() is the monotonic clock (vDSO, no system call)
 *    and SysTime() is 0. Ipopt's "CPU time" statistics and max_cpu_time then mean elapsed time
 *    for every Ipopt problem of the process, which for a real-time controller is the one that
 *    matters; the controller's own budget and solve times use their own clocks either way.
 * The programs that want it (mpc_node, bench_nmpc, evaluate) call setIpoptClock() with the
 * configured choice; a library user who does not, keeps Ipopt's behaviour.
 *
 * ipoptClockCalls() counts the calls that reach these definitions: a solve that leaves it
 * unchanged ran on libipopt's own functions (the interposition did not take, e.g. libipopt was
 * linked first), whatever setIpoptClock() chose.
 */

#include <cstdint>
#include <string>

namespace auv_docking {

enum class IpoptClock { kIpopt, kWall };

/** Selects the clock of Ipopt::CpuTime()/SysTime() for the whole process (thread-safe). */
void setIpoptClock(IpoptClock clock);
IpoptClock ipoptClock();

/** The clock named by config/mpc.yaml solver.ipopt_clock: "wall" or "process" (kIpopt).
 *  Throws std::invalid_argument on another name. */
IpoptClock ipoptClockFromName(const std::string& name);

/** Calls of the interposed Ipopt::CpuTime() and SysTime() so far (whatever the clock). */
std::int64_t ipoptClockCalls();

}  // namespace auv_docking
