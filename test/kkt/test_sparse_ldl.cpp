// SparseLdl (sparse_ldl.h): the KKT solver installed into Ipopt as its MA27 (ipopt_ldl.h).
// Inertia against Eigen's eigenvalues, solves against the matrix (residuals), the pattern input
// contract, and the closed loop with ldl against the same loop with MUMPS.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <limits>
#include <thread>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/kkt/ipopt_ldl.h"
#include "auv_docking/kkt/sparse_ldl.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"

using namespace auv_docking;

namespace {

struct Triplets {
  std::vector<int> r, c;
  std::vector<double> v;
};

/** Lower triangle of K as 1-based triplets, with every diagonal entry present (as Ipopt's KKT
 *  matrix has them), plus optional zero-valued structural entries. */
Triplets lowerTriplets(const Eigen::MatrixXd& K) {
  Triplets t;
  for (int j = 0; j < K.cols(); ++j) {
    for (int i = j; i < K.rows(); ++i) {
      if (K(i, j) != 0.0 || i == j) {
        t.r.push_back(i + 1);
        t.c.push_back(j + 1);
        t.v.push_back(K(i, j));
      }
    }
  }
  return t;
}

int negativeEigenvalues(const Eigen::MatrixXd& K, double* min_abs) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K);
  int neg = 0;
  *min_abs = INFINITY;
  for (int i = 0; i < K.rows(); ++i) {
    neg += es.eigenvalues()(i) < 0.0 ? 1 : 0;
    *min_abs = std::min(*min_abs, std::fabs(es.eigenvalues()(i)));
  }
  return neg;
}

/** Normwise backward error of a solve of K x = b with a random b: |K x - b| / (|K| |x| + |b|)
 *  (max norms). Matrices with barrier terms of 1e8 next to entries of 1 are ill conditioned by
 *  design; the backward error, not the forward error, is what a solver controls. */
double relativeResidual(const Eigen::MatrixXd& K, const SparseLdl& ldl, std::mt19937* rng) {
  std::normal_distribution<double> n01;
  Eigen::VectorXd b(K.rows());
  for (int i = 0; i < b.size(); ++i) b(i) = n01(*rng);
  Eigen::VectorXd x = b;
  ldl.solve(x.data());
  const double knorm = K.cwiseAbs().rowwise().sum().maxCoeff();
  return (K * x - b).lpNorm<Eigen::Infinity>() /
         (knorm * x.lpNorm<Eigen::Infinity>() + b.lpNorm<Eigen::Infinity>());
}

/** An interior-point KKT matrix of a small multiple-shooting OCP in Ipopt's layout
 *  [x, s, y_c, y_d]: stages of 6 states (velocities without cost: zero Hessian diagonal) and 3
 *  inputs (barrier Σ > 0), dynamics x_{k+1} = A x_k + B u_k, two inequality rows per stage with
 *  Ipopt's slack (Σ_s from 1e-6, inactive, to 1e8, active), duals with -δ_c on the diagonal. */
Eigen::MatrixXd ocpKkt(int stages, double delta_c, std::mt19937* rng) {
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> logu(-6.0, 8.0);
  const int nx = 6, nu = 3, nd = 2;
  const int nprim = stages * (nx + nu) + nx;  // x_0..x_N, u_0..u_{N-1}
  const int ns = stages * nd, mc = stages * nx + nx, md = ns;
  const int n = nprim + ns + mc + md;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  auto xi = [&](int k, int i) { return k * (nx + nu) + i; };
  auto ui = [&](int k, int i) { return k * (nx + nu) + nx + i; };
  const int s0 = nprim, c0 = nprim + ns, d0 = nprim + ns + mc;
  auto sym = [&](int i, int j, double v) {
    K(i, j) += v;
    if (i != j) K(j, i) += v;
  };
  for (int k = 0; k <= stages; ++k) {
    for (int i = 0; i < 3; ++i) sym(xi(k, i), xi(k, i), 1.0 + std::fabs(n01(*rng)));
    sym(xi(k, 3), xi(k, 0), 0.1 * n01(*rng));  // curvature of the dynamics / FOV terms
    if (k < stages) {
      for (int i = 0; i < nu; ++i) sym(ui(k, i), ui(k, i), 1.0 + std::pow(10.0, logu(*rng)));
    }
  }
  // x_0 = given (equality rows on x_0), then dynamics.
  for (int i = 0; i < nx; ++i) sym(c0 + i, xi(0, i), 1.0);
  for (int k = 0; k < stages; ++k) {
    for (int i = 0; i < nx; ++i) {
      const int row = c0 + nx + k * nx + i;
      sym(row, xi(k + 1, i), 1.0);
      sym(row, xi(k, i), -1.0);
      if (i < 3) sym(row, xi(k, i + 3), -0.02);  // position += dt · velocity
      if (i >= 3) {
        for (int j = 0; j < nu; ++j) sym(row, ui(k, j), 0.02 * n01(*rng));
      }
    }
    for (int j = 0; j < nd; ++j) {
      const int s = s0 + k * nd + j, d = d0 + k * nd + j;
      sym(s, s, std::pow(10.0, logu(*rng)));  // Σ_s
      sym(d, s, -1.0);
      for (int i = 0; i < 3; ++i) sym(d, xi(k + 1, i), n01(*rng));
    }
  }
  for (int i = c0; i < n; ++i) K(i, i) -= delta_c;
  return K;
}

