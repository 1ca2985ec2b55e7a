#pragma once
// The per-step inequality rows of the docking OCP (docs/ocp.md#per-step-rows): one class per kind
// (the DS-FOV and AUV-FOV pyramids, the approach corridor, the attitude envelope), each a set of
// rows g(x_i) ≤ 0 on the state x_i of step i = 1..ph. A kind gives its row count, the steps it
// constrains, its slack policy (an L1 slack per row, or hard), its values, and the sparsity and
// values of its Jacobian and of its multiplier-weighted Hessian with respect to x_i.
// StepLayout places the enabled kinds' rows and slacks inside a step once, and DockingNlp, the
// controller's dual warm start and its violation checks all loop over that one layout.
//
// Every step carries the rows of every enabled kind (so that the warm start shifts multipliers
// step by step). At a step a kind does not constrain (activeAt false) its rows are free
// placeholders: value 0, no Jacobian entry but their slack's, bounds (−∞, ∞).
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "auv_docking/model/approach_corridor.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

/** The kinds of per-step rows, in the order their rows sit within a step. */
enum class StepConstraintKind { kDsFov, kAuvFov, kCorridor, kAttitude };
constexpr int kStepConstraintKinds = 4;
const char* toString(StepConstraintKind kind);

class StepConstraint {
 public:
  /** (local row r, state component c) of one structural nonzero of ∂g/∂x_i, or of the lower
   *  triangle of Σ μ_r ∇²g_r with respect to x_i. */
  using Pattern = std::vector<std::pair<int, int>>;

  virtual ~StepConstraint() = default;
  virtual StepConstraintKind kind() const = 0;
  /** Rows per step. */
  virtual int rows() const = 0;
  /** Whether the rows constrain step i = 1..ph (else they are free placeholders there). */
  virtual bool activeAt(int i) const { return true; }
  /** One slack ≥ 0 per row (g − s ≤ 0), penalised penalty() · s in the cost; else hard. */
  virtual bool slacked() const = 0;
  virtual double penalty() const = 0;
  /** Whether every row is linear in x_i (Ipopt's constraint linearity). */
  virtual bool linear() const = 0;
  /** ∂g/∂x_i's structural nonzeros, ordered by row, then column: the order of jacobian(). */
  const Pattern& jacobianPattern() const { return jacobian_pattern_; }
  /** Lower triangle (r ≥ c) of the Hessian's structural nonzeros (empty for linear rows). */
  const Pattern& hessianPattern() const { return hessian_pattern_; }
  /** g(x_i) into g[0..rows()) (without slacks), at an active step. */
  virtual void values(int i, const Vec12& x, double* g) const = 0;
  /** ∂g/∂x_i at the entries of jacobianPattern(), in its order, at an active step. */
  virtual void jacobian(int i, const Vec12& x, double* values) const = 0;
  /** H += Σ_r μ_r ∇²g_r(x_i) (12 × 12, both triangles), at an active step. */
  virtual void addHessian(int i, const Vec12& x, const double* mu, Mat12* H) const = 0;

 protected:
  Pattern jacobian_pattern_, hessian_pattern_;
};

/** (4.9) at the DS camera: the AUV centre inside the DS's pyramid at the predicted DS pose,
 *  n_k · (p_i − a_i) ≤ 0, k = 1..4 (linear in p_i). */
class DsFovRows : public StepConstraint {
 public:
  DsFovRows(int horizon, bool soft, double penalty);
  StepConstraintKind kind() const override { return StepConstraintKind::kDsFov; }
  int rows() const override { return 4; }
  bool slacked() const override { return soft_; }
  double penalty() const override { return penalty_; }
  bool linear() const override { return true; }
  void values(int i, const Vec12& x, double* g) const override;
  void jacobian(int i, const Vec12& x, double* values) const override;
  void addHessian(int, const Vec12&, const double*, Mat12*) const override {}
  /** The DS pyramid at step i = 1..ph (world apex and unit outward normals). */
  void setPyramid(int i, const FovPyramid& pyramid);

 private:
  bool soft_;
  double penalty_;
  std::vector<Vec3> apex_;
  std::vector<std::array<Vec3, 4>> normals_;
};

/** (4.8)-(4.9) at the AUV camera: the DS centre q_i inside the AUV's pyramid,
 *  n_kᵇ · (R(Θ_i)ᵀ(q_i − p_i) − c) ≤ 0, k = 1..4 (nonlinear in p_i, Θ_i). */
class AuvFovRows : public StepConstraint {
 public:
  AuvFovRows(int horizon, bool soft, double penalty, const FovPyramidBody& pyramid_body);
  StepConstraintKind kind() const override { return StepConstraintKind::kAuvFov; }
  int rows() const override { return 4; }
  bool slacked() const override { return soft_; }
  double penalty() const override { return penalty_; }
  bool linear() const override { return false; }
  void values(int i, const Vec12& x, double* g) const override;
  void jacobian(int i, const Vec12& x, double* values) const override;
  void addHessian(int i, const Vec12& x, const double* mu, Mat12* H) const override;
  /** The DS centre the AUV camera observes at step i = 1..ph [m, world]. */
  void setDsPosition(int i, const Vec3& q) { q_[i - 1] = q; }

 private:
  bool soft_;
  double penalty_;
  FovPyramidBody pyramid_;
  std::vector<Vec3> q_;
};

/** The approach corridor (docs/physical_docking.md#approach-corridor): its radius row and its
 *  closing-speed row on a point of the AUV body, always with slacks, at the steps ph, ph − k,
 *  ph − 2k, ... (k = interval). */
