#include "auv_docking/mpc/docking_nlp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpTimingStatistics.hpp>

#include <stdexcept>
#include <string>

namespace auv_docking {

namespace {

constexpr double kInf = 2e19;  // beyond Ipopt's nlp_{lower,upper}_bound_inf (±1e19)

using Clock = std::chrono::steady_clock;

/** Accumulates the wall time of one eval_* call into a counter. */
class EvalTimer {
 public:
  explicit EvalTimer(double* acc) : acc_(acc), t0_(Clock::now()) {}
  ~EvalTimer() { *acc_ += std::chrono::duration<double>(Clock::now() - t0_).count(); }

 private:
  double* acc_;
  Clock::time_point t0_;
};

template <int R, int C>
using Mask = Eigen::Matrix<int, R, C>;  // 1 = structural nonzero

/** mask |= (M ≠ 0), optionally symmetrised (M or Mᵀ nonzero). */
template <int R, int C, typename Derived>
void markNonzeros(Mask<R, C>& mask, const Eigen::MatrixBase<Derived>& M, bool symmetric) {
  for (int r = 0; r < R; ++r) {
    for (int c = 0; c < C; ++c) {
      if (M(r, c) != 0.0 || (symmetric && M(c, r) != 0.0)) mask(r, c) = 1;
    }
  }
}

template <int R, int C>
std::vector<std::pair<int, int>> maskToList(const Mask<R, C>& mask, bool lower_only) {
  std::vector<std::pair<int, int>> list;
  for (int r = 0; r < R; ++r) {
    for (int c = 0; c < C; ++c) {
      if (lower_only && c > r) continue;
      if (mask(r, c)) list.emplace_back(r, c);
    }
  }
  return list;
}

}  // namespace

namespace {

/** The per-step rows the settings enable, in StepConstraintKind order (null = disabled). */
std::vector<std::unique_ptr<StepConstraint>> makeStepConstraints(
    const MpcSettings& s, const CameraParams& auv_camera, const ApproachCorridor& corridor,
    const Vec3& corridor_point, int corridor_interval) {
  std::vector<std::unique_ptr<StepConstraint>> c(kStepConstraintKinds);
  if (s.ds_fov) c[0] = std::make_unique<DsFovRows>(s.horizon, s.soft, s.soft_penalty);
  if (s.auv_fov) {
    c[1] = std::make_unique<AuvFovRows>(s.horizon, s.soft, s.soft_penalty, fovPyramidInBody(auv_camera));
  }
  if (s.approach_corridor.enabled) {
    c[2] = std::make_unique<CorridorRows>(s.horizon, corridor_interval, s.approach_corridor.penalty,
                                          corridor, corridor_point);
  }
  if (s.attitude.enabled) {
    c[3] = std::make_unique<AttitudeRows>(s.horizon, s.attitude.max_roll, s.attitude.max_pitch,
                                          s.attitude.penalty, s.attitude.reference_margin,
                                          s.attitude.follow_limit);
  }
  return c;
}

/** round(step_spacing / dt) within [1, ph]. */
int corridorInterval(const MpcSettings& s) {
  const double spacing = s.approach_corridor.step_spacing;
  if (!(spacing >= 0.0) || !std::isfinite(spacing) || !(s.dt > 0.0)) {
    throw std::invalid_argument("DockingNlp: need approach_corridor.step_spacing >= 0 and dt > 0, got " +
                                std::to_string(spacing) + " and " + std::to_string(s.dt));
  }
  if (s.horizon < 1 || s.control_horizon < 1 || s.control_horizon > s.horizon) {
    throw std::invalid_argument("DockingNlp: need 1 <= control_horizon <= horizon, got ch = " +
                                std::to_string(s.control_horizon) + ", ph = " + std::to_string(s.horizon));
  }
  const double k = std::round(spacing / s.dt);
  return k < 1.0 ? 1 : (k > s.horizon ? s.horizon : static_cast<int>(k));
}

}  // namespace

DockingNlp::DockingNlp(const MpcSettings& settings, const MpcModel& model,
                       const CameraParams& auv_camera, const ApproachCorridor& corridor,
                       const Vec3& corridor_point)
    : ph_(settings.horizon),
      ch_(settings.control_horizon),
      ds_fov_(settings.ds_fov),
      auv_fov_(settings.auv_fov),
      corridor_(settings.approach_corridor.enabled),
      attitude_(settings.attitude.enabled),
      soft_(settings.soft),
      exact_hessian_(settings.hessian == HessianMode::kExact),
      held_copies_(settings.held_input_copies && settings.control_horizon < settings.horizon),
      q_w_(settings.q_diag),
      qt_w_(settings.qt_diag),
      s_w_(settings.s_diag),
      eps_(settings.input_weight),
      u_min_(model.params().thrust_min),
      u_max_(model.params().thrust_max),
      model_(model, settings.dt, settings.integrator),
      corridor_interval_(corridorInterval(settings)),
      layout_(makeStepConstraints(settings, auv_camera, corridor, corridor_point,
                                  corridorInterval(settings))) {
  tol_ = settings.tol;
  ds_rows_ = static_cast<DsFovRows*>(layout_.constraint(StepConstraintKind::kDsFov));
  auv_rows_ = static_cast<AuvFovRows*>(layout_.constraint(StepConstraintKind::kAuvFov));
  corridor_rows_ = static_cast<CorridorRows*>(layout_.constraint(StepConstraintKind::kCorridor));
  attitude_rows_ = static_cast<AttitudeRows*>(layout_.constraint(StepConstraintKind::kAttitude));
  n_u_ = kNu * (held_copies_ ? ph_ : ch_);
  n_x_ = kNx * ph_;
  n_s_ = slacksPerStep() * ph_;
  n_ = n_u_ + n_x_ + n_s_;
  rows_per_step_ = kNx + inequalityRowsPerStep();
  m_ = rows_per_step_ * ph_ + (held_copies_ ? kNu * (ph_ - ch_) : 0);

  refs_.assign(ph_, Vec12::Zero());
  guess_z_.assign(n_, 0.0);
  guess_lambda_.assign(m_, 0.0);
  guess_zl_.assign(n_, 0.0);
  guess_zu_.assign(n_, 0.0);
  ax_.assign(ph_, Mat12::Zero());
  bu_.assign(ph_, Mat12x8::Zero());
  hu_acc_.assign(numInputBlocks(), Mat8::Zero());
  std::size_t widest = 0;
  for (const auto& b : layout_.blocks()) widest = std::max(widest, b.constraint->jacobianPattern().size());
  row_jac_.assign(widest, 0.0);
  solution_.z.assign(n_, 0.0);
  solution_.z_l.assign(n_, 0.0);
  solution_.z_u.assign(n_, 0.0);
  solution_.lambda.assign(m_, 0.0);
  solution_.g.assign(m_, 0.0);
  buildStructure();
}

OcpKktLayout DockingNlp::kktLayout() const {
  OcpKktLayout l;
  if (held_copies_) return l;
  l.ph = ph_;
  l.ch = ch_;
  l.nx = kNx;
  l.nu = kNu;
  l.slacks_per_step = slacksPerStep();
  l.ineq_rows_per_step = inequalityRowsPerStep();
  return l;
}

int DockingNlp::rowOf(StepConstraintKind kind, int i) const {
  const StepLayout::Block* b = layout_.block(kind);
  return b ? inequalityRow(i) + b->row : -1;
}

int DockingNlp::slackOf(StepConstraintKind kind, int i) const {
  const StepLayout::Block* b = layout_.block(kind);
  return (b && b->slack >= 0) ? slackIndex(i) + b->slack : -1;
}

/** The model's second-derivative patterns the Hessian's blocks are built from. */
struct DockingNlp::ModelMasks {
  Mask<12, 12> hxx;
  Mask<8, 8> huu;
};

void DockingNlp::buildStructure() {
  ModelMasks masks;
  probeModelPatterns(&masks);
  buildJacobianStructure();
  buildHessianStructure(masks);
}

void DockingNlp::probeModelPatterns(ModelMasks* masks) {
  // Structural nonzeros of the model blocks, probed at random points with random multipliers:
  // an entry that is nonzero at any probe is kept. Entries that vanish identically for these
  // parameters (e.g. g(Θ) terms when W = B and r_g = r_b) are left out, which is exact. The
  // per-step rows give their own patterns (step_constraints.h).
  std::mt19937 rng(20230917);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto random = [&](auto& v, double scale) {
    for (int k = 0; k < v.size(); ++k) v(k) = scale * uni(rng);
  };
  Mask<12, 12> m_ax = Mask<12, 12>::Zero();
  Mask<12, 8> m_bu = Mask<12, 8>::Zero(), m_hxu = m_bu;
  Mask<12, 12>& m_hxx = masks->hxx;
  Mask<8, 8>& m_huu = masks->huu;
  m_hxx.setZero();
  m_huu.setZero();
  for (int trial = 0; trial < 4; ++trial) {
    Vec12 x, lam;
    Vec8 u;
    random(x, 1.0);
    x.segment<3>(idx::kAtt) *= 0.8;
    random(u, 20.0);
    random(lam, 1.0);
    Mat12 A, Hxx;
    Mat12x8 B, Hxu;
    Mat8 Huu;
    model_.jacobians(x, u, &A, &B);
    Hxx.setZero();
    Hxu.setZero();
    Huu.setZero();
    model_.hessianContracted(x, u, lam, &Hxx, &Hxu, &Huu);
    markNonzeros(m_ax, A, false);
    markNonzeros(m_bu, B, false);
    markNonzeros(m_hxx, Hxx, true);
    markNonzeros(m_hxu, Hxu, false);
    markNonzeros(m_huu, Huu, true);
  }
  m_ax.diagonal().setConstant(1);
  pat_ax_ = maskToList(m_ax, false);
  pat_bu_ = maskToList(m_bu, false);
  pat_hxx_ = maskToList(m_hxx, true);
  pat_hxu_ = maskToList(m_hxu, false);
  pat_huu_ = maskToList(m_huu, true);
}

void DockingNlp::buildJacobianStructure() {
  // Rows of step i, see rowIndex.
  jac_rows_.clear();
  jac_cols_.clear();
  jac_dyn_off_.assign(ph_, 0);
  jac_ineq_off_.assign(ph_, 0);
  auto push = [&](int r, int c) {
    jac_rows_.push_back(r);
    jac_cols_.push_back(c);
  };
  for (int i = 1; i <= ph_; ++i) {
    const int row = rowIndex(i);
    jac_dyn_off_[i - 1] = static_cast<int>(jac_rows_.size());
    for (int r = 0; r < kNx; ++r) push(row + r, xIndex(i) + r);  // ∂/∂x_i = I
    if (i >= 2) {
      for (const auto& rc : pat_ax_) push(row + rc.first, xIndex(i - 1) + rc.second);  // −∂Φ/∂x
    }
    for (const auto& rc : pat_bu_) push(row + rc.first, uIndex(i - 1) + rc.second);  // −∂Φ/∂u
    // Per-step rows, kind by kind and row by row: ∂g_r/∂x_i (at an active step), then −1 on the
    // row's slack. A free placeholder has its slack's entry only, so that it adds no coupling to
    // the KKT matrix.
    jac_ineq_off_[i - 1] = static_cast<int>(jac_rows_.size());
    for (const StepLayout::Block& b : layout_.blocks()) {
      const StepConstraint& c = *b.constraint;
      const bool active = c.activeAt(i);
      for (int r = 0; r < c.rows(); ++r) {
        const int g_row = inequalityRow(i) + b.row + r;
        if (active) {
          for (int e = b.row_begin[r]; e < b.row_begin[r + 1]; ++e) {
            push(g_row, xIndex(i) + c.jacobianPattern()[e].second);
          }
        }
        if (b.slack >= 0) push(g_row, slackIndex(i) + b.slack + r);
      }
    }
  }

  jac_held_off_ = static_cast<int>(jac_rows_.size());
  if (held_copies_) {
    for (int k = ch_; k < ph_; ++k) {
      for (int a = 0; a < kNu; ++a) {
        push(heldRow(k) + a, uIndex(k) + a);      // +1 on the copy u_k
        push(heldRow(k) + a, uIndex(k - 1) + a);  // −1 on u_{k−1}
      }
    }
  }
}

void DockingNlp::buildHessianStructure(const ModelMasks& masks) {
  // Lower triangle, variables ordered u, x, s.
  hess_rows_.clear();
  hess_cols_.clear();
  hess_x_.assign(ph_, {});
  hess_u_.assign(numInputBlocks(), {});
  hess_uu_.assign(std::max(ch_ - 1, 0), {});
  hess_xu_.assign(std::max(ph_ - 1, 0), {});
  if (!exact_hessian_) return;
  auto hpush = [&](std::vector<Entry>& block, int r0, int c0, int r, int c) {
    block.push_back(Entry{r, c, static_cast<int>(hess_rows_.size())});
    hess_rows_.push_back(r0 + r);
    hess_cols_.push_back(c0 + c);
  };
  const Mask<12, 12>& m_hxx = masks.hxx;
  const Mask<8, 8>& m_huu = masks.huu;
  for (int k = 0; k < numInputBlocks(); ++k) {
    // input block k: cost diagonal (2S, 2ε) ∪ −Σλᵀ∂²Φ/∂u² (RK4)
    Mask<8, 8> m = m_huu;
    m.diagonal().setConstant(1);
    for (const auto& rc : maskToList(m, true)) hpush(hess_u_[k], kNu * k, kNu * k, rc.first, rc.second);
    if (k + 1 < ch_) {
      // (u_{k+1}, u_k): −2S, diagonal
      for (int a = 0; a < kNu; ++a) hpush(hess_uu_[k], uIndex(k + 1), uIndex(k), a, a);
    }
  }
  for (int i = 1; i <= ph_; ++i) {
    // x_i: cost diagonal (2Q, 2Q_t) ∪ −λᵀ∂²Φ/∂x² of the step leaving x_i ∪ the per-step rows
    // active at step i
    Mask<12, 12> m = Mask<12, 12>::Zero();
    m.diagonal().setConstant(1);
    if (i < ph_) m = m.cwiseMax(m_hxx);
    for (const StepLayout::Block& b : layout_.blocks()) {
      if (!b.constraint->activeAt(i)) continue;
      for (const auto& rc : b.constraint->hessianPattern()) m(rc.first, rc.second) = 1;
    }
    for (const auto& rc : maskToList(m, true)) hpush(hess_x_[i - 1], xIndex(i), xIndex(i), rc.first, rc.second);
    if (i < ph_) {
      // (x_i, u_{k(i)}): −λᵀ∂²Φ/∂x∂u (RK4); x indices exceed u indices, so this is lower
      for (const auto& rc : pat_hxu_) hpush(hess_xu_[i - 1], xIndex(i), uIndex(i), rc.first, rc.second);
    }
  }
}

void DockingNlp::setDsPyramid(int i, const FovPyramid& pyramid) {
  if (ds_rows_) ds_rows_->setPyramid(i, pyramid);
}

void DockingNlp::setDsPosition(int i, const Vec3& q) {
  if (auv_rows_) auv_rows_->setDsPosition(i, q);
}

void DockingNlp::setCorridor(int i, const Vec3& throat_world, const Vec3& throat_velocity_world,
                             const Mat3& ds_rotation) {
  if (corridor_rows_) corridor_rows_->set(i, throat_world, throat_velocity_world, ds_rotation);
}

void DockingNlp::setDeadline(std::chrono::steady_clock::time_point deadline, bool enabled) {
  deadline_ = deadline;
  deadline_enabled_ = enabled;
  last_callback_ = Clock::now();
}

Vec8 DockingNlp::inputOf(const double* z, int k) const {
  return Eigen::Map<const Vec8>(z + kNu * std::min(k, ch_ - 1));
}

Vec12 DockingNlp::stateOf(const double* z, int i) const {
  if (i == 0) return x0_;
  return Eigen::Map<const Vec12>(z + xIndex(i));
}

void DockingNlp::setPrimalGuess(const Eigen::MatrixXd& u, const Eigen::MatrixXd& x) {
  if (u.rows() != kNu || u.cols() != ch_ || x.rows() != kNx || x.cols() != ph_) {
    throw std::invalid_argument("DockingNlp::setPrimalGuess: expected 8 x ch and 12 x ph");
  }
  for (int k = 0; k < ph_; ++k) {
    Eigen::Map<Vec8>(guess_z_.data() + uIndex(k)) = u.col(std::min(k, ch_ - 1));
  }
  for (int i = 1; i <= ph_; ++i) Eigen::Map<Vec12>(guess_z_.data() + xIndex(i)) = x.col(i - 1);
  if (n_s_ > 0) {
    // Slacks start at the rows' violation of the primal guess (0 when the guess is inside).
    std::fill(guess_z_.begin() + n_u_ + n_x_, guess_z_.end(), 0.0);
    std::vector<double> g(m_, 0.0);
    computeInequalityRowValues(guess_z_.data(), g.data());
    for (int i = 1; i <= ph_; ++i) {
      for (const StepLayout::Block& b : layout_.blocks()) {
        if (b.slack < 0) continue;
        for (int r = 0; r < b.constraint->rows(); ++r) {
          guess_z_[slackIndex(i) + b.slack + r] = std::max(0.0, g[inequalityRow(i) + b.row + r]);
        }
      }
    }
  }
}

void DockingNlp::setDualGuess(const std::vector<double>& lambda, const std::vector<double>& z_l,
                              const std::vector<double>& z_u) {
  if (static_cast<int>(lambda.size()) != m_ || static_cast<int>(z_l.size()) != n_ ||
      static_cast<int>(z_u.size()) != n_) {
    throw std::invalid_argument("DockingNlp::setDualGuess: wrong sizes");
  }
  guess_lambda_ = lambda;
  guess_zl_ = z_l;
  guess_zu_ = z_u;
  dual_guess_valid_ = true;
}

void DockingNlp::computeInequalityRowValues(const double* z, double* g) const {
  // The per-step rows without their slacks (step_constraints.h); placeholders are 0.
  for (int i = 1; i <= ph_; ++i) {
    const Eigen::Map<const Vec12> xm(z + xIndex(i));
    const Vec12 x = xm;
    for (const StepLayout::Block& b : layout_.blocks()) {
      double* row = g + inequalityRow(i) + b.row;
      if (b.constraint->activeAt(i)) {
        b.constraint->values(i, x, row);
      } else {
        std::fill(row, row + b.constraint->rows(), 0.0);
      }
    }
  }
}

bool DockingNlp::hasInequalityHessian(int s) const {
  for (const StepLayout::Block& b : layout_.blocks()) {
    if (!b.constraint->linear() && b.constraint->activeAt(s)) return true;
  }
  return false;
}

Mat12 DockingNlp::inequalityHessian(const double* z, const double* lambda, int s) const {
  Mat12 H = Mat12::Zero();
  const Vec12 xs = Eigen::Map<const Vec12>(z + xIndex(s));
  for (const StepLayout::Block& b : layout_.blocks()) {
    if (b.constraint->linear() || !b.constraint->activeAt(s)) continue;
    b.constraint->addHessian(s, xs, lambda + inequalityRow(s) + b.row, &H);
  }
  return H;
}

double DockingNlp::costDirect(const double* z) const {
  // docs/ocp.md, term by term.
  double J = 0.0;
  for (int i = 1; i <= ph_; ++i) {  // (4.3) B
    const Vec12 e = stateOf(z, i) - refs_[i - 1];
    for (int a = 0; a < kNx; ++a) J += q_w_(a) * e(a) * e(a);
  }
  {  // (4.3) A
    const Vec12 e = stateOf(z, ph_) - refs_[ph_ - 1];
    for (int a = 0; a < kNx; ++a) J += qt_w_(a) * e(a) * e(a);
  }
  for (int i = 0; i <= ph_ - 2; ++i) {  // (4.3) C, over the expanded input sequence
    const Vec8 d = inputOf(z, i + 1) - inputOf(z, i);
    for (int a = 0; a < kNu; ++a) J += s_w_(a) * d(a) * d(a);
  }
  for (int i = 0; i <= ph_ - 1; ++i) J += eps_ * inputOf(z, i).squaredNorm();  // ε Σ uᵀu
  for (int j = 0; j < n_s_; ++j) J += slackWeight(j) * z[n_u_ + n_x_ + j];     // ρ Σ s
  return J;
}

// ------------------------------------------------------------------------------------------------
// Ipopt::TNLP
// ------------------------------------------------------------------------------------------------

bool DockingNlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                              Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = n_;
  m = m_;
  nnz_jac_g = numJacobianNonzeros();
  nnz_h_lag = numHessianNonzeros();
  index_style = C_STYLE;
  return true;
}

