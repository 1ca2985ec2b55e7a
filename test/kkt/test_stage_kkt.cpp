// StageKkt (stage_kkt.h): the OCP's KKT matrix factorised stage-wise. Solves and inertia against
// dense linear algebra on random matrices with the OCP's pattern (Ipopt's augmented system),
// the cases it must refuse or report (indefinite reduced Hessian, a singular pivot, δ_c on the
// dynamics rows, an entry outside the structure), and the MPC's solves with it against SparseLdl.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <vector>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/kkt/ipopt_ldl.h"
#include "auv_docking/kkt/stage_kkt.h"
#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"

using namespace auv_docking;

namespace {

struct Kkt {
  OcpKktLayout lay;
  Eigen::MatrixXd K;  ///< dense, symmetric
  std::vector<int> r, c;  ///< 1-based lower triplets of the pattern
  std::vector<double> v;
};

struct Build {
  double hessian_shift = 1.0;   ///< added to the input Hessians' diagonal (negative: indefinite)
  double delta_c = 0.0;         ///< −δ_c on every multiplier row
  bool singular_pair = false;   ///< one inequality pair all zero
};

/** A random matrix with the OCP's structure (stage_kkt.h), its pattern including zero-valued
 *  structural entries. */
Kkt randomKkt(const OcpKktLayout& lay, unsigned seed, const Build& opt = {}) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::uniform_real_distribution<double> Pos(0.1, 2.0);
  const int nx = 12, nu = 8, ph = lay.ph, ch = lay.ch, se = lay.slacks_per_step,
            nd = lay.ineq_rows_per_step;
  const int nU = nu * ch, nXv = nx * ph, nE = se * ph, nVar = nU + nXv + nE, nD = nd * ph, nC = nx * ph;
  const int n = lay.kktDimension();
  Kkt k;
  k.lay = lay;
  k.K = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXi pat = Eigen::MatrixXi::Zero(n, n);
  auto put = [&](int i, int j, double val) {
    k.K(i, j) = val;
    k.K(j, i) = val;
    pat(std::max(i, j), std::min(i, j)) = 1;
  };
  auto uI = [&](int kk, int a) { return nu * kk + a; };
  auto xI = [&](int i, int a) { return nU + nx * (i - 1) + a; };
  auto eI = [&](int i, int a) { return nU + nXv + se * (i - 1) + a; };
  auto sI = [&](int i, int a) { return nVar + nd * (i - 1) + a; };
  auto lI = [&](int i, int a) { return nVar + nD + nx * (i - 1) + a; };
  auto yI = [&](int i, int a) { return nVar + nD + nC + nd * (i - 1) + a; };
  auto q = [&](int kk) { return std::min(kk, ch - 1); };
  for (int kk = 0; kk < ch; ++kk) {  // input Hessians (Δu couples neighbours)
    Eigen::MatrixXd G = Eigen::MatrixXd::NullaryExpr(nu, nu, [&]() { return U(gen); });
    Eigen::MatrixXd R = 0.3 * G * G.transpose() + opt.hessian_shift * Eigen::MatrixXd::Identity(nu, nu);
    for (int a = 0; a < nu; ++a)
      for (int b = 0; b <= a; ++b) put(uI(kk, a), uI(kk, b), R(a, b));
    if (kk >= 1)
      for (int a = 0; a < nu; ++a)
        for (int b = 0; b < nu; ++b) put(uI(kk, a), uI(kk - 1, b), 0.03 * U(gen));
  }
  for (int i = 1; i <= ph; ++i) {
    Eigen::MatrixXd G = Eigen::MatrixXd::NullaryExpr(nx, nx, [&]() { return U(gen); });
    Eigen::MatrixXd Q = 0.2 * G * G.transpose();  // positive semidefinite, near singular
    for (int a = 0; a < nx; ++a)
      for (int b = 0; b <= a; ++b) put(xI(i, a), xI(i, b), Q(a, b));
    if (i <= ph - 1)
      for (int a = 0; a < nx; ++a)
        for (int b = 0; b < nu; ++b) put(xI(i, a), uI(q(i), b), 0.05 * U(gen));
    for (int a = 0; a < se; ++a) put(eI(i, a), eI(i, a), Pos(gen));  // slack barrier terms
    for (int j = 0; j < nd; ++j) {
      const bool zero = opt.singular_pair && i == 2 && j == 0;
      put(sI(i, j), sI(i, j), zero ? 0.0 : (j == 1 ? 0.0 : Pos(gen) * 10.0));  // one free row
      put(yI(i, j), sI(i, j), zero ? 0.0 : -1.0);
      put(yI(i, j), yI(i, j), -opt.delta_c);
      for (int a = 0; a < nx; ++a) put(yI(i, j), xI(i, a), (a % 3 == j % 3) ? U(gen) : 0.0);
      if (se > 0) put(yI(i, j), eI(i, j % se), -1.0);
    }
    for (int a = 0; a < nx; ++a) {
      put(lI(i, a), xI(i, a), 1.0);
      put(lI(i, a), lI(i, a), -opt.delta_c);
      if (i >= 2)
        for (int b = 0; b < nx; ++b) put(lI(i, a), xI(i - 1, b), -((a == b ? 1.0 : 0.0) + 0.05 * U(gen)));
      for (int b = 0; b < nu; ++b) put(lI(i, a), uI(q(i - 1), b), -0.02 * U(gen));
    }
  }
  for (int j = 0; j < n; ++j)
    for (int i = j; i < n; ++i)
      if (pat(i, j)) {
        k.r.push_back(i + 1);
        k.c.push_back(j + 1);
        k.v.push_back(k.K(i, j));
      }
  return k;
}

