#include "auv_docking/kkt/stage_kkt.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace auv_docking {

bool OcpKktLayout::valid() const {
  return nx == 12 && nu == 8 && ph >= 1 && ch >= 1 && ch <= ph && slacks_per_step >= 0 &&
         ineq_rows_per_step >= 0;
}

namespace {
thread_local bool t_hint_set = false;
thread_local OcpKktLayout t_hint;
}  // namespace

void setOcpKktLayoutHint(const OcpKktLayout& layout) {
  t_hint = layout;
  t_hint_set = layout.valid();
}
void clearOcpKktLayoutHint() { t_hint_set = false; }
const OcpKktLayout* ocpKktLayoutHint() { return t_hint_set ? &t_hint : nullptr; }

namespace {

constexpr int kNx = 12;
constexpr int kNu = 8;
constexpr int kNz = kNx + kNu;
using MatXX = Eigen::Matrix<double, kNx, kNx>;
using MatXU = Eigen::Matrix<double, kNx, kNu>;
using MatUU = Eigen::Matrix<double, kNu, kNu>;
using MatZZ = Eigen::Matrix<double, kNz, kNz>;
using MatZU = Eigen::Matrix<double, kNz, kNu>;
using MatUZ = Eigen::Matrix<double, kNu, kNz>;
using VecX = Eigen::Matrix<double, kNx, 1>;
using VecU = Eigen::Matrix<double, kNu, 1>;
using VecZ = Eigen::Matrix<double, kNz, 1>;
using RowsX = Eigen::Matrix<double, Eigen::Dynamic, kNx, Eigen::RowMajor>;  ///< rows over x

enum class Kind { kU, kX, kE, kS, kL, kY };
struct Index {
  Kind kind;
  int stage;  ///< u: k = 0..ch−1; everything else: step i = 1..ph
  int local;
};

}  // namespace

struct StageKkt::Impl {
  Options opt;
  OcpKktLayout lay;
  int n = 0;
  bool analysed = false;
  int neg = 0;
  double verify_error = 0.0;
  bool factored = false;
  // Pattern (normalised i >= j), and where each entry's value goes (two places for an
  // off-diagonal entry of a symmetric block, else one; -1 none).
  std::vector<int> ent_i, ent_j;
  // The entries reordered, off-diagonal ones first (products with A without a branch): ord_i/j
  // and vals in that order, pos[k] the place of input entry k.
  std::vector<int> ord_i, ord_j, pos;
  std::size_t n_off = 0;
  std::vector<double*> dest1, dest2;
  std::vector<double> vals;  ///< the last factorised values, per input entry
  double row_abs_max = 0.0;  ///< max_i Σ_j |a_ij| of the last factorised matrix
  double sink = 0.0;         ///< dest2 of the entries with one place (branch-free scatter)
  double unrefined_error = INFINITY;  ///< the verification's backward error before refinement
  bool refine_solves = true;          ///< whether this factorisation's solves are refined
  int corrupt_count = 0;              ///< tests: factorisations to corrupt

  // Blocks assembled from the values (per step i = 1..ph at [i], [0] unused; per input k).
  std::vector<MatXX> Q, Ix, Am;  ///< (x_i,x_i); (λ_i,x_i) = I; (λ_i,x_{i−1}) = −A_{i−1}
  std::vector<MatXU> C, Bm;      ///< (x_i,u_q(i)) Hessian; (λ_i,u_q(i−1)) = −B_{i−1}
  std::vector<VecX> el;          ///< (λ_i,λ_i) diagonal (−δ_c)
  std::vector<Eigen::MatrixXd> De, ae;  ///< (e,e) se×se; (y,e) nd×se
  std::vector<RowsX> ax;                 ///< (y,x) nd×12
  std::vector<Eigen::VectorXd> ds, bsy, ey;  ///< (s,s), (y,s), (y,y) per row
  std::vector<MatUU> Ruu, Rud;  ///< (u_k,u_k); (u_k,u_{k−1})
  // Structure: with one slack per row at most, each slack in one row at most and the slack
  // block diagonal (the OCP's), each row's slack is eliminated with its pair (simple_slacks);
  // otherwise the step's slack block is factorised densely.
  bool simple_slacks = true;
  std::vector<std::vector<int>> row_slack;  ///< per step and row: its slack (local) or -1
  std::vector<std::vector<int>> slack_row;  ///< per step and slack: its row or -1
  std::vector<std::vector<std::vector<int>>> ax_cols;  ///< per step and row: its entries on x
  // Factor.
  std::vector<Eigen::VectorXd> mss, msy, myy;  ///< M⁻¹ of each row's (s, y) pair
  std::vector<Eigen::VectorXd> hrow;            ///< simple slacks: pivot of each slack
  std::vector<Eigen::MatrixXd> Hxe;             ///< x–slack block after condensation
  std::vector<Eigen::LLT<Eigen::MatrixXd>> Hee;  ///< slack block after condensation
  std::vector<MatXX> Qt;                          ///< x block after both eliminations
  std::vector<MatZZ> Pnext;                       ///< P_{k+1} per transition k
  std::vector<MatXX> Amat;                        ///< A_k per transition k (k >= 1)
  std::vector<MatXU> Bmat;                        ///< B_k per transition k
  std::vector<MatZU> VT;  ///< V_kᵀ = M_zu L⁻ᵀ per free input
  std::vector<Eigen::LLT<MatUU>> Rt;
  // Solve work.
  mutable std::vector<VecX> rx, lam, xs;
  mutable std::vector<VecU> us, yvec;
  mutable std::vector<Eigen::VectorXd> re, es;
  mutable std::vector<double> rhs_copy, resid, corr;
  std::vector<double> row_sums, probe_resid;
  std::vector<double> probe_b, probe_sol, probe_scale;