TEST(SparseLdl, OcpKktInertiaAndSolveMatchTheDenseMatrix) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 60; ++trial) {
    const double delta_c = (trial % 2 == 0) ? 0.0 : 1e-8;
    const Eigen::MatrixXd K = ocpKkt(5 + trial % 20, delta_c, &rng);
    const Triplets t = lowerTriplets(K);
    SparseLdl ldl;
    ldl.setPattern(static_cast<int>(K.rows()), static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
    ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk) << "trial " << trial;
    double min_abs = 0.0;
    EXPECT_EQ(ldl.negativeEigenvalues(), negativeEigenvalues(K, &min_abs)) << "trial " << trial;
    EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-14) << "trial " << trial;
    // Every dual row of the OCP is in a 2×2 pivot (its diagonal is 0 or -δ_c).
    EXPECT_GE(ldl.stats().pivots_2x2, (5 + trial % 20 + 1) * 6);
  }
}

TEST(SparseLdl, MinimumFillOrderingBookkeepingMatchesARecount) {
  // check_ordering recounts every group's fill after each elimination step and throws on a
  // mismatch with the incremental bookkeeping.
  std::mt19937 rng(11);
  SparseLdl::Options o;
  o.check_ordering = true;
  for (int stages : {1, 4, 12, 25}) {
    const Eigen::MatrixXd K = ocpKkt(stages, 1e-8, &rng);
    const Triplets t = lowerTriplets(K);
    SparseLdl ldl(o);
    ldl.setPattern(static_cast<int>(K.rows()), static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
    SparseLdl::Status st = SparseLdl::Status::kSingular;
    ASSERT_NO_THROW(st = ldl.factor(t.v.data())) << stages << " stages";
    ASSERT_EQ(st, SparseLdl::Status::kOk);
    double min_abs = 0.0;
    EXPECT_EQ(ldl.negativeEigenvalues(), negativeEigenvalues(K, &min_abs));
  }
}

TEST(SparseLdl, MinimumFillOrderingAddsNoFillWhereNoneIsNeeded) {
  // An arrow matrix with its hub first: eliminating the hub first would fill everything; the
  // ordering takes the leaves first (no fill: L has one entry per leaf). And a tridiagonal
  // matrix factorises without fill in any end-first order.
  const int n = 40;
  for (int shape = 0; shape < 2; ++shape) {
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) K(i, i) = 4.0 + i;
    for (int i = 1; i < n; ++i) {
      const int j = shape == 0 ? 0 : i - 1;
      K(i, j) = K(j, i) = 1.0;
    }
    const Triplets t = lowerTriplets(K);
    SparseLdl ldl;
    ldl.setPattern(n, static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
    ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
    EXPECT_EQ(ldl.stats().factor_nonzeros, n - 1) << (shape == 0 ? "arrow" : "tridiagonal");
    EXPECT_EQ(ldl.negativeEigenvalues(), 0);
  }
}

TEST(SparseLdl, NewValuesOnTheSamePatternReuseTheAnalysis) {
  std::mt19937 rng(3);
  Eigen::MatrixXd K = ocpKkt(25, 0.0, &rng);
  Triplets t = lowerTriplets(K);
  SparseLdl ldl;
  ldl.setPattern(static_cast<int>(K.rows()), static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  for (int f = 0; f < 20; ++f) {
    // Same pattern, new values: an Ipopt iteration (barrier terms and curvature change).
    Eigen::MatrixXd K2 = K;
    for (int i = 0; i < K.rows(); ++i) {
      if (K(i, i) > 0.0) K2(i, i) = K(i, i) * scale(rng);
    }
    const Triplets t2 = lowerTriplets(K2);
    ASSERT_EQ(t2.v.size(), t.v.size());
    ASSERT_EQ(ldl.factor(t2.v.data()), SparseLdl::Status::kOk);
    double min_abs = 0.0;
    EXPECT_EQ(ldl.negativeEigenvalues(), negativeEigenvalues(K2, &min_abs));
    EXPECT_LT(relativeResidual(K2, ldl, &rng), 1e-14);
  }
  EXPECT_EQ(ldl.stats().analyses, 1);
  EXPECT_EQ(ldl.stats().factorizations, 20);
}

TEST(SparseLdl, RandomIndefiniteKktIsEitherSolvedExactlyOrReportedSingular) {
  // Harder than an OCP: random couplings and random indefinite curvature. Static pivoting may
  // give up on some (reported singular: Ipopt then regularises), but an accepted factorisation is
  // always right: inertia and residual.
  std::mt19937 rng(1);
  std::normal_distribution<double> n01;
  int accepted = 0, regular = 0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    const int n = 5 + static_cast<int>(rng() % 30), m = 1 + static_cast<int>(rng() % n);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n), A = Eigen::MatrixXd::Zero(m, n);
    for (int i = 0; i < n; ++i) {
      if (rng() % 3) H(i, i) = std::fabs(n01(rng)) + ((rng() % 2) ? 0.0 : 1.0);
    }
    for (int k = 0; k < n; ++k) {
      const int i = static_cast<int>(rng() % n), j = static_cast<int>(rng() % n);
      const double v = n01(rng);
      H(i, j) += v;
      H(j, i) += v;
    }
    for (int r = 0; r < m; ++r) {
      A(r, r % n) = 1.0;
      for (int k = 0; k < 2; ++k) A(r, rng() % n) += n01(rng);
    }
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
    K.topLeftCorner(n, n) = H;
    K.block(n, 0, m, n) = A;
    K.block(0, n, n, m) = A.transpose();
    const Triplets t = lowerTriplets(K);
    SparseLdl ldl;
    ldl.setPattern(n + m, static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
    double min_abs = 0.0;
    const int neg = negativeEigenvalues(K, &min_abs);
    if (min_abs < 1e-6) continue;  // (numerically) singular: no inertia to compare
    ++regular;
    if (ldl.factor(t.v.data()) != SparseLdl::Status::kOk) continue;
    ++accepted;
    EXPECT_EQ(ldl.negativeEigenvalues(), neg) << "trial " << trial;
    EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-12) << "trial " << trial;
  }
  std::printf("random KKT: %d of %d regular matrices factorised\n", accepted, regular);
  EXPECT_GT(accepted, regular * 3 / 4);
}

