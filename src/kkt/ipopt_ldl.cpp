#include "auv_docking/kkt/ipopt_ldl.h"

#include <atomic>
#include <cmath>
#include <limits>

#ifdef AUV_DOCKING_HAVE_HSL_LOADER
#include <HSLLoader.h>

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "auv_docking/kkt/sparse_ldl.h"
#include "auv_docking/kkt/stage_kkt.h"

namespace auv_docking {
namespace {

// MA27's INFO(1) codes that Ipopt's Ma27TSolverInterface reads.
constexpr ipfint kOk = 0;
constexpr ipfint kIndexOutOfRange = 1;  // (MA27AD) Ipopt reports a bad matrix structure
constexpr ipfint kSingular = -5;
constexpr ipfint kFatal = -1;
constexpr ipfint kMagic = 0x4C444C54;  // "LDLT": marks our handle in IKEEP / IW

/** One MA27 solver's factorisation, with the CNTL(1) of its first factorisation. A pattern with
 *  the OCP's structure (the thread's ocpKktLayoutHint() when it was analysed) also has a
 *  StageKkt, which factorises it where it can (stage_kkt.h); SparseLdl takes every matrix the
 *  stage-wise method does not (and is analysed only when it first does). */
struct Ma27Factor : SparseLdl {
  double base_pivtol = -1.0;
  std::unique_ptr<StageKkt> stage;
  bool stage_active = false;  ///< the last factorisation is the stage-wise one
};

struct Slot {
  std::shared_ptr<Ma27Factor> ldl;
  ipfint id = 0;
  ipfint n = 0, nz = 0;
  std::uint64_t last_use = 0;
};

/** Every factorisation of the process, behind a mutex (Ipopt calls analysis, factorisation and
 *  solves of one solver from the thread that runs its solve; different solvers may run in
 *  different threads). Ids are unique in the process. The table is bounded: beyond kMaxSlots the
 *  least recently used slot is reused; a solver whose slot was reused gets a new one, analysed
 *  again from the pattern MA27BD receives, so eviction costs time, never a wrong answer. */
class Table {
 public:
  static constexpr std::size_t kMaxSlots = 64;

  /** A new slot for a pattern; returns its id. */
  ipfint create(ipfint n, ipfint nz, const ipfint* irn, const ipfint* icn) {
    auto ldl = std::make_shared<Ma27Factor>();
    ldl->setPattern(n, nz, irn, icn, 1);  // may throw (bad index): nothing is inserted
    if (const OcpKktLayout* hint = ocpKktLayoutHint()) {
      auto stage = std::make_unique<StageKkt>();
      if (stage->analyse(*hint, n, nz, irn, icn, 1)) ldl->stage = std::move(stage);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    Slot* s = nullptr;
    if (slots_.size() < kMaxSlots) {
      slots_.emplace_back();
      s = &slots_.back();
    } else {
      s = &slots_.front();
      for (Slot& c : slots_) {
        if (c.last_use < s->last_use) s = &c;
      }
    }
    s->ldl = std::move(ldl);
    s->id = next_id_++;
    if (next_id_ <= 0) next_id_ = 1;
    s->n = n;
    s->nz = nz;
    s->last_use = ++clock_;
    return s->id;
  }

  /** The factorisation of `id` if it exists and has this size (nz < 0: any), else null. Shared:
   *  it outlives its slot if the slot is reused meanwhile. */
  std::shared_ptr<Ma27Factor> find(ipfint id, ipfint n, ipfint nz) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (Slot& s : slots_) {
      if (s.id == id) {
        if (s.n != n || (nz >= 0 && s.nz != nz)) return nullptr;
        s.last_use = ++clock_;
        return s.ldl;
      }
    }
    return nullptr;
  }

