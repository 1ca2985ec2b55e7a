#pragma once
/**
 * @file ipopt_clock.h
 * @brief The clock behind Ipopt 3.11's internal timing statistics.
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
 * libauv_docking_mpc before libipopt). They read the clock chosen here, process-wide:
 *  - kWall (default, config/mpc.yaml solver.ipopt_clock: wall): CpuTime() is the monotonic
 *    clock (vDSO, no system call) and SysTime() is 0. Ipopt's "CPU time" statistics and
 *    max_cpu_time then mean elapsed time, which for a real-time controller is the one that
 *    matters; the controller's own budget and solve times use their own clocks either way.
 *  - kProcess: Ipopt's own behaviour (getrusage: user and system CPU time of the process).
 * ipoptClockInterposed() says whether libipopt's calls do reach these definitions.
 */

#include <cstdint>

namespace auv_docking {

enum class IpoptClock { kWall, kProcess };

/** Selects the clock of Ipopt::CpuTime()/SysTime() for the whole process (thread-safe). */
void setIpoptClock(IpoptClock clock);
IpoptClock ipoptClock();

/** Whether the Ipopt::CpuTime that the process resolves (the one libipopt calls) is ours. */
bool ipoptClockInterposed();

/** Calls of our Ipopt::CpuTime() and SysTime() so far (tests and profiles). */
std::int64_t ipoptClockCalls();

}  // namespace auv_docking
