#pragma once
// The docking OCP of docs/ocp.md as an Ipopt TNLP (co-visibility: docs/model.md#co-visibility):
// multiple shooting with x_0 fixed, held inputs eliminated or tied by copies (held_input_copies),
// DS-FOV and AUV-FOV rows (hard or soft with L1 slacks), the approach corridor's two rows at the
// steps step_spacing apart and the attitude envelope's two rows at every step (both always with
// L1 slacks; docs/physical_docking.md#approach-corridor, docs/ocp.md#per-step-rows), exact Hessian. The TNLP only maps the OCP to
// Ipopt's arrays; the model, FOV and corridor derivatives live in model/. Dimensions and sparsity depend only on the settings and are built
// once in the constructor; the per-solve data (x0, references, DS pyramids, guess) is set between
// solves, so one object is reused with IpoptApplication::ReOptimizeTNLP.
#include <IpTNLP.hpp>

#include <array>
#include <chrono>
#include <vector>

#include "auv_docking/kkt/stage_kkt.h"
#include "auv_docking/model/approach_corridor.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/mpc_model.h"
#include "auv_docking/model/types.h"
#include "auv_docking/mpc/mpc_settings.h"
#include "auv_docking/mpc/step_constraints.h"

namespace auv_docking {

/** The per-solve budget: another Ipopt iteration is started only if one more iteration as long
 *  as the last one (from the previous intermediate callback, or from the solve's start) still
 *  ends by the deadline. The solve then ends near the budget instead of up to one iteration
 *  after it. */
inline bool anotherIterationFits(std::chrono::steady_clock::time_point now,
                                 std::chrono::steady_clock::time_point deadline,
                                 std::chrono::steady_clock::duration last_iteration) {
  return now + last_iteration <= deadline;
}

class DockingNlp : public Ipopt::TNLP {
 public:
  /** `auv_camera` gives the AUV's FOV pyramid (in its body frame) for the AUV-FOV rows;
   *  `corridor` the approach corridor and `corridor_point` the point of the AUV body that its
   *  row keeps inside (the AUV connector), used when settings.approach_corridor.enabled. */
  DockingNlp(const MpcSettings& settings, const MpcModel& model, const CameraParams& auv_camera,
             const ApproachCorridor& corridor = ApproachCorridor(),
             const Vec3& corridor_point = Vec3::Zero());

  // ---- layout (fixed at construction) ----
  int horizon() const { return ph_; }
  int controlHorizon() const { return ch_; }
  int numVariables() const { return n_; }
  int numConstraints() const { return m_; }
  int numJacobianNonzeros() const { return static_cast<int>(jac_rows_.size()); }
  int numHessianNonzeros() const { return static_cast<int>(hess_rows_.size()); }
  /** Index of the input variable used at step k = 0..ph−1: u_k for k < ch; for k ≥ ch either
   *  u_{ch−1} itself (held inputs eliminated) or the held copy of step k (held_input_copies). */
  int uIndex(int k) const { return kNu * (held_copies_ ? k : (k < ch_ ? k : ch_ - 1)); }
  /** Number of input variable blocks: ch, or ph with held copies. */
  int numInputBlocks() const { return n_u_ / kNu; }
  /** With held copies: first row of the 8 equalities u_k − u_{k−1} = 0, k = ch..ph−1. */
  int heldRow(int k) const { return rows_per_step_ * ph_ + kNu * (k - ch_); }
  bool heldCopies() const { return held_copies_; }
  /** The layout of Ipopt's KKT matrix for the stage-wise factorisation (stage_kkt.h); invalid
   *  (ph = 0) with the held-input copies, whose tie rows it does not take. */
  OcpKktLayout kktLayout() const;
  /** Index of x_i's first component, i = 1..ph. */
  int xIndex(int i) const { return n_u_ + kNx * (i - 1); }
  /** The per-step inequality rows (step_constraints.h): which kinds are enabled and where their
   *  rows and slacks sit within a step. */
  const StepLayout& layout() const { return layout_; }
  /** Inequality rows (and slacks) per step: 4 per enabled FOV pyramid, 2 for the approach
   *  corridor (its radius and the closing speed), 2 for the attitude envelope (roll, pitch). */
  int inequalityRowsPerStep() const { return layout_.rowsPerStep(); }
  /** Rows of the approach corridor per step (0 when it is off). */
  int corridorRowsPerStep() const { return corridor_ ? 2 : 0; }
  /** Steps between the ones the corridor's rows constrain: round(approach_corridor.step_spacing
   *  / dt) within [1, ph]. */
  int corridorStepInterval() const { return corridor_interval_; }
  /** Whether the corridor's rows constrain step i = 1..ph: steps ph, ph − k, ph − 2k, ... with
   *  k = corridorStepInterval(). At the other steps the two rows stay in the layout (every step
   *  has the same rows, which the warm-start shift relies on) but are free: value 0, zero
   *  gradient, bounds (−∞, ∞), so that their slacks go to 0. */
  bool corridorAt(int i) const { return corridor_ && (ph_ - i) % corridor_interval_ == 0; }
  /** Slacks per step: one per row of every slacked kind (the FOV rows in soft mode; the corridor
   *  and attitude rows always, guidance rows that a vehicle starting outside them cannot meet at
   *  once). */
  int slacksPerStep() const { return layout_.slacksPerStep(); }
  /** Index of the first slack of step i = 1..ph (when slacksPerStep() > 0). */
  int slackIndex(int i) const { return n_u_ + n_x_ + slacksPerStep() * (i - 1); }
  /** First constraint row of step i = 1..ph: 12 dynamics rows x_i − Φ(x_{i−1}, u_{i−1}), then
   *  the inequality rows of the enabled kinds in StepConstraintKind order: 4 DS-FOV rows, 4
   *  AUV-FOV rows, the 2 approach-corridor rows (radius, closing speed), the 2 attitude rows
   *  (roll, pitch), all at x_i. */
  int rowIndex(int i) const { return rows_per_step_ * (i - 1); }
  /** First inequality row of step i (all ≤ 0; slacked rows minus their slack). */
  int inequalityRow(int i) const { return rowIndex(i) + kNx; }
  /** First row of a kind at step i (−1 when the kind is disabled). */
  int rowOf(StepConstraintKind kind, int i) const;
  /** Index of the first slack of a kind at step i (−1 when disabled or hard). */
  int slackOf(StepConstraintKind kind, int i) const;
  int dsFovRow(int i) const { return rowOf(StepConstraintKind::kDsFov, i); }
  int auvFovRow(int i) const { return rowOf(StepConstraintKind::kAuvFov, i); }
  int corridorRow(int i) const { return rowOf(StepConstraintKind::kCorridor, i); }
  int attitudeRow(int i) const { return rowOf(StepConstraintKind::kAttitude, i); }
  bool soft() const { return soft_; }
  bool dsFov() const { return ds_fov_; }
  bool auvFov() const { return auv_fov_; }
  bool corridor() const { return corridor_; }
  bool attitude() const { return attitude_; }