int negativeEigenvalues(const Eigen::MatrixXd& K) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K);
  int neg = 0;
  for (int i = 0; i < K.rows(); ++i) neg += es.eigenvalues()(i) < 0.0 ? 1 : 0;
  return neg;
}

OcpKktLayout smallLayout(int ph = 6, int ch = 4, int se = 3, int nd = 4) {
  OcpKktLayout l;
  l.ph = ph;
  l.ch = ch;
  l.slacks_per_step = se;
  l.ineq_rows_per_step = nd;
  return l;
}

}  // namespace

TEST(StageKkt, SolvesMatchDenseAndTheInertiaIsSylvesters) {
  // Layouts with and without held inputs, slacks and inequality rows.
  const std::vector<OcpKktLayout> layouts = {smallLayout(), smallLayout(5, 5, 2, 3), smallLayout(7, 1, 0, 2),
                                             smallLayout(4, 2, 0, 0), smallLayout(6, 4, 4, 3),
                                             smallLayout(10, 6, 12, 12)};
  for (std::size_t li = 0; li < layouts.size(); ++li) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const Kkt k = randomKkt(layouts[li], seed + 10 * li);
      StageKkt s;
      ASSERT_TRUE(s.analyse(k.lay, k.K.rows(), k.v.size(), k.r.data(), k.c.data(), 1)) << li;
      ASSERT_EQ(s.factor(k.v.data()), StageKkt::Status::kOk) << "layout " << li << " seed " << seed;
      const int m = k.lay.numEqualities() + k.lay.numInequalities();
      EXPECT_EQ(s.negativeEigenvalues(), m);
      EXPECT_EQ(negativeEigenvalues(k.K), m);
      std::mt19937 gen(seed);
      std::uniform_real_distribution<double> U(-1.0, 1.0);
      const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(k.K.rows(), [&]() { return U(gen); });
      EXPECT_LE(s.lastVerifyError(), 1e-10);
      Eigen::VectorXd x = b;
      s.solve(x.data());
      const Eigen::VectorXd ref = k.K.fullPivLu().solve(b);
      EXPECT_LT((k.K * x - b).lpNorm<Eigen::Infinity>(), 1e-10 * (1.0 + b.lpNorm<Eigen::Infinity>()))
          << "layout " << li << " seed " << seed;
      EXPECT_LT((x - ref).lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + ref.lpNorm<Eigen::Infinity>()))
          << "layout " << li << " seed " << seed;
    }
  }
}

TEST(StageKkt, AnIndefiniteReducedHessianIsReportedAsWrongInertia) {
  Build opt;
  opt.hessian_shift = -3.0;  // input Hessians indefinite
  const Kkt k = randomKkt(smallLayout(), 5, opt);
  const int m = k.lay.numEqualities() + k.lay.numInequalities();
  ASSERT_GT(negativeEigenvalues(k.K), m);  // the dense truth: too many negative eigenvalues
  StageKkt s;
  ASSERT_TRUE(s.analyse(k.lay, k.K.rows(), k.v.size(), k.r.data(), k.c.data(), 1));
  EXPECT_EQ(s.factor(k.v.data()), StageKkt::Status::kWrongInertia);
  EXPECT_GT(s.negativeEigenvalues(), m);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(k.K.rows());
  s.solve(x.data());  // no factor to solve with: NaN, never a step
  EXPECT_TRUE(std::isnan(x(0)));
}