TEST(SparseLdl, ZeroRowIsSingular) {
  // [[1, 0], [0, 0]]: the second row has no entry but its zero diagonal.
  const int r[] = {1, 2}, c[] = {1, 2};
  const double v[] = {1.0, 0.0};
  SparseLdl ldl;
  ldl.setPattern(2, 2, r, c, 1);
  EXPECT_EQ(ldl.factor(v), SparseLdl::Status::kSingular);
}

TEST(SparseLdl, DuplicatesAreSummedAndEitherTriangleAndBaseAreAccepted) {
  // K = [[4, 1, 0], [1, 0, 2], [0, 2, -3]] given as upper-triangle 0-based triplets with the
  // (0,0) entry split in two and (1,2) given once in each triangle (halves).
  const int r[] = {0, 0, 0, 1, 2, 2};
  const int c[] = {0, 0, 1, 2, 1, 2};
  const double v[] = {3.0, 1.0, 1.0, 1.0, 1.0, -3.0};
  SparseLdl ldl;
  ldl.setPattern(3, 6, r, c, 0);
  ASSERT_EQ(ldl.factor(v), SparseLdl::Status::kOk);
  Eigen::Matrix3d K;
  K << 4, 1, 0, 1, 0, 2, 0, 2, -3;
  double min_abs = 0.0;
  EXPECT_EQ(ldl.negativeEigenvalues(), negativeEigenvalues(K, &min_abs));
  Eigen::Vector3d b(1.0, -2.0, 0.5), x = b;
  ldl.solve(x.data());
  EXPECT_LT((K * x - b).norm(), 1e-12);
}

TEST(SparseLdl, IndexOutOfRangeNamesTheEntry) {
  const int r[] = {1, 3}, c[] = {1, 1};
  SparseLdl ldl;
  try {
    ldl.setPattern(2, 2, r, c, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("entry 1 at (3, 1)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("2x2"), std::string::npos) << msg;
  }
}

Triplets withValues(const Triplets& pattern, const Eigen::MatrixXd& K) {
  Triplets t = pattern;
  for (std::size_t e = 0; e < t.r.size(); ++e) t.v[e] = K(t.r[e] - 1, t.c[e] - 1);
  return t;
}

TEST(SparseLdl, AnAnalysisFromOtherValuesIsRepairedNotTrusted) {
  // Ipopt factorises new values on the first values' analysis. Start from a matrix that says
  // nothing about the pivots (all zeros: singular), then OCP matrices: each must be factorised
  // with the right inertia, the analysis repeated from good values.
  std::mt19937 rng(11);
  const Eigen::MatrixXd K0 = ocpKkt(8, 0.0, &rng);
  const Triplets pattern = lowerTriplets(K0);
  SparseLdl ldl;
  ldl.setPattern(static_cast<int>(K0.rows()), static_cast<int>(pattern.r.size()), pattern.r.data(),
                 pattern.c.data(), 1);
  const std::vector<double> zeros(pattern.v.size(), 0.0);
  EXPECT_EQ(ldl.factor(zeros.data()), SparseLdl::Status::kSingular);
  for (int f = 0; f < 10; ++f) {
    Eigen::MatrixXd K = ocpKkt(8, f % 2 ? 1e-8 : 0.0, &rng);
    // The same pattern (ocpKkt's structure does not depend on the draw); values differ.
    const Triplets t = withValues(pattern, K);
    ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk) << "matrix " << f;
    double min_abs = 0.0;
    EXPECT_EQ(ldl.negativeEigenvalues(), negativeEigenvalues(K, &min_abs)) << "matrix " << f;
    EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-14) << "matrix " << f;
  }
  EXPECT_GE(ldl.stats().analyses, 2);
}

