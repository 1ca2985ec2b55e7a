#include "auv_docking/kkt/sparse_ldl.h"

#include <algorithm>
#include <array>
#include <iterator>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numeric>
#include <queue>
#include <tuple>
#include <stdexcept>
#include <string>

namespace auv_docking {

void SparseLdl::setPattern(int n, int nz, const int* rows, const int* cols, int base) {
  if (n < 0 || nz < 0) {
    throw std::invalid_argument("SparseLdl: n = " + std::to_string(n) + ", nz = " + std::to_string(nz));
  }
  n_ = n;
  std::vector<std::int64_t> keys(nz);
  for (int k = 0; k < nz; ++k) {
    const int r = rows[k] - base;
    const int c = cols[k] - base;
    if (r < 0 || r >= n || c < 0 || c >= n) {
      throw std::invalid_argument("SparseLdl: entry " + std::to_string(k) + " at (" +
                                  std::to_string(rows[k]) + ", " + std::to_string(cols[k]) +
                                  ") is outside a " + std::to_string(n) + "x" + std::to_string(n) +
                                  " matrix with index base " + std::to_string(base));
    }
    const int i = std::max(r, c);
    const int j = std::min(r, c);
    keys[k] = static_cast<std::int64_t>(i) * n + j;
  }
  std::vector<std::int64_t> unique = keys;
  std::sort(unique.begin(), unique.end());
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  ent_i_.resize(unique.size());
  ent_j_.resize(unique.size());
  for (std::size_t e = 0; e < unique.size(); ++e) {
    ent_i_[e] = static_cast<int>(unique[e] / n);
    ent_j_[e] = static_cast<int>(unique[e] % n);
  }
  input_to_entry_.resize(nz);
  for (int k = 0; k < nz; ++k) {
    input_to_entry_[k] =
        static_cast<int>(std::lower_bound(unique.begin(), unique.end(), keys[k]) - unique.begin());
  }
  analysed_ = false;
  force_weak_.assign(n, 0);
  entry_vals_.assign(unique.size(), 0.0);
  work_.assign(n, 0.0);
  work2_.assign(n, 0.0);
  pair_work_.assign(2 * static_cast<std::size_t>(n), 0.0);
  stats_ = Stats();
  stats_.n = n;
}

namespace {

/** The |values| of a symmetric pattern per row: the diagonal, the largest off-diagonal and the
 *  neighbours. */
struct RowCouplings {
  std::vector<double> diag, offmax;
  std::vector<std::vector<std::pair<int, double>>> adj;
};

RowCouplings rowCouplings(int n, const std::vector<int>& ent_i, const std::vector<int>& ent_j,
                          const std::vector<double>& ev) {
  RowCouplings c;
  c.diag.assign(n, 0.0);
  c.offmax.assign(n, 0.0);
  c.adj.resize(n);
  for (std::size_t e = 0; e < ev.size(); ++e) {
    const int i = ent_i[e], j = ent_j[e];
    const double a = std::fabs(ev[e]);
    if (i == j) {
      c.diag[i] = a;
    } else {
      c.adj[i].push_back({j, a});
      c.adj[j].push_back({i, a});
      c.offmax[i] = std::max(c.offmax[i], a);
      c.offmax[j] = std::max(c.offmax[j], a);
    }
  }
  return c;
}

/** Pair every weak row with a neighbour: a maximum matching of the weak rows into the graph of
 *  nonzero couplings. First greedily (fewest candidates first, the strongest coupling: a
 *  dynamics row takes the state it defines, coefficient 1), then along augmenting paths for the
 *  rows left over (a chain i - j = k - ... - free), so that a dual never stays a 1×1 pivot with a
 *  zero diagonal just because its neighbours were taken first. Returns each row's mate, -1 for
 *  none. */
std::vector<int> matchWeakRows(const std::vector<char>& weak,
                               const std::vector<std::vector<std::pair<int, double>>>& adj) {
  const int n = static_cast<int>(weak.size());
  std::vector<int> mate(n, -1);
  std::vector<int> weak_rows;
  std::vector<int> candidates(n, 0);
  for (int i = 0; i < n; ++i) {
    if (!weak[i]) continue;
    weak_rows.push_back(i);
    for (const auto& nb : adj[i]) candidates[i] += nb.second > 0.0 ? 1 : 0;
  }
  std::stable_sort(weak_rows.begin(), weak_rows.end(),
                   [&](int a, int b) { return candidates[a] < candidates[b]; });
  for (int i : weak_rows) {
    if (mate[i] >= 0) continue;
    int best = -1;
    double best_val = 0.0;
    for (const auto& nb : adj[i]) {
      if (mate[nb.first] >= 0 || nb.second <= best_val) continue;
      best_val = nb.second;
      best = nb.first;
    }
    if (best >= 0) {
      mate[i] = best;
      mate[best] = i;
    }
  }
  // Augmenting paths from each unmatched weak row: i -(free edge)- j =(matched)= k -(free
  // edge)- ... until an unmatched row. Depth-first, each row visited once per search.
  std::vector<int> visit_mark(n, -1), parent(n, -1), edge_pos(n, 0);
  std::vector<int> stack;
  int search = 0;
  for (int root : weak_rows) {
    if (mate[root] >= 0) continue;
    ++search;
    stack.assign(1, root);
    visit_mark[root] = search;
    edge_pos[root] = 0;
    int found = -1;  // the free row that ends the path
    while (!stack.empty() && found < 0) {
      const int u = stack.back();
      if (edge_pos[u] >= static_cast<int>(adj[u].size())) {
        stack.pop_back();
        continue;
      }
      const auto& e = adj[u][edge_pos[u]++];
      const int j = e.first;
      if (e.second <= 0.0 || visit_mark[j] == search || j == mate[u]) continue;
      visit_mark[j] = search;
      parent[j] = u;
      if (mate[j] < 0) {
        found = j;
        break;
      }
      const int k = mate[j];
      if (visit_mark[k] == search) continue;
      visit_mark[k] = search;
      parent[k] = j;
      edge_pos[k] = 0;
      stack.push_back(k);
    }
    if (found < 0) continue;
    // Flip the path: found - parent(found) is new, parent - its mate becomes free, ...
    int j = found;
    while (true) {
      const int u = parent[j];  // u is the root or a row whose old mate is parent[u]
      const int old = (u == root) ? -1 : parent[u];
      mate[j] = u;
      mate[u] = j;
      if (old < 0) break;
      j = old;
    }
  }
  return mate;
}

/** The pivot groups: each row alone or with its mate, numbered in the order of their first row. */
struct PivotGroups {
  std::vector<int> group_of;
  std::vector<std::array<int, 2>> members;
  std::vector<int> width;
};

PivotGroups pivotGroups(const std::vector<int>& mate) {
  const int n = static_cast<int>(mate.size());
  PivotGroups p;
  p.group_of.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    if (p.group_of[i] >= 0) continue;
    const int g = static_cast<int>(p.members.size());
    p.group_of[i] = g;
    if (mate[i] >= 0) {
      p.group_of[mate[i]] = g;
      p.members.push_back({i, mate[i]});
      p.width.push_back(2);
    } else {
      p.members.push_back({i, -1});
      p.width.push_back(1);
    }
  }
  return p;
}

/** The graph of the pivot groups: the groups each group's entries couple it to. */
std::vector<std::vector<int>> groupGraph(const PivotGroups& groups, const std::vector<int>& ent_i,
                                         const std::vector<int>& ent_j, std::size_t entries) {
  std::vector<std::vector<int>> nb(groups.members.size());
  for (std::size_t e = 0; e < entries; ++e) {
    const int gi = groups.group_of[ent_i[e]], gj = groups.group_of[ent_j[e]];
    if (gi == gj) continue;
    nb[gi].push_back(gj);
    nb[gj].push_back(gi);
  }
  return nb;
}

/** Minimum fill on the group graph: eliminate next the group whose elimination adds the fewest
 *  new entries (scalar, i.e. weighted by the groups' widths) to the factor, ties broken by the
 *  smaller degree and then the lower index. On the docking OCP it needs fewer multiply-adds
 *  and fewer entries in L than exact minimum degree (docs/kkt_solver.md); this analysis is done
 *  once per pattern. The neighbours at elimination are the pattern of the group's block column
 *  of L.
 *
 *  The fills are kept up to date incrementally: eliminating p joins its neighbours P into a
 *  clique.
 *   - Each new edge (a, b) (two members of P not adjacent before) removes w_a·w_b from the fill
 *     of every common neighbour of a and b other than p.
 *   - A member q of P loses p (the pairs (p, x), x a neighbour of q outside P, were fill) and
 *     gains the members c of P it was not adjacent to; each pair (c, x), x a neighbour of q
 *     outside P and not adjacent to c, is new fill.
 *  (Options::check_ordering checks every update against a recount.) */
class MinimumFillOrdering {
 public:
  MinimumFillOrdering(std::vector<std::vector<int>> nb, const std::vector<int>& width, bool check)
      : nb_(std::move(nb)), width_(width), check_(check) {
    const int ng = static_cast<int>(nb_.size());
    degree_.assign(ng, 0);
    for (int g = 0; g < ng; ++g) {
      std::sort(nb_[g].begin(), nb_[g].end());
      nb_[g].erase(std::unique(nb_[g].begin(), nb_[g].end()), nb_[g].end());
      for (int q : nb_[g]) degree_[g] += width_[q];
    }
    gfill_.assign(ng, 0);
    mark_.assign(ng, -1);
    in_p_.assign(ng, -1);
  }