bool DockingNlp::get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u,
                                 Ipopt::Index m, Ipopt::Number* g_l, Ipopt::Number* g_u) {
  for (int j = 0; j < n_u_; ++j) {  // thrust bounds (4.10); held copies are tied to u_{ch−1}
    const bool copy = j >= kNu * ch_;
    x_l[j] = copy ? -kInf : u_min_;
    x_u[j] = copy ? kInf : u_max_;
  }
  for (int j = n_u_; j < n_u_ + n_x_; ++j) {  // states free
    x_l[j] = -kInf;
    x_u[j] = kInf;
  }
  for (int j = n_u_ + n_x_; j < n_; ++j) {  // slacks ≥ 0
    x_l[j] = 0.0;
    x_u[j] = kInf;
  }
  for (int i = 1; i <= ph_; ++i) {
    for (int r = 0; r < kNx; ++r) {  // dynamics equalities
      g_l[rowIndex(i) + r] = 0.0;
      g_u[rowIndex(i) + r] = 0.0;
    }
    for (const StepLayout::Block& b : layout_.blocks()) {  // per-step rows ≤ 0; placeholders free
      const double upper = b.constraint->activeAt(i) ? 0.0 : kInf;
      for (int r = 0; r < b.constraint->rows(); ++r) {
        g_l[inequalityRow(i) + b.row + r] = -kInf;
        g_u[inequalityRow(i) + b.row + r] = upper;
      }
    }
  }
  for (int j = rows_per_step_ * ph_; j < m_; ++j) {  // held copies u_k − u_{k−1} = 0
    g_l[j] = 0.0;
    g_u[j] = 0.0;
  }
  return true;
}