TEST(StageKkt, ASingularPivotIsReportedNotHidden) {
  Build opt;
  opt.singular_pair = true;  // an inequality row whose slack and multiplier rows are all zero
  const Kkt k = randomKkt(smallLayout(), 6, opt);
  StageKkt s;
  ASSERT_TRUE(s.analyse(k.lay, k.K.rows(), k.v.size(), k.r.data(), k.c.data(), 1));
  EXPECT_EQ(s.factor(k.v.data()), StageKkt::Status::kSingular);
}

TEST(StageKkt, RegularisedDynamicsRowsAndNonFiniteValuesAreLeftToSparseLdl) {
  Build opt;
  opt.delta_c = 1e-8;
  const Kkt k = randomKkt(smallLayout(), 7, opt);
  StageKkt s;
  ASSERT_TRUE(s.analyse(k.lay, k.K.rows(), k.v.size(), k.r.data(), k.c.data(), 1));
  EXPECT_EQ(s.factor(k.v.data()), StageKkt::Status::kNotApplicable);
  const Kkt k2 = randomKkt(smallLayout(), 8);
  ASSERT_TRUE(s.analyse(k2.lay, k2.K.rows(), k2.v.size(), k2.r.data(), k2.c.data(), 1));
  std::vector<double> bad = k2.v;
  bad[3] = std::nan("");
  EXPECT_EQ(s.factor(bad.data()), StageKkt::Status::kSingular);
  EXPECT_EQ(s.factor(k2.v.data()), StageKkt::Status::kOk);  // and the next good matrix factorises
}

