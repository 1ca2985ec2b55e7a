#pragma once
/**
 * @file sparse_ldl.h
 * @brief Sparse LDLᵀ of symmetric indefinite (KKT) matrices with 1×1 and 2×2 pivots, and their
 * inertia. ROS-free; used as Ipopt's KKT solver (ipopt_ldl.h).
 *
 * Why: on the docking OCP most of a solve was spent in MUMPS, mostly per-front overhead on
 * hundreds of tiny fronts plus a symbolic analysis that Ipopt 3.11 redoes every solve
 * (results/bench.md, docs/kkt_solver.md). This factorisation
 * does the analysis once per sparsity pattern, then each numerical factorisation is a fixed
 * sequence of small dense updates with precomputed indices.
 *
 * Method:
 *  - Pivot blocks. A row whose diagonal is small against its off-diagonals ("weak": a dual row
 *    of a KKT matrix, whose diagonal is 0 or -δ_c, or a primal with no curvature) is paired with
 *    a neighbour j into a 2×2 pivot [[a_ii, a_ij], [a_ij, a_jj]]; with a_ij ≠ 0 and a_ii ≈ 0 its
 *    determinant a_ii a_jj - a_ij² is negative, so the block is well defined. Every other row is
 *    a 1×1 pivot. The pairing is chosen from the values of the first factorisation.
 *  - Ordering. Minimum fill on the graph of pivot blocks (the elimination graph also gives the
 *    factor's pattern), kept up to date incrementally; on a multiple-shooting OCP this is a
 *    stage-wise (Riccati-like) elimination.
 *  - Numerics. Left-looking block LDLᵀ into dense work vectors; the pivot order is fixed (static
 *    pivoting). A pivot that is singular to working precision, or small against its column by
 *    the threshold test of MA27 (Options::pivot_threshold, MA27's CNTL(1), which Ipopt raises
 *    to repair a bad step), triggers one re-analysis with the current values (the offending
 *    rows are then paired); a singular pivot after it means the matrix is reported singular,
 *    which Ipopt answers by regularising (δ_w, δ_c).
 *  - Check. Every factorisation is verified with one solve of a known right-hand side; a factor
 *    whose solve misses it (backward error above Options::verify_tol) is repaired once as above
 *    and otherwise reported singular, never handed out.
 *  - Inertia. Sylvester's law: the negative eigenvalues of A are those of the block diagonal D.
 */

#include <array>
#include <cstdint>
#include <vector>

namespace auv_docking {

class SparseLdl {
 public:
  enum class Status { kOk, kSingular };

  struct Options {
    /** A row is weak (paired into a 2×2 pivot) when |a_ii| < weak_ratio · max_j≠i |a_ij|. */
    double weak_ratio = 0.1;
    /** A pivot is singular when |d| (1×1) or |det| (2×2) is below this times its scale. */
    double singular_tol = 1e-13;
    /** Element growth max(|W|, |D|) above this times max_i Σ_j |a_ij| (and above 100 times the
     *  growth of the values the analysis came from) means the static pivots no longer suit the
     *  values: the factorisation is repeated with an analysis from the current values. */
    double growth_limit = 1e8;
    /** Iterative refinement steps of solve() with the original matrix (0 = none). */
    int max_refinement = 2;
    /** Refinement stops when max|A x - b| <= this · (max_i Σ_j |a_ij| · max|x| + max|b|). */
    double refinement_tol = 1e-15;
    /** MA27's pivot threshold u (CNTL(1)): a 1×1 pivot d needs |d| >= u · max|column|, a 2×2
     *  pivot D needs |D⁻¹| · (max|column 1|, max|column 2|)ᵀ <= 1/u (columns of the reduced
     *  matrix below the pivot). A pivot that fails is repaired by one re-analysis (it is then
     *  paired); one that still fails after it is kept (the static order has no other). 0: only
     *  the singularity test. */
    double pivot_threshold = 0.0;
    /** Verification of each factorisation: the normwise backward error of solve() (with its
     *  refinement) on b = A v for a fixed v must be at most this. The default is the residual
     *  ratio that Ipopt's own iterative refinement aims at (residual_ratio_max, with
     *  fast_step_computation no). <= 0: no verification. */
    double verify_tol = 1e-10;
    /** Tests: recount the fill of every group after each elimination step of the ordering and
     *  throw std::logic_error if the incremental bookkeeping disagrees (O(n³)). */
    bool check_ordering = false;
  };

  struct Stats {
    int n = 0;
    int pivots_2x2 = 0;
    std::int64_t factor_nonzeros = 0;  ///< off-diagonal entries of L
    int analyses = 0;                  ///< orderings computed (first factorisation + repairs)
    int factorizations = 0;
    int threshold_repairs = 0;  ///< re-analyses because a pivot failed pivot_threshold
    int verify_failures = 0;    ///< factorisations whose verification solve missed verify_tol
  };