  /** The elimination order; (*pattern)[g] is g's neighbours when it is eliminated. */
  std::vector<int> run(std::vector<std::vector<int>>* pattern) {
    const int ng = static_cast<int>(nb_.size());
    std::vector<char> done(ng, 0);
    std::vector<int> order;
    order.reserve(ng);
    pattern->assign(ng, {});
    for (int g = 0; g < ng; ++g) gfill_[g] = fillOf(g);
    // The candidates in a min-heap by (fill, degree, index); a group whose fill or degree
    // changed is pushed again and its older entries are skipped when they come up.
    using Key = std::tuple<std::int64_t, int, int>;
    std::priority_queue<Key, std::vector<Key>, std::greater<Key>> queue;
    for (int g = 0; g < ng; ++g) queue.push({gfill_[g], degree_[g], g});
    std::vector<int> pushed(ng, -1);
    for (int step = 0; step < ng; ++step) {
      int p = -1;
      while (p < 0) {
        const Key top = queue.top();
        queue.pop();
        const int g = std::get<2>(top);
        if (!done[g] && std::get<0>(top) == gfill_[g] && std::get<1>(top) == degree_[g]) p = g;
      }
      done[p] = 1;
      order.push_back(p);
      (*pattern)[p] = nb_[p];
      eliminate(p, step);
      // Re-queue the groups whose fill or degree changed (P and the common neighbours).
      for (int g : changed_) {
        if (done[g] || pushed[g] == step) continue;
        pushed[g] = step;
        queue.push({gfill_[g], degree_[g], g});
      }
      if (check_) {
        for (int g = 0; g < ng; ++g) {
          if (!done[g] && gfill_[g] != fillOf(g)) {
            throw std::logic_error("SparseLdl: minimum-fill bookkeeping of group " +
                                   std::to_string(g) + " at step " + std::to_string(step));
          }
        }
      }
      p_.clear();
    }
    return order;
  }