TEST(StageKkt, AWrongFactorisationIsCaughtByItsVerificationAndNeverHandedOut) {
  const Kkt k = randomKkt(smallLayout(), 11);
  StageKkt s;
  ASSERT_TRUE(s.analyse(k.lay, k.K.rows(), k.v.size(), k.r.data(), k.c.data(), 1));
  s.corruptNextFactorizationsForTesting(1);
  EXPECT_EQ(s.factor(k.v.data()), StageKkt::Status::kSingular);  // the inertia was right, the factor not
  EXPECT_GT(s.lastVerifyError(), 1e-10);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(k.K.rows(), -1.0, 1.0);
  Eigen::VectorXd x = b;
  s.solve(x.data());  // not factorised: NaN, never a step
  EXPECT_TRUE(std::isnan(x(0)));
  ASSERT_EQ(s.factor(k.v.data()), StageKkt::Status::kOk);  // the next factorisation is clean
  x = b;
  s.solve(x.data());
  EXPECT_LT((k.K * x - b).lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(StageKkt, APatternOutsideTheStructureIsNotTaken) {
  const Kkt k = randomKkt(smallLayout(), 9);
  StageKkt s;
  // A coupling between x_1 and x_3 (no stage structure has it).
  std::vector<int> r = k.r, c = k.c;
  r.push_back(8 * 4 + 12 * 2 + 1);
  c.push_back(8 * 4 + 1);
  std::vector<double> v = k.v;
  v.push_back(0.0);
  EXPECT_FALSE(s.analyse(k.lay, k.K.rows(), static_cast<int>(v.size()), r.data(), c.data(), 1));
  EXPECT_FALSE(s.analysed());
  // The wrong size.
  EXPECT_FALSE(s.analyse(k.lay, k.K.rows() + 1, k.v.size(), k.r.data(), k.c.data(), 1));
  // A layout that is not the OCP's (state dimension).
  OcpKktLayout other = k.lay;
  other.nx = 13;
  EXPECT_FALSE(s.analyse(other, k.K.rows(), k.v.size(), k.r.data(), k.c.data(), 1));
}

namespace {

/** The closed loops of the tests below: the shipped configuration with ldl, no budget, a tight
 *  tolerance, and the plant at the default start. */
struct Loop {
  VehicleConfig veh;
  MpcSettings settings;
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
};

Loop defaultLoop() {
  const std::string root = AUV_DOCKING_SOURCE_DIR;
  Loop l;
  l.veh = loadVehicleConfig(root + "/config/bluerov2_heavy.yaml");
  l.settings = loadMpcSettings(root + "/config/mpc.yaml");
  l.settings.linear_solver = "ldl";
  l.settings.time_budget_ms = 0.0;
  l.settings.tol = l.settings.acceptable_tol = 1e-9;
  l.x_ds(2) = -2.0;
  l.x_auv.head<3>() = Vec3(3.5, 0.4, -2.3);
  l.x_auv(5) = M_PI;
  return l;
}

}  // namespace

TEST(StageKkt, TheClosedLoopSolvesTheSameWithAndWithoutIt) {
  if (!sparseLdlAvailable()) GTEST_SKIP() << "built without Ipopt's HSL loader";
  const Loop l = defaultLoop();
  const VehicleConfig& veh = l.veh;
  const MpcSettings& s = l.settings;
  ASSERT_TRUE(s.stage_kkt);  // the shipped configuration factorises stage-wise
  MpcSettings off = s;
  off.stage_kkt = false;
  ModelPlant plant(veh, veh, l.x_auv, l.x_ds, 0.002);
  MpcController with(s, veh, veh), without(off, veh, veh);
  double worst_du = 0.0;
  std::int64_t stage_with = 0, stage_without = 0;
  for (int k = 0; k < 40; ++k) {
    std::int64_t before = sparseLdlIpoptCounters().stage_factorizations;
    const MpcResult a = with.step(plant.time(), plant.auvState(), plant.dsState());
    stage_with += sparseLdlIpoptCounters().stage_factorizations - before;
    before = sparseLdlIpoptCounters().stage_factorizations;
    const MpcResult b = without.step(plant.time(), plant.auvState(), plant.dsState());
    stage_without += sparseLdlIpoptCounters().stage_factorizations - before;
    ASSERT_FALSE(a.used_fallback) << "step " << k << " " << toString(a.status);
    ASSERT_FALSE(b.used_fallback) << "step " << k << " " << toString(b.status);
    EXPECT_EQ(a.iterations, b.iterations) << "step " << k;
    worst_du = std::max(worst_du, (a.command - b.command).cwiseAbs().maxCoeff());
    plant.advance(0.02, a.command, Vec6::Zero());
  }
  EXPECT_GT(stage_with, 40);     // every solve's factorisations, all but a rare fallback
  EXPECT_EQ(stage_without, 0);
  // [N], of commands up to 40 N: the same solves to rounding (amplified by the KKT systems'
  // conditioning at tol 1e-9; the cross-check against MUMPS allows 1e-4 N).
  EXPECT_LT(worst_du, 2e-5);
}

TEST(StageKkt, InIpoptAWrongStageFactorisationIsAnsweredBySparseLdl) {
  if (!sparseLdlAvailable()) GTEST_SKIP() << "built without Ipopt's HSL loader";
  const Loop l = defaultLoop();
  const VehicleConfig& veh = l.veh;
  const MpcSettings& s = l.settings;
  ModelPlant plant(veh, veh, l.x_auv, l.x_ds, 0.002);
  MpcController faulty(s, veh, veh), clean(s, veh, veh);
  double worst_du = 0.0;
  std::int64_t caught = 0;
  for (int k = 0; k < 10; ++k) {
    const MpcResult b = clean.step(plant.time(), plant.auvState(), plant.dsState());
    injectSparseLdlFaultForTesting(SparseLdlFault::kCorruptStageFactor, 1000);
    const std::int64_t before = sparseLdlIpoptCounters().verify_failures;
    const MpcResult a = faulty.step(plant.time(), plant.auvState(), plant.dsState());
    caught += sparseLdlIpoptCounters().verify_failures - before;
    injectSparseLdlFaultForTesting(SparseLdlFault::kNone, 0);
    ASSERT_FALSE(a.used_fallback) << "step " << k << " " << toString(a.status);
    EXPECT_EQ(a.iterations, b.iterations) << "step " << k;
    ASSERT_FALSE(b.used_fallback) << "step " << k << " " << toString(b.status);
    worst_du = std::max(worst_du, (a.command - b.command).cwiseAbs().maxCoeff());
    plant.advance(0.02, b.command, Vec6::Zero());
  }
  EXPECT_GE(caught, 10);  // every corrupted factorisation was caught (at least one per solve)
  EXPECT_LT(worst_du, 1e-4);  // [N]: SparseLdl's answers, as in the cross-check against MUMPS
}
