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
 * Factorisations live in one process-wide table behind a mutex (unique ids; bounded, least
 * recently used reused, and a solver whose slot was reused is analysed again); the handle is
 * kept in the MA27 work arrays that Ipopt owns (IKEEP, IW).
 */

namespace auv_docking {

/** Installs the entry points (idempotent, thread-safe). */
void registerSparseLdlWithIpopt();

/** Whether Ipopt now reports MA27 available (i.e. the hook took). */
bool sparseLdlRegistered();

}  // namespace auv_docking
