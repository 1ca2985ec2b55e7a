#include "auv_docking/mpc/docking_nlp.h"

#include <algorithm>
#include <cmath>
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

DockingNlp::DockingNlp(const MpcSettings& settings, const MpcModel& model,
                       const CameraParams& auv_camera, const ApproachCorridor& corridor,
                       const Vec3& corridor_point)
    : ph_(settings.horizon),
      ch_(settings.control_horizon),
      ds_fov_(settings.ds_fov),
      auv_fov_(settings.auv_fov),
      corridor_(settings.approach_corridor.enabled),
      soft_(settings.soft),
      exact_hessian_(settings.hessian == HessianMode::kExact),
      held_copies_(settings.held_input_copies && settings.control_horizon < settings.horizon),
      q_w_(settings.q_diag),
      qt_w_(settings.qt_diag),
      s_w_(settings.s_diag),
      eps_(settings.input_weight),
      rho_(settings.soft_penalty),
      u_min_(model.params().thrust_min),
      u_max_(model.params().thrust_max),
      model_(model, settings.dt, settings.integrator),
      auv_pyramid_body_(fovPyramidInBody(auv_camera)),
      corridor_geometry_(corridor),
      corridor_point_(corridor_point),
      rho_corridor_(settings.approach_corridor.penalty) {
  tol_ = settings.tol;
  {
    const double spacing = settings.approach_corridor.step_spacing;
    if (!(spacing >= 0.0) || !std::isfinite(spacing) || !(settings.dt > 0.0)) {
      throw std::invalid_argument("DockingNlp: need approach_corridor.step_spacing >= 0 and dt > 0, got " +
                                  std::to_string(spacing) + " and " + std::to_string(settings.dt));
    }
    const double k = std::round(spacing / settings.dt);
    corridor_interval_ = k < 1.0 ? 1 : (k > ph_ ? ph_ : static_cast<int>(k));
  }
  if (ph_ < 1 || ch_ < 1 || ch_ > ph_) {
    throw std::invalid_argument("DockingNlp: need 1 <= control_horizon <= horizon, got ch = " +
                                std::to_string(ch_) + ", ph = " + std::to_string(ph_));
  }
  n_u_ = kNu * (held_copies_ ? ph_ : ch_);
  n_x_ = kNx * ph_;
  n_s_ = slacksPerStep() * ph_;
  n_ = n_u_ + n_x_ + n_s_;
  rows_per_step_ = kNx + inequalityRowsPerStep();
  m_ = rows_per_step_ * ph_ + (held_copies_ ? kNu * (ph_ - ch_) : 0);

  refs_.assign(ph_, Vec12::Zero());
  ds_apex_.assign(ph_, Vec3::Zero());
  ds_normals_.assign(ph_, std::array<Vec3, 4>{Vec3::UnitX(), Vec3::UnitX(), Vec3::UnitX(),
                                              Vec3::UnitX()});
  q_.assign(ph_, Vec3::Zero());
  corridor_throat_.assign(ph_, Vec3::Zero());
  corridor_throat_velocity_.assign(ph_, Vec3::Zero());
  corridor_rotation_.assign(ph_, Mat3::Identity());
  guess_z_.assign(n_, 0.0);
  guess_lambda_.assign(m_, 0.0);
  guess_zl_.assign(n_, 0.0);
  guess_zu_.assign(n_, 0.0);
  ax_.assign(ph_, Mat12::Zero());
  bu_.assign(ph_, Mat12x8::Zero());
  hu_acc_.assign(numInputBlocks(), Mat8::Zero());
  solution_.z.assign(n_, 0.0);
  solution_.z_l.assign(n_, 0.0);
  solution_.z_u.assign(n_, 0.0);
  solution_.lambda.assign(m_, 0.0);
  solution_.g.assign(m_, 0.0);
  buildStructure();
}