  // ---- per-solve data ----
  void setInitialState(const Vec12& x0) { x0_ = x0; }
  /** τ̂ of the fossen model, held over the horizon (offset-free MPC; body frame [N, N·m]). It
   *  shifts the dynamics rows only, so the derivatives and their structure are unchanged. */
  void setWrenchOffset(const Vec6& tau_hat_body) { model_.setWrenchOffset(tau_hat_body); }
  const Vec6& wrenchOffset() const { return model_.model().wrenchOffset(); }
  /** Reference r_i, i = 1..ph (angles already unwrapped). */
  /** The reference r_i; with the attitude envelope on, it also widens the envelope at step i to
   *  the reference's roll and pitch where they exceed the limits. */
  void setReference(int i, const Vec12& r) {
    refs_[i - 1] = r;
    if (attitude_rows_) attitude_rows_->setReference(i, r(idx::kAtt), r(idx::kAtt + 1));
  }
  /** DS-FOV pyramid at step i = 1..ph (world apex and unit outward normals). */
  void setDsPyramid(int i, const FovPyramid& pyramid);
  /** DS position q_i observed by the AUV camera at step i = 1..ph [m, world]. */
  void setDsPosition(int i, const Vec3& q);
  /** Approach corridor at step i = 1..ph: the DS connector's world position and velocity and the
   *  DS's body→world rotation at the predicted state. */
  void setCorridor(int i, const Vec3& throat_world, const Vec3& throat_velocity_world,
                   const Mat3& ds_rotation);
  /** Primal initial guess: inputs 8 × ch and states 12 × ph. Slacks are set to max(0, row value)
   *  of the guess. */
  void setPrimalGuess(const Eigen::MatrixXd& u, const Eigen::MatrixXd& x);
  /** Dual initial guess (λ of size m, bound multipliers of size n), used when Ipopt warm starts
   *  primal-dual. */
  void setDualGuess(const std::vector<double>& lambda, const std::vector<double>& z_l,
                    const std::vector<double>& z_u);
  void clearDualGuess() { dual_guess_valid_ = false; }
  bool hasDualGuess() const { return dual_guess_valid_; }
  /** Wall-clock deadline of the solve that starts now: intermediate_callback stops Ipopt before
   *  an iteration that would end after it (anotherIterationFits). */
  void setDeadline(std::chrono::steady_clock::time_point deadline, bool enabled);

  /** Result of the last solve (filled by finalize_solution, never printed). */
  struct Solution {
    bool valid = false;
    Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;
    std::vector<double> z, lambda, z_l, z_u, g;
    double objective = 0.0;
    int iterations = 0;
    bool budget_hit = false;
    /** Ipopt's scaled NLP error at the last iteration (the convergence measure tol applies to). */
    double nlp_error = 0.0;
    /** Ipopt's cumulative wall time in the linear solver (MUMPS: symbolic + numeric factorisation
     *  and back-solves) at the end of this solve [s]; the counter may persist across solves. */
    double linear_solver_seconds = 0.0;
  };
  const Solution& solution() const { return solution_; }
  /** u_k (k = 0..ph−1, docs/ocp.md: u_k = u_{ch−1} for k ≥ ch) and x_i (i = 0..ph, x_0 the fixed
   *  initial state) out of a variable vector. */
  Vec8 inputOf(const double* z, int k) const;
  Vec12 stateOf(const double* z, int i) const;