bool DockingNlp::get_constraints_linearity(Ipopt::Index m, LinearityType* const_types) {
  for (int i = 1; i <= ph_; ++i) {
    for (int r = 0; r < kNx; ++r) const_types[rowIndex(i) + r] = NON_LINEAR;
    for (const StepLayout::Block& b : layout_.blocks()) {
      for (int r = 0; r < b.constraint->rows(); ++r) {
        const_types[inequalityRow(i) + b.row + r] = b.constraint->linear() ? LINEAR : NON_LINEAR;
      }
    }
  }
  for (int j = rows_per_step_ * ph_; j < m_; ++j) const_types[j] = LINEAR;
  return true;
}

bool DockingNlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                                    Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m,
                                    bool init_lambda, Ipopt::Number* lambda) {
  solution_.valid = false;
  solution_.iterations = 0;
  solution_.budget_hit = false;
  solution_.nlp_error = std::numeric_limits<double>::infinity();
  if (init_x) std::copy(guess_z_.begin(), guess_z_.end(), x);
  const bool have_dual = dual_guess_valid_;
  if (init_z) {
    for (int j = 0; j < n_; ++j) {
      z_L[j] = have_dual ? guess_zl_[j] : 0.0;
      z_U[j] = have_dual ? guess_zu_[j] : 0.0;
    }
  }
  if (init_lambda) {
    for (int j = 0; j < m_; ++j) lambda[j] = have_dual ? guess_lambda_[j] : 0.0;
  }
  return true;
}