 private:
  /** Pairs (a, b) of g's neighbours that are not yet adjacent, weighted by width_a · width_b. */
  std::int64_t fillOf(int g) {
    std::int64_t f = 0;
    const std::vector<int>& ng_g = nb_[g];
    for (std::size_t x = 0; x < ng_g.size(); ++x) {
      const int a = ng_g[x];
      ++stamp_;
      for (int r : nb_[a]) mark_[r] = stamp_;
      for (std::size_t y = x + 1; y < ng_g.size(); ++y) {
        if (mark_[ng_g[y]] != stamp_) f += static_cast<std::int64_t>(width_[a]) * width_[ng_g[y]];
      }
    }
    return f;
  }

  /** Σ w_x over x in nb[q] \ P \ {p} (and, if not_adjacent_to >= 0, not in its neighbours). */
  std::int64_t outsideSum(int q, int exclude_p, int step_id, int not_adjacent_to) {
    std::int64_t sum = 0;
    if (not_adjacent_to >= 0) {
      ++stamp_;
      for (int r : nb_[not_adjacent_to]) mark_[r] = stamp_;
    }
    for (int x : nb_[q]) {
      if (x == exclude_p || in_p_[x] == step_id) continue;
      if (not_adjacent_to >= 0 && mark_[x] == stamp_) continue;
      sum += width_[x];
    }
    return sum;
  }

  /** Eliminate p: its neighbours P become a clique, the fills and degrees follow; changed_ holds
   *  the groups whose fill or degree changed. */
  void eliminate(int p, int step) {
    p_.swap(nb_[p]);  // p leaves the graph (p is removed from its neighbours' lists below)
    for (int q : p_) in_p_[q] = step;
    // New edges, from the lists before the update.
    new_edges_.clear();
    changed_.clear();
    for (int q : p_) {
      ++stamp_;
      for (int r : nb_[q]) mark_[r] = stamp_;
      for (int c : p_) {
        if (c > q && mark_[c] != stamp_) new_edges_.push_back({q, c});
      }
    }
    for (const auto& e : new_edges_) {
      const int ea = e.first, eb = e.second;
      common_.clear();
      std::set_intersection(nb_[ea].begin(), nb_[ea].end(), nb_[eb].begin(), nb_[eb].end(),
                            std::back_inserter(common_));
      const std::int64_t w = static_cast<std::int64_t>(width_[ea]) * width_[eb];
      for (int r : common_) {
        if (r == p) continue;
        gfill_[r] -= w;
        changed_.push_back(r);
      }
      gfill_[ea] += width_[eb] * outsideSum(ea, p, step, eb);
      gfill_[eb] += width_[ea] * outsideSum(eb, p, step, ea);
    }
    for (int q : p_) gfill_[q] -= width_[p] * outsideSum(q, p, step, -1);
    for (int q : p_) {
      merged_.clear();
      std::set_union(nb_[q].begin(), nb_[q].end(), p_.begin(), p_.end(), std::back_inserter(merged_));
      nb_[q].clear();
      degree_[q] = 0;
      for (int r : merged_) {
        if (r == p || r == q) continue;
        nb_[q].push_back(r);
        degree_[q] += width_[r];
      }
    }
    changed_.insert(changed_.end(), p_.begin(), p_.end());
  }

  std::vector<std::vector<int>> nb_;
  const std::vector<int>& width_;
  const bool check_;
  std::vector<int> degree_;
  std::vector<std::int64_t> gfill_;
  std::vector<int> mark_;
  int stamp_ = 0;
  std::vector<int> in_p_;
  std::vector<int> p_, common_, merged_, changed_;
  std::vector<std::pair<int, int>> new_edges_;
};

}  // namespace