void DockingNlp::buildStructure() {
  // Structural nonzeros of the model and FOV blocks, probed at random points with random
  // multipliers: an entry that is nonzero at any probe is kept. Entries that vanish identically
  // for these parameters (e.g. g(Θ) terms when W = B and r_g = r_b) are left out, which is exact.
  std::mt19937 rng(20230917);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto random = [&](auto& v, double scale) {
    for (int k = 0; k < v.size(); ++k) v(k) = scale * uni(rng);
  };
  Mask<12, 12> m_ax = Mask<12, 12>::Zero(), m_hxx = m_ax;
  Mask<12, 8> m_bu = Mask<12, 8>::Zero(), m_hxu = m_bu;
  Mask<8, 8> m_huu = Mask<8, 8>::Zero();
  Mask<4, 6> m_fj = Mask<4, 6>::Zero();
  Mask<6, 6> m_fh = Mask<6, 6>::Zero();
  Mask<1, 6> m_cj = Mask<1, 6>::Zero();
  Mask<1, 12> m_sj = Mask<1, 12>::Zero();
  Mask<12, 12> m_sh = Mask<12, 12>::Zero();
  Mask<6, 6> m_ch = Mask<6, 6>::Zero();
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

    Vec3 p, rpy, q;
    random(p, 2.0);
    random(rpy, 0.8);
    random(q, 2.0);
    Eigen::Vector4d mu;
    random(mu, 1.0);
    Eigen::Matrix<double, 4, 6> dh;
    Mat6 H;
    H.setZero();
    fovConstraintOnObserver(p, rpy, q, auv_pyramid_body_, nullptr, &dh, &mu, &H);
    markNonzeros(m_fj, dh, false);
    markNonzeros(m_fh, H, true);

    Vec3 throat, ds_rpy;
    random(throat, 2.0);
    random(ds_rpy, 0.8);
    Vec3 point = corridor_point_;
    if (point.isZero()) random(point, 0.5);  // the structure of a general point
    Eigen::Matrix<double, 1, 6> dg;
    const double mu_c = 1.0 + uni(rng);
    H.setZero();
    corridorConstraintOnBodyPoint(corridor_geometry_, throat, rotation(ds_rpy), p, rpy, point,
                                  nullptr, &dg, &mu_c, &H);
    markNonzeros(m_cj, dg, false);
    markNonzeros(m_ch, H, true);
    Vec3 throat_velocity;
    random(throat_velocity, 0.5);
    Eigen::Matrix<double, 1, 12> dgs;
    Mat12 Hs;
    closingSpeedConstraintOnBodyPoint(corridor_geometry_, throat, throat_velocity, rotation(ds_rpy),
                                      x, point, nullptr, &dgs, &mu_c, &Hs);
    markNonzeros(m_sj, dgs, false);
    markNonzeros(m_sh, Hs, true);
  }
  m_ax.diagonal().setConstant(1);
  pat_ax_ = maskToList(m_ax, false);
  pat_bu_ = maskToList(m_bu, false);
  pat_hxx_ = maskToList(m_hxx, true);
  pat_hxu_ = maskToList(m_hxu, false);
  pat_huu_ = maskToList(m_huu, true);
  pat_fov_jac_ = maskToList(m_fj, false);
  pat_fov_hess_ = maskToList(m_fh, true);
  pat_cor_jac_ = maskToList(m_cj, false);
  pat_spd_jac_ = maskToList(m_sj, false);

  // ---- Jacobian of the constraints, step by step (rows of step i, see rowIndex) ----
  jac_rows_.clear();
  jac_cols_.clear();
  jac_dyn_off_.assign(ph_, 0);
  jac_ds_off_.assign(ph_, 0);
  jac_auv_off_.assign(ph_, 0);
  jac_cor_off_.assign(ph_, 0);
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
    int slack = slackIndex(i);
    if (ds_fov_) {
      jac_ds_off_[i - 1] = static_cast<int>(jac_rows_.size());
      for (int k = 0; k < 4; ++k) {
        for (int a = 0; a < 3; ++a) push(dsFovRow(i) + k, xIndex(i) + idx::kPos + a);  // n_k
        if (soft_) push(dsFovRow(i) + k, slack + k);                                  // −1
      }
      if (soft_) slack += 4;
    }
    if (auv_fov_) {
      jac_auv_off_[i - 1] = static_cast<int>(jac_rows_.size());
      for (int k = 0; k < 4; ++k) {
        for (const auto& rc : pat_fov_jac_) {
          if (rc.first == k) push(auvFovRow(i) + k, xIndex(i) + rc.second);  // ∂h_k/∂(p,Θ)
        }
        if (soft_) push(auvFovRow(i) + k, slack + k);  // −1
      }
      if (soft_) slack += 4;
    }
    if (corridor_) {
      // A free placeholder between the corridor's steps (corridorAt) has its slack's entry only,
      // so that it adds no coupling to the KKT matrix.
      jac_cor_off_[i - 1] = static_cast<int>(jac_rows_.size());
      const bool rows = corridorAt(i);
      if (rows) {
        for (const auto& rc : pat_cor_jac_) push(corridorRow(i), xIndex(i) + rc.second);  // ∂g/∂(p,Θ)
      }
      push(corridorRow(i), slack);  // −1
      if (rows) {
        for (const auto& rc : pat_spd_jac_) push(corridorRow(i) + 1, xIndex(i) + rc.second);  // ∂g/∂x
      }
      push(corridorRow(i) + 1, slack + 1);  // −1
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

  // ---- Hessian of the Lagrangian, lower triangle (variables ordered u, x, s) ----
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
    // x_i: cost diagonal (2Q, 2Q_t) ∪ −λᵀ∂²Φ/∂x² of the step leaving x_i ∪ AUV-FOV and corridor
    // on (p, Θ)
    Mask<12, 12> m = Mask<12, 12>::Zero();
    m.diagonal().setConstant(1);
    if (i < ph_) m = m.cwiseMax(m_hxx);
    if (auv_fov_) m.topLeftCorner<6, 6>() = m.topLeftCorner<6, 6>().cwiseMax(m_fh);
    if (corridorAt(i)) {
      m.topLeftCorner<6, 6>() = m.topLeftCorner<6, 6>().cwiseMax(m_ch);
      m = m.cwiseMax(m_sh);
    }
    for (const auto& rc : maskToList(m, true)) hpush(hess_x_[i - 1], xIndex(i), xIndex(i), rc.first, rc.second);
    if (i < ph_) {
      // (x_i, u_{k(i)}): −λᵀ∂²Φ/∂x∂u (RK4); x indices exceed u indices, so this is lower
      for (const auto& rc : pat_hxu_) hpush(hess_xu_[i - 1], xIndex(i), uIndex(i), rc.first, rc.second);
    }
  }
}