TEST(SparseLdl, NonFiniteValuesAreSingularAndLeaveTheAnalysisIntact) {
  std::mt19937 rng(12);
  const Eigen::MatrixXd K = ocpKkt(6, 0.0, &rng);
  const Triplets t = lowerTriplets(K);
  SparseLdl ldl;
  ldl.setPattern(static_cast<int>(K.rows()), static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
  ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
  const int analyses = ldl.stats().analyses;
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), inf, -inf}) {
    std::vector<double> v = t.v;
    v[v.size() / 2] = bad;
    EXPECT_EQ(ldl.factor(v.data()), SparseLdl::Status::kSingular) << bad;
  }
  EXPECT_EQ(ldl.stats().analyses, analyses);  // nothing was analysed from the bad values
  ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
  double min_abs = 0.0;
  EXPECT_EQ(ldl.negativeEigenvalues(), negativeEigenvalues(K, &min_abs));
  EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-14);
}

TEST(SparseLdl, NonFiniteRightHandSidesGiveNonFiniteSolutionsAndLeaveTheFactorIntact) {
  // A solution that overflows leaves a residual that is not finite after the first solve: there
  // is no refinement correction to take back (on a fresh solver none was ever made; reading one
  // was out of bounds). diag(1e-10, 1) with b = (1e300, 1): x_0 overflows to inf.
  {
    const std::vector<int> r = {0, 1}, c = {0, 1};
    const std::vector<double> v = {1e-10, 1.0};
    SparseLdl ldl;
    ldl.setPattern(2, 2, r.data(), c.data(), 0);
    ASSERT_EQ(ldl.factor(v.data()), SparseLdl::Status::kOk);
    std::vector<double> b = {1e300, 1.0};
    ldl.solve(b.data());
    EXPECT_FALSE(std::isfinite(b[0]));
    EXPECT_DOUBLE_EQ(b[1], 1.0);
  }
  // NaN or inf in the right-hand side of an OCP's KKT system: the solution says so, and the
  // factor still solves the next system.
  std::mt19937 rng(21);
  const Eigen::MatrixXd K = ocpKkt(8, 1e-8, &rng);
  const Triplets t = lowerTriplets(K);
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), inf, -inf}) {
    SparseLdl ldl;
    ldl.setPattern(static_cast<int>(K.rows()), static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
    ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
    std::vector<double> b(K.rows(), 1.0);
    b[b.size() / 3] = bad;
    ldl.solve(b.data());
    EXPECT_FALSE(std::all_of(b.begin(), b.end(), [](double x) { return std::isfinite(x); })) << bad;
    EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-14) << bad;
  }
}

TEST(SparseLdl, ExtremeScalesOfA2x2PivotAreNotSingular) {
  // [[0, s], [s, s]]: one negative eigenvalue at any scale (the determinant is formed scaled).
  for (double s : {1e-300, 1e-150, 1.0, 1e150, 1e300}) {
    const int r[] = {1, 2, 2}, c[] = {1, 1, 2};
    const double v[] = {0.0, s, s};
    SparseLdl ldl;
    ldl.setPattern(2, 3, r, c, 1);
    ASSERT_EQ(ldl.factor(v), SparseLdl::Status::kOk) << s;
    EXPECT_EQ(ldl.negativeEigenvalues(), 1) << s;
    double x[] = {s, 2.0 * s};  // K (1, 1)ᵀ
    ldl.solve(x);
    EXPECT_NEAR(x[0], 1.0, 1e-12) << s;
    EXPECT_NEAR(x[1], 1.0, 1e-12) << s;
  }
}

TEST(SparseLdl, ReusedAnalysisUnderChangingValuesKeepsTheInertia) {
  // Random KKT patterns, 30 value sets each on one analysis (what Ipopt does): every accepted
  // factorisation has the right inertia and a small backward error.
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  int accepted = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 4 + static_cast<int>(rng() % 12), m = 1 + static_cast<int>(rng() % n);
    const int N = n + m;
    Eigen::MatrixXi P = Eigen::MatrixXi::Identity(N, N);
    for (int k = 0; k < 2 * N; ++k) {
      const int i = static_cast<int>(rng() % n), j = static_cast<int>(rng() % n);
      P(i, j) = P(j, i) = 1;
    }
    for (int r = 0; r < m; ++r) {
      for (int k = 0; k < 3; ++k) {
        const int j = static_cast<int>(rng() % n);
        P(n + r, j) = P(j, n + r) = 1;
      }
    }
    Triplets t;
    for (int j = 0; j < N; ++j) {
      for (int i = j; i < N; ++i) {
        if (P(i, j)) {
          t.r.push_back(i + 1);
          t.c.push_back(j + 1);
          t.v.push_back(0.0);
        }
      }
    }
    SparseLdl ldl;
    ldl.setPattern(N, static_cast<int>(t.r.size()), t.r.data(), t.c.data(), 1);
    for (int f = 0; f < 30; ++f) {
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N, N);
      for (std::size_t e = 0; e < t.r.size(); ++e) {
        const int i = t.r[e] - 1, j = t.c[e] - 1;
        double x = 0.0;
        if (i == j) {
          x = i < n ? ((rng() % 3) ? std::fabs(n01(rng)) * std::pow(10.0, static_cast<int>(rng() % 8) - 3) : 0.0)
                    : 0.0;
        } else {
          x = (rng() % 5 == 0) ? 0.0 : n01(rng);
        }
        t.v[e] = x;
        K(i, j) = K(j, i) = x;
      }
      double min_abs = 0.0;
      const int neg = negativeEigenvalues(K, &min_abs);
      if (ldl.factor(t.v.data()) != SparseLdl::Status::kOk) continue;
      if (min_abs < 1e-6) continue;  // numerically singular: no inertia to compare
      ++accepted;
      EXPECT_EQ(ldl.negativeEigenvalues(), neg) << "trial " << trial << " values " << f;
      EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-6) << "trial " << trial << " values " << f;
    }
  }
  EXPECT_GT(accepted, 300);
}