  int nU() const { return lay.nu * lay.ch; }
  int nXv() const { return lay.nx * lay.ph; }
  int nE() const { return lay.slacks_per_step * lay.ph; }
  int nVar() const { return nU() + nXv() + nE(); }
  int nD() const { return lay.ineq_rows_per_step * lay.ph; }
  int nC() const { return lay.nx * lay.ph; }
  int q(int k) const { return std::min(k, lay.ch - 1); }

  Index classify(int i) const {
    const int se = lay.slacks_per_step, nd = lay.ineq_rows_per_step;
    if (i < nU()) return {Kind::kU, i / kNu, i % kNu};
    i -= nU();
    if (i < nXv()) return {Kind::kX, i / kNx + 1, i % kNx};
    i -= nXv();
    if (i < nE()) return {Kind::kE, i / se + 1, i % se};
    i -= nE();
    if (i < nD()) return {Kind::kS, i / nd + 1, i % nd};
    i -= nD();
    if (i < nC()) return {Kind::kL, i / kNx + 1, i % kNx};
    i -= nC();
    return {Kind::kY, i / nd + 1, i % nd};
  }

  void allocate() {
    const int ph = lay.ph, ch = lay.ch, se = lay.slacks_per_step, nd = lay.ineq_rows_per_step;
    Q.assign(ph + 1, MatXX::Zero());
    Ix.assign(ph + 1, MatXX::Zero());
    Am.assign(ph + 1, MatXX::Zero());
    C.assign(ph + 1, MatXU::Zero());
    Bm.assign(ph + 1, MatXU::Zero());
    el.assign(ph + 1, VecX::Zero());
    De.assign(ph + 1, Eigen::MatrixXd::Zero(se, se));
    ax.assign(ph + 1, RowsX::Zero(nd, kNx));
    ae.assign(ph + 1, Eigen::MatrixXd::Zero(nd, se));
    ds.assign(ph + 1, Eigen::VectorXd::Zero(nd));
    bsy.assign(ph + 1, Eigen::VectorXd::Zero(nd));
    ey.assign(ph + 1, Eigen::VectorXd::Zero(nd));
    Ruu.assign(ch, MatUU::Zero());
    Rud.assign(ch, MatUU::Zero());
    mss.assign(ph + 1, Eigen::VectorXd::Zero(nd));
    msy.assign(ph + 1, Eigen::VectorXd::Zero(nd));
    myy.assign(ph + 1, Eigen::VectorXd::Zero(nd));
    hrow.assign(ph + 1, Eigen::VectorXd::Zero(se));
    row_slack.assign(ph + 1, std::vector<int>(nd, -1));
    slack_row.assign(ph + 1, std::vector<int>(se, -1));
    ax_cols.assign(ph + 1, std::vector<std::vector<int>>(nd));
    simple_slacks = true;
    Hxe.assign(ph + 1, Eigen::MatrixXd::Zero(kNx, se));
    Hee.assign(ph + 1, Eigen::LLT<Eigen::MatrixXd>(se));
    Qt.assign(ph + 1, MatXX::Zero());
    Pnext.assign(ph, MatZZ::Zero());
    Amat.assign(ph, MatXX::Zero());
    Bmat.assign(ph, MatXU::Zero());
    VT.assign(ch, MatZU::Zero());
    Rt.assign(ch, Eigen::LLT<MatUU>());
    rx.assign(ph + 2, VecX::Zero());
    lam.assign(ph + 2, VecX::Zero());
    xs.assign(ph + 1, VecX::Zero());
    us.assign(ch, VecU::Zero());
    yvec.assign(ch, VecU::Zero());
    re.assign(ph + 1, Eigen::VectorXd::Zero(se));
    es.assign(ph + 1, Eigen::VectorXd::Zero(se));
  }

