#pragma once
/**
 * @file ipopt_ldl.h
 * @brief SparseLdl (sparse_ldl.h) as Ipopt's KKT solver.
 *
 * Debian's Ipopt 3.11 ships MUMPS only, but it is built with the HSL loader, which accepts
 * MA27 entry points at run time (LSL_setMA27). registerSparseLdlWithIpopt() installs
 * MA27-compatible entry points backed by SparseLdl; Ipopt's `linear_solver ma27` then uses
 * them through its own Ma27TSolverInterface (analysis, factorisation with inertia, solves).
 * `linear_system_scaling` must be "none" (MC19 is not available).
 *
 * Ipopt 3.13 and later have no HSL loader API: the package then builds without this solver
 * (cmake/ipopt_kkt.cmake) and sparseLdlAvailable() is false.
 *
 * What Ipopt sees (docs/kkt_solver.md):
 *  - CNTL(1) (Ipopt's ma27_pivtol, raised up to ma27_pivtolmax to repair an inaccurate step):
 *    once raised above the solver's first value, it is the threshold of SparseLdl's pivot test
 *    (SparseLdl::Options::pivot_threshold), so the same matrix is factorised more stably.
 *  - Every factorisation is verified (SparseLdl::Options::verify_tol); one that cannot be made
 *    right is INFO(1) = -5 (singular: Ipopt regularises), a missing or foreign handle -1
 *    (Ipopt's SYMSOLVER_FATAL_ERROR: the solve ends in an error). MA27CD has no status: it can
 *    only be called on a factorisation that succeeded, and if it were not, its answer is NaN
 *    (never a step), which Ipopt cannot accept as a trial point.
 *
 * Factorisations live in one process-wide table behind a mutex (unique ids; bounded, least
 * recently used reused, and a solver whose slot was reused is analysed again); the handle is
 * kept in the MA27 work arrays that Ipopt owns (IKEEP, IW), and each thread holds its last few
 * factorisations so that their solves never lose them.
 */

#include <cstdint>

namespace auv_docking {

/** Whether this build has the solver (Ipopt's HSL loader was found when it was configured). */
bool sparseLdlAvailable();

/** Installs the entry points (idempotent, thread-safe). Returns whether Ipopt now has them;
 *  false, doing nothing, when the solver is not built in. */
bool registerSparseLdlWithIpopt();

/** Whether Ipopt now reports MA27 available (i.e. the hook took). */
bool sparseLdlRegistered();

/** Process-wide counts of what the entry points did (tests, benchmarks). */
struct SparseLdlIpoptCounters {
  std::int64_t factorizations = 0;     ///< MA27BD calls with a matrix
  std::int64_t stage_factorizations = 0;  ///< of them factorised stage-wise (stage_kkt.h)
  std::int64_t verify_failures = 0;    ///< factorisations whose verification solve missed
  std::int64_t threshold_repairs = 0;  ///< re-analyses for pivots below CNTL(1)
  std::int64_t missing_handles = 0;    ///< MA27CD calls with no factorisation (answered NaN)
};
SparseLdlIpoptCounters sparseLdlIpoptCounters();

/** Tests only: faults the entry points inject into the next `count` calls that can take them.
 *  kCorruptFactor: one factorisation comes out wrong once (its repair is clean);
 *  kCorruptFactorAlways: it and its repair come out wrong; kLoseHandle: MA27CD finds no
 *  factorisation; kCorruptStageFactor: a stage-wise factorisation (stage_kkt.h) comes out wrong
 *  (its verification must catch it, and SparseLdl factorise that matrix). kNone clears. */
enum class SparseLdlFault { kNone, kCorruptFactor, kCorruptFactorAlways, kLoseHandle, kCorruptStageFactor };
void injectSparseLdlFaultForTesting(SparseLdlFault fault, int count);

}  // namespace auv_docking
