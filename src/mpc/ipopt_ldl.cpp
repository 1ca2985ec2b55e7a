#include "auv_docking/mpc/ipopt_ldl.h"

#include <HSLLoader.h>

#include <cstdint>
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
  std::unique_ptr<SparseLdl> ldl;
  ipfint id = 0;
  std::uint64_t last_use = 0;
};

/** Factorisations of this thread. Ipopt calls analysis, factorisation and solves from the
 *  thread that runs the solve; the table is bounded (least recently used slot is reused). */
struct Table {
  static constexpr std::size_t kMaxSlots = 32;
  std::vector<Slot> slots;
  ipfint next_id = 1;
  std::uint64_t clock = 0;

  Slot& create() {
    ++clock;
    if (slots.size() < kMaxSlots) {
      slots.emplace_back();
    } else {
      std::size_t lru = 0;
      for (std::size_t s = 1; s < slots.size(); ++s) {
        if (slots[s].last_use < slots[lru].last_use) lru = s;
      }
      std::swap(slots[lru], slots.back());
    }
    Slot& s = slots.back();
    s.ldl = std::make_unique<SparseLdl>();
    s.id = next_id++;
    s.last_use = clock;
    return s;
  }
  SparseLdl* find(ipfint id) {
    for (Slot& s : slots) {
      if (s.id == id) {
        s.last_use = ++clock;
        return s.ldl.get();
      }
    }
    return nullptr;
  }
};

Table& table() {
  thread_local Table t;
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
  try {
    Slot& s = table().create();
    s.ldl->setPattern(*n, *nz, irn, icn, 1);
    ikeep[0] = kMagic;
    ikeep[1] = s.id;
    info[4] = *nz + 2;  // LA: Ipopt keeps the values in A(1:NZ); the factor is ours
    info[5] = 4;        // LIW: IW(1:2) carries the handle to MA27CD
  } catch (const std::exception&) {
    info[0] = kIndexOutOfRange;
  }
}

extern "C" void ldlMa27bd(ipfint* /*n*/, ipfint* /*nz*/, const ipfint* /*irn*/, const ipfint* /*icn*/,
                          double* a, ipfint* /*la*/, ipfint* iw, ipfint* liw, ipfint* ikeep,
                          ipfint* /*nsteps*/, ipfint* maxfrt, ipfint* /*iw1*/, ipfint* /*icntl*/,
                          double* /*cntl*/, ipfint* info) {
  clearInfo(info);
  *maxfrt = 1;
  SparseLdl* ldl = ikeep[0] == kMagic ? table().find(ikeep[1]) : nullptr;
  if (ldl == nullptr || *liw < 2) {
    info[0] = kFatal;
    return;
  }
  iw[0] = kMagic;
  iw[1] = ikeep[1];
  const SparseLdl::Status st = ldl->factor(a);
  if (st != SparseLdl::Status::kOk) {
    info[0] = kSingular;
    return;
  }
  info[0] = kOk;
  info[14] = ldl->negativeEigenvalues();
}

extern "C" void ldlMa27cd(ipfint* n, double* /*a*/, ipfint* /*la*/, ipfint* iw, ipfint* /*liw*/,
                          double* /*w*/, ipfint* /*maxfrt*/, double* rhs, ipfint* /*iw1*/,
                          ipfint* /*nsteps*/, ipfint* /*icntl*/, double* /*cntl*/) {
  SparseLdl* ldl = iw[0] == kMagic ? table().find(iw[1]) : nullptr;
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