  /** Where the entry (a, b), a >= b in the numbering, goes; false if no block allows it. */
  bool place(int a, int b, double** d1, double** d2) {
    *d1 = *d2 = nullptr;
    Index A = classify(a), B = classify(b);
    // Order the pair by kind so that each case is written once: A.kind >= B.kind.
    if (static_cast<int>(A.kind) < static_cast<int>(B.kind)) std::swap(A, B);
    auto sym = [&](auto& M, int r, int c) {
      *d1 = &M(r, c);
      if (r != c) *d2 = &M(c, r);
    };
    switch (A.kind) {
      case Kind::kU:  // (u, u)
        if (A.stage == B.stage) {
          sym(Ruu[A.stage], A.local, B.local);
          return true;
        }
        if (A.stage < B.stage) std::swap(A, B);
        if (A.stage == B.stage + 1) {
          *d1 = &Rud[A.stage](A.local, B.local);
          return true;
        }
        return false;
      case Kind::kX:
        if (B.kind == Kind::kX) {
          if (A.stage != B.stage) return false;
          sym(Q[A.stage], A.local, B.local);
          return true;
        }
        // (x_i, u_k): the Hessian of row i+1, k = q(i).
        if (A.stage <= lay.ph - 1 && B.stage == q(A.stage)) {
          *d1 = &C[A.stage](A.local, B.local);
          return true;
        }
        return false;
      case Kind::kE:
        if (B.kind == Kind::kE && A.stage == B.stage) {
          sym(De[A.stage], A.local, B.local);
          if (A.local != B.local) simple_slacks = false;
          return true;
        }
        return false;
      case Kind::kS:
        if (B.kind == Kind::kS && A.stage == B.stage && A.local == B.local) {
          *d1 = &ds[A.stage](A.local);
          return true;
        }
        return false;
      case Kind::kL:
        if (B.kind == Kind::kL) {
          if (A.stage == B.stage && A.local == B.local) {
            *d1 = &el[A.stage](A.local);
            return true;
          }
          return false;
        }
        if (B.kind == Kind::kX) {
          if (B.stage == A.stage) {
            *d1 = &Ix[A.stage](A.local, B.local);
            return true;
          }
          if (A.stage >= 2 && B.stage == A.stage - 1) {
            *d1 = &Am[A.stage](A.local, B.local);
            return true;
          }
          return false;
        }
        if (B.kind == Kind::kU && B.stage == q(A.stage - 1)) {
          *d1 = &Bm[A.stage](A.local, B.local);
          return true;
        }
        return false;
      case Kind::kY:
        if (B.kind == Kind::kY) {
          if (A.stage == B.stage && A.local == B.local) {
            *d1 = &ey[A.stage](A.local);
            return true;
          }
          return false;
        }
        if (B.stage != A.stage) return false;
        if (B.kind == Kind::kS) {
          if (B.local != A.local) return false;
          *d1 = &bsy[A.stage](A.local);
          return true;
        }
        if (B.kind == Kind::kX) {
          *d1 = &ax[A.stage](A.local, B.local);
          std::vector<int>& cols = ax_cols[A.stage][A.local];
          if (std::find(cols.begin(), cols.end(), B.local) == cols.end()) {
            cols.insert(std::upper_bound(cols.begin(), cols.end(), B.local), B.local);
          }
          return true;
        }
        if (B.kind == Kind::kE) {
          *d1 = &ae[A.stage](A.local, B.local);
          int& rs = row_slack[A.stage][A.local];
          int& sr = slack_row[A.stage][B.local];
          if ((rs >= 0 && rs != B.local) || (sr >= 0 && sr != A.local)) simple_slacks = false;
          rs = B.local;
          sr = A.local;
          return true;
        }
        return false;
    }
    return false;
  }

  void zeroBlocks() {
    for (int i = 0; i <= lay.ph; ++i) {
      Q[i].setZero();
      Ix[i].setZero();
      Am[i].setZero();
      C[i].setZero();
      Bm[i].setZero();
      el[i].setZero();
      De[i].setZero();
      ax[i].setZero();
      ae[i].setZero();
      ds[i].setZero();
      bsy[i].setZero();
      ey[i].setZero();
    }
    for (int k = 0; k < lay.ch; ++k) {
      Ruu[k].setZero();
      Rud[k].setZero();
    }
  }