void SparseLdl::analyse(const std::vector<double>& ev) {
  const int n = n_;
  ++stats_.analyses;
  // Rows whose diagonal is weak against their couplings get a 2×2 pivot with a neighbour.
  const RowCouplings c = rowCouplings(n, ent_i_, ent_j_, ev);
  std::vector<char> weak(n, 0);
  for (int i = 0; i < n; ++i) {
    weak[i] = force_weak_[i] || !(c.diag[i] >= opt_.weak_ratio * c.offmax[i]) || c.diag[i] == 0.0;
  }
  const PivotGroups groups = pivotGroups(matchWeakRows(weak, c.adj));
  std::vector<std::vector<int>> pattern;
  const std::vector<int> order =
      MinimumFillOrdering(groupGraph(groups, ent_i_, ent_j_, ev.size()), groups.width,
                          opt_.check_ordering)
          .run(&pattern);
  layOutBlocks(order, pattern, groups.members, groups.width);
  buildColumnsAndUpdates(ev);
  analysed_ = true;
}

void SparseLdl::layOutBlocks(const std::vector<int>& order, const std::vector<std::vector<int>>& pattern,
                             const std::vector<std::array<int, 2>>& members,
                             const std::vector<int>& width) {
  const int n = n_;
  const int ng = static_cast<int>(order.size());
  // Permuted scalar numbering: groups in elimination order, their rows consecutive.
  perm_.assign(n, -1);
  inv_perm_.assign(n, -1);
  std::vector<int> group_first(ng, 0);
  std::vector<int> block_index(ng, 0);
  blocks_.assign(ng, Block());
  int next = 0;
  for (int t = 0; t < ng; ++t) {
    const int g = order[t];
    block_index[g] = t;
    group_first[g] = next;
    blocks_[t].width = width[g];
    blocks_[t].first = next;
    for (int a = 0; a < width[g]; ++a) {
      perm_[next] = members[g][a];
      inv_perm_[members[g][a]] = next;
      ++next;
    }
  }
  block_of_.assign(n, 0);
  for (int t = 0; t < ng; ++t) {
    for (int a = 0; a < blocks_[t].width; ++a) block_of_[blocks_[t].first + a] = t;
  }
  // Patterns of L per block (scalar rows, sorted) and value offsets.
  rows_.clear();
  std::int64_t vals = 0;
  stats_.pivots_2x2 = 0;
  for (int t = 0; t < ng; ++t) {
    const int g = order[t];
    Block& b = blocks_[t];
    b.row_begin = static_cast<int>(rows_.size());
    for (int q : pattern[g]) {
      for (int a = 0; a < width[q]; ++a) rows_.push_back(group_first[q] + a);
    }
    std::sort(rows_.begin() + b.row_begin, rows_.end());
    b.row_end = static_cast<int>(rows_.size());
    b.val_begin = vals;
    vals += static_cast<std::int64_t>(b.row_end - b.row_begin) * b.width;
    if (b.width == 2) ++stats_.pivots_2x2;
  }
  stats_.factor_nonzeros = vals;
  lval_.assign(vals, 0.0);
  wval_.assign(vals, 0.0);
  dinv_.assign(4 * static_cast<std::size_t>(ng), 0.0);
}

void SparseLdl::buildColumnsAndUpdates(const std::vector<double>& ev) {
  const int n = n_;
  const int ng = static_cast<int>(blocks_.size());
  // Entries of A per permuted column (lower triangle).
  acol_ptr_.assign(n + 1, 0);
  for (std::size_t e = 0; e < ev.size(); ++e) {
    const int c = std::min(inv_perm_[ent_i_[e]], inv_perm_[ent_j_[e]]);
    ++acol_ptr_[c + 1];
  }
  std::partial_sum(acol_ptr_.begin(), acol_ptr_.end(), acol_ptr_.begin());
  acol_row_.assign(ev.size(), 0);
  acol_ent_.assign(ev.size(), 0);
  std::vector<int> fill(acol_ptr_.begin(), acol_ptr_.end() - 1);
  for (std::size_t e = 0; e < ev.size(); ++e) {
    const int pi = inv_perm_[ent_i_[e]], pj = inv_perm_[ent_j_[e]];
    const int c = std::min(pi, pj);
    acol_row_[fill[c]] = std::max(pi, pj);
    acol_ent_[fill[c]] = static_cast<int>(e);
    ++fill[c];
  }
  // Left-looking updates: block J is updated by every earlier block K whose pattern holds J's
  // rows, from the position of J's first row in K's pattern.
  upd_ptr_.assign(ng + 1, 0);
  for (int k = 0; k < ng; ++k) {
    for (int idx = blocks_[k].row_begin; idx < blocks_[k].row_end; ++idx) {
      const int j = block_of_[rows_[idx]];
      if (blocks_[j].first == rows_[idx]) ++upd_ptr_[j + 1];
    }
  }
  std::partial_sum(upd_ptr_.begin(), upd_ptr_.end(), upd_ptr_.begin());
  upd_.assign(upd_ptr_[ng], Update());
  std::vector<int> ufill(upd_ptr_.begin(), upd_ptr_.end() - 1);
  for (int k = 0; k < ng; ++k) {
    for (int idx = blocks_[k].row_begin; idx < blocks_[k].row_end; ++idx) {
      const int j = block_of_[rows_[idx]];
      if (blocks_[j].first == rows_[idx]) upd_[ufill[j]++] = {k, idx - blocks_[k].row_begin};
    }
  }
  // Each block's updates grouped by the width of the updating block (fewer mispredicted
  // branches in numeric()).
  for (int j = 0; j < ng; ++j) {
    std::stable_sort(upd_.begin() + upd_ptr_[j], upd_.begin() + upd_ptr_[j + 1],
                     [this](const Update& a, const Update& b) {
                       return blocks_[a.block].width < blocks_[b.block].width;
                     });
  }
}

