#include "auv_docking/mpc/step_constraints.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace auv_docking {

namespace {

using Mask12 = Eigen::Matrix<int, 12, 12>;  // 1 = structural nonzero

/** mask |= (M ≠ 0) on the rows/cols [0, R) × [c0, c0 + C) of a 12-wide block. */
template <typename Derived>
void mark(Eigen::MatrixBase<Derived> const& M, int row0, int c0, Mask12* mask) {
  for (int r = 0; r < M.rows(); ++r) {
    for (int c = 0; c < M.cols(); ++c) {
      if (M(r, c) != 0.0) (*mask)(row0 + r, c0 + c) = 1;
    }
  }
}

/** The entries of a mask, ordered by row then column; lower_only: r ≥ c of a symmetrised mask. */
StepConstraint::Pattern toPattern(const Mask12& mask, int rows, bool lower_only) {
  StepConstraint::Pattern p;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < kNx; ++c) {
      if (lower_only && c > r) continue;
      if (mask(r, c) || (lower_only && mask(c, r))) p.emplace_back(r, c);
    }
  }
  return p;
}

/** Probes of the structure: entries nonzero at any of a few random points are kept, so that
 *  entries vanishing identically for these parameters are left out (exact). */
struct Probe {
  std::mt19937 rng{20230917};
  std::uniform_real_distribution<double> uni{-1.0, 1.0};
  Vec3 vec3(double scale) { return scale * Vec3(uni(rng), uni(rng), uni(rng)); }
  Vec12 state() {
    Vec12 x;
    for (int k = 0; k < kNx; ++k) x(k) = uni(rng);
    x.segment<3>(idx::kAtt) *= 0.8;
    return x;
  }
};
constexpr int kProbes = 4;

}  // namespace

const char* toString(StepConstraintKind kind) {
  switch (kind) {
    case StepConstraintKind::kDsFov:
      return "ds_fov";
    case StepConstraintKind::kAuvFov:
      return "auv_fov";
    case StepConstraintKind::kCorridor:
      return "approach_corridor";
    case StepConstraintKind::kAttitude:
      return "attitude";
  }
  return "unknown";
}

// ---- DS FOV ----------------------------------------------------------------------------------

DsFovRows::DsFovRows(int horizon, bool soft, double penalty)
    : soft_(soft),
      penalty_(penalty),
      apex_(horizon, Vec3::Zero()),
      normals_(horizon, std::array<Vec3, 4>{Vec3::UnitX(), Vec3::UnitX(), Vec3::UnitX(), Vec3::UnitX()}) {
  for (int r = 0; r < 4; ++r) {
    for (int a = 0; a < 3; ++a) jacobian_pattern_.emplace_back(r, idx::kPos + a);  // n_k
  }
}

void DsFovRows::setPyramid(int i, const FovPyramid& pyramid) {
  apex_[i - 1] = pyramid.apex;
  normals_[i - 1] = pyramid.normals;
}

void DsFovRows::values(int i, const Vec12& x, double* g) const {
  const Vec3 d = x.segment<3>(idx::kPos) - apex_[i - 1];
  for (int k = 0; k < 4; ++k) g[k] = normals_[i - 1][k].dot(d);
}

void DsFovRows::jacobian(int i, const Vec12&, double* values) const {
  int e = 0;
  for (int k = 0; k < 4; ++k) {
    for (int a = 0; a < 3; ++a) values[e++] = normals_[i - 1][k](a);
  }
}

// ---- AUV FOV ---------------------------------------------------------------------------------

AuvFovRows::AuvFovRows(int horizon, bool soft, double penalty, const FovPyramidBody& pyramid_body)
    : soft_(soft), penalty_(penalty), pyramid_(pyramid_body), q_(horizon, Vec3::Zero()) {
  Probe probe;
  Mask12 jac = Mask12::Zero(), hess = Mask12::Zero();
  for (int t = 0; t < kProbes; ++t) {
    const Vec3 p = probe.vec3(2.0), rpy = probe.vec3(0.8), q = probe.vec3(2.0);
    const Eigen::Vector4d mu(probe.uni(probe.rng), probe.uni(probe.rng), probe.uni(probe.rng),
                             probe.uni(probe.rng));
    Eigen::Matrix<double, 4, 6> dh;
    Mat6 H = Mat6::Zero();
    fovConstraintOnObserver(p, rpy, q, pyramid_, nullptr, &dh, &mu, &H);
    mark(dh, 0, 0, &jac);
    mark(H, 0, 0, &hess);
  }
  jacobian_pattern_ = toPattern(jac, 4, false);
  hessian_pattern_ = toPattern(hess, kNx, true);
}

void AuvFovRows::values(int i, const Vec12& x, double* g) const {
  Eigen::Vector4d h;
  fovConstraintOnObserver(x.segment<3>(idx::kPos), x.segment<3>(idx::kAtt), q_[i - 1], pyramid_, &h,
                          nullptr, nullptr, nullptr);
  for (int k = 0; k < 4; ++k) g[k] = h(k);
}