  /** A_k and B_k of x_{k+1} = A_k x_k + B_k u + f (the Jacobian of row k+1 negated), set by
   *  numeric(). */
  const MatXX& A(int k) const { return Amat[k]; }
  const MatXU& B(int k) const { return Bmat[k]; }

  /** Step i's pairs and slacks eliminated into Qt[i], each slack with its row. True: a slack
   *  pivot is not positive (the reduced Hessian is not positive definite). */
  bool condenseSimple(int i) {
    const int se = lay.slacks_per_step, nd = lay.ineq_rows_per_step;
    Qt[i] = Q[i];
    for (int j = 0; j < nd; ++j) {
      const double c = -myy[i](j);
      double gamma = c;
      const int e = row_slack[i][j];
      if (e >= 0) {
        const double alpha = ae[i](j, e), de = De[i](e, e);
        const double h = de + c * alpha * alpha;
        if (!(h > 0.0)) return true;
        hrow[i](e) = h;
        gamma = c * de / h;
      }
      // γ a aᵀ over the row's entries on x (a few of the twelve).
      const std::vector<int>& cols = ax_cols[i][j];
      for (int cb : cols) {
        const double gb = gamma * ax[i](j, cb);
        for (int ca : cols) Qt[i](ca, cb) += gb * ax[i](j, ca);
      }
    }
    for (int e = 0; e < se; ++e) {
      if (slack_row[i][e] >= 0) continue;
      const double de = De[i](e, e);
      if (!(de > 0.0)) return true;
      hrow[i](e) = de;
    }
    return false;
  }