// Ipopt's MA27 entry points (its HSL loader forwards them to what LSL_setMA27 installed).
extern "C" {
void ma27id_(int* icntl, double* cntl);
void ma27ad_(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep,
             int* iw1, int* nsteps, int* iflag, int* icntl, double* cntl, int* info, double* ops);
void ma27bd_(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw,
             int* liw, int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl,
             int* info);
void ma27cd_(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs,
             int* iw1, int* nsteps, int* icntl, double* cntl);
}

/** One MA27 solver as Ipopt's Ma27TSolverInterface drives it (its array sizes from INFO). */
struct Ma27Like {
  int n = 0, nz = 0, nsteps = 0, maxfrt = 0, la = 0, liw = 0;
  int icntl[30] = {}, info[20] = {};
  double cntl[5] = {};
  std::vector<int> irn, icn, iw, ikeep;
  std::vector<double> a;
  Ma27Like(int n_in, const Triplets& t) : n(n_in), nz(static_cast<int>(t.r.size())), irn(t.r), icn(t.c) {
    ma27id_(icntl, cntl);
    liw = 2 * (2 * nz + 3 * n + 1);
    iw.assign(liw, 0);
    ikeep.assign(3 * n, 0);
    std::vector<int> iw1(2 * n);
    int iflag = 0;
    double ops = 0.0;
    ma27ad_(&n, &nz, irn.data(), icn.data(), iw.data(), &liw, ikeep.data(), iw1.data(), &nsteps,
            &iflag, icntl, cntl, info, &ops);
    liw = std::max(2, 5 * info[5]);
    iw.assign(liw, 0);
    la = std::max(nz, 5 * info[4]);
    a.assign(la, 0.0);
  }
  int factor(const std::vector<double>& v, double pivtol = 1e-8) {
    std::copy(v.begin(), v.end(), a.begin());
    std::vector<int> iw1(2 * n);
    cntl[0] = pivtol;  // Ipopt's ma27_pivtol (raised up to ma27_pivtolmax = 1e-4)
    ma27bd_(&n, &nz, irn.data(), icn.data(), a.data(), &la, iw.data(), &liw, ikeep.data(), &nsteps,
            &maxfrt, iw1.data(), icntl, cntl, info);
    return info[0];
  }
  void solve(double* rhs) {
    std::vector<double> w(std::max(1, maxfrt));
    std::vector<int> iw1(std::max(1, nsteps));
    ma27cd_(&n, a.data(), &la, iw.data(), &liw, w.data(), &maxfrt, rhs, iw1.data(), &nsteps, icntl,
            cntl);
  }
};

TEST(SparseLdlInIpopt, Ma27EntryPointsFactorSolveAndRecover) {
  if (!sparseLdlAvailable()) GTEST_SKIP() << "built without Ipopt's HSL loader";
  registerSparseLdlWithIpopt();
  ASSERT_TRUE(sparseLdlRegistered());
  std::mt19937 rng(21);
  const Eigen::MatrixXd K = ocpKkt(6, 0.0, &rng);
  const int n = static_cast<int>(K.rows());
  const Triplets t = lowerTriplets(K);
  Ma27Like solver(n, t);
  EXPECT_EQ(solver.info[0], 0);
  // INFO(15) is the number of negative eigenvalues; MA27CD solves in place.
  ASSERT_EQ(solver.factor(t.v), 0);
  double min_abs = 0.0;
  EXPECT_EQ(solver.info[14], negativeEigenvalues(K, &min_abs));
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0), x = b;
  solver.solve(x.data());
  EXPECT_LT((K * x - b).norm() / b.norm(), 1e-9);
  // A singular matrix: IFLAG -5 (Ipopt regularises); then the next matrix factorises again.
  EXPECT_EQ(solver.factor(std::vector<double>(t.v.size(), 0.0)), -5);
  ASSERT_EQ(solver.factor(t.v), 0);
  EXPECT_EQ(solver.info[14], negativeEigenvalues(K, &min_abs));
  // The same solver used from another thread (a multi-threaded spinner, a moved controller)
  // while this thread has other solvers of other sizes: the handle is process-wide.
  std::vector<std::unique_ptr<Ma27Like>> others;
  for (int k = 0; k < 3; ++k) {
    const Eigen::MatrixXd Kk = ocpKkt(3 + k, 0.0, &rng);
    others.push_back(std::make_unique<Ma27Like>(static_cast<int>(Kk.rows()), lowerTriplets(Kk)));
  }
  int info0 = -99, neg = -1;
  Eigen::VectorXd y = b;
  std::thread other([&] {
    info0 = solver.factor(t.v);
    neg = solver.info[14];
    solver.solve(y.data());
  });
  other.join();
  EXPECT_EQ(info0, 0);
  EXPECT_EQ(neg, negativeEigenvalues(K, &min_abs));
  EXPECT_LT((K * y - b).norm() / b.norm(), 1e-9);
  // A handle whose slot was reused (more patterns than the table holds) is analysed again.
  std::vector<std::unique_ptr<Ma27Like>> many;
  for (int k = 0; k < 70; ++k) many.push_back(std::make_unique<Ma27Like>(n, t));
  ASSERT_EQ(solver.factor(t.v), 0);
  EXPECT_EQ(solver.info[14], negativeEigenvalues(K, &min_abs));
  x = b;
  solver.solve(x.data());
  EXPECT_LT((K * x - b).norm() / b.norm(), 1e-9);
}