 private:
  std::mutex mutex_;
  std::deque<Slot> slots_;  // stable addresses
  ipfint next_id_ = 1;
  std::uint64_t clock_ = 0;
};

Table& table() {
  static Table t;
  return t;
}

void clearInfo(ipfint* info) {
  for (int i = 0; i < 20; ++i) info[i] = 0;
}

// The factorisations this thread made last. Ipopt solves with a factorisation from the thread
// that made it (Ma27TSolverInterface::MultiSolve: MA27BD, then MA27CD), with at most two
// solvers in turn (the algorithm's and the restoration phase's): holding the last few here keeps
// them alive for MA27CD even if other threads meanwhile reuse their slots in the table.
struct Recent {
  ipfint id = 0;
  std::shared_ptr<Ma27Factor> ldl;
};
thread_local std::array<Recent, 4> t_recent;

void remember(ipfint id, const std::shared_ptr<Ma27Factor>& ldl) {
  for (std::size_t k = 0; k < t_recent.size(); ++k) {
    if (t_recent[k].id == id || k + 1 == t_recent.size()) {
      for (std::size_t m = k; m > 0; --m) t_recent[m] = std::move(t_recent[m - 1]);
      t_recent[0] = {id, ldl};
      return;
    }
  }
}

std::shared_ptr<Ma27Factor> recall(ipfint id, ipfint n) {
  for (const Recent& r : t_recent) {
    if (r.ldl != nullptr && r.id == id && r.ldl->n() == n) return r.ldl;
  }
  return table().find(id, n, -1);
}

std::atomic<std::int64_t> g_missing_handles{0};
std::atomic<std::int64_t> g_verify_failures{0};
std::atomic<std::int64_t> g_threshold_repairs{0};
std::atomic<std::int64_t> g_factorizations{0};
std::atomic<std::int64_t> g_stage_factorizations{0};
std::atomic<int> g_fault{static_cast<int>(SparseLdlFault::kNone)};
std::atomic<int> g_fault_count{0};

/** Takes one injected fault of this kind if any is pending. */
bool takeFault(SparseLdlFault kind) {
  if (g_fault.load() != static_cast<int>(kind)) return false;
  int c = g_fault_count.load();
  while (c > 0) {
    if (g_fault_count.compare_exchange_weak(c, c - 1)) return true;
  }
  return false;
}

extern "C" void ldlMa27id(ipfint* icntl, double* cntl) {
  for (int i = 0; i < 30; ++i) icntl[i] = 0;
  for (int i = 0; i < 5; ++i) cntl[i] = 0.0;
  cntl[0] = 0.1;  // MA27's default pivot threshold; Ipopt overwrites it with ma27_pivtol
}

extern "C" void ldlMa27ad(ipfint* n, ipfint* nz, const ipfint* irn, const ipfint* icn, ipfint* /*iw*/,
                          ipfint* /*liw*/, ipfint* ikeep, ipfint* /*iw1*/, ipfint* nsteps,
                          ipfint* /*iflag*/, ipfint* /*icntl*/, double* /*cntl*/, ipfint* info,
                          double* ops) {
  clearInfo(info);
  *ops = 0.0;
  *nsteps = 1;
  info[4] = 1;  // LA: Ipopt keeps max(NZ, 5 LA) doubles for the values; the factor is ours
  info[5] = 4;  // LIW: IW(1:2) carries the handle to MA27CD
  if (*n < 1) return;  // nothing to factorise (and IKEEP has no room)
  try {
    const ipfint id = table().create(*n, *nz, irn, icn);
    ikeep[0] = kMagic;
    ikeep[1] = id;
  } catch (const std::exception&) {
    info[0] = kIndexOutOfRange;
  }
}

extern "C" void ldlMa27bd(ipfint* n, ipfint* nz, const ipfint* irn, const ipfint* icn, double* a,
                          ipfint* /*la*/, ipfint* iw, ipfint* liw, ipfint* ikeep,
                          ipfint* /*nsteps*/, ipfint* maxfrt, ipfint* /*iw1*/, ipfint* /*icntl*/,
                          double* cntl, ipfint* info) {
  clearInfo(info);
  *maxfrt = 1;
  if (*n < 1) return;  // an empty matrix: nothing to do, no negative eigenvalue
  if (*liw < 2) {
    info[0] = kFatal;
    return;
  }
  // IW(1:2) names the factorisation for MA27CD only once it succeeded.
  iw[0] = 0;
  iw[1] = 0;
  if (ikeep[0] != kMagic) {
    info[0] = kFatal;  // IKEEP was not set by our MA27AD: a missing handle is an error
    return;
  }
  try {
    std::shared_ptr<Ma27Factor> ldl = table().find(ikeep[1], *n, *nz);
    if (ldl == nullptr) {
      // Its slot was reused by another pattern: analyse again from the pattern given here.
      const ipfint id = table().create(*n, *nz, irn, icn);
      ikeep[1] = id;
      ldl = table().find(id, *n, *nz);
      if (ldl == nullptr) {
        info[0] = kFatal;
        return;
      }
    }
    // CNTL(1): Ipopt's ma27_pivtol, raised towards ma27_pivtolmax when a step is not accurate
    // enough. At the solver's first value the static pivots stand as they are (checked for
    // singularity, growth and by the verification); once Ipopt raises it, it is the threshold
    // of MA27's pivot test, and pivots that fail it are repaired (SparseLdl::Options).
    const double u = std::isfinite(cntl[0]) ? std::min(std::max(cntl[0], 0.0), 0.5) : 0.0;
    if (ldl->base_pivtol < 0.0) ldl->base_pivtol = u;
    ldl->setPivotThreshold(u > ldl->base_pivtol ? u : 0.0);
    g_factorizations.fetch_add(1);
    ldl->stage_active = false;
    // The stage-wise factorisation where it applies (an injected fault of SparseLdl's skips it).
    // Whatever it does not factorise, or factorises but fails to verify, SparseLdl does.
    const int fault = g_fault.load();
    const bool stage_fault = fault == static_cast<int>(SparseLdlFault::kCorruptStageFactor);
    StageKkt::Status stage_st = StageKkt::Status::kNotApplicable;
    if (ldl->stage != nullptr && (fault == static_cast<int>(SparseLdlFault::kNone) || stage_fault)) {
      if (stage_fault && takeFault(SparseLdlFault::kCorruptStageFactor)) {
        ldl->stage->corruptNextFactorizationsForTesting(1);
      }
      stage_st = ldl->stage->factor(a);
      ldl->stage->corruptNextFactorizationsForTesting(0);
      if (stage_st == StageKkt::Status::kSingular && ldl->stage->lastVerifyError() > 0.0) {
        g_verify_failures.fetch_add(1);  // (a singular pivot leaves the error at 0)
      }
    }
    if (stage_st == StageKkt::Status::kOk) {
      ldl->stage_active = true;
      g_stage_factorizations.fetch_add(1);
      remember(ikeep[1], ldl);
      iw[0] = kMagic;
      iw[1] = ikeep[1];
      info[0] = kOk;
      info[14] = ldl->stage->negativeEigenvalues();
      return;
    }
    if (takeFault(SparseLdlFault::kCorruptFactor)) ldl->corruptNextFactorizationsForTesting(1);
    if (takeFault(SparseLdlFault::kCorruptFactorAlways)) ldl->corruptNextFactorizationsForTesting(2);
    const SparseLdl::Stats before = ldl->stats();
    const SparseLdl::Status st = ldl->factor(a);
    g_verify_failures.fetch_add(ldl->stats().verify_failures - before.verify_failures);
    g_threshold_repairs.fetch_add(ldl->stats().threshold_repairs - before.threshold_repairs);
    ldl->corruptNextFactorizationsForTesting(0);
    if (st != SparseLdl::Status::kOk) {
      info[0] = kSingular;  // Ipopt regularises (δ_w, δ_c) and factorises again
      return;
    }
    remember(ikeep[1], ldl);
    iw[0] = kMagic;
    iw[1] = ikeep[1];
    info[0] = kOk;
    info[14] = ldl->negativeEigenvalues();
  } catch (const std::exception&) {
    info[0] = kFatal;  // (bad_alloc) Ipopt reports an error; the controller falls back
  }
}

extern "C" void ldlMa27cd(ipfint* n, double* /*a*/, ipfint* /*la*/, ipfint* iw, ipfint* /*liw*/,
                          double* /*w*/, ipfint* /*maxfrt*/, double* rhs, ipfint* /*iw1*/,
                          ipfint* /*nsteps*/, ipfint* /*icntl*/, double* /*cntl*/) {
  if (*n < 1) return;
  std::shared_ptr<Ma27Factor> ldl = iw[0] == kMagic ? recall(iw[1], *n) : nullptr;
  if (takeFault(SparseLdlFault::kLoseHandle)) ldl = nullptr;
  if (ldl == nullptr) {
    // MA27CD has no status, and Ipopt calls it only after MA27BD succeeded, which keeps the
    // factorisation in this thread's recent list: no factorisation here is an error of this
    // file. The answer is NaN, never a step: Ipopt rejects every trial point on it and the
    // solve ends in failure (the controller's fallback).
    g_missing_handles.fetch_add(1);
    for (ipfint i = 0; i < *n; ++i) rhs[i] = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  if (ldl->stage_active) {
    ldl->stage->solve(rhs);
  } else {
    ldl->solve(rhs);
  }
}

std::once_flag g_once;

}  // namespace

bool sparseLdlAvailable() { return true; }

bool registerSparseLdlWithIpopt() {
  std::call_once(g_once, [] { LSL_setMA27(&ldlMa27ad, &ldlMa27bd, &ldlMa27cd, &ldlMa27id); });
  return sparseLdlRegistered();
}

bool sparseLdlRegistered() { return LSL_isMA27available() != 0; }

SparseLdlIpoptCounters sparseLdlIpoptCounters() {
  SparseLdlIpoptCounters c;
  c.factorizations = g_factorizations.load();
  c.stage_factorizations = g_stage_factorizations.load();
  c.verify_failures = g_verify_failures.load();
  c.threshold_repairs = g_threshold_repairs.load();
  c.missing_handles = g_missing_handles.load();
  return c;
}

void injectSparseLdlFaultForTesting(SparseLdlFault fault, int count) {
  g_fault_count.store(0);
  g_fault.store(static_cast<int>(fault));
  g_fault_count.store(fault == SparseLdlFault::kNone ? 0 : count);
}

}  // namespace auv_docking

#else  // no HSL loader in this Ipopt: the solver is not built in (cmake/ipopt_kkt.cmake)

namespace auv_docking {

bool sparseLdlAvailable() { return false; }
bool registerSparseLdlWithIpopt() { return false; }
bool sparseLdlRegistered() { return false; }
SparseLdlIpoptCounters sparseLdlIpoptCounters() { return {}; }
void injectSparseLdlFaultForTesting(SparseLdlFault, int) {}

}  // namespace auv_docking

#endif