  /** As condenseSimple for any slack structure: the step's (x, slack) block, then the slacks by
   *  a dense Cholesky. */
  bool condenseDense(int i) {
    const int se = lay.slacks_per_step, nd = lay.ineq_rows_per_step;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kNx + se, kNx + se);
    Eigen::VectorXd a(kNx + se);
    H.topLeftCorner(kNx, kNx) = Q[i];
    if (se > 0) H.bottomRightCorner(se, se) = De[i];
    for (int j = 0; j < nd; ++j) {
      a.head(kNx) = ax[i].row(j).transpose();
      if (se > 0) a.tail(se) = ae[i].row(j).transpose();
      H.noalias() -= myy[i](j) * a * a.transpose();
    }
    Qt[i] = H.topLeftCorner(kNx, kNx);
    if (se > 0) {
      Hee[i].compute(H.bottomRightCorner(se, se));
      if (Hee[i].info() != Eigen::Success) return true;
      Hxe[i] = H.topRightCorner(kNx, se);
      Qt[i] -= Hxe[i] * Hee[i].solve(Hxe[i].transpose());
    }
    return false;
  }

  Status numeric() {
    const int ph = lay.ph, ch = lay.ch, se = lay.slacks_per_step, nd = lay.ineq_rows_per_step;
    for (int i = 1; i <= ph; ++i) {
      if (!el[i].isZero(0.0)) return Status::kNotApplicable;  // δ_c on the dynamics rows
      if (Ix[i] != MatXX::Identity()) return Status::kNotApplicable;
    }
    int negatives = 0;
    bool wrong = false;
    for (int i = 1; i <= ph && !wrong; ++i) {
      for (int j = 0; j < nd; ++j) {
        const double d = ds[i](j), b = bsy[i](j), e = ey[i](j);
        const double det = d * e - b * b;
        if (!(det != 0.0) || !std::isfinite(det)) return Status::kSingular;
        // 2×2 inertia: det < 0 one negative; det > 0 both of the trace's sign.
        if (det < 0.0) {
          negatives += 1;
        } else {
          negatives += (d + e < 0.0) ? 2 : 0;
        }
        mss[i](j) = e / det;
        msy[i](j) = -b / det;
        myy[i](j) = d / det;
      }
      wrong = simple_slacks ? condenseSimple(i) : condenseDense(i);
    }
    if (wrong) {
      neg_result(negatives, true);
      return Status::kWrongInertia;
    }
    if (!riccati()) {
      neg_result(negatives, true);
      return Status::kWrongInertia;
    }
    negatives += kNx * ph;  // the (x_{i}, λ_i) pairs
    neg_result(negatives, false);
    return Status::kOk;
  }

  /** The backward Riccati recursion over z = (x, w) after the condensation: Pnext[k] = P_{k+1};
   *  for each free input its Cholesky R̃_k = L Lᵀ and V_k = L⁻¹ M_uz, kept as V_kᵀ (so that
   *  K_k = L⁻ᵀ V_k and P_k = M_zz − V_kᵀ V_k). False: an R̃_k is not positive definite. */
  bool riccati() {
    const int ph = lay.ph, ch = lay.ch;
    for (int k = 0; k < ph; ++k) {
      Bmat[k] = -Bm[k + 1];
      if (k >= 1) Amat[k] = -Am[k + 1];
    }
    Pnext[ph - 1].setZero();
    Pnext[ph - 1].topLeftCorner<kNx, kNx>() = Qt[ph];
    for (int k = ph - 1; k >= 0; --k) {
      const MatZZ& P = Pnext[k];
      const auto Pxx = P.topLeftCorner<kNx, kNx>();
      const auto Pxw = P.topRightCorner<kNx, kNu>();
      const auto Pww = P.bottomRightCorner<kNu, kNu>();
      const MatXU& Bk = B(k);
      const MatXU PxxB = Pxx.lazyProduct(Bk);
      const MatXU PxxB_Pxw = PxxB + Pxw;
      const MatUU BtPxw = Bk.transpose().lazyProduct(Pxw);
      const MatUU BPB = Bk.transpose().lazyProduct(PxxB) + BtPxw + BtPxw.transpose() + Pww;
      if (k >= ch) {  // held input: no decision, w carried (k >= ch >= 1)
        MatZZ& Pk = Pnext[k - 1];
        const MatXX& Ak = A(k);
        const MatXX PxxA = Pxx.lazyProduct(Ak);
        Pk.topLeftCorner<kNx, kNx>().noalias() = Qt[k] + Ak.transpose().lazyProduct(PxxA);
        Pk.topRightCorner<kNx, kNu>().noalias() = C[k] + Ak.transpose().lazyProduct(PxxB_Pxw);
        Pk.bottomLeftCorner<kNu, kNx>() = Pk.topRightCorner<kNx, kNu>().transpose();
        Pk.bottomRightCorner<kNu, kNu>() = BPB;
        continue;
      }
      // Decision u_k over z_k = (x_k, u_{k−1}).
      const MatUU Ruut = Ruu[k] + BPB;
      Rt[k].compute(0.5 * (Ruut + Ruut.transpose()));
      if (Rt[k].info() != Eigen::Success) return false;
      if (k == 0) break;
      const MatXX& Ak = A(k);
      MatZU Mzu;
      Mzu.topRows<kNx>() = C[k] + Ak.transpose().lazyProduct(PxxB_Pxw);
      Mzu.bottomRows<kNu>() = Rud[k].transpose();
      // Vᵀ = Mzu L⁻ᵀ by forward substitution, a column of 20 at a time.
      const MatUU& L = Rt[k].matrixLLT();  // L in its lower triangle
      MatZU& Vt = VT[k];
      for (int r = 0; r < kNu; ++r) {
        VecZ col = Mzu.col(r);
        for (int c = 0; c < r; ++c) col -= L(r, c) * Vt.col(c);
        Vt.col(r) = col / L(r, r);
      }
      MatZZ& Pk = Pnext[k - 1];
      const MatXX PxxA = Pxx.lazyProduct(Ak);
      Pk.noalias() = -Vt.lazyProduct(Vt.transpose());
      Pk.topLeftCorner<kNx, kNx>() += Qt[k] + Ak.transpose().lazyProduct(PxxA);
    }
    return true;
  }

  void neg_result(int negatives, bool wrong) {
    const int m = nC() + nD();
    neg = wrong ? m + 1 : negatives;
  }

  // ---- solve ----
  void solveOnce(double* b) const {
    const int ph = lay.ph, ch = lay.ch, se = lay.slacks_per_step, nd = lay.ineq_rows_per_step;
    const int oU = 0, oX = nU(), oE = nU() + nXv(), oS = nVar(), oL = nVar() + nD(),
              oY = nVar() + nD() + nC();
    auto seg = [&](int off, int len) { return Eigen::Map<Eigen::VectorXd>(b + off, len); };
    // 1.–2. Condensation of the right-hand side.
    for (int i = 1; i <= ph; ++i) {
      rx[i] = Eigen::Map<const VecX>(b + oX + kNx * (i - 1));
      if (se > 0) re[i] = seg(oE + se * (i - 1), se);
      if (simple_slacks) {
        for (int j = 0; j < nd; ++j) {
          const double rs = b[oS + nd * (i - 1) + j], ry = b[oY + nd * (i - 1) + j];
          const double wy = msy[i](j) * rs + myy[i](j) * ry;
          const VecX a = ax[i].row(j).transpose();
          rx[i] -= a * wy;
          const int e = row_slack[i][j];
          if (e >= 0) {
            const double alpha = ae[i](j, e);
            re[i](e) -= alpha * wy;
            // The slack's elimination: its coupling to x is -myy alpha a after the pair's.
            rx[i] -= (-myy[i](j) * alpha * re[i](e) / hrow[i](e)) * a;
          }
        }
        continue;
      }
      for (int j = 0; j < nd; ++j) {
        const double rs = b[oS + nd * (i - 1) + j], ry = b[oY + nd * (i - 1) + j];
        const double wy = msy[i](j) * rs + myy[i](j) * ry;
        rx[i] -= ax[i].row(j).transpose() * wy;
        if (se > 0) re[i] -= ae[i].row(j).transpose() * wy;
      }
      if (se > 0) rx[i] -= Hxe[i] * Hee[i].solve(re[i]);
    }
    auto f = [&](int k) { return Eigen::Map<const VecX>(b + oL + kNx * k); };  // row k+1's rhs
    auto ru = [&](int k) { return Eigen::Map<const VecU>(b + oU + kNu * k); };
    // 3. Backward: p over z_{k+1}.
    VecZ p = VecZ::Zero();
    p.head<kNx>() = rx[ph];
    for (int k = ph - 1; k >= 0; --k) {
      VecZ t = VecZ::Zero();
      t.head<kNx>() = f(k);
      const VecZ g = p - Pnext[k].leftCols<kNx>().lazyProduct(t.head<kNx>());
      VecZ pk = VecZ::Zero();
      if (k >= 1) pk.head<kNx>() = rx[k] + A(k).transpose().lazyProduct(g.head<kNx>());
      const VecU gu = B(k).transpose().lazyProduct(g.head<kNx>()) + g.tail<kNu>();
      if (k >= ch) {
        pk.tail<kNu>() = gu;
        p = pk;
        continue;
      }
      const VecU mu = ru(k) + gu;
      yvec[k] = Rt[k].matrixL().solve(mu);  // u_k = L⁻ᵀ (y_k − V_k z_k)
      if (k == 0) break;
      p = pk - VT[k].lazyProduct(yvec[k]);
    }
    // 4. Forward.
    VecU w = Rt[0].matrixU().solve(yvec[0]);
    us[0] = w;
    xs[1] = B(0).lazyProduct(w) + f(0);
    for (int k = 1; k <= ph - 1; ++k) {
      if (k <= ch - 1) {
        VecZ z;
        z.head<kNx>() = xs[k];
        z.tail<kNu>() = us[k - 1];
        us[k] = Rt[k].matrixU().solve(yvec[k] - VT[k].transpose().lazyProduct(z));
        w = us[k];
      }
      xs[k + 1] = A(k).lazyProduct(xs[k]) + B(k).lazyProduct(w) + f(k);
    }
    // 5. Multipliers of the dynamics rows, from the states' stationarity, backwards.
    lam[ph + 1].setZero();
    for (int s = ph; s >= 1; --s) {
      VecX l = rx[s] - Qt[s].lazyProduct(xs[s]);
      if (s <= ph - 1) l += A(s).transpose().lazyProduct(lam[s + 1]) - C[s].lazyProduct(us[q(s)]);
      lam[s] = l;
    }
    // 6.–7. Slacks and the inequality pairs.
    for (int i = 1; i <= ph; ++i) {
      if (se > 0 && simple_slacks) {
        for (int e = 0; e < se; ++e) {
          const int j = slack_row[i][e];
          double r = re[i](e);
          if (j >= 0) r -= -myy[i](j) * ae[i](j, e) * ax[i].row(j).dot(xs[i]);
          es[i](e) = r / hrow[i](e);
        }
      } else if (se > 0) {
        es[i] = Hee[i].solve(re[i] - Hxe[i].transpose() * xs[i]);
      }
      for (int j = 0; j < nd; ++j) {
        double* ps = b + oS + nd * (i - 1) + j;
        double* py = b + oY + nd * (i - 1) + j;
        double r2 = *py - ax[i].row(j).dot(xs[i]);
        if (se > 0) r2 -= ae[i].row(j).dot(es[i]);
        const double rs = *ps;
        *ps = mss[i](j) * rs + msy[i](j) * r2;
        *py = msy[i](j) * rs + myy[i](j) * r2;
      }
    }
    for (int k = 0; k < ch; ++k) Eigen::Map<VecU>(b + oU + kNu * k) = us[k];
    for (int i = 1; i <= ph; ++i) {
      Eigen::Map<VecX>(b + oX + kNx * (i - 1)) = xs[i];
      if (se > 0) seg(oE + se * (i - 1), se) = es[i];
      Eigen::Map<VecX>(b + oL + kNx * (i - 1)) = lam[i];
    }
  }

  /** r = b - A x over the pattern; returns max|r|. */
  double residual(const double* x, const double* b, std::vector<double>& r) const {
    r.assign(b, b + n);
    double* rr = r.data();
    for (std::size_t e = 0; e < n_off; ++e) {
      const int i = ord_i[e], j = ord_j[e];
      const double v = vals[e];
      rr[i] -= v * x[j];
      rr[j] -= v * x[i];
    }
    for (std::size_t e = n_off; e < ord_i.size(); ++e) rr[ord_i[e]] -= vals[e] * x[ord_i[e]];
    double m = 0.0;
    for (double v : r) m = std::max(m, std::fabs(v));
    return m;
  }

  static double maxAbs(const double* v, int n) {
    double m = 0.0;
    for (int i = 0; i < n; ++i) m = std::max(m, std::fabs(v[i]));
    return m;
  }

  void solve(double* b) const {
    if (opt.max_refinement <= 0 || !refine_solves) {
      solveOnce(b);
      return;
    }
    rhs_copy.assign(b, b + n);
    solveOnce(b);
    const double bn = maxAbs(rhs_copy.data(), n);
    for (int it = 0; it < opt.max_refinement; ++it) {
      const double rn = residual(b, rhs_copy.data(), resid);
      const double xn = maxAbs(b, n);
      if (!std::isfinite(rn) || rn <= opt.refinement_tol * (row_abs_max * xn + bn)) break;
      corr = resid;
      solveOnce(corr.data());
      for (int i = 0; i < n; ++i) b[i] += corr[i];
    }
  }

  /** row_abs_max from the values (verify() computes it with its product). */
  void rowSums() {
    row_sums.assign(n, 0.0);
    for (std::size_t e = 0; e < ord_i.size(); ++e) {
      const double av = std::fabs(vals[e]);
      row_sums[ord_i[e]] += av;
      if (e < n_off) row_sums[ord_j[e]] += av;
    }
    row_abs_max = 0.0;
    for (double v : row_sums) row_abs_max = std::max(row_abs_max, v);
  }

  bool verify() {
    if (!(opt.verify_tol > 0.0)) {
      rowSums();
      return true;
    }
    // A fixed right-hand side with entries of both signs and varied sizes in [0.25, 1.25]; the
    // backward error of its solve is the check.
    if (static_cast<int>(probe_b.size()) != n) {
      probe_b.resize(n);
      for (int i = 0; i < n; ++i) {
        const double fr = static_cast<double>((i * 7919 + 13) % 101) / 100.0;
        probe_b[i] = (i % 2 == 0 ? 1.0 : -1.0) * (0.25 + fr);
      }
    }
    probe_sol = probe_b;
    solveOnce(probe_sol.data());
    // r = b - A x, and with it the row sums of |A| (the backward error's scale).
    std::vector<double>& r = probe_resid;
    r = probe_b;
    row_sums.assign(n, 0.0);
    const double* x = probe_sol.data();
    double* rr = r.data();
    double* rs = row_sums.data();
    std::vector<double>& ax_abs = probe_scale;  // (|A| |x|)_i
    ax_abs.assign(n, 0.0);
    double* sc = ax_abs.data();
    for (std::size_t e = 0; e < n_off; ++e) {
      const int i = ord_i[e], j = ord_j[e];
      const double v = vals[e], av = std::fabs(v);
      rr[i] -= v * x[j];
      rr[j] -= v * x[i];
      rs[i] += av;
      rs[j] += av;
      sc[i] += av * std::fabs(x[j]);
      sc[j] += av * std::fabs(x[i]);
    }
    for (std::size_t e = n_off; e < ord_i.size(); ++e) {
      const int i = ord_i[e];
      const double av = std::fabs(vals[e]);
      rr[i] -= vals[e] * x[i];
      rs[i] += av;
      sc[i] += av * std::fabs(x[i]);
    }
    row_abs_max = 0.0;
    for (double v : row_sums) row_abs_max = std::max(row_abs_max, v);
    // The backward error row by row (Oettli–Prager's componentwise one, max_i |r_i| / (|A| |x| +
    // |b|)_i), each row's scale floored at verify_row_floor times the normwise scale
    // (max_i Σ_j |a_ij| · max|x| + max|b|). The normwise error alone, scaled by the largest row,
    // hides wrong solutions of the rows far below it: a KKT matrix's barrier terms span many
    // orders of magnitude.
    const double floor =
        opt.verify_row_floor * (row_abs_max * maxAbs(x, n) + maxAbs(probe_b.data(), n));
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      const double d = std::max(sc[i] + std::fabs(probe_b[i]), floor);
      const double ri = std::fabs(rr[i]);
      const double e = d > 0.0 ? ri / d : (ri > 0.0 ? INFINITY : 0.0);
      if (!(e <= worst)) worst = e;  // NaN stays
    }
    verify_error = worst;
    unrefined_error = verify_error;
    // A sound factorisation solves to rounding without refinement; one that needs refinement to
    // pass is not trusted (refinement that mends one right-hand side need not mend the others),
    // and SparseLdl factorises that matrix instead.
    return verify_error <= opt.verify_tol;
  }
};