void AuvFovRows::jacobian(int i, const Vec12& x, double* values) const {
  Eigen::Matrix<double, 4, 6> dh;
  fovConstraintOnObserver(x.segment<3>(idx::kPos), x.segment<3>(idx::kAtt), q_[i - 1], pyramid_,
                          nullptr, &dh, nullptr, nullptr);
  int e = 0;
  for (const auto& rc : jacobian_pattern_) values[e++] = dh(rc.first, rc.second);
}

void AuvFovRows::addHessian(int i, const Vec12& x, const double* mu, Mat12* H) const {
  const Eigen::Vector4d m(mu);
  Mat6 Hf;
  fovConstraintOnObserver(x.segment<3>(idx::kPos), x.segment<3>(idx::kAtt), q_[i - 1], pyramid_,
                          nullptr, nullptr, &m, &Hf);
  H->topLeftCorner<6, 6>() += Hf;
}

// ---- approach corridor -----------------------------------------------------------------------

CorridorRows::CorridorRows(int horizon, int interval, double penalty,
                           const ApproachCorridor& corridor, const Vec3& point_in_body)
    : horizon_(horizon),
      interval_(interval),
      penalty_(penalty),
      corridor_(corridor),
      point_(point_in_body),
      throat_(horizon, Vec3::Zero()),
      throat_velocity_(horizon, Vec3::Zero()),
      rotation_(horizon, Mat3::Identity()) {
  if (horizon < 1 || interval < 1 || interval > horizon) {
    throw std::invalid_argument("CorridorRows: need 1 <= interval <= horizon, got " +
                                std::to_string(interval) + " and " + std::to_string(horizon));
  }
  Probe probe;
  Mask12 jac = Mask12::Zero(), hess = Mask12::Zero();
  for (int t = 0; t < kProbes; ++t) {
    const Vec12 x = probe.state();
    const Vec3 throat = probe.vec3(2.0), ds_rpy = probe.vec3(0.8), velocity = probe.vec3(0.5);
    Vec3 point = point_;
    if (point.isZero()) point = probe.vec3(0.5);  // the structure of a general point
    const double mu = 1.0 + probe.uni(probe.rng);
    Eigen::Matrix<double, 1, 6> dg;
    Mat6 H = Mat6::Zero();
    corridorConstraintOnBodyPoint(corridor_, throat, rotation(ds_rpy), x.segment<3>(idx::kPos),
                                  x.segment<3>(idx::kAtt), point, nullptr, &dg, &mu, &H);
    mark(dg, 0, 0, &jac);
    mark(H, 0, 0, &hess);
    Eigen::Matrix<double, 1, 12> ds;
    Mat12 Hs = Mat12::Zero();
    closingSpeedConstraintOnBodyPoint(corridor_, throat, velocity, rotation(ds_rpy), x, point,
                                      nullptr, &ds, &mu, &Hs);
    mark(ds, 1, 0, &jac);
    mark(Hs, 0, 0, &hess);
  }
  jacobian_pattern_ = toPattern(jac, 2, false);
  hessian_pattern_ = toPattern(hess, kNx, true);
}

void CorridorRows::set(int i, const Vec3& throat_world, const Vec3& throat_velocity_world,
                       const Mat3& ds_rotation) {
  throat_[i - 1] = throat_world;
  throat_velocity_[i - 1] = throat_velocity_world;
  rotation_[i - 1] = ds_rotation;
}

void CorridorRows::values(int i, const Vec12& x, double* g) const {
  corridorConstraintOnBodyPoint(corridor_, throat_[i - 1], rotation_[i - 1], x.segment<3>(idx::kPos),
                                x.segment<3>(idx::kAtt), point_, &g[0], nullptr, nullptr, nullptr);
  closingSpeedConstraintOnBodyPoint(corridor_, throat_[i - 1], throat_velocity_[i - 1],
                                    rotation_[i - 1], x, point_, &g[1], nullptr, nullptr, nullptr);
}

void CorridorRows::jacobian(int i, const Vec12& x, double* values) const {
  Eigen::Matrix<double, 1, 6> dg;
  Eigen::Matrix<double, 1, 12> ds;
  corridorConstraintOnBodyPoint(corridor_, throat_[i - 1], rotation_[i - 1], x.segment<3>(idx::kPos),
                                x.segment<3>(idx::kAtt), point_, nullptr, &dg, nullptr, nullptr);
  closingSpeedConstraintOnBodyPoint(corridor_, throat_[i - 1], throat_velocity_[i - 1],
                                    rotation_[i - 1], x, point_, nullptr, &ds, nullptr, nullptr);
  int e = 0;
  for (const auto& rc : jacobian_pattern_) values[e++] = rc.first == 0 ? dg(0, rc.second) : ds(0, rc.second);
}