void DockingNlp::setDsPyramid(int i, const FovPyramid& pyramid) {
  ds_apex_[i - 1] = pyramid.apex;
  ds_normals_[i - 1] = pyramid.normals;
}

void DockingNlp::setCorridor(int i, const Vec3& throat_world, const Vec3& throat_velocity_world,
                             const Mat3& ds_rotation) {
  corridor_throat_[i - 1] = throat_world;
  corridor_throat_velocity_[i - 1] = throat_velocity_world;
  corridor_rotation_[i - 1] = ds_rotation;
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
      for (int j = 0; j < slacksPerStep(); ++j) {
        guess_z_[slackIndex(i) + j] = std::max(0.0, g[firstSlackedRow(i) + j]);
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
  // Inequality rows without their slacks: DS FOV n_{k,i}·(p_i − a_i) (4.9, linear in p), AUV FOV
  // n_kᵇ·(R(Θ_i)ᵀ(q_i − p_i) − c) (4.8)-(4.9), the corridor row g of approach_corridor.h.
  for (int i = 1; i <= ph_; ++i) {
    const Eigen::Map<const Vec12> x(z + xIndex(i));
    const Vec3 p = x.segment<3>(idx::kPos);
    if (ds_fov_) {
      const Vec3 d = p - ds_apex_[i - 1];
      for (int k = 0; k < 4; ++k) g[dsFovRow(i) + k] = ds_normals_[i - 1][k].dot(d);
    }
    if (auv_fov_) {
      Eigen::Vector4d h;
      fovConstraintOnObserver(p, x.segment<3>(idx::kAtt), q_[i - 1], auv_pyramid_body_, &h,
                              nullptr, nullptr, nullptr);
      for (int k = 0; k < 4; ++k) g[auvFovRow(i) + k] = h(k);
    }
    if (corridor_ && !corridorAt(i)) {
      g[corridorRow(i)] = g[corridorRow(i) + 1] = 0.0;
    } else if (corridor_) {
      corridorConstraintOnBodyPoint(corridor_geometry_, corridor_throat_[i - 1],
                                    corridor_rotation_[i - 1], p, x.segment<3>(idx::kAtt),
                                    corridor_point_, &g[corridorRow(i)], nullptr, nullptr, nullptr);
      closingSpeedConstraintOnBodyPoint(corridor_geometry_, corridor_throat_[i - 1],
                                        corridor_throat_velocity_[i - 1], corridor_rotation_[i - 1],
                                        x, corridor_point_, &g[corridorRow(i) + 1], nullptr, nullptr,
                                        nullptr);
    }
  }
}

Mat12 DockingNlp::inequalityHessian(const double* z, const double* lambda, int s) const {
  Mat12 H = Mat12::Zero();
  const Eigen::Map<const Vec12> xs(z + xIndex(s));
  Mat6 Hf;
  if (auv_fov_) {
    const Eigen::Vector4d mu(lambda + auvFovRow(s));
    fovConstraintOnObserver(xs.segment<3>(idx::kPos), xs.segment<3>(idx::kAtt), q_[s - 1],
                            auv_pyramid_body_, nullptr, nullptr, &mu, &Hf);
    H.topLeftCorner<6, 6>() += Hf;
  }
  if (corridorAt(s)) {
    corridorConstraintOnBodyPoint(corridor_geometry_, corridor_throat_[s - 1], corridor_rotation_[s - 1],
                                  xs.segment<3>(idx::kPos), xs.segment<3>(idx::kAtt), corridor_point_,
                                  nullptr, nullptr, lambda + corridorRow(s), &Hf);
    H.topLeftCorner<6, 6>() += Hf;
    Mat12 Hs;
    closingSpeedConstraintOnBodyPoint(corridor_geometry_, corridor_throat_[s - 1],
                                      corridor_throat_velocity_[s - 1], corridor_rotation_[s - 1],
                                      xs, corridor_point_, nullptr, nullptr,
                                      lambda + corridorRow(s) + 1, &Hs);
    H += Hs;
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
    for (int j = 0; j < inequalityRowsPerStep(); ++j) {  // FOV and corridor rows ≤ 0
      g_l[inequalityRow(i) + j] = -kInf;
      g_u[inequalityRow(i) + j] = 0.0;
    }
    if (corridor_ && !corridorAt(i)) {  // free placeholders between the corridor's steps
      g_u[corridorRow(i)] = kInf;
      g_u[corridorRow(i) + 1] = kInf;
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
    if (ds_fov_) {
      for (int k = 0; k < 4; ++k) const_types[dsFovRow(i) + k] = LINEAR;
    }
    if (auv_fov_) {
      for (int k = 0; k < 4; ++k) const_types[auvFovRow(i) + k] = NON_LINEAR;
    }
    if (corridor_) const_types[corridorRow(i)] = const_types[corridorRow(i) + 1] = NON_LINEAR;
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
    if (slacksPerStep() > 0) {
      for (int i = 1; i <= ph_; ++i) {
        for (int j = 0; j < slacksPerStep(); ++j) g[firstSlackedRow(i) + j] -= z[slackIndex(i) + j];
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
    if (ds_fov_) {
      k = jac_ds_off_[i - 1];
      for (int r = 0; r < 4; ++r) {
        const Vec3& nk = ds_normals_[i - 1][r];
        for (int a = 0; a < 3; ++a) values[k++] = nk(a);  // row dsFovRow(i)+r, col p_i+a
        if (soft_) values[k++] = -1.0;                    // row dsFovRow(i)+r, col slack
      }
    }
    if (auv_fov_) {
      const Eigen::Map<const Vec12> x(z + xIndex(i));
      Eigen::Matrix<double, 4, 6> dh;
      fovConstraintOnObserver(x.segment<3>(idx::kPos), x.segment<3>(idx::kAtt), q_[i - 1],
                              auv_pyramid_body_, nullptr, &dh, nullptr, nullptr);
      k = jac_auv_off_[i - 1];
      for (int r = 0; r < 4; ++r) {
        for (const auto& rc : pat_fov_jac_) {
          if (rc.first == r) values[k++] = dh(r, rc.second);  // row auvFovRow(i)+r, col (p,Θ)_i+c
        }
        if (soft_) values[k++] = -1.0;  // row auvFovRow(i)+r, col slack
      }
    }
    if (corridor_) {
      // Between the corridor's steps (corridorAt) the rows are free placeholders: zero gradient.
      const Eigen::Map<const Vec12> x(z + xIndex(i));
      Eigen::Matrix<double, 1, 6> dg = Eigen::Matrix<double, 1, 6>::Zero();
      Eigen::Matrix<double, 1, 12> dgs = Eigen::Matrix<double, 1, 12>::Zero();
      if (corridorAt(i)) {
        corridorConstraintOnBodyPoint(corridor_geometry_, corridor_throat_[i - 1],
                                      corridor_rotation_[i - 1], x.segment<3>(idx::kPos),
                                      x.segment<3>(idx::kAtt), corridor_point_, nullptr, &dg,
                                      nullptr, nullptr);
        closingSpeedConstraintOnBodyPoint(corridor_geometry_, corridor_throat_[i - 1],
                                          corridor_throat_velocity_[i - 1],
                                          corridor_rotation_[i - 1], x, corridor_point_, nullptr,
                                          &dgs, nullptr, nullptr);
      }
      k = jac_cor_off_[i - 1];
      const bool rows = corridorAt(i);
      if (rows) {
        for (const auto& rc : pat_cor_jac_) values[k++] = dg(0, rc.second);  // row corridorRow(i), col (p,Θ)_i+c
      }
      values[k++] = -1.0;  // row corridorRow(i), col slack
      if (rows) {
        for (const auto& rc : pat_spd_jac_) values[k++] = dgs(0, rc.second);  // row corridorRow(i)+1, col x_i+c
      }
      values[k++] = -1.0;  // row corridorRow(i)+1, col slack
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
      // x_{i−1} block: cost + this step's −Hxx + AUV FOV and corridor at step i−1
      const int s = i - 1;
      HX = -Hxx;
      HX.diagonal() += obj_factor * 2.0 * q_w_;
      if (auv_fov_ || corridor_) HX += inequalityHessian(z, lambda, s);
      for (const Entry& e : hess_x_[s - 1]) values[e.k] = HX(e.r, e.c);  // row x_s+r, col x_s+c
      for (const Entry& e : hess_xu_[s - 1]) values[e.k] = -Hxu(e.r, e.c);  // row x_s+r, col u+c
    }
  }
  {
    // x_ph block: cost (stage + terminal) + AUV FOV and corridor at step ph
    HX.setZero();
    HX.diagonal() = obj_factor * 2.0 * (q_w_ + qt_w_);
    if (auv_fov_ || corridor_) HX += inequalityHessian(z, lambda, ph_);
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
  const Clock::time_point now = Clock::now();
  const Clock::duration last_iteration = now - last_callback_;
  last_callback_ = now;
  if (deadline_enabled_ && !anotherIterationFits(now, deadline_, last_iteration)) {
    // Ipopt calls this before its convergence test: an iterate that already meets tol is let
    // through, so that Ipopt reports it converged (with its multipliers for the next warm
    // start) instead of a budget hit.
    if (ip_cq != nullptr && ip_cq->curr_nlp_error() <= tol_) return true;
    solution_.budget_hit = true;
    return false;  // → USER_REQUESTED_STOP
  }
  return true;
}

}  // namespace auv_docking