MpcSettings loopSettings(const std::string& solver) {
  MpcSettings s = loadMpcSettings(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml");
  s.linear_solver = solver;
  s.time_budget_ms = 0.0;  // no dependence on the machine's speed
  s.tol = 1e-9;             // both loops converge tightly, so they must agree tightly
  s.acceptable_tol = 1e-9;
  s.ds_fov = s.auv_fov = true;
  return s;
}

TEST(SparseLdlInIpopt, ClosedLoopMatchesMumps) {
  if (!sparseLdlAvailable()) GTEST_SKIP() << "built without Ipopt's HSL loader";
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(3.5, 0.4, -2.3);
  x_auv(5) = M_PI;
  ModelPlant plant(veh, veh, x_auv, x_ds, 0.002);
  MpcController ldl(loopSettings("ldl"), veh, veh);
  MpcController mumps(loopSettings("mumps"), veh, veh);
  EXPECT_TRUE(sparseLdlRegistered());
  double worst_du = 0.0, worst_dj = 0.0;
  for (int k = 0; k < 40; ++k) {
    const MpcResult a = ldl.step(plant.time(), plant.auvState(), plant.dsState());
    const MpcResult b = mumps.step(plant.time(), plant.auvState(), plant.dsState());
    ASSERT_FALSE(a.used_fallback) << "step " << k << " " << toString(a.status);
    ASSERT_FALSE(b.used_fallback) << "step " << k << " " << toString(b.status);
    worst_du = std::max(worst_du, (a.command - b.command).cwiseAbs().maxCoeff());
    worst_dj = std::max(worst_dj, std::fabs(a.cost - b.cost) / std::max(1.0, std::fabs(b.cost)));
    plant.advance(0.02, a.command, Vec6::Zero());
  }
  EXPECT_LT(worst_du, 1e-4);  // [N], of commands up to 40 N
  EXPECT_LT(worst_dj, 1e-7);
}


/** `blocks` independent 3×3 blocks [[d, a, 0], [a, b, c], [0, c, e]] with random a, b, c, e of
 *  order 1: with d of order 1 the first row is a good 1×1 pivot (and is eliminated first: no
 *  fill); with d tiny it is still not singular, but eliminating it alone multiplies the block's
 *  other entries by ~1/d. */
Eigen::MatrixXd smallPivotBlocks(int blocks, double d, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * blocks, 3 * blocks);
  for (int k = 0; k < blocks; ++k) {
    const int o = 3 * k;
    const double a = u(rng), b = u(rng), c = u(rng), e = -u(rng);
    K(o, o) = d * u(rng);
    K(o + 1, o) = K(o, o + 1) = a;
    K(o + 1, o + 1) = b;
    K(o + 2, o + 1) = K(o + 1, o + 2) = c;
    K(o + 2, o + 2) = e;
  }
  return K;
}

/** Backward error of one unrefined solve (the factor's own accuracy), worst of 5 rhs. */
double unrefinedResidual(const Eigen::MatrixXd& K, const SparseLdl& ldl) {
  std::mt19937 rng(3);
  double worst = 0.0;
  for (int k = 0; k < 5; ++k) worst = std::max(worst, relativeResidual(K, ldl, &rng));
  return worst;
}

TEST(SparseLdl, RaisedPivotThresholdRepairsSmallPivots) {
  // Analysed on values where every first row is a good pivot, then factorised with d = 1e-7:
  // not singular, and the element growth (~1e7) is below the limit that forces a re-analysis,
  // so at Ipopt's default threshold (ma27_pivtol 1e-8) the 1×1 pivots stay.
  const Eigen::MatrixXd K0 = smallPivotBlocks(20, 1.0, 5), K = smallPivotBlocks(20, 1e-7, 5);
  const Triplets t0 = lowerTriplets(K0), t = lowerTriplets(K);
  const int n = static_cast<int>(K.rows()), nz = static_cast<int>(t.r.size());
  double error_at[2] = {0.0, 0.0};
  int pairs_at[2] = {0, 0};
  const double thresholds[2] = {1e-8, 1e-4};  // ma27_pivtol, then raised to ma27_pivtolmax
  for (int k = 0; k < 2; ++k) {
    SparseLdl::Options o;
    o.max_refinement = 0;  // the factor's own accuracy, not the refinement's
    o.verify_tol = 0.0;    // (whose absence the verification would catch and repair too)
    SparseLdl ldl(o);
    ldl.setPattern(n, nz, t0.r.data(), t0.c.data(), 1);
    ASSERT_EQ(ldl.factor(t0.v.data()), SparseLdl::Status::kOk);
    EXPECT_EQ(ldl.stats().pivots_2x2, 0);
    ldl.setPivotThreshold(thresholds[k]);
    ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk) << "threshold " << thresholds[k];
    double min_abs = 0.0;
    EXPECT_EQ(ldl.negativeEigenvalues(), negativeEigenvalues(K, &min_abs));
    error_at[k] = unrefinedResidual(K, ldl);
    pairs_at[k] = ldl.stats().pivots_2x2;
    EXPECT_EQ(ldl.stats().threshold_repairs, k == 0 ? 0 : 1) << "threshold " << thresholds[k];
  }
  // 1e-8: the 1×1 pivots d ~ 1e-7 pass, and the solve carries the growth.
  EXPECT_EQ(pairs_at[0], 0);
  EXPECT_GT(error_at[0], 1e-13);
  // 1e-4: they fail the test, are paired with their neighbour (one 2×2 pivot per block), and
  // the solve is accurate to rounding.
  EXPECT_EQ(pairs_at[1], 20);
  EXPECT_LT(error_at[1], 1e-15);
  EXPECT_LT(error_at[1], 1e-2 * error_at[0]);
}