namespace {
// Two doubles as one value (GCC/Clang vector extension; 8-byte alignment, so any even or odd
// position of a double array can be read): the two columns of a 2×2 pivot block are updated
// together.
typedef double Pair __attribute__((vector_size(16), aligned(8)));
inline Pair loadPair(const double* p) { return *reinterpret_cast<const Pair*>(p); }
inline void storePair(double* p, Pair v) { *reinterpret_cast<Pair*>(p) = v; }

// The steps of numeric(), inlined into its loop over the blocks.
#define AUV_DOCKING_LDL_INLINE inline __attribute__((always_inline))

/** The update of block J (width wj) by an earlier block K (width wk, nr rows rk, L and W values,
 *  J's first row at position off): w_a[r] -= L(r, K) · W(c_a, K)ᵀ, in one pass over K's rows for
 *  both columns of J (the second starts one row later). */
AUV_DOCKING_LDL_INLINE void subtractUpdate(double* pw, int wj, int wk, int off, int nr, const int* rk,
                                           const double* L, const double* W) {
  if (wk == 1) {
    const double m0 = W[off];
    if (wj == 1) {
      for (int idx = off; idx < nr; ++idx) pw[2 * rk[idx]] -= L[idx] * m0;
    } else {
      const Pair m = {m0, W[off + 1]};
      pw[2 * rk[off]] -= L[off] * m0;
      for (int idx = off + 1; idx < nr; ++idx) {
        double* q = pw + 2 * rk[idx];
        storePair(q, loadPair(q) - L[idx] * m);
      }
    }
  } else {
    const double m00 = W[2 * off], m01 = W[2 * off + 1];
    if (wj == 1) {
      for (int idx = off; idx < nr; ++idx) pw[2 * rk[idx]] -= L[2 * idx] * m00 + L[2 * idx + 1] * m01;
    } else {
      const double m10 = W[2 * off + 2], m11 = W[2 * off + 3];
      const Pair mc0 = {m00, m10}, mc1 = {m01, m11};
      pw[2 * rk[off]] -= L[2 * off] * m00 + L[2 * off + 1] * m01;
      for (int idx = off + 1; idx < nr; ++idx) {
        double* q = pw + 2 * rk[idx];
        storePair(q, loadPair(q) - (L[2 * idx] * mc0 + L[2 * idx + 1] * mc1));
      }
    }
  }
}

/** The pivot block D_J of a block (its lower entries) and the largest |W| of each column. */
struct PivotBlock {
  double d00 = 0.0, d10 = 0.0, d11 = 0.0;
  double colmax[2] = {0.0, 0.0};
};

/** Gather W(:, J) of block J (width wj, first row c0, nr rows rj) from the work vector and clear
 *  it (the updates only touch J's rows and its pattern) in one pass. */
AUV_DOCKING_LDL_INLINE PivotBlock gatherBlock(double* pw, int wj, int c0, const int* rj, int nr, double* W) {
  PivotBlock d;
  d.d00 = pw[2 * c0];
  pw[2 * c0] = 0.0;
  if (wj == 1) {
    for (int idx = 0; idx < nr; ++idx) {
      double* q = pw + 2 * rj[idx];
      const double v = *q;
      *q = 0.0;
      W[idx] = v;
      d.colmax[0] = std::max(d.colmax[0], std::fabs(v));
    }
  } else {
    d.d10 = pw[2 * (c0 + 1)];
    d.d11 = pw[2 * (c0 + 1) + 1];
    pw[2 * c0 + 1] = 0.0;
    pw[2 * (c0 + 1)] = 0.0;
    pw[2 * (c0 + 1) + 1] = 0.0;
    for (int idx = 0; idx < nr; ++idx) {
      double* q = pw + 2 * rj[idx];
      const double v0 = q[0], v1 = q[1];
      q[0] = 0.0;
      q[1] = 0.0;
      W[2 * idx] = v0;
      W[2 * idx + 1] = v1;
      d.colmax[0] = std::max(d.colmax[0], std::fabs(v0));
      d.colmax[1] = std::max(d.colmax[1], std::fabs(v1));
    }
  }
  return d;
}

/** A 1×1 pivot d: its inverse di[0], L = W / d, the inertia and growth counts and MA27's
 *  threshold test on the reduced column (u > 0). False when d is singular. */
AUV_DOCKING_LDL_INLINE bool pivot1x1(const PivotBlock& d, double singular_tol, double u, int nr,
                                     const double* W, double* L, double* di, int* neg, double* growth,
                                     bool* unstable) {
  const double p = d.d00;
  if (!std::isfinite(p) || p == 0.0 || std::fabs(p) <= singular_tol * d.colmax[0] ||
      !std::isfinite(d.colmax[0]))
    return false;
  di[0] = 1.0 / p;
  if (p < 0.0) ++*neg;
  *growth = std::max(*growth, std::fabs(p));
  const double inv = di[0];
  for (int idx = 0; idx < nr; ++idx) L[idx] = W[idx] * inv;
  *unstable = u > 0.0 && std::fabs(p) < u * d.colmax[0];
  return true;
}

/** A 2×2 pivot: its inverse di (row-major), L = W D⁻¹, the inertia and growth counts and MA27's
 *  2×2 threshold test |D⁻¹| (max|col 0|, max|col 1|)ᵀ <= 1/u (u > 0). False when D is singular. */
AUV_DOCKING_LDL_INLINE bool pivot2x2(const PivotBlock& d, double singular_tol, double u, int nr,
                                     const double* W, double* L, double* di, int* neg, double* growth,
                                     bool* unstable) {
  // Scaled by the block's largest entry, so that the determinant neither overflows nor
  // underflows: D = s D', D⁻¹ = D'⁻¹ / s.
  const double sc = std::max(std::fabs(d.d00), std::max(std::fabs(d.d10), std::fabs(d.d11)));
  const double a = d.d00 / sc, b = d.d10 / sc, c = d.d11 / sc;
  const double det = a * c - b * b;
  const double scale = std::max(std::fabs(a * c), b * b);
  if (!(sc > 0.0) || !std::isfinite(sc) || !std::isfinite(det) || det == 0.0 ||
      std::fabs(det) <= singular_tol * scale || !std::isfinite(d.colmax[0]) ||
      !std::isfinite(d.colmax[1]))
    return false;
  const double f = 1.0 / (det * sc);
  di[0] = c * f;
  di[1] = -b * f;
  di[2] = -b * f;
  di[3] = a * f;
  if (det < 0.0) {
    ++*neg;
  } else if (a < 0.0) {
    *neg += 2;
  }
  *growth = std::max(*growth, sc);
  const double i00 = di[0], i01 = di[1], i11 = di[3];
  for (int idx = 0; idx < nr; ++idx) {
    const double v0 = W[2 * idx], v1 = W[2 * idx + 1];
    L[2 * idx] = v0 * i00 + v1 * i01;
    L[2 * idx + 1] = v0 * i01 + v1 * i11;
  }
  *unstable = u > 0.0 && (u * (std::fabs(i00) * d.colmax[0] + std::fabs(i01) * d.colmax[1]) > 1.0 ||
                          u * (std::fabs(i01) * d.colmax[0] + std::fabs(i11) * d.colmax[1]) > 1.0);
  return true;
}

#undef AUV_DOCKING_LDL_INLINE
}  // namespace