class CorridorRows : public StepConstraint {
 public:
  CorridorRows(int horizon, int interval, double penalty, const ApproachCorridor& corridor,
               const Vec3& point_in_body);
  StepConstraintKind kind() const override { return StepConstraintKind::kCorridor; }
  int rows() const override { return 2; }
  bool activeAt(int i) const override { return (horizon_ - i) % interval_ == 0; }
  bool slacked() const override { return true; }
  double penalty() const override { return penalty_; }
  bool linear() const override { return false; }
  void values(int i, const Vec12& x, double* g) const override;
  void jacobian(int i, const Vec12& x, double* values) const override;
  void addHessian(int i, const Vec12& x, const double* mu, Mat12* H) const override;
  int interval() const { return interval_; }
  /** The corridor at step i: the DS connector's world position and velocity and the DS's
   *  body→world rotation at the predicted DS state. */
  void set(int i, const Vec3& throat_world, const Vec3& throat_velocity_world,
           const Mat3& ds_rotation);

 private:
  int horizon_, interval_;
  double penalty_;
  ApproachCorridor corridor_;
  Vec3 point_;
  std::vector<Vec3> throat_, throat_velocity_;
  std::vector<Mat3> rotation_;
};

/** The envelope's half-width for one angle at one step (docs/ocp.md#attitude-envelope):
 *  max(limit, |reference| + margin), widened no further than max(limit, follow_limit), so that a
 *  station knocked or tipped beyond follow_limit is not followed; the limit where the reference
 *  is not finite. The plan's rows and the attitude recovery both use it. */
double envelopeBound(double limit, double reference, double margin, double follow_limit);

/** The attitude envelope (docs/ocp.md#attitude-envelope): φ_i² − φ̄_i² ≤ 0 and θ_i² − θ̄_i² ≤ 0
 *  at every step, each with an L1 slack, so that the plan keeps |roll| ≤ φ̄_i and |pitch| ≤ θ̄_i
 *  where it can and pays penalty per rad² of excess where it cannot (a start outside the
 *  envelope). φ̄_i = envelopeBound(φ_max, φ_ref,i, margin, follow_limit) and θ̄_i alike: where
 *  the station itself tilts beyond the limits, the envelope widens past the docked pose's own
 *  roll and pitch, which docking needs, up to follow_limit. */
class AttitudeRows : public StepConstraint {
 public:
  AttitudeRows(int horizon, double max_roll, double max_pitch, double penalty,
               double reference_margin, double follow_limit);
  StepConstraintKind kind() const override { return StepConstraintKind::kAttitude; }
  int rows() const override { return 2; }
  bool slacked() const override { return true; }
  double penalty() const override { return penalty_; }
  bool linear() const override { return false; }
  void values(int i, const Vec12& x, double* g) const override;
  void jacobian(int i, const Vec12& x, double* values) const override;
  void addHessian(int i, const Vec12& x, const double* mu, Mat12* H) const override;
  /** The reference (docked-pose) roll and pitch at step i: the envelope there is
   *  envelopeBound(limit, reference, margin, follow_limit) per angle. */
  void setReference(int i, double roll, double pitch);
  /** The envelope's half-widths at step i [rad]. */
  double rollLimit(int i) const { return std::sqrt(roll_sq_[i]); }
  double pitchLimit(int i) const { return std::sqrt(pitch_sq_[i]); }

 private:
  double max_roll_, max_pitch_, penalty_, margin_, follow_limit_;
  std::vector<double> roll_sq_, pitch_sq_;  ///< per step 0..ph
};

/** Where each enabled kind's rows and slacks sit within a step. Rows of step i start at the
 *  step's first inequality row (after its 12 dynamics rows); slacks at the step's first slack. */
class StepLayout {
 public:
  struct Block {
    const StepConstraint* constraint = nullptr;
    int row = 0;     ///< offset of the first row within the step's inequality rows
    int slack = -1;  ///< offset of the first slack within the step's slacks (−1: hard)
    /** Offsets into constraint->jacobianPattern() where each local row's entries begin
     *  (rows() + 1 entries). */
    std::vector<int> row_begin;
  };
  /** The kinds, in StepConstraintKind order; null entries are disabled. */
  explicit StepLayout(std::vector<std::unique_ptr<StepConstraint>> constraints);

  const std::vector<Block>& blocks() const { return blocks_; }
  /** The block of a kind, or null when it is disabled. */
  const Block* block(StepConstraintKind kind) const;
  /** The constraint of a kind, or null. */
  StepConstraint* constraint(StepConstraintKind kind) const {
    return owned_[static_cast<int>(kind)].get();
  }
  int rowsPerStep() const { return rows_; }
  int slacksPerStep() const { return slacks_; }
  /** L1 weight of the step's j-th slack. */
  double slackWeight(int j) const { return slack_weight_[j]; }
  /** Structural Jacobian entries of one step's inequality rows at step i (active or not). */
  int jacobianEntries(int i) const;
  /** The step whose multipliers of `block` a shifted warm start gives to step i = 1..ph: the next
   *  step if it is as active as step i (every-step kinds shift by one), else step i itself (the
   *  steps of a subset stay on the subset, the placeholders on placeholders). */
  int shiftSource(const Block& block, int i, int horizon) const;

 private:
  std::vector<std::unique_ptr<StepConstraint>> owned_;
  std::vector<Block> blocks_;
  int rows_ = 0, slacks_ = 0;
  std::vector<double> slack_weight_;
};

}  // namespace auv_docking
