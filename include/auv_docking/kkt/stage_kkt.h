#pragma once
/**
 * @file stage_kkt.h
 * @brief The docking OCP's KKT matrix factorised stage by stage: the inequality rows condensed
 * into each step's state block, then a Riccati recursion on dense stage blocks. ROS-free; used
 * by Ipopt's KKT solver (ipopt_ldl.h) in place of SparseLdl where the matrix has the OCP's
 * structure (docs/kkt_solver.md#stage-wise-factorisation).
 *
 * Why: a general sparse LDLᵀ of the OCP's KKT matrix runs at the speed of its indexed loads
 * (one or two columns per pivot block). The OCP's structure makes every stage a handful of small
 * dense products instead.
 *
 * The matrix is Ipopt 3.11's augmented system in its own order (x, s, y_c, y_d):
 *
 *     [ W + Σ_x + δ_w   0           J_cᵀ    J_dᵀ ]
 *     [ 0               Σ_s + δ_w   0       −I   ]
 *     [ J_c             0           −δ_c    0    ]
 *     [ J_d             −I          0       −δ_c ]
 *
 * with x = (u_0 … u_{ch−1}, x_1 … x_ph, the slacks of steps 1 … ph), c the dynamics rows
 * x_i − Φ(x_{i−1}, u_{min(i−1, ch−1)}) (12 per step) and d the per-step inequality rows (the held
 * inputs eliminated; OcpKktLayout). Each entry of the pattern must fall into one of the blocks
 * this structure allows, or the matrix is not taken (analyse() returns false) and SparseLdl
 * factorises it.
 *
 * Method (a factorisation is a block LDLᵀ in this elimination order, so Sylvester's law gives
 * the inertia):
 *  1. Each inequality row's pair (s_j, y_j): its 2×2 block [[σ_s, −1], [−1, −δ_c]] (determinant
 *     < 0: one positive, one negative eigenvalue) is eliminated, adding −(M⁻¹)_yy a_j a_jᵀ to
 *     the step's (x_i, slack) block, a_j the row's Jacobian.
 *  2. The step's slacks: their block (diagonal plus those products) by Cholesky, a Schur
 *     complement on x_i. A slack pivot that is not positive means the reduced Hessian is not
 *     positive definite.
 *  3. A backward Riccati recursion over z_i = (x_i, w_i), w_i the input that steps ≥ i inherit
 *     (u_{i−1}, or the held u_{ch−1}): each (x_{i+1}, dynamics multiplier) pair is eliminated
 *     through the dynamics' identity block (12 positive, 12 negative eigenvalues), and each
 *     decision u_k through a Cholesky of its reduced Hessian R̃_k. A failed Cholesky means the
 *     reduced Hessian is not positive definite: the inertia is reported wrong (one negative
 *     eigenvalue too many), and Ipopt raises δ_w.
 *  A dynamics row with δ_c ≠ 0 (Ipopt's regularisation of a rank-deficient Jacobian), or one
 *  whose coefficient on x_i is not exactly I, is outside this method: factor() returns
 *  kNotApplicable and the caller factorises that matrix with SparseLdl.
 *
 * Solves run the same elimination on a right-hand side (condensation, the Riccati backward and
 * forward passes, the multipliers from the states' stationarity rows backwards). Each
 * factorisation is verified by one solve of a fixed right-hand side, its backward error taken row
 * by row (Options::verify_tol); one that misses is reported singular, and the caller factorises
 * that matrix with SparseLdl. The solves of a factorisation whose verification needed no
 * refinement (Options::refine_above) are not refined; the others are, against the original
 * matrix, as SparseLdl::solve() does.
 */

#include <cstdint>
#include <memory>
#include <vector>

namespace auv_docking {

/** The OCP's layout as the KKT solver needs it (docking_nlp.h: variables and rows). */
struct OcpKktLayout {
  int ph = 0;                ///< prediction horizon (steps with a state)
  int ch = 0;                ///< control horizon (free inputs; steps ≥ ch hold u_{ch−1})
  int nx = 12;               ///< state dimension
  int nu = 8;                ///< input dimension
  int slacks_per_step = 0;   ///< NLP slack variables per step
  int ineq_rows_per_step = 0;  ///< inequality rows per step (after the 12 dynamics rows)

  int numVariables() const { return nu * ch + nx * ph + slacks_per_step * ph; }
  int numEqualities() const { return nx * ph; }
  int numInequalities() const { return ineq_rows_per_step * ph; }
  /** Dimension of Ipopt's augmented system. */
  int kktDimension() const { return numVariables() + 2 * numInequalities() + numEqualities(); }
  bool valid() const;
};

/** Tells the KKT solver of this thread the layout of the next OCP that Ipopt solves (a KKT matrix
 *  of another size, e.g. the restoration phase's, is not matched to it). Cleared by clear. */
void setOcpKktLayoutHint(const OcpKktLayout& layout);
void clearOcpKktLayoutHint();
/** The hint of this thread, or null. */
const OcpKktLayout* ocpKktLayoutHint();

class StageKkt {
 public:
  enum class Status { kOk, kSingular, kWrongInertia, kNotApplicable };

  struct Options {
    /** The verification: the backward error of one solve of a fixed right-hand side, before
     *  refinement, row by row (|r_i| / (|A| |x| + |b|)_i, each row's scale at least
     *  verify_row_floor times the normwise max_i Σ_j |a_ij| · max|x| + max|b|), must be at most
     *  this (<= 0: none). */
    double verify_tol = 1e-10;
    double verify_row_floor = 1e-8;
    int max_refinement = 2;        ///< as SparseLdl::Options::max_refinement
    double refinement_tol = 1e-15;  ///< as SparseLdl::Options::refinement_tol
    /** A factorisation whose verification solve (before refinement) has a backward error of at
     *  most this solves without the refinement's residual check: it solved its known right-hand
     *  side to this accuracy. Above it, or without verification, every solve is refined. */
    double refine_above = 1e-14;
  };

  StageKkt();
  explicit StageKkt(const Options& o);
  ~StageKkt();
  StageKkt(StageKkt&&) noexcept;
  StageKkt& operator=(StageKkt&&) noexcept;

  /** Classifies the pattern (nz entries, index base `base`, either triangle, duplicates summed)
   *  against the layout. False (and nothing kept) if n is not the layout's KKT dimension or any
   *  entry falls outside the blocks the structure allows. */
  bool analyse(const OcpKktLayout& layout, int n, int nz, const int* rows, const int* cols, int base);
  bool analysed() const;

  /** Factorises the values of the analysed pattern. kWrongInertia: the factorisation ran, but the
   *  reduced Hessian is not positive definite (negativeEigenvalues() is then one more than the
   *  number of constraints); kSingular: a pivot is singular or the verification missed;
   *  kNotApplicable: the values are outside the method (see the file comment). */
  Status factor(const double* vals);

  /** Solves A x = b in place after a factor() that returned kOk. */
  void solve(double* b) const;

  /** Tests: the next `count` factorisations come out wrong after their elimination (the
   *  feedback gains and state blocks scaled by −3), as a bad update would leave them; the
   *  verification must catch each (factor() then reports kSingular). */
  void corruptNextFactorizationsForTesting(int count);

  /** Negative eigenvalues of the last factorised matrix (kOk: the number of constraints). */
  int negativeEigenvalues() const;
  int n() const;
  double lastVerifyError() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auv_docking