SparseLdl::Status SparseLdl::numeric(const std::vector<double>& ev, std::vector<int>* bad_rows,
                                     std::vector<int>* unstable_rows) {
  const double u = opt_.pivot_threshold;
  const int nb = static_cast<int>(blocks_.size());
  // Work vector of row pairs: pw[2r + a] is row r of the current block's column a, so that the
  // two columns of a 2×2 block are one 16-byte location per row.
  double* pw = pair_work_.data();
  int neg = 0;
  growth_ = 0.0;
  for (int t = 0; t < nb; ++t) {
    const Block& bj = blocks_[t];
    const int wj = bj.width;
    const int c0 = bj.first;
    // A's column(s).
    for (int a = 0; a < wj; ++a) {
      const int c = c0 + a;
      for (int p = acol_ptr_[c]; p < acol_ptr_[c + 1]; ++p) pw[2 * acol_row_[p] + a] += ev[acol_ent_[p]];
    }
    // Updates from earlier blocks.
    for (int k = upd_ptr_[t]; k < upd_ptr_[t + 1]; ++k) {
      const Block& bk = blocks_[upd_[k].block];
      subtractUpdate(pw, wj, bk.width, upd_[k].offset, bk.row_end - bk.row_begin,
                     rows_.data() + bk.row_begin, lval_.data() + bk.val_begin,
                     wval_.data() + bk.val_begin);
    }
    // W(:, J), then the pivot block D_J, its inverse and L(:, J) = W D_J⁻¹.
    const int nr = bj.row_end - bj.row_begin;
    double* W = wval_.data() + bj.val_begin;
    double* L = lval_.data() + bj.val_begin;
    const PivotBlock d = gatherBlock(pw, wj, c0, rows_.data() + bj.row_begin, nr, W);
    growth_ = std::max(growth_, std::max(d.colmax[0], d.colmax[1]));
    double* di = dinv_.data() + 4 * static_cast<std::size_t>(t);
    bool unstable = false;
    const bool ok = wj == 1 ? pivot1x1(d, opt_.singular_tol, u, nr, W, L, di, &neg, &growth_, &unstable)
                            : pivot2x2(d, opt_.singular_tol, u, nr, W, L, di, &neg, &growth_, &unstable);
    if (!ok) {
      // The work vectors are already clean for the next call (left-looking: later blocks' rows
      // hold nothing yet).
      if (bad_rows) {
        for (int q = 0; q < wj; ++q) bad_rows->push_back(perm_[c0 + q]);
      }
      return Status::kSingular;
    }
    if (unstable) {
      for (int q = 0; q < wj; ++q) unstable_rows->push_back(perm_[c0 + q]);
    }
  }
  neg_ = neg;
  return Status::kOk;
}