bool DockingNlp::eval_f(Ipopt::Index n, const Ipopt::Number* z, bool new_x,
                        Ipopt::Number& obj_value) {
  EvalTimer timer(&eval_seconds_);
  double J = 0.0;
  for (int i = 1; i <= ph_; ++i) {
    const Vec12 e = Eigen::Map<const Vec12>(z + xIndex(i)) - refs_[i - 1];
    J += e.dot(q_w_.cwiseProduct(e));                    // (4.3) B
    if (i == ph_) J += e.dot(qt_w_.cwiseProduct(e));     // (4.3) A
  }
  for (int k = 0; k + 1 < ch_; ++k) {  // (4.3) C: zero beyond ch − 1 (held inputs)
    const Vec8 d = Eigen::Map<const Vec8>(z + uIndex(k + 1)) - Eigen::Map<const Vec8>(z + uIndex(k));
    J += d.dot(s_w_.cwiseProduct(d));
  }
  for (int b = 0; b < numInputBlocks(); ++b) {  // ε Σ_{i<ph} uᵢᵀuᵢ
    J += eps_ * inputCount(b) * Eigen::Map<const Vec8>(z + kNu * b).squaredNorm();
  }
  for (int j = 0; j < n_s_; ++j) J += slackWeight(j) * z[n_u_ + n_x_ + j];  // ρ Σ s
  obj_value = J;
  return true;
}