StageKkt::StageKkt() : impl_(new Impl) {}
StageKkt::StageKkt(const Options& o) : impl_(new Impl) { impl_->opt = o; }
StageKkt::~StageKkt() = default;
StageKkt::StageKkt(StageKkt&&) noexcept = default;
StageKkt& StageKkt::operator=(StageKkt&&) noexcept = default;

bool StageKkt::analyse(const OcpKktLayout& layout, int n, int nz, const int* rows, const int* cols,
                       int base) {
  Impl& s = *impl_;
  s.analysed = false;
  s.factored = false;
  if (!layout.valid() || n != layout.kktDimension() || nz < 0) return false;
  s.lay = layout;
  s.n = n;
  s.allocate();
  s.ent_i.resize(nz);
  s.ent_j.resize(nz);
  s.dest1.resize(nz);
  s.dest2.resize(nz);
  for (int k = 0; k < nz; ++k) {
    int i = rows[k] - base, j = cols[k] - base;
    if (i < 0 || j < 0 || i >= n || j >= n) return false;
    if (i < j) std::swap(i, j);
    s.ent_i[k] = i;
    s.ent_j[k] = j;
    if (!s.place(i, j, &s.dest1[k], &s.dest2[k])) return false;
    if (s.dest2[k] == nullptr) s.dest2[k] = &s.sink;
  }
  s.n_off = 0;
  for (int k = 0; k < nz; ++k) s.n_off += s.ent_i[k] != s.ent_j[k] ? 1 : 0;
  s.ord_i.resize(nz);
  s.ord_j.resize(nz);
  s.pos.resize(nz);
  std::size_t off = 0, diag = s.n_off;
  for (int k = 0; k < nz; ++k) {
    const std::size_t p = s.ent_i[k] != s.ent_j[k] ? off++ : diag++;
    s.pos[k] = static_cast<int>(p);
    s.ord_i[p] = s.ent_i[k];
    s.ord_j[p] = s.ent_j[k];
  }
  s.vals.assign(nz, 0.0);
  s.analysed = true;
  return true;
}