  SparseLdl() = default;
  explicit SparseLdl(const Options& o) : opt_(o) {}

  /** The pattern: nz entries (rows[k], cols[k]) with index base `base` (0 or 1), either
   *  triangle, duplicates allowed (their values are summed). Throws std::invalid_argument on an
   *  index out of range. Resets any analysis. */
  void setPattern(int n, int nz, const int* rows, const int* cols, int base);

  /** Factorise the matrix with values vals[k] for entry k of the pattern. */
  Status factor(const double* vals);

  /** Solves A x = b in place (after a successful factor). */
  void solve(double* b) const;

  /** MA27's CNTL(1) for the next factorisations (Options::pivot_threshold). A change from the
   *  last factorisation's threshold applies from the next factor(). */
  void setPivotThreshold(double u) { opt_.pivot_threshold = u; }
  double pivotThreshold() const { return opt_.pivot_threshold; }

  /** Normwise backward error of the last verification solve (0 before any). */
  double lastVerifyError() const { return verify_error_; }

  /** Tests: the next `count` numerical factorisations are corrupted after they finish (the
   *  sign of D⁻¹ flipped in the second half of the blocks), as memory corruption or a wrong
   *  update would; the verification must catch them. */
  void corruptNextFactorizationsForTesting(int count) { corrupt_count_ = count; }

  /** Negative eigenvalues of the last factorised matrix. */
  int negativeEigenvalues() const { return neg_; }
  int n() const { return n_; }
  const Stats& stats() const { return stats_; }

 private:
  struct Block {
    int width = 1;      ///< 1 or 2 scalar rows
    int first = 0;      ///< first scalar index in the permuted numbering
    int row_begin = 0;  ///< into rows_ / values (per block row offset)
    int row_end = 0;
    std::int64_t val_begin = 0;  ///< into lval_/wval_ (row-major, width per row)
  };
  struct Update {
    int block;   ///< earlier block K with this block in its pattern
    int offset;  ///< position (in K's rows) of this block's first scalar row
  };

  /** The pivots (1×1, or 2×2 for rows weak against their couplings), their order (minimum
   *  fill) and the factor's storage, from the pattern and the values it first comes with. */
  void analyse(const std::vector<double>& entry_vals);
  /** The permuted numbering, the blocks in elimination order and their patterns of L. */
  void layOutBlocks(const std::vector<int>& order, const std::vector<std::vector<int>>& pattern,
                    const std::vector<std::array<int, 2>>& members, const std::vector<int>& width);
  /** A's lower entries per permuted column and each block's left-looking updates. */
  void buildColumnsAndUpdates(const std::vector<double>& entry_vals);
  Status numeric(const std::vector<double>& entry_vals, std::vector<int>* bad_rows,
                 std::vector<int>* unstable_rows);
  bool verify();
  void solveOnce(double* b) const;

  Options opt_;
  int n_ = 0;
  // Unique entries of the pattern (i >= j, original numbering) and the map from input entries.
  std::vector<int> ent_i_, ent_j_;
  std::vector<int> input_to_entry_;
  // Analysis.
  bool analysed_ = false;
  std::vector<char> force_weak_;  ///< rows paired because their 1×1 pivot failed once
  std::vector<int> perm_;      ///< perm_[new] = original index
  std::vector<int> inv_perm_;  ///< inv_perm_[original] = new index
  std::vector<Block> blocks_;  ///< in elimination order
  std::vector<int> block_of_;  ///< new scalar index -> block
  std::vector<int> rows_;      ///< scalar rows (new numbering) of each block's L pattern, sorted
  std::vector<int> acol_ptr_, acol_row_, acol_ent_;  ///< lower entries of A per new column
  std::vector<int> upd_ptr_;
  std::vector<Update> upd_;
  // Numeric.
  std::vector<double> entry_vals_;
  std::vector<double> lval_, wval_;  ///< L and W = L·D per block, row-major
  std::vector<double> dinv_;         ///< per block: inverse of D (4 entries, 2×2 row-major)
  mutable std::vector<double> work_, work2_, rhs_copy_;
  std::vector<double> pair_work_;  ///< numeric(): row pairs (2 per row), zero between blocks
  double row_abs_max_ = 0.0;  ///< max_i Σ_j |a_ij| of the last factorised matrix
  double growth_ = 0.0;       ///< max |W| and |D| entry of the last numeric factorisation
  double analysed_growth_ = 0.0;  ///< growth / max row sum of the values the analysis came from
  mutable std::vector<double> corr_;  ///< solve(): the last refinement correction
  std::vector<double> probe_x_, probe_b_, probe_x2_;  ///< verify(): known solution, rhs, answer
  double verify_error_ = 0.0;
  int corrupt_count_ = 0;
  int neg_ = 0;
  Stats stats_;
};

}  // namespace auv_docking