bool DockingNlp::eval_grad_f(Ipopt::Index n, const Ipopt::Number* z, bool new_x,
                             Ipopt::Number* grad_f) {
  EvalTimer timer(&eval_seconds_);
  Eigen::Map<Eigen::VectorXd> grad(grad_f, n_);
  for (int b = 0; b < numInputBlocks(); ++b) {
    grad.segment<kNu>(kNu * b) = 2.0 * eps_ * inputCount(b) * Eigen::Map<const Vec8>(z + kNu * b);
  }
  for (int k = 0; k + 1 < ch_; ++k) {
    const Vec8 d = Eigen::Map<const Vec8>(z + uIndex(k + 1)) - Eigen::Map<const Vec8>(z + uIndex(k));
    const Vec8 sd = 2.0 * s_w_.cwiseProduct(d);
    grad.segment<kNu>(uIndex(k + 1)) += sd;
    grad.segment<kNu>(uIndex(k)) -= sd;
  }
  for (int i = 1; i <= ph_; ++i) {
    const Vec12 e = Eigen::Map<const Vec12>(z + xIndex(i)) - refs_[i - 1];
    Vec12 g = 2.0 * q_w_.cwiseProduct(e);
    if (i == ph_) g += 2.0 * qt_w_.cwiseProduct(e);
    grad.segment<kNx>(xIndex(i)) = g;
  }
  for (int j = 0; j < n_s_; ++j) grad_f[n_u_ + n_x_ + j] = slackWeight(j);
  return true;
}