TEST(SparseLdl, VerificationCatchesACorruptedFactorization) {
  std::mt19937 rng(17);
  const Eigen::MatrixXd K = ocpKkt(8, 0.0, &rng);
  const Triplets t = lowerTriplets(K);
  const int n = static_cast<int>(K.rows()), nz = static_cast<int>(t.r.size());
  double min_abs = 0.0;
  const int neg = negativeEigenvalues(K, &min_abs);
  {
    // Without the verification the corruption goes through: the solve misses by far more than
    // the verification allows (1e-10), refinement included.
    SparseLdl::Options o;
    o.verify_tol = 0.0;
    SparseLdl ldl(o);
    ldl.setPattern(n, nz, t.r.data(), t.c.data(), 1);
    ldl.corruptNextFactorizationsForTesting(1);
    ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
    EXPECT_GT(relativeResidual(K, ldl, &rng), 1e-9);
  }
  // With it (the default): a one-off corruption is caught and repaired by a fresh factorisation.
  SparseLdl ldl;
  ldl.setPattern(n, nz, t.r.data(), t.c.data(), 1);
  ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
  EXPECT_LT(ldl.lastVerifyError(), 1e-14);
  ldl.corruptNextFactorizationsForTesting(1);
  ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
  EXPECT_EQ(ldl.stats().verify_failures, 1);
  EXPECT_EQ(ldl.negativeEigenvalues(), neg);
  EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-14);
  // A factorisation that stays wrong is never handed out: the matrix is reported singular.
  ldl.corruptNextFactorizationsForTesting(2);
  EXPECT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kSingular);
  EXPECT_EQ(ldl.stats().verify_failures, 3);
  // And the next clean one is fine again.
  ASSERT_EQ(ldl.factor(t.v.data()), SparseLdl::Status::kOk);
  EXPECT_LT(relativeResidual(K, ldl, &rng), 1e-14);
}

TEST(SparseLdlInIpopt, Ma27HonoursCntlAndReportsEveryFailure) {
  if (!sparseLdlAvailable()) GTEST_SKIP() << "built without Ipopt's HSL loader";
  ASSERT_TRUE(registerSparseLdlWithIpopt());
  const Eigen::MatrixXd K0 = smallPivotBlocks(10, 1.0, 9), K = smallPivotBlocks(10, 1e-7, 9);
  const Triplets t0 = lowerTriplets(K0), t = lowerTriplets(K);
  const int n = static_cast<int>(K.rows());
  Ma27Like solver(n, t0);
  ASSERT_EQ(solver.factor(t0.v), 0);
  // CNTL(1) at Ipopt's ma27_pivtol keeps the analysis; raised, the small pivots are repaired.
  const SparseLdlIpoptCounters c0 = sparseLdlIpoptCounters();
  ASSERT_EQ(solver.factor(t.v), 0);
  EXPECT_EQ(sparseLdlIpoptCounters().threshold_repairs, c0.threshold_repairs);
  ASSERT_EQ(solver.factor(t.v, 1e-4), 0);
  EXPECT_EQ(sparseLdlIpoptCounters().threshold_repairs, c0.threshold_repairs + 1);
  double min_abs = 0.0;
  EXPECT_EQ(solver.info[14], negativeEigenvalues(K, &min_abs));
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0), x = b;
  solver.solve(x.data());
  EXPECT_LT((K * x - b).norm() / b.norm(), 1e-14);
  // A corrupted factorisation is caught (and repaired); one that stays wrong is INFO(1) = -5.
  injectSparseLdlFaultForTesting(SparseLdlFault::kCorruptFactor, 1);
  ASSERT_EQ(solver.factor(t.v, 1e-4), 0);
  EXPECT_EQ(sparseLdlIpoptCounters().verify_failures, c0.verify_failures + 1);
  x = b;
  solver.solve(x.data());
  EXPECT_LT((K * x - b).norm() / b.norm(), 1e-14);
  injectSparseLdlFaultForTesting(SparseLdlFault::kCorruptFactorAlways, 1);
  EXPECT_EQ(solver.factor(t.v, 1e-4), -5);
  injectSparseLdlFaultForTesting(SparseLdlFault::kNone, 0);
  // After a failed MA27BD there is no factorisation to solve with: MA27CD answers NaN (never a
  // step) and counts it.
  x = b;
  solver.solve(x.data());
  EXPECT_TRUE(x.array().isNaN().all());
  EXPECT_EQ(sparseLdlIpoptCounters().missing_handles, c0.missing_handles + 1);
  // A handle that MA27AD did not make is INFO(1) = -1 (Ipopt's SYMSOLVER_FATAL_ERROR).
  ASSERT_EQ(solver.factor(t.v), 0);
  const int saved = solver.ikeep[0];
  solver.ikeep[0] = 0;
  EXPECT_EQ(solver.factor(t.v), -1);
  solver.ikeep[0] = saved;
  ASSERT_EQ(solver.factor(t.v), 0);
  x = b;
  solver.solve(x.data());
  EXPECT_LT((K * x - b).norm() / b.norm(), 1e-14);
}