SparseLdl::Status SparseLdl::factor(const double* vals) {
  std::fill(entry_vals_.begin(), entry_vals_.end(), 0.0);
  for (std::size_t k = 0; k < input_to_entry_.size(); ++k) entry_vals_[input_to_entry_[k]] += vals[k];
  {
    std::vector<double>& rs = work2_;  // zero between calls
    for (std::size_t e = 0; e < entry_vals_.size(); ++e) {
      const double a = std::fabs(entry_vals_[e]);
      rs[ent_i_[e]] += a;
      if (ent_i_[e] != ent_j_[e]) rs[ent_j_[e]] += a;
    }
    row_abs_max_ = 0.0;
    for (int i = 0; i < n_; ++i) {
      row_abs_max_ = std::max(row_abs_max_, rs[i]);
      rs[i] = 0.0;
    }
  }
  ++stats_.factorizations;
  for (double v : entry_vals_) {
    if (!std::isfinite(v)) return Status::kSingular;  // never analysed or factorised
  }
  bool fresh = false;  // the analysis was made from these values
  if (!analysed_) {
    analyse(entry_vals_);
    fresh = true;
  }
  // Element growth (max |W|, |D| over max_i Σ_j |a_ij|) beyond growth_limit, or beyond 100 times
  // what the analysis's own values gave, means the static pivots no longer suit the values.
  const double growth_limit = std::max(opt_.growth_limit, 100.0 * analysed_growth_);
  std::vector<int> bad, unstable;
  auto attempt = [&]() {
    bad.clear();
    unstable.clear();
    const Status st = numeric(entry_vals_, &bad, &unstable);
    if (st == Status::kOk && corrupt_count_ > 0) {
      --corrupt_count_;
      // Wrong pivots, as a bad update would leave: the sign of D⁻¹ flipped from the middle
      // block on (the factor then solves a different matrix; refinement cannot mend it).
      for (std::size_t t = blocks_.size() / 2; t < blocks_.size(); ++t) {
        for (int q = 0; q < 4; ++q) dinv_[4 * t + q] = -dinv_[4 * t + q];
      }
    }
    return st;
  };
  // Rows whose pivot failed become weak (paired) in the next analysis; true if any is new.
  auto markWeak = [this](const std::vector<int>& rows) {
    bool changed = false;
    for (int i : rows) {
      if (!force_weak_[i]) {
        force_weak_[i] = 1;
        changed = true;
      }
    }
    return changed;
  };
  Status st = attempt();
  if (st == Status::kOk && (fresh || growth_ <= growth_limit * row_abs_max_)) {
    // Pivots below the threshold are repaired by pairing them; if they all are paired already
    // the static order has no other choice, and the factor is kept if its solve is right.
    const bool repairable = markWeak(unstable);
    if (!repairable) {
      if (verify()) {
        if (fresh) analysed_growth_ = growth_ / row_abs_max_;
        return st;
      }
      ++stats_.verify_failures;
    } else {
      ++stats_.threshold_repairs;
    }
  } else if (st != Status::kOk) {
    // A singular pivot: pair its rows. (A fresh analysis that failed with no new row to pair
    // would fail the same way.)
    if (!markWeak(bad) && fresh) return st;
  }
  // Repair once: analyse again from these values.
  analyse(entry_vals_);
  st = attempt();
  if (st != Status::kOk) return st;
  // Pivots that still fail the threshold are kept (the static order has no other); a factor
  // whose solve misses is not.
  if (!verify()) {
    ++stats_.verify_failures;
    return Status::kSingular;
  }
  analysed_growth_ = growth_ / row_abs_max_;
  return st;
}

bool SparseLdl::verify() {
  if (!(opt_.verify_tol > 0.0)) return true;
  const int n = n_;
  if (static_cast<int>(probe_x_.size()) != n) {
    // A fixed vector with entries of both signs and varied sizes in [0.25, 1.25].
    probe_x_.resize(n);
    for (int i = 0; i < n; ++i) {
      const double f = static_cast<double>((i * 7919 + 13) % 101) / 100.0;
      probe_x_[i] = (i % 2 == 0 ? 1.0 : -1.0) * (0.25 + f);
    }
  }
  probe_b_.assign(n, 0.0);
  for (std::size_t e = 0; e < entry_vals_.size(); ++e) {
    const int i = ent_i_[e], j = ent_j_[e];
    const double v = entry_vals_[e];
    probe_b_[i] += v * probe_x_[j];
    if (i != j) probe_b_[j] += v * probe_x_[i];
  }
  // One plain solve first (what a sound factor passes); only if it misses, the solve with its
  // refinement, which is what Ipopt's solves get.
  std::vector<double>& x = probe_x2_;
  auto backwardError = [&](bool refined) {
    x.assign(probe_b_.begin(), probe_b_.end());
    if (refined) {
      solve(x.data());
    } else {
      solveOnce(x.data());
    }
    std::vector<double>& r = work2_;  // zero between calls
    for (int i = 0; i < n; ++i) r[i] = probe_b_[i];
    for (std::size_t e = 0; e < entry_vals_.size(); ++e) {
      const int i = ent_i_[e], j = ent_j_[e];
      const double v = entry_vals_[e];
      r[i] -= v * x[j];
      if (i != j) r[j] -= v * x[i];
    }
    double rn = 0.0, xn = 0.0, bn = 0.0;
    for (int i = 0; i < n; ++i) {
      rn = std::max(rn, std::fabs(r[i]));
      xn = std::max(xn, std::fabs(x[i]));
      bn = std::max(bn, std::fabs(probe_b_[i]));
      r[i] = 0.0;
    }
    const double denom = row_abs_max_ * xn + bn;
    return denom > 0.0 ? rn / denom : (rn > 0.0 ? INFINITY : 0.0);
  };
  verify_error_ = backwardError(false);
  if (!(verify_error_ <= opt_.verify_tol) && opt_.max_refinement > 0) verify_error_ = backwardError(true);
  return verify_error_ <= opt_.verify_tol;  // false for NaN
}