bool DockingNlp::eval_g(Ipopt::Index n, const Ipopt::Number* z, bool new_x, Ipopt::Index m,
                        Ipopt::Number* g) {
  EvalTimer timer(&eval_seconds_);
  for (int i = 1; i <= ph_; ++i) {
    // (4.4): x_i − Φ(x_{i−1}, u_{i−1})
    const Vec12 x_prev = (i == 1) ? x0_ : Vec12(Eigen::Map<const Vec12>(z + xIndex(i - 1)));
    const Vec8 u = Eigen::Map<const Vec8>(z + uIndex(i - 1));
    Eigen::Map<Vec12>(g + rowIndex(i)) =
        Eigen::Map<const Vec12>(z + xIndex(i)) - model_.step(x_prev, u);
  }
  if (inequalityRowsPerStep() > 0) {
    computeInequalityRowValues(z, g);
    for (int i = 1; i <= ph_; ++i) {
      for (const StepLayout::Block& b : layout_.blocks()) {
        if (b.slack < 0) continue;
        for (int r = 0; r < b.constraint->rows(); ++r) {
          g[inequalityRow(i) + b.row + r] -= z[slackIndex(i) + b.slack + r];
        }
      }
    }
  }
  if (held_copies_) {
    for (int k = ch_; k < ph_; ++k) {  // (4.5): u_k − u_{k−1} = 0
      Eigen::Map<Vec8>(g + heldRow(k)) =
          Eigen::Map<const Vec8>(z + uIndex(k)) - Eigen::Map<const Vec8>(z + uIndex(k - 1));
    }
  }
  return true;
}

