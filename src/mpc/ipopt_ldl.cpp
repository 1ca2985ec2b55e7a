#include "auv_docking/mpc/ipopt_ldl.h"

#include <HSLLoader.h>

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "auv_docking/mpc/sparse_ldl.h"

namespace auv_docking {
namespace {

// MA27's INFO(1) codes that Ipopt's Ma27TSolverInterface reads.
constexpr ipfint kOk = 0;
constexpr ipfint kIndexOutOfRange = 1;  // (MA27AD) Ipopt reports a bad matrix structure
constexpr ipfint kSingular = -5;
constexpr ipfint kFatal = -1;
constexpr ipfint kMagic = 0x4C444C54;  // "LDLT": marks our handle in IKEEP / IW

struct Slot {
  std::shared_ptr<SparseLdl> ldl;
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
    auto ldl = std::make_shared<SparseLdl>();
    ldl->setPattern(n, nz, irn, icn, 1);  // may throw (bad index): nothing is inserted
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
  std::shared_ptr<SparseLdl> find(ipfint id, ipfint n, ipfint nz) {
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
                          double* /*cntl*/, ipfint* info) {
  clearInfo(info);
  *maxfrt = 1;
  if (*n < 1) return;  // an empty matrix: nothing to do, no negative eigenvalue
  if (*liw < 2) {
    info[0] = kFatal;
    return;
  }
  try {
    std::shared_ptr<SparseLdl> ldl =
        ikeep[0] == kMagic ? table().find(ikeep[1], *n, *nz) : nullptr;
    if (ldl == nullptr) {
      // Evicted (or never analysed): analyse again from the pattern given here.
      const ipfint id = table().create(*n, *nz, irn, icn);
      ikeep[0] = kMagic;
      ikeep[1] = id;
      ldl = table().find(id, *n, *nz);
    }
    iw[0] = kMagic;
    iw[1] = ikeep[1];
    if (ldl == nullptr || ldl->factor(a) != SparseLdl::Status::kOk) {
      info[0] = ldl == nullptr ? kFatal : kSingular;
      return;
    }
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
  const std::shared_ptr<SparseLdl> ldl = iw[0] == kMagic ? table().find(iw[1], *n, -1) : nullptr;
  // MA27CD has no status. Ipopt calls it only after a successful factorisation, so the handle
  // exists; if it did not (a bug here), a zero step makes the solve stall and report failure
  // (the controller's fallback) rather than crash.
  if (ldl == nullptr) {
    for (ipfint i = 0; i < *n; ++i) rhs[i] = 0.0;
    return;
  }
  ldl->solve(rhs);
}

std::once_flag g_once;

}  // namespace

void registerSparseLdlWithIpopt() {
  std::call_once(g_once, [] { LSL_setMA27(&ldlMa27ad, &ldlMa27bd, &ldlMa27cd, &ldlMa27id); });
}

bool sparseLdlRegistered() { return LSL_isMA27available() != 0; }

}  // namespace auv_docking