void SparseLdl::solve(double* b) const {
  // The pivot order is static, so the factor can carry some growth: when the normwise backward
  // error max|A x - b| / (max_i Σ_j |a_ij| · max|x| + max|b|) is above refinement_tol, refine
  // with the original matrix, at most max_refinement steps. On the docking OCP it is ~1e-17
  // after the first solve, so this costs one residual (a sparse product) per solve.
  const int n = n_;
  if (opt_.max_refinement <= 0) {
    solveOnce(b);
    return;
  }
  rhs_copy_.assign(b, b + n);
  solveOnce(b);
  std::vector<double>& r = work2_;
  double bnorm = 0.0;
  for (int i = 0; i < n; ++i) bnorm = std::max(bnorm, std::fabs(rhs_copy_[i]));
  double last = INFINITY;
  for (int it = 0; it < opt_.max_refinement; ++it) {
    for (int i = 0; i < n; ++i) r[i] = rhs_copy_[i];
    for (std::size_t e = 0; e < entry_vals_.size(); ++e) {
      const int i = ent_i_[e], j = ent_j_[e];
      const double v = entry_vals_[e];
      r[i] -= v * b[j];
      if (i != j) r[j] -= v * b[i];
    }
    double rn = 0.0, xn = 0.0;
    for (int i = 0; i < n; ++i) {
      rn = std::max(rn, std::fabs(r[i]));
      xn = std::max(xn, std::fabs(b[i]));
    }
    if (!(rn < last)) {
      // The last correction made it worse: take it back. A residual that is not finite after
      // the first solve (a right-hand side with inf or NaN, or one whose solution overflows)
      // has no correction to take back: the solution stays as solved.
      if (it > 0) {
        for (int i = 0; i < n; ++i) b[i] -= corr_[i];
      }
      break;
    }
    if (!(rn > opt_.refinement_tol * (row_abs_max_ * xn + bnorm)) || !(rn < 0.5 * last)) break;
    last = rn;
    solveOnce(r.data());
    corr_.assign(r.begin(), r.end());
    for (int i = 0; i < n; ++i) b[i] += r[i];
  }
  for (int i = 0; i < n; ++i) r[i] = 0.0;
}

void SparseLdl::solveOnce(double* b) const {
  const int n = n_;
  double* y = work_.data();
  for (int i = 0; i < n; ++i) y[i] = b[perm_[i]];
  const int nb = static_cast<int>(blocks_.size());
  // L z = P b
  for (int t = 0; t < nb; ++t) {
    const Block& bj = blocks_[t];
    const int* rj = rows_.data() + bj.row_begin;
    const int nr = bj.row_end - bj.row_begin;
    const double* L = lval_.data() + bj.val_begin;
    if (bj.width == 1) {
      const double yc = y[bj.first];
      if (yc != 0.0) {
        for (int idx = 0; idx < nr; ++idx) y[rj[idx]] -= L[idx] * yc;
      }
    } else {
      const double y0 = y[bj.first], y1 = y[bj.first + 1];
      for (int idx = 0; idx < nr; ++idx) y[rj[idx]] -= L[2 * idx] * y0 + L[2 * idx + 1] * y1;
    }
  }
  // D
  for (int t = 0; t < nb; ++t) {
    const Block& bj = blocks_[t];
    const double* di = dinv_.data() + 4 * static_cast<std::size_t>(t);
    if (bj.width == 1) {
      y[bj.first] *= di[0];
    } else {
      const double y0 = y[bj.first], y1 = y[bj.first + 1];
      y[bj.first] = di[0] * y0 + di[1] * y1;
      y[bj.first + 1] = di[2] * y0 + di[3] * y1;
    }
  }
  // Lᵀ x = z
  for (int t = nb - 1; t >= 0; --t) {
    const Block& bj = blocks_[t];
    const int* rj = rows_.data() + bj.row_begin;
    const int nr = bj.row_end - bj.row_begin;
    const double* L = lval_.data() + bj.val_begin;
    if (bj.width == 1) {
      double s = 0.0;
      for (int idx = 0; idx < nr; ++idx) s += L[idx] * y[rj[idx]];
      y[bj.first] -= s;
    } else {
      double s0 = 0.0, s1 = 0.0;
      for (int idx = 0; idx < nr; ++idx) {
        const double v = y[rj[idx]];
        s0 += L[2 * idx] * v;
        s1 += L[2 * idx + 1] * v;
      }
      y[bj.first] -= s0;
      y[bj.first + 1] -= s1;
    }
  }
  for (int i = 0; i < n; ++i) b[perm_[i]] = y[i];
  for (int i = 0; i < n; ++i) y[i] = 0.0;
}

}  // namespace auv_docking