bool DockingNlp::eval_jac_g(Ipopt::Index n, const Ipopt::Number* z, bool new_x, Ipopt::Index m,
                            Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                            Ipopt::Number* values) {
  if (values == nullptr) {  // structure, built once in the constructor
    std::copy(jac_rows_.begin(), jac_rows_.end(), iRow);
    std::copy(jac_cols_.begin(), jac_cols_.end(), jCol);
    return true;
  }
  EvalTimer timer(&eval_seconds_);
  for (int i = 1; i <= ph_; ++i) {
    const Vec12 x_prev = (i == 1) ? x0_ : Vec12(Eigen::Map<const Vec12>(z + xIndex(i - 1)));
    const Vec8 u = Eigen::Map<const Vec8>(z + uIndex(i - 1));
    Mat12& A = ax_[i - 1];
    Mat12x8& B = bu_[i - 1];
    model_.jacobians(x_prev, u, (i >= 2) ? &A : nullptr, &B);
    int k = jac_dyn_off_[i - 1];
    for (int r = 0; r < kNx; ++r) values[k++] = 1.0;  // row rowIndex(i)+r, col xIndex(i)+r
    if (i >= 2) {
      for (const auto& rc : pat_ax_) values[k++] = -A(rc.first, rc.second);  // row +r, col x_{i−1}+c
    }
    for (const auto& rc : pat_bu_) values[k++] = -B(rc.first, rc.second);  // row +r, col u_{i−1}+c
    // Per-step rows in the order of buildStructure: per kind and row, ∂g_r/∂x_i (active steps),
    // then −1 on the row's slack.
    const Vec12 x = Eigen::Map<const Vec12>(z + xIndex(i));
    k = jac_ineq_off_[i - 1];
    for (const StepLayout::Block& b : layout_.blocks()) {
      const StepConstraint& c = *b.constraint;
      const bool active = c.activeAt(i);
      if (active) c.jacobian(i, x, row_jac_.data());
      for (int r = 0; r < c.rows(); ++r) {
        if (active) {
          for (int e = b.row_begin[r]; e < b.row_begin[r + 1]; ++e) values[k++] = row_jac_[e];
        }
        if (b.slack >= 0) values[k++] = -1.0;
      }
    }
  }
  if (held_copies_) {
    int k = jac_held_off_;
    for (int h = ch_; h < ph_; ++h) {
      for (int a = 0; a < kNu; ++a) {
        values[k++] = 1.0;   // row heldRow(h)+a, col u_h+a
        values[k++] = -1.0;  // row heldRow(h)+a, col u_{h−1}+a
      }
    }
  }
  return true;
}