  /** J of docs/ocp.md at z, written directly from the formula (used by tests). */
  double costDirect(const double* z) const;

  // ---- Ipopt::TNLP ----
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_constraints_linearity(Ipopt::Index m, LinearityType* const_types) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m,
                          bool init_lambda, Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
              Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu,
                             Ipopt::Number d_norm, Ipopt::Number regularization_size,
                             Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  /** Cumulative wall time spent inside eval_* since the last resetEvalTime() [s] (profiling). */
  double evalSeconds() const { return eval_seconds_; }
  void resetEvalTime() { eval_seconds_ = 0.0; }

 private:
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  /** One structural nonzero of a dense local block: local row, col and global value index. */
  struct Entry {
    int r, c, k;
  };
  void buildStructure();
  struct ModelMasks;
  /** The structural nonzeros of the model's Jacobians and Hessians (pat_*_), probed at random
   *  points; the masks of the second derivatives for buildHessianStructure. */
  void probeModelPatterns(ModelMasks* masks);
  /** The pattern of the constraints' Jacobian and each step's offsets into it. */
  void buildJacobianStructure();
  /** The pattern of the Lagrangian's Hessian (lower triangle) and its blocks. */
  void buildHessianStructure(const ModelMasks& masks);
  /** L1 weight of slack j (0-based among all slacks). */
  double slackWeight(int j) const { return layout_.slackWeight(j % slacksPerStep()); }
  /** How many steps use input block b in ε Σ uᵢᵀuᵢ: ph − ch + 1 for an eliminated u_{ch−1}. */
  double inputCount(int b) const { return (!held_copies_ && b == ch_ - 1) ? (ph_ - ch_ + 1) : 1.0; }
  void computeInequalityRowValues(const double* z, double* g) const;
  /** Σ μ ∇² of the per-step rows active at step s w.r.t. x_s. */
  Mat12 inequalityHessian(const double* z, const double* lambda, int s) const;
  /** Σ μ ∇² at step s is structurally nonzero (some active kind is nonlinear). */
  bool hasInequalityHessian(int s) const;

  // settings that fix the structure
  int ph_, ch_;
  bool ds_fov_, auv_fov_, corridor_, attitude_, soft_;
  bool exact_hessian_;
  bool held_copies_;
  int n_u_, n_x_, n_s_, n_, m_, rows_per_step_;
  Vec12 q_w_, qt_w_;
  Vec8 s_w_;
  double eps_;
  double u_min_, u_max_;
  DiscreteModel model_;
  int corridor_interval_ = 1;  ///< corridorStepInterval()
  StepLayout layout_;
  DsFovRows* ds_rows_ = nullptr;  ///< the layout's constraints of each kind (null when off)
  AuvFovRows* auv_rows_ = nullptr;
  CorridorRows* corridor_rows_ = nullptr;
  AttitudeRows* attitude_rows_ = nullptr;

  // sparsity patterns of the model blocks (probed at construction at random points)
  std::vector<std::pair<int, int>> pat_ax_, pat_bu_;        // ∂Φ/∂x, ∂Φ/∂u
  std::vector<std::pair<int, int>> pat_hxx_, pat_hxu_, pat_huu_;  // lower Hxx, Hxu, lower Huu

  // Jacobian structure and offsets of each block's values
  std::vector<Ipopt::Index> jac_rows_, jac_cols_;
  std::vector<int> jac_dyn_off_, jac_ineq_off_;  // per step i−1
  int jac_held_off_ = 0;
  std::vector<double> row_jac_;  ///< one kind's ∂g/∂x_i values (scratch, allocated once)
  // Hessian structure and the entries of each block
  std::vector<Ipopt::Index> hess_rows_, hess_cols_;
  std::vector<std::vector<Entry>> hess_x_;   // x_i block (i−1), lower
  std::vector<std::vector<Entry>> hess_u_;   // u_k block, lower
  std::vector<std::vector<Entry>> hess_uu_;  // (u_{k+1}, u_k) diagonal
  std::vector<std::vector<Entry>> hess_xu_;  // (x_i, u_{k(i)}) for i = 1..ph−1 (index i−1)

  // per-solve data
  Vec12 x0_ = Vec12::Zero();
  std::vector<Vec12> refs_;
  std::vector<double> guess_z_, guess_lambda_, guess_zl_, guess_zu_;
  bool dual_guess_valid_ = false;
  std::chrono::steady_clock::time_point deadline_;
  std::chrono::steady_clock::time_point last_callback_;  ///< solve start, then the last callback
  double tol_ = 1e-6;  ///< Ipopt tol: an iterate at it is never stopped by the budget
  bool deadline_enabled_ = false;

  // per-iterate caches (allocated once)
  std::vector<Mat12> ax_;
  std::vector<Mat12x8> bu_;
  std::vector<Mat8> hu_acc_;  ///< Hessian accumulators of the u blocks

  Solution solution_;
  double eval_seconds_ = 0.0;
};

}  // namespace auv_docking