void CorridorRows::addHessian(int i, const Vec12& x, const double* mu, Mat12* H) const {
  Mat6 Hc;
  corridorConstraintOnBodyPoint(corridor_, throat_[i - 1], rotation_[i - 1], x.segment<3>(idx::kPos),
                                x.segment<3>(idx::kAtt), point_, nullptr, nullptr, &mu[0], &Hc);
  H->topLeftCorner<6, 6>() += Hc;
  Mat12 Hs;
  closingSpeedConstraintOnBodyPoint(corridor_, throat_[i - 1], throat_velocity_[i - 1],
                                    rotation_[i - 1], x, point_, nullptr, nullptr, &mu[1], &Hs);
  *H += Hs;
}

// ---- attitude envelope -----------------------------------------------------------------------

double envelopeBound(double limit, double reference, double margin, double follow_limit) {
  if (!std::isfinite(reference)) return limit;  // the NLP never sees a NaN bound
  return std::min(std::max(limit, std::abs(reference) + margin), std::max(limit, follow_limit));
}

AttitudeRows::AttitudeRows(int horizon, double max_roll, double max_pitch, double penalty,
                           double reference_margin, double follow_limit)
    : max_roll_(max_roll),
      max_pitch_(max_pitch),
      penalty_(penalty),
      margin_(reference_margin),
      follow_limit_(follow_limit),
      roll_sq_(horizon + 1, max_roll * max_roll),
      pitch_sq_(horizon + 1, max_pitch * max_pitch) {
  jacobian_pattern_ = {{0, idx::kAtt}, {1, idx::kAtt + 1}};
  hessian_pattern_ = {{idx::kAtt, idx::kAtt}, {idx::kAtt + 1, idx::kAtt + 1}};
}

void AttitudeRows::setReference(int i, double roll, double pitch) {
  const double r = envelopeBound(max_roll_, roll, margin_, follow_limit_);
  const double p = envelopeBound(max_pitch_, pitch, margin_, follow_limit_);
  roll_sq_.at(i) = r * r;
  pitch_sq_.at(i) = p * p;
}

void AttitudeRows::values(int i, const Vec12& x, double* g) const {
  const double roll = x(idx::kAtt), pitch = x(idx::kAtt + 1);
  g[0] = roll * roll - roll_sq_[i];
  g[1] = pitch * pitch - pitch_sq_[i];
}

void AttitudeRows::jacobian(int, const Vec12& x, double* values) const {
  values[0] = 2.0 * x(idx::kAtt);
  values[1] = 2.0 * x(idx::kAtt + 1);
}

void AttitudeRows::addHessian(int, const Vec12&, const double* mu, Mat12* H) const {
  (*H)(idx::kAtt, idx::kAtt) += 2.0 * mu[0];
  (*H)(idx::kAtt + 1, idx::kAtt + 1) += 2.0 * mu[1];
}

// ---- layout ----------------------------------------------------------------------------------

StepLayout::StepLayout(std::vector<std::unique_ptr<StepConstraint>> constraints)
    : owned_(std::move(constraints)) {
  if (static_cast<int>(owned_.size()) != kStepConstraintKinds) {
    throw std::invalid_argument("StepLayout: expected one entry per StepConstraintKind");
  }
  for (int k = 0; k < kStepConstraintKinds; ++k) {
    const StepConstraint* c = owned_[k].get();
    if (c == nullptr) continue;
    if (static_cast<int>(c->kind()) != k) throw std::invalid_argument("StepLayout: kinds out of order");
    Block b;
    b.constraint = c;
    b.row = rows_;
    rows_ += c->rows();
    if (c->slacked()) {
      b.slack = slacks_;
      slacks_ += c->rows();
      slack_weight_.insert(slack_weight_.end(), c->rows(), c->penalty());
    }
    b.row_begin.assign(c->rows() + 1, 0);
    for (const auto& rc : c->jacobianPattern()) ++b.row_begin[rc.first + 1];
    for (int r = 0; r < c->rows(); ++r) b.row_begin[r + 1] += b.row_begin[r];
    blocks_.push_back(std::move(b));
  }
}

const StepLayout::Block* StepLayout::block(StepConstraintKind kind) const {
  for (const Block& b : blocks_) {
    if (b.constraint->kind() == kind) return &b;
  }
  return nullptr;
}

int StepLayout::jacobianEntries(int i) const {
  int n = 0;
  for (const Block& b : blocks_) {
    if (b.constraint->activeAt(i)) n += static_cast<int>(b.constraint->jacobianPattern().size());
    if (b.slack >= 0) n += b.constraint->rows();
  }
  return n;
}

int StepLayout::shiftSource(const Block& block, int i, int horizon) const {
  const int next = i + 1 <= horizon ? i + 1 : horizon;
  return block.constraint->activeAt(next) == block.constraint->activeAt(i) ? next : i;
}

}  // namespace auv_docking