bool DockingNlp::eval_h(Ipopt::Index n, const Ipopt::Number* z, bool new_x,
                        Ipopt::Number obj_factor, Ipopt::Index m, const Ipopt::Number* lambda,
                        bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
                        Ipopt::Index* jCol, Ipopt::Number* values) {
  if (!exact_hessian_) return false;
  if (values == nullptr) {  // structure, built once in the constructor
    std::copy(hess_rows_.begin(), hess_rows_.end(), iRow);
    std::copy(hess_cols_.begin(), hess_cols_.end(), jCol);
    return true;
  }
  EvalTimer timer(&eval_seconds_);
  // Input blocks: cost (2S per increment touching u_k, 2ε per step using u_k).
  for (int k = 0; k < numInputBlocks(); ++k) {
    const int increments = (ch_ == 1 || k >= ch_) ? 0 : ((k == 0 || k == ch_ - 1) ? 1 : 2);
    hu_acc_[k].setZero();
    hu_acc_[k].diagonal() =
        obj_factor * (2.0 * eps_ * inputCount(k) * Vec8::Ones() + 2.0 * increments * s_w_);
  }
  Mat12 Hxx;
  Mat12x8 Hxu;
  Mat8 Huu;
  Mat12 HX;
  for (int i = 1; i <= ph_; ++i) {
    // Dynamics of step i−1 (rows of step i): λᵀ(x_i − Φ(x_{i−1}, u_{i−1})) → −Σλ∇²Φ.
    const Vec12 x_prev = (i == 1) ? x0_ : Vec12(Eigen::Map<const Vec12>(z + xIndex(i - 1)));
    const Vec8 u = Eigen::Map<const Vec8>(z + uIndex(i - 1));
    const Eigen::Map<const Vec12> lam(lambda + rowIndex(i));
    Hxx.setZero();
    Hxu.setZero();
    Huu.setZero();
    model_.hessianContracted(x_prev, u, lam, &Hxx, &Hxu, &Huu);
    hu_acc_[uIndex(i - 1) / kNu] -= Huu;
    if (i >= 2) {
      // x_{i−1} block: cost + this step's −Hxx + the nonlinear per-step rows at step i−1
      const int s = i - 1;
      HX = -Hxx;
      HX.diagonal() += obj_factor * 2.0 * q_w_;
      if (hasInequalityHessian(s)) HX += inequalityHessian(z, lambda, s);
      for (const Entry& e : hess_x_[s - 1]) values[e.k] = HX(e.r, e.c);  // row x_s+r, col x_s+c
      for (const Entry& e : hess_xu_[s - 1]) values[e.k] = -Hxu(e.r, e.c);  // row x_s+r, col u+c
    }
  }
  {
    // x_ph block: cost (stage + terminal) + the nonlinear per-step rows at step ph
    HX.setZero();
    HX.diagonal() = obj_factor * 2.0 * (q_w_ + qt_w_);
    if (hasInequalityHessian(ph_)) HX += inequalityHessian(z, lambda, ph_);
    for (const Entry& e : hess_x_[ph_ - 1]) values[e.k] = HX(e.r, e.c);  // row x_ph+r, col x_ph+c
  }
  for (int k = 0; k < numInputBlocks(); ++k) {
    for (const Entry& e : hess_u_[k]) values[e.k] = hu_acc_[k](e.r, e.c);  // row u_k+r, col u_k+c
  }
  for (int k = 0; k + 1 < ch_; ++k) {
    for (const Entry& e : hess_uu_[k]) values[e.k] = -obj_factor * 2.0 * s_w_(e.r);  // row u_{k+1}+a, col u_k+a
  }
  return true;
}

void DockingNlp::finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n,
                                   const Ipopt::Number* x, const Ipopt::Number* z_L,
                                   const Ipopt::Number* z_U, Ipopt::Index m,
                                   const Ipopt::Number* g, const Ipopt::Number* lambda,
                                   Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                                   Ipopt::IpoptCalculatedQuantities* ip_cq) {
  solution_.status = status;
  solution_.valid = (x != nullptr);
  if (x) std::copy(x, x + n_, solution_.z.begin());
  // J at the returned point: Ipopt's obj_value predates the projection of the iterate back into
  // the original bounds (bound_relax_factor), which moves zero slacks by ~1e-8.
  solution_.objective = x ? costDirect(x) : obj_value;
  if (z_L) std::copy(z_L, z_L + n_, solution_.z_l.begin());
  if (z_U) std::copy(z_U, z_U + n_, solution_.z_u.begin());
  if (lambda) std::copy(lambda, lambda + m_, solution_.lambda.begin());
  if (g) std::copy(g, g + m_, solution_.g.begin());
  if (ip_data) {
    Ipopt::TimingStatistics& t = const_cast<Ipopt::IpoptData*>(ip_data)->TimingStats();
    solution_.linear_solver_seconds = t.LinearSystemSymbolicFactorization().TotalWallclockTime() +
                                      t.LinearSystemFactorization().TotalWallclockTime() +
                                      t.LinearSystemBackSolve().TotalWallclockTime();
  }
}

bool DockingNlp::intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter,
                                       Ipopt::Number obj_value, Ipopt::Number inf_pr,
                                       Ipopt::Number inf_du, Ipopt::Number mu,
                                       Ipopt::Number d_norm, Ipopt::Number regularization_size,
                                       Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                                       Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                                       Ipopt::IpoptCalculatedQuantities* ip_cq) {
  solution_.iterations = iter;
  // Cached by Ipopt for its own convergence test of this iterate, which follows this callback.
  solution_.nlp_error = ip_cq != nullptr ? ip_cq->curr_nlp_error() : 0.0;
  const Clock::time_point now = Clock::now();
  const Clock::duration last_iteration = now - last_callback_;
  last_callback_ = now;
  if (deadline_enabled_ && !anotherIterationFits(now, deadline_, last_iteration)) {
    // Ipopt calls this before its convergence test: an iterate that already meets tol is let
    // through, so that Ipopt reports it converged (with its multipliers for the next warm
    // start) instead of a budget hit.
    if (ip_cq != nullptr && solution_.nlp_error <= tol_) return true;
    solution_.budget_hit = true;
    return false;  // → USER_REQUESTED_STOP
  }
  return true;
}

}  // namespace auv_docking
