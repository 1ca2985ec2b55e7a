#pragma once
// CPU time the hypervisor took from this (virtual) machine: the "steal" column of /proc/stat,
// summed over the CPUs. The real-time SIL run records it per control period, so that a deadline
// miss can be told apart from the controller's own lateness: while a vCPU is stolen, whatever
// runs on it (the controller, the simulator, the transport) stops, and the guest's scheduler
// cannot see it. Linux reports steal in ticks (1/USER_HZ, 10 ms here), so a per-period value is
// 0 or a multiple of the tick; a window of a few periods around a miss is what to look at.
#include <string>

namespace auv_docking {

/** Steal time [s] from the text of /proc/stat (its aggregate "cpu" line, the 8th value, in ticks
 *  of `ticks_per_second`); NaN if the line or the value is missing or malformed. */
double parseProcStatSteal(const std::string& proc_stat, double ticks_per_second);

/** Steal time of this machine so far [s] (/proc/stat); NaN where it cannot be read. */
double cpuStealSeconds();

}  // namespace auv_docking