MpcSettings faultSettings() {
  MpcSettings s = loadMpcSettings(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml");
  s.linear_solver = "ldl";
  s.time_budget_ms = 0.0;  // no dependence on the machine's speed
  s.ds_fov = s.auv_fov = true;
  return s;
}

TEST(SparseLdlInIpopt, WrongStepsAreCaughtWithFastStepComputation) {
  if (!sparseLdlAvailable()) GTEST_SKIP() << "built without Ipopt's HSL loader";
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  MpcSettings s = faultSettings();
  ASSERT_TRUE(s.fast_step_computation) << "config/mpc.yaml: the check below is what allows it";
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(3.5, 0.4, -2.3);
  x_auv(5) = M_PI;
  ModelPlant plant(veh, veh, x_auv, x_ds, 0.002);
  // Two controllers on the same states; only the first one's factorisations are corrupted.
  MpcController faulty(s, veh, veh), clean(s, veh, veh);
  for (int k = 0; k < 12; ++k) {
    const SparseLdlIpoptCounters c0 = sparseLdlIpoptCounters();
    // Every third period: each of its first 3 factorisations comes out wrong once.
    if (k % 3 == 1) injectSparseLdlFaultForTesting(SparseLdlFault::kCorruptFactor, 3);
    const MpcResult a = faulty.step(plant.time(), plant.auvState(), plant.dsState());
    injectSparseLdlFaultForTesting(SparseLdlFault::kNone, 0);
    const SparseLdlIpoptCounters c1 = sparseLdlIpoptCounters();
    if (k % 3 == 1) {
      // Corrupted factorisations were caught (one whose first attempt was repaired for another
      // reason never reached the verification).
      EXPECT_GE(c1.verify_failures - c0.verify_failures, 1) << "step " << k;
    } else {
      EXPECT_EQ(c1.verify_failures, c0.verify_failures);  // none in clean solves
    }
    const MpcResult b = clean.step(plant.time(), plant.auvState(), plant.dsState());
    ASSERT_FALSE(a.used_fallback) << "step " << k << " " << toString(a.status);
    ASSERT_FALSE(b.used_fallback) << "step " << k << " " << toString(b.status);
    // The repaired factorisations give the clean steps: the same iterations and the same
    // command to the solver's tolerance (a re-analysis orders and pairs the pivots anew, from
    // other values, so the steps differ by rounding; the solves stop at tol 1e-6 on iterates
    // that differ by it: below a milli-newton on thrusts of tens of newtons).
    EXPECT_EQ(a.iterations, b.iterations) << "step " << k;
    EXPECT_LT((a.command - b.command).cwiseAbs().maxCoeff(), 1e-3) << "step " << k;
    plant.advance(s.dt, b.command, Vec6::Zero());
  }
  // Factorisations that stay wrong: Ipopt sees singular matrices, regularises in vain and the
  // solve fails; the controller falls back to a finite command within the bounds.
  injectSparseLdlFaultForTesting(SparseLdlFault::kCorruptFactorAlways, 100000);
  const MpcResult bad = faulty.step(plant.time(), plant.auvState(), plant.dsState());
  injectSparseLdlFaultForTesting(SparseLdlFault::kNone, 0);
  EXPECT_TRUE(bad.used_fallback) << toString(bad.status);
  EXPECT_FALSE(bad.status == SolveStatus::kSolved || bad.status == SolveStatus::kAcceptable);
  EXPECT_TRUE(bad.command.allFinite());
  EXPECT_LE(bad.command.cwiseAbs().maxCoeff(), veh.params.thrust_max);
  // Solves that find no factorisation (MA27CD answers NaN): the solve fails, never a zero step.
  const SparseLdlIpoptCounters c1 = sparseLdlIpoptCounters();
  injectSparseLdlFaultForTesting(SparseLdlFault::kLoseHandle, 100000);
  const MpcResult lost = faulty.step(plant.time(), plant.auvState(), plant.dsState());
  injectSparseLdlFaultForTesting(SparseLdlFault::kNone, 0);
  EXPECT_GT(sparseLdlIpoptCounters().missing_handles, c1.missing_handles);
  EXPECT_TRUE(lost.used_fallback) << toString(lost.status);
  EXPECT_FALSE(lost.status == SolveStatus::kSolved || lost.status == SolveStatus::kAcceptable);
  EXPECT_TRUE(lost.command.allFinite());
  // The controller recovers on the next period.
  const MpcResult next = faulty.step(plant.time(), plant.auvState(), plant.dsState());
  EXPECT_FALSE(next.used_fallback) << toString(next.status);
}

}  // namespace