bool StageKkt::analysed() const { return impl_->analysed; }

StageKkt::Status StageKkt::factor(const double* vals) {
  Impl& s = *impl_;
  s.factored = false;
  if (!s.analysed) return Status::kNotApplicable;
  const std::size_t nz = s.ent_i.size();
  s.zeroBlocks();
  double sum = 0.0;  // not finite if any value is not
  double* const* d1 = s.dest1.data();
  double* const* d2 = s.dest2.data();
  double* kept = s.vals.data();
  for (std::size_t k = 0; k < nz; ++k) {
    const double v = vals[k];
    sum += v * 0.0;
    kept[s.pos[k]] = v;
    *d1[k] += v;
    *d2[k] += v;  // the sink for an entry with one place
  }
  if (!std::isfinite(sum)) return Status::kSingular;
  const Status st = s.numeric();
  if (st != Status::kOk) return st;
  if (s.corrupt_count > 0) {  // tests: a wrong factorisation, as a bad update would leave
    --s.corrupt_count;
    for (MatZU& v : s.VT) v *= -3.0;
    for (MatXX& q : s.Qt) q *= -3.0;
  }
  s.unrefined_error = INFINITY;
  s.refine_solves = true;
  if (!s.verify()) return Status::kSingular;
  s.refine_solves = !(s.opt.verify_tol > 0.0 && s.unrefined_error <= s.opt.refine_above);
  s.factored = true;
  return Status::kOk;
}

void StageKkt::solve(double* b) const {
  if (!impl_->factored) {
    for (int i = 0; i < impl_->n; ++i) b[i] = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  impl_->solve(b);
}

void StageKkt::corruptNextFactorizationsForTesting(int count) { impl_->corrupt_count = count; }

int StageKkt::negativeEigenvalues() const { return impl_->neg; }
int StageKkt::n() const { return impl_->n; }
double StageKkt::lastVerifyError() const { return impl_->verify_error; }

}  // namespace auv_docking
