// DockingNlp (docs/ocp.md as an Ipopt TNLP): derivatives against finite differences and Ipopt's own
// derivative checker (with and without the approach corridor's rows), structure, the corridor's
// slacks, held inputs, thrust bounds and the cost at the solution.
#include <gtest/gtest.h>

#include <IpIpoptApplication.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/approach_corridor.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/mpc/docking_nlp.h"
#include "mpc_test_util.h"

using namespace auv_docking;

namespace {

struct Variant {
  Integrator integrator;
  bool soft;
  bool ds_fov;
  bool auv_fov;
  bool copies = true;  ///< held inputs as tied copies (true) or eliminated (false)
  ModelKind model = ModelKind::kFossen;  ///< the prediction model
  bool corridor = false;  ///< the approach corridor's two rows (always slacked)
  int corridor_interval = 1;  ///< steps between the corridor's (step_spacing = this × dt)
  bool attitude = false;  ///< the attitude envelope's two rows (always slacked)
};

MpcModelOptions optionsOf(const Variant& v) {
  return v.model == ModelKind::kThesis ? thesisModel() : fossenModel(0.05);
}

std::string variantName(const Variant& v) {
  return std::string(v.integrator == Integrator::kRk4 ? "rk4" : "euler") + (v.soft ? "_soft" : "_hard") +
         (v.ds_fov ? "_ds" : "") + (v.auv_fov ? "_auv" : "") + (v.copies ? "" : "_eliminated") +
         "_" + toString(v.model) + (v.corridor ? "_corridor" : "") +
         (v.corridor_interval > 1 ? "_every" + std::to_string(v.corridor_interval) : "") +
         (v.attitude ? "_attitude" : "");
}

/** The approach corridor of the default vehicles (docs/physical_docking.md#approach-corridor),
 *  and the point it holds, the default AUV connector. */
ApproachCorridor defaultCorridor() {
  const VehicleConfig veh;
  ApproachCorridorSettings a;
  a.enabled = true;
  return makeApproachCorridor(a, veh.docking, veh.collision.geometry.receptacle,
                              veh.collision.geometry.probe_radius);
}
const Vec3 kCorridorPoint = DockingGeometry().auv_connector_in_auv.p;

/** The corridor slacks' L1 weight in the tests: unlike ρ, so that a mix-up shows. */
constexpr double kCorridorPenalty = 320.0;
/** The attitude slacks' L1 weight in the tests, unlike both. */
constexpr double kAttitudePenalty = 170.0;

MpcSettings smallSettings(const Variant& v, int ph = 6, int ch = 4) {
  MpcSettings s;
  s.horizon = ph;
  s.control_horizon = ch;
  s.dt = 0.05;
  s.integrator = v.integrator;
  s.soft = v.soft;
  s.ds_fov = v.ds_fov;
  s.auv_fov = v.auv_fov;
  s.soft_penalty = 50.0;
  s.input_weight = 1e-3;
  s.held_input_copies = v.copies;
  s.approach_corridor.enabled = v.corridor;
  s.approach_corridor.penalty = kCorridorPenalty;
  s.approach_corridor.step_spacing = v.corridor_interval * s.dt;
  s.attitude.enabled = v.attitude;
  s.attitude.max_roll = 0.1;  // below the scenes' angles, so that the rows are active
  s.attitude.max_pitch = 0.12;
  s.attitude.penalty = kAttitudePenalty;
  return s;
}

/** The NLP of a variant (with the default corridor when it is on). */
DockingNlp* newNlp(const Variant& v, const MpcModel& model) {
  return new DockingNlp(smallSettings(v), model, CameraParams(), defaultCorridor(), kCorridorPoint);
}

/** Fill the NLP with the data of the default scene (docs/scenarios.md#start-states: DS near
 *  (0,0,−2) yaw 0, drifting), the AUV at x0, and a guess near the zero-input rollout, perturbed by
 *  `seed`. */
void fillScene(DockingNlp& nlp, const MpcModel& model, const Vec12& x0, unsigned seed,
               Eigen::MatrixXd* u_guess = nullptr, Eigen::MatrixXd* x_guess = nullptr) {
  const CameraParams cam;
  const DockingGeometry geo;
  const Pose dp_in_ds = geo.dockedPoseInDs();
  std::mt19937 rng(seed);
  const int ph = nlp.horizon(), ch = nlp.controlHorizon();
  Eigen::MatrixXd refs(kNx, ph);
  for (int i = 1; i <= ph; ++i) {
    Vec12 x_ds = Vec12::Zero();
    x_ds.segment<3>(0) = Vec3(0.02 * i, -0.01 * i, -2.0 + 0.03 * i);
    x_ds.segment<3>(3) = Vec3(0.02, -0.03, 0.05 + 0.01 * i);
    x_ds.segment<3>(6) = Vec3(0.1, -0.05, 0.15);
    x_ds.segment<3>(9) = Vec3(0.01, 0.0, 0.02);
    refs.col(i - 1) = dockedPoseState(x_ds, dp_in_ds);
    nlp.setDsPyramid(i, fovPyramid(poseOf(x_ds), cam));
    nlp.setDsPosition(i, x_ds.segment<3>(0));
    if (nlp.corridor()) {  // as MpcController sets it: the DS connector's position and velocity
      const Pose ds = poseOf(x_ds);
      const Vec3 throat_in_ds = geo.ds_connector_in_ds.p;
      nlp.setCorridor(i, ds.p + ds.R() * throat_in_ds,
                      ds.R() * (x_ds.segment<3>(6) + x_ds.segment<3>(9).cross(throat_in_ds)), ds.R());
    }
  }
  unwrapReferenceAngles(x0.segment<3>(3), refs);
  for (int i = 1; i <= ph; ++i) nlp.setReference(i, refs.col(i - 1));
  nlp.setInitialState(x0);
  DiscreteModel dm(model, 0.05, Integrator::kEuler);
  test::setNoisyRolloutGuess(nlp, dm, x0, ch, ph, rng, u_guess, x_guess);
}

Vec12 sceneStart(int which) {
  Vec12 x0 = Vec12::Zero();
  if (which == 0) {
    x0 << 3.5, 0.4, -2.3, 0.0, 0.0, M_PI, 0, 0, 0, 0, 0, 0;  // Default start (docs/scenarios.md)
  } else if (which == 1) {
    x0 << 2.0, -0.3, -1.8, 0.1, -0.15, -3.0, 0.3, -0.1, 0.2, 0.05, -0.1, 0.2;  // moving, yaw near −π
  } else {
    x0 << 1.3, 0.1, -2.05, -0.2, 0.25, 2.8, -0.2, 0.3, -0.1, -0.2, 0.1, -0.3;
  }
  return x0;
}

/** A point z of the NLP (the guess plus noise, slacks positive). */
std::vector<double> randomPoint(DockingNlp& nlp, unsigned seed) {
  const int n = nlp.numVariables(), m = nlp.numConstraints();
  std::vector<double> z(n), zl(n), zu(n), lam(m);
  nlp.get_starting_point(n, true, z.data(), false, zl.data(), zu.data(), m, false, lam.data());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int j = 0; j < n; ++j) z[j] += 0.01 * uni(rng);
  if (nlp.slacksPerStep() > 0) {
    for (int j = nlp.slackIndex(1); j < n; ++j) z[j] = 0.1 + 0.05 * uni(rng);
  }
  return z;
}

Eigen::MatrixXd denseJacobian(DockingNlp& nlp, const std::vector<double>& z) {
  const int n = nlp.numVariables(), m = nlp.numConstraints(), nnz = nlp.numJacobianNonzeros();
  std::vector<Ipopt::Index> r(nnz), c(nnz);
  std::vector<double> v(nnz);
  nlp.eval_jac_g(n, z.data(), true, m, nnz, r.data(), c.data(), nullptr);
  nlp.eval_jac_g(n, z.data(), true, m, nnz, nullptr, nullptr, v.data());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
  for (int k = 0; k < nnz; ++k) J(r[k], c[k]) += v[k];
  return J;
}

Eigen::VectorXd gradient(DockingNlp& nlp, const std::vector<double>& z) {
  Eigen::VectorXd g(nlp.numVariables());
  nlp.eval_grad_f(nlp.numVariables(), z.data(), true, g.data());
  return g;
}

Eigen::VectorXd constraints(DockingNlp& nlp, const std::vector<double>& z) {
  Eigen::VectorXd g(nlp.numConstraints());
  nlp.eval_g(nlp.numVariables(), z.data(), true, nlp.numConstraints(), g.data());
  return g;
}

class DockingNlpDerivatives : public ::testing::TestWithParam<Variant> {};

}  // namespace

TEST_P(DockingNlpDerivatives, ObjectiveGradientMatchesFiniteDifferences) {
  const Variant v = GetParam();
  const MpcModel model{VehicleParams(), optionsOf(v)};
  Ipopt::SmartPtr<DockingNlp> owner = newNlp(v, model);
  DockingNlp& nlp = *owner;
  for (int scene = 0; scene < 3; ++scene) {
    fillScene(nlp, model, sceneStart(scene), 10 + scene);
    std::vector<double> z = randomPoint(nlp, 20 + scene);
    const Eigen::VectorXd g = gradient(nlp, z);
    for (int j = 0; j < nlp.numVariables(); ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
      std::vector<double> zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      double fp, fm;
      nlp.eval_f(nlp.numVariables(), zp.data(), true, fp);
      nlp.eval_f(nlp.numVariables(), zm.data(), true, fm);
      const double fd = (fp - fm) / (2 * h);
      EXPECT_NEAR(g(j), fd, 1e-5 * std::max(1.0, std::abs(fd))) << variantName(v) << " var " << j;
    }
    // eval_f is J of docs/ocp.md written term by term (at a point whose held copies are tied).
    for (int k = nlp.controlHorizon(); k < nlp.horizon(); ++k)
      for (int a = 0; a < 8; ++a) z[nlp.uIndex(k) + a] = z[nlp.uIndex(k - 1) + a];
    double f;
    nlp.eval_f(nlp.numVariables(), z.data(), true, f);
    EXPECT_NEAR(f, nlp.costDirect(z.data()), 1e-9 * std::max(1.0, std::abs(f)));
  }
}

TEST_P(DockingNlpDerivatives, ConstraintJacobianMatchesFiniteDifferences) {
  const Variant v = GetParam();
  const MpcModel model{VehicleParams(), optionsOf(v)};
  Ipopt::SmartPtr<DockingNlp> owner = newNlp(v, model);
  DockingNlp& nlp = *owner;
  for (int scene = 0; scene < 3; ++scene) {
    fillScene(nlp, model, sceneStart(scene), 30 + scene);
    std::vector<double> z = randomPoint(nlp, 40 + scene);
    const Eigen::MatrixXd J = denseJacobian(nlp, z);
    Eigen::MatrixXd J_fd(nlp.numConstraints(), nlp.numVariables());
    for (int j = 0; j < nlp.numVariables(); ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
      std::vector<double> zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      J_fd.col(j) = (constraints(nlp, zp) - constraints(nlp, zm)) / (2 * h);
    }
    const double err = (J - J_fd).cwiseAbs().maxCoeff();
    EXPECT_LT(err, 1e-6 * std::max(1.0, J.cwiseAbs().maxCoeff())) << variantName(v);
  }
}

TEST_P(DockingNlpDerivatives, LagrangianHessianMatchesFiniteDifferences) {
  const Variant v = GetParam();
  const MpcModel model{VehicleParams(), optionsOf(v)};
  Ipopt::SmartPtr<DockingNlp> owner = newNlp(v, model);
  DockingNlp& nlp = *owner;
  const int n = nlp.numVariables(), m = nlp.numConstraints(), nnz = nlp.numHessianNonzeros();
  std::vector<Ipopt::Index> r(nnz), c(nnz);
  nlp.eval_h(n, nullptr, true, 1.0, m, nullptr, true, nnz, r.data(), c.data(), nullptr);
  std::set<std::pair<int, int>> seen;
  for (int k = 0; k < nnz; ++k) {
    ASSERT_GE(r[k], c[k]) << "Hessian entry above the diagonal";
    ASSERT_TRUE(seen.insert({r[k], c[k]}).second) << "duplicate Hessian entry " << r[k] << "," << c[k];
  }
  for (int scene = 0; scene < 3; ++scene) {
    fillScene(nlp, model, sceneStart(scene), 50 + scene);
    std::vector<double> z = randomPoint(nlp, 60 + scene);
    std::mt19937 rng(70 + scene);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    Eigen::VectorXd lambda(m);
    for (int k = 0; k < m; ++k) lambda(k) = uni(rng);
    const double sigma = 0.7;
    std::vector<double> vals(nnz);
    nlp.eval_h(n, z.data(), true, sigma, m, lambda.data(), true, nnz, nullptr, nullptr, vals.data());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (int k = 0; k < nnz; ++k) {
      H(r[k], c[k]) += vals[k];
      if (r[k] != c[k]) H(c[k], r[k]) += vals[k];
    }
    // ∇L = σ∇f + Jᵀλ, differentiated numerically.
    auto gradL = [&](const std::vector<double>& zz) {
      return Eigen::VectorXd(sigma * gradient(nlp, zz) + denseJacobian(nlp, zz).transpose() * lambda);
    };
    Eigen::MatrixXd H_fd(n, n);
    for (int j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
      std::vector<double> zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      H_fd.col(j) = (gradL(zp) - gradL(zm)) / (2 * h);
    }
    const double err = (H - H_fd).cwiseAbs().maxCoeff();
    EXPECT_LT(err, 1e-5 * std::max(1.0, H.cwiseAbs().maxCoeff())) << variantName(v) << " scene " << scene;
  }
}

TEST_P(DockingNlpDerivatives, IpoptSecondOrderDerivativeCheckerFindsNoError) {
  const Variant v = GetParam();
  const MpcModel model{VehicleParams(), optionsOf(v)};
  for (int scene = 0; scene < 3; ++scene) {
    Ipopt::SmartPtr<DockingNlp> nlp = newNlp(v, model);
    fillScene(*nlp, model, sceneStart(scene), 80 + scene);
    const std::string out =
        test::runDerivativeChecker(nlp, "derivcheck_" + variantName(v) + ".txt");
    // The checker prints a summary line, and one line starting with '*' per mismatch.
    ASSERT_NE(out.find("Starting derivative checker for second derivatives"), std::string::npos)
        << out.substr(0, 2000);
    EXPECT_NE(out.find("No errors detected by derivative checker."), std::string::npos)
        << variantName(v) << " scene " << scene << "\n" << out.substr(0, 4000);
    int flagged = 0;
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      if (!line.empty() && line[0] == '*') ++flagged;
    }
    EXPECT_EQ(flagged, 0) << variantName(v);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllConstraintModes, DockingNlpDerivatives,
    ::testing::Values(Variant{Integrator::kEuler, true, true, true},
                      Variant{Integrator::kEuler, false, true, true},
                      Variant{Integrator::kRk4, true, true, true},
                      Variant{Integrator::kRk4, false, true, true},
                      Variant{Integrator::kEuler, true, false, true},
                      Variant{Integrator::kRk4, false, true, false},
                      Variant{Integrator::kEuler, false, false, false},
                      Variant{Integrator::kEuler, true, true, true, false},
                      Variant{Integrator::kRk4, false, true, true, false},
                      Variant{Integrator::kEuler, true, true, true, true, ModelKind::kThesis},
                      Variant{Integrator::kRk4, false, true, true, true, ModelKind::kThesis},
                      // With the approach corridor (its rows slacked in hard mode too).
                      Variant{Integrator::kEuler, true, true, true, true, ModelKind::kFossen, true},
                      Variant{Integrator::kEuler, false, true, true, true, ModelKind::kFossen, true},
                      Variant{Integrator::kRk4, false, true, true, true, ModelKind::kFossen, true},
                      Variant{Integrator::kEuler, false, false, false, true, ModelKind::kFossen, true},
                      Variant{Integrator::kRk4, true, true, false, false, ModelKind::kFossen, true},
                      Variant{Integrator::kEuler, false, true, true, true, ModelKind::kThesis, true},
                      // The corridor on a subset of the steps (free placeholder rows between).
                      Variant{Integrator::kEuler, true, true, true, true, ModelKind::kFossen, true, 2},
                      Variant{Integrator::kRk4, false, true, true, true, ModelKind::kFossen, true, 4},
                      // With the attitude envelope (its rows slacked in hard mode too).
                      Variant{Integrator::kEuler, true, true, true, true, ModelKind::kFossen, true, 2, true},
                      Variant{Integrator::kRk4, false, true, true, true, ModelKind::kFossen, true, 1, true},
                      Variant{Integrator::kEuler, false, false, false, true, ModelKind::kFossen, false, 1, true},
                      Variant{Integrator::kRk4, true, false, true, false, ModelKind::kFossen, false, 1, true}),
    [](const ::testing::TestParamInfo<Variant>& info) { return variantName(info.param); });

TEST(DockingNlpLayout, DimensionsFollowDocsOcp) {
  MpcSettings s;  // ph 25, ch 15, both FOVs, soft, the attitude envelope
  s.approach_corridor.enabled = false;
  s.held_input_copies = true;
  const MpcModel model{VehicleParams(), thesisModel()};
  DockingNlp nlp(s, model, CameraParams());
  // Held copies: u_0..u_24 (u_15..u_24 tied to u_14 by 8 equalities each), x_1..x_25,
  // 8 FOV + 2 attitude slacks per step.
  EXPECT_EQ(nlp.numVariables(), 8 * 25 + 12 * 25 + 10 * 25);
  EXPECT_EQ(nlp.numConstraints(), (12 + 8 + 2) * 25 + 8 * 10);
  s.soft = false;
  s.auv_fov = false;
  s.attitude.enabled = false;
  s.held_input_copies = false;
  DockingNlp hard(s, model, CameraParams());
  // Eliminated: only u_0..u_14; steps >= 15 use u_14 itself.
  EXPECT_EQ(hard.numVariables(), 8 * 15 + 12 * 25);
  EXPECT_EQ(hard.numConstraints(), (12 + 4) * 25);
  EXPECT_EQ(hard.uIndex(14), hard.uIndex(24));
  EXPECT_EQ(hard.uIndex(13) + 8, hard.uIndex(14));
}

// The corridor's two rows per step come after the FOV rows and always have slacks: in soft mode
// with the FOV rows' (the last two of each step's slacks), in hard mode alone. Their slacks are
// bounded [0, ∞) and weighed by approach_corridor.penalty, the FOV rows' by soft_penalty.
TEST(DockingNlpLayout, CorridorRowsAreAlwaysSlackedAndWeighedByTheirPenalty) {
  const MpcModel model{VehicleParams(), fossenModel(0.05)};
  for (bool soft : {false, true}) {
    SCOPED_TRACE(soft ? "soft" : "hard");
    const Variant v{Integrator::kEuler, soft, true, true, true, ModelKind::kFossen, true};
    const MpcSettings s = smallSettings(v);
    const int ph = s.horizon, ch = s.control_horizon;
    Ipopt::SmartPtr<DockingNlp> nlp = newNlp(v, model);
    fillScene(*nlp, model, sceneStart(0), 3);
    ASSERT_TRUE(nlp->corridor());
    EXPECT_EQ(nlp->corridorRowsPerStep(), 2);
    EXPECT_EQ(nlp->inequalityRowsPerStep(), 8 + 2);
    EXPECT_EQ(nlp->slacksPerStep(), soft ? 10 : 2);
    const int n_in = 8 * ph, n_x = 12 * ph;  // held copies: an input block per step
    EXPECT_EQ(nlp->numVariables(), n_in + n_x + (soft ? 10 : 2) * ph);
    EXPECT_EQ(nlp->numConstraints(), (12 + 10) * ph + 8 * (ph - ch));
    for (int i = 1; i <= ph; ++i) {
      EXPECT_EQ(nlp->corridorRow(i), nlp->rowIndex(i) + 12 + 8);
      EXPECT_EQ(nlp->slackOf(StepConstraintKind::kCorridor, i), nlp->slackIndex(i) + (soft ? 8 : 0));
      EXPECT_EQ(nlp->slackOf(StepConstraintKind::kDsFov, i), soft ? nlp->slackIndex(i) : -1);
    }
    const int n = nlp->numVariables(), m = nlp->numConstraints();
    std::vector<double> x_l(n), x_u(n), g_l(m), g_u(m);
    ASSERT_TRUE(nlp->get_bounds_info(n, x_l.data(), x_u.data(), m, g_l.data(), g_u.data()));
    for (int j = nlp->slackIndex(1); j < n; ++j) {
      EXPECT_EQ(x_l[j], 0.0) << "slack " << j;
      EXPECT_GE(x_u[j], 1e19) << "slack " << j;  // Ipopt's infinity
    }
    for (int i = 1; i <= ph; ++i) {
      for (int k = 0; k < 2; ++k) {
        EXPECT_LE(g_l[nlp->corridorRow(i) + k], -1e19);
        EXPECT_EQ(g_u[nlp->corridorRow(i) + k], 0.0);
      }
    }
    // Weights: the objective's gradient in a slack is its L1 weight, at any point.
    std::vector<double> z = randomPoint(*nlp, 4);
    const Eigen::VectorXd grad = gradient(*nlp, z);
    for (int i = 1; i <= ph; ++i) {
      const int ns = nlp->slacksPerStep();
      for (int j = 0; j < ns; ++j) {
        const double expected = j >= ns - 2 ? kCorridorPenalty : s.soft_penalty;
        EXPECT_EQ(grad(nlp->slackIndex(i) + j), expected) << "step " << i << " slack " << j;
      }
    }
    // The corridor rows are g − s: one more unit of slack lowers the row by one and raises the
    // cost by the penalty; the FOV rows and the dynamics do not see the corridor slacks.
    const Eigen::VectorXd g0 = constraints(*nlp, z);
    double f0, f1;
    nlp->eval_f(n, z.data(), true, f0);
    for (int i = 1; i <= ph; ++i) {
      for (int k = 0; k < 2; ++k) {
        std::vector<double> zp = z;
        const int slack = nlp->slackOf(StepConstraintKind::kCorridor, i) + k;
        zp[slack] += 0.25;
        const Eigen::VectorXd g1 = constraints(*nlp, zp);
        nlp->eval_f(n, zp.data(), true, f1);
        Eigen::VectorXd expected = g0;
        expected(nlp->corridorRow(i) + k) -= 0.25;
        EXPECT_LT((g1 - expected).cwiseAbs().maxCoeff(), 1e-12) << "step " << i << " row " << k;
        EXPECT_NEAR(f1 - f0, 0.25 * kCorridorPenalty, 1e-9 * kCorridorPenalty);
      }
    }
    // The starting point's corridor slacks are the rows' violations at the guess (hard too).
    std::vector<double> start(n), zl(n), zu(n), lam(m);
    nlp->get_starting_point(n, true, start.data(), false, zl.data(), zu.data(), m, false, lam.data());
    const Eigen::VectorXd g_start = constraints(*nlp, start);
    for (int i = 1; i <= ph; ++i) {
      for (int k = 0; k < 2; ++k) {
        const double slack = start[nlp->slackOf(StepConstraintKind::kCorridor, i) + k];
        const double row = g_start(nlp->corridorRow(i) + k) + slack;  // without its slack
        EXPECT_NEAR(slack, std::max(0.0, row), 1e-12);
      }
    }
  }
}

// approach_corridor.step_spacing = k dt: the corridor's rows constrain steps ph, ph − k, ph − 2k, ...
// exactly as with k = 1; at the other steps they are free placeholders (bounds (−∞, ∞), value 0
// besides the slack, zero gradient), so that every step keeps the same layout. A placeholder's
// Jacobian row holds its slack's entry only, so it couples nothing in the KKT matrix.
TEST(DockingNlpLayout, CorridorRowsConstrainEveryStepIntervalThStepCountedBackFromTheLast) {
  const MpcModel model{VehicleParams(), fossenModel(0.05)};
  for (bool soft : {false, true}) {
    SCOPED_TRACE(soft ? "soft" : "hard");
    const Variant all{Integrator::kEuler, soft, true, true, true, ModelKind::kFossen, true, 1};
    Variant some = all;
    some.corridor_interval = 4;  // ph = 6: steps 6 and 2
    Ipopt::SmartPtr<DockingNlp> full = newNlp(all, model), sub = newNlp(some, model);
    fillScene(*full, model, sceneStart(1), 5);
    fillScene(*sub, model, sceneStart(1), 5);
    const int ph = sub->horizon();
    ASSERT_EQ(ph, 6);
    ASSERT_EQ(sub->numVariables(), full->numVariables());
    ASSERT_EQ(sub->numConstraints(), full->numConstraints());
    // The 4 placeholder steps (1, 3, 4, 5) drop the same structural entries each.
    const int dropped = full->numJacobianNonzeros() - sub->numJacobianNonzeros();
    EXPECT_GT(dropped, 0);
    EXPECT_EQ(dropped % 4, 0) << dropped;
    EXPECT_LT(sub->numHessianNonzeros(), full->numHessianNonzeros());
    for (int i = 1; i <= ph; ++i) {
      EXPECT_TRUE(full->corridorAt(i)) << i;
      EXPECT_EQ(sub->corridorAt(i), i == 6 || i == 2) << i;
    }
    const int n = sub->numVariables(), m = sub->numConstraints();
    std::vector<double> x_l(n), x_u(n), g_l(m), g_u(m);
    ASSERT_TRUE(sub->get_bounds_info(n, x_l.data(), x_u.data(), m, g_l.data(), g_u.data()));
    const std::vector<double> z = randomPoint(*sub, 8);
    const Eigen::VectorXd g_full = constraints(*full, z), g_sub = constraints(*sub, z);
    const Eigen::MatrixXd J_full = denseJacobian(*full, z), J_sub = denseJacobian(*sub, z);
    for (int i = 1; i <= ph; ++i) {
      SCOPED_TRACE("step " + std::to_string(i));
      for (int k = 0; k < 2; ++k) {
        const int row = sub->corridorRow(i) + k;
        const int slack = sub->slackOf(StepConstraintKind::kCorridor, i) + k;
        EXPECT_LE(g_l[row], -1e19);
        if (sub->corridorAt(i)) {
          EXPECT_EQ(g_u[row], 0.0);
          EXPECT_NEAR(g_sub(row), g_full(row), 1e-12);
          EXPECT_LT((J_sub.row(row) - J_full.row(row)).cwiseAbs().maxCoeff(), 1e-12);
          EXPECT_GT(J_sub.row(row).leftCols(slack).cwiseAbs().maxCoeff(), 0.0);  // it sees x_i
        } else {
          EXPECT_GE(g_u[row], 1e19);  // free
          EXPECT_NEAR(g_sub(row), -z[slack], 1e-15);  // 0 − s
          Eigen::RowVectorXd expected = Eigen::RowVectorXd::Zero(n);
          expected(slack) = -1.0;
          EXPECT_EQ((J_sub.row(row) - expected).cwiseAbs().maxCoeff(), 0.0);
        }
      }
      // The other rows of the step do not change.
      for (int r = sub->rowIndex(i); r < sub->corridorRow(i); ++r) EXPECT_EQ(g_sub(r), g_full(r));
    }
    // A placeholder's starting slack is 0, as for any row that holds at the guess.
    std::vector<double> start(n), zl(n), zu(n), lam(m);
    sub->get_starting_point(n, true, start.data(), false, zl.data(), zu.data(), m, false, lam.data());
    for (int i = 1; i <= ph; ++i) {
      if (sub->corridorAt(i)) continue;
      EXPECT_EQ(start[sub->slackOf(StepConstraintKind::kCorridor, i)], 0.0);
      EXPECT_EQ(start[sub->slackOf(StepConstraintKind::kCorridor, i) + 1], 0.0);
    }
  }
  // k = round(step_spacing / dt) within [1, ph]: 0 and anything up to 1.5 dt give every step,
  // beyond the horizon only the last step; a negative spacing is refused (settings not validated).
  const Variant v{Integrator::kEuler, true, true, true, true, ModelKind::kFossen, true};
  MpcSettings s = smallSettings(v);  // dt 0.05, ph 6
  const std::vector<std::pair<double, int>> spacing_to_k = {
      {0.0, 1}, {0.07, 1}, {0.08, 2}, {0.12, 2}, {0.15, 3}, {0.3, 6}, {5.0, 6}};
  for (const auto& sk : spacing_to_k) {
    s.approach_corridor.step_spacing = sk.first;
    Ipopt::SmartPtr<DockingNlp> nlp =
        new DockingNlp(s, model, CameraParams(), defaultCorridor(), kCorridorPoint);
    EXPECT_EQ(nlp->corridorStepInterval(), sk.second) << sk.first;
    EXPECT_TRUE(nlp->corridorAt(6));
    EXPECT_EQ(nlp->corridorAt(1), sk.second == 1 || sk.second == 5) << sk.first;
  }
  s.approach_corridor.step_spacing = -0.05;
  EXPECT_THROW(DockingNlp(s, model, CameraParams(), defaultCorridor(), kCorridorPoint),
               std::invalid_argument);
}

// The step layout (step_constraints.h) in every combination of the per-step kinds, soft and hard:
// each kind's rows at each step hold exactly its own values, its own Jacobian entries on x_i (as
// the kind computes them, and as finite differences of its values) and −1 on its own slacks, its
// slacks weigh its own penalty, and its multiplier-weighted Hessian lands on x_i's block. A row
// whose entries were written in another row's order, or a kind placed at another kind's offset,
// fails here.
TEST(DockingNlpLayout, AttitudeEnvelopeWidensToAStationTiltedBeyondIt) {
  // The envelope at step i is max(limit, |reference| + margin) per angle, up to the follow
  // limit: a station pitched beyond the limit can still be docked (the docked pose has its
  // pitch), a level one keeps the limit, and one knocked far over is followed only to the follow
  // limit.
  const MpcModel model{VehicleParams(), fossenModel(0.05)};
  const Variant v{Integrator::kEuler, true, true, true, true, ModelKind::kFossen, false, 2, true};
  Ipopt::SmartPtr<DockingNlp> nlp = newNlp(v, model);
  fillScene(*nlp, model, sceneStart(2), 5);
  const double limit = smallSettings(v).attitude.max_pitch, roll_limit = smallSettings(v).attitude.max_roll;
  const double margin = smallSettings(v).attitude.reference_margin;
  const double follow = smallSettings(v).attitude.follow_limit;
  ASSERT_GT(follow, limit + 0.06 + margin) << "the tilted step must stay below the follow limit";
  const int n = nlp->numVariables(), m = nlp->numConstraints();
  std::vector<double> z = randomPoint(*nlp, 3);
  const int i_tilted = 2, i_level = 3, i_knocked = 4;
  Vec12 r_tilted = Vec12::Zero(), r_level = Vec12::Zero(), r_knocked = Vec12::Zero();
  r_tilted(idx::kAtt) = -(roll_limit + 0.03);  // rolled beyond the limit, either sign
  r_tilted(idx::kAtt + 1) = limit + 0.06;
  r_knocked(idx::kAtt) = 1.2;  // a station tipped far over
  r_knocked(idx::kAtt + 1) = -1.4;
  nlp->setReference(i_tilted, r_tilted);
  nlp->setReference(i_level, r_level);
  nlp->setReference(i_knocked, r_knocked);
  for (int i : {i_tilted, i_level, i_knocked}) {
    z[nlp->xIndex(i) + idx::kAtt] = 0.0;
    z[nlp->xIndex(i) + idx::kAtt + 1] = limit + 0.04;  // between the limit and the tilted reference
    for (int k = 0; k < 2; ++k) z[nlp->slackOf(StepConstraintKind::kAttitude, i) + k] = 0.0;
  }
  std::vector<double> g(m);
  ASSERT_TRUE(nlp->eval_g(n, z.data(), true, m, g.data()));
  const int tilted = nlp->rowOf(StepConstraintKind::kAttitude, i_tilted);
  const int level = nlp->rowOf(StepConstraintKind::kAttitude, i_level);
  const int knocked = nlp->rowOf(StepConstraintKind::kAttitude, i_knocked);
  const double p = limit + 0.04;
  const double wide_roll = roll_limit + 0.03 + margin, wide_pitch = limit + 0.06 + margin;
  EXPECT_NEAR(g[tilted + 0], -wide_roll * wide_roll, 1e-12);
  EXPECT_NEAR(g[tilted + 1], p * p - wide_pitch * wide_pitch, 1e-12);
  EXPECT_LT(g[tilted + 1], 0.0) << "inside the widened envelope";
  EXPECT_NEAR(g[level + 0], -roll_limit * roll_limit, 1e-12);
  EXPECT_NEAR(g[level + 1], p * p - limit * limit, 1e-12);
  EXPECT_GT(g[level + 1], 0.0) << "outside the limit where the station is level";
  EXPECT_NEAR(g[knocked + 0], -follow * follow, 1e-12) << "a knocked station is followed no further";
  EXPECT_NEAR(g[knocked + 1], p * p - follow * follow, 1e-12);
  // A non-finite reference keeps the plain limit.
  Vec12 r_nan = Vec12::Zero();
  r_nan(idx::kAtt + 1) = std::nan("");
  nlp->setReference(i_tilted, r_nan);
  ASSERT_TRUE(nlp->eval_g(n, z.data(), true, m, g.data()));
  EXPECT_NEAR(g[tilted + 1], p * p - limit * limit, 1e-12);
}

TEST(DockingNlpLayout, EveryCombinationOfKindsPlacesEachRowsValuesJacobianAndHessian) {
  const MpcModel model{VehicleParams(), fossenModel(0.05)};
  for (int kinds = 0; kinds < 16; ++kinds) {
    for (bool soft : {false, true}) {
      const Variant v{Integrator::kEuler, soft, (kinds & 1) != 0, (kinds & 2) != 0, true,
                      ModelKind::kFossen, (kinds & 4) != 0, 2, (kinds & 8) != 0};
      SCOPED_TRACE(variantName(v));
      Ipopt::SmartPtr<DockingNlp> nlp = newNlp(v, model);
      fillScene(*nlp, model, sceneStart(2), 11 + kinds);
      const int n = nlp->numVariables(), m = nlp->numConstraints(), ph = nlp->horizon();
      const std::vector<double> z = randomPoint(*nlp, 90 + kinds);
      const Eigen::MatrixXd J = denseJacobian(*nlp, z);
      const Eigen::VectorXd g = constraints(*nlp, z), grad = gradient(*nlp, z);
      const int nnz_h = nlp->numHessianNonzeros();
      std::vector<Ipopt::Index> hr(nnz_h), hc(nnz_h);
      nlp->eval_h(n, nullptr, true, 0.0, m, nullptr, true, nnz_h, hr.data(), hc.data(), nullptr);
      int rows = 0;
      for (const StepLayout::Block& b : nlp->layout().blocks()) {
        const StepConstraint& c = *b.constraint;
        rows += c.rows();
        EXPECT_EQ(b.slack >= 0, c.slacked());
        for (int i = 1; i <= ph; ++i) {
          const int row0 = nlp->rowOf(c.kind(), i);
          ASSERT_EQ(row0, nlp->inequalityRow(i) + b.row);
          const bool active = c.activeAt(i);
          const Vec12 x = nlp->stateOf(z.data(), i);
          std::vector<double> val(c.rows(), 0.0), jac(c.jacobianPattern().size(), 0.0);
          if (active) {
            c.values(i, x, val.data());
            c.jacobian(i, x, jac.data());
          }
          for (int r = 0; r < c.rows(); ++r) {
            Eigen::RowVectorXd expected = Eigen::RowVectorXd::Zero(n);
            for (std::size_t e = 0; active && e < jac.size(); ++e) {
              if (c.jacobianPattern()[e].first == r) expected(nlp->xIndex(i) + c.jacobianPattern()[e].second) = jac[e];
            }
            double slack = 0.0;
            if (b.slack >= 0) {
              const int j = nlp->slackOf(c.kind(), i) + r;
              expected(j) = -1.0;
              slack = z[j];
              EXPECT_EQ(grad(j), c.penalty()) << "slack weight, step " << i << " row " << r;
            }
            EXPECT_EQ((J.row(row0 + r) - expected).cwiseAbs().maxCoeff(), 0.0) << "step " << i << " row " << r;
            EXPECT_NEAR(g(row0 + r), val[r] - slack, 1e-12) << "step " << i << " row " << r;
            if (!active) continue;
            for (int a = 0; a < kNx; ++a) {  // the kind's own values, differentiated numerically
              Vec12 xp = x, xm = x;
              xp(a) += 1e-6;
              xm(a) -= 1e-6;
              std::vector<double> vp(c.rows()), vm(c.rows());
              c.values(i, xp, vp.data());
              c.values(i, xm, vm.data());
              EXPECT_NEAR(expected(nlp->xIndex(i) + a), (vp[r] - vm[r]) / 2e-6, 1e-6) << "step " << i << " row " << r << " x" << a;
            }
          }
          // μ on this kind's rows of step i alone: the Lagrangian's Hessian is the kind's.
          std::vector<double> lambda(m, 0.0), hv(nnz_h, 0.0);
          std::vector<double> mu(c.rows());
          for (int r = 0; r < c.rows(); ++r) lambda[row0 + r] = mu[r] = 0.5 + 0.25 * r;
          nlp->eval_h(n, z.data(), true, 0.0, m, lambda.data(), true, nnz_h, nullptr, nullptr, hv.data());
          Mat12 expected_h = Mat12::Zero();
          if (active) c.addHessian(i, x, mu.data(), &expected_h);
          Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
          for (int k = 0; k < nnz_h; ++k) {
            H(hr[k], hc[k]) += hv[k];
            if (hr[k] != hc[k]) H(hc[k], hr[k]) += hv[k];
          }
          Eigen::MatrixXd rest = H;
          rest.block<12, 12>(nlp->xIndex(i), nlp->xIndex(i)).setZero();
          EXPECT_LT((H.block<12, 12>(nlp->xIndex(i), nlp->xIndex(i)) - expected_h).cwiseAbs().maxCoeff(), 1e-12)
              << "step " << i;
          EXPECT_EQ(rest.cwiseAbs().maxCoeff(), 0.0) << "step " << i;
        }
      }
      EXPECT_EQ(nlp->inequalityRowsPerStep(), rows);
      EXPECT_EQ(nlp->numConstraints(), (12 + rows) * ph + 8 * (ph - nlp->controlHorizon()));
    }
  }
}

namespace {

/** Solve one problem to tol 1e-9 with a fresh Ipopt application. */
Ipopt::ApplicationReturnStatus solveOnce(const Ipopt::SmartPtr<DockingNlp>& nlp) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetNumericValue("tol", 1e-9);
  app->Options()->SetIntegerValue("max_iter", 500);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Initialize();
  return app->OptimizeTNLP(nlp);
}

}  // namespace

TEST(DockingNlpSolution, HeldInputsAreHeldAndTheStatesFollowTheModel) {
  const Variant v{Integrator::kRk4, true, true, true};
  MpcSettings s = smallSettings(v, 10, 4);
  const MpcModel model{VehicleParams(), thesisModel()};
  Ipopt::SmartPtr<DockingNlp> nlp = new DockingNlp(s, model, CameraParams());
  fillScene(*nlp, model, sceneStart(0), 5);
  ASSERT_EQ(solveOnce(nlp), Ipopt::Solve_Succeeded);
  const DockingNlp::Solution& sol = nlp->solution();
  ASSERT_TRUE(sol.valid);
  // Roll the model out with u_i = u_{ch−1} for i ≥ ch: it must reproduce the optimal states.
  DiscreteModel dm(model, s.dt, s.integrator);
  Vec12 x = sceneStart(0);
  double err_held = 0.0, err_other = 0.0;
  Vec12 x_other = x;
  for (int i = 0; i < s.horizon; ++i) {
    const int k = std::min(i, s.control_horizon - 1);
    const Vec8 u = Eigen::Map<const Vec8>(sol.z.data() + 8 * k);
    x = dm.step(x, u);
    err_held = std::max(err_held, (x - nlp->stateOf(sol.z.data(), i + 1)).cwiseAbs().maxCoeff());
    // Counter-check: holding u_{ch−2} instead gives a different trajectory.
    const int k2 = std::min(i, s.control_horizon - 2);
    x_other = dm.step(x_other, Eigen::Map<const Vec8>(sol.z.data() + 8 * k2));
    if (i + 1 == s.horizon)
      err_other = (x_other - nlp->stateOf(sol.z.data(), i + 1)).cwiseAbs().maxCoeff();
  }
  EXPECT_LT(err_held, 1e-7);
  EXPECT_GT(err_other, 1e-4);
}

TEST(DockingNlpBudget, AnIterateAtTolIsNotStoppedByAPassedDeadline) {
  // Ipopt calls intermediate_callback before its convergence test. Re-solved from its own optimum
  // (primal and dual) with the deadline already passed, the first iterate meets tol: the solve
  // must end converged, not as a budget hit. From a point that is not optimal, the passed deadline
  // stops it.
  const Variant v{Integrator::kEuler, true, true, true};
  MpcSettings s = smallSettings(v, 10, 4);
  const MpcModel model{VehicleParams(), thesisModel()};
  Ipopt::SmartPtr<DockingNlp> nlp = new DockingNlp(s, model, CameraParams());
  fillScene(*nlp, model, sceneStart(0), 5);
  ASSERT_EQ(solveOnce(nlp), Ipopt::Solve_Succeeded);  // to 1e-9
  const DockingNlp::Solution opt = nlp->solution();
  Eigen::MatrixXd u(kNu, s.control_horizon), x(kNx, s.horizon);
  for (int k = 0; k < s.control_horizon; ++k) u.col(k) = nlp->inputOf(opt.z.data(), k);
  for (int i = 1; i <= s.horizon; ++i) x.col(i - 1) = nlp->stateOf(opt.z.data(), i);
  nlp->setPrimalGuess(u, x);
  nlp->setDualGuess(opt.lambda, opt.z_l, opt.z_u);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetNumericValue("tol", s.tol);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("warm_start_init_point", "yes");
  for (const char* name : {"warm_start_bound_push", "warm_start_bound_frac",
                           "warm_start_slack_bound_push", "warm_start_slack_bound_frac",
                           "warm_start_mult_bound_push"}) {
    app->Options()->SetNumericValue(name, 1e-12);  // keep the optimum where it is
  }
  app->Options()->SetNumericValue("mu_init", 1e-12);
  ASSERT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  nlp->setDeadline(std::chrono::steady_clock::now() - std::chrono::seconds(1), true);
  EXPECT_EQ(app->OptimizeTNLP(nlp), Ipopt::Solve_Succeeded);
  EXPECT_FALSE(nlp->solution().budget_hit);
  EXPECT_EQ(nlp->solution().iterations, 0);
  // The noisy guess of fillScene, primal only: stopped at once.
  fillScene(*nlp, model, sceneStart(0), 5);
  nlp->clearDualGuess();
  app->Options()->SetStringValue("warm_start_init_point", "no");
  nlp->setDeadline(std::chrono::steady_clock::now() - std::chrono::seconds(1), true);
  EXPECT_EQ(app->ReOptimizeTNLP(nlp), Ipopt::User_Requested_Stop);
  EXPECT_TRUE(nlp->solution().budget_hit);
}

TEST(DockingNlpSolution, ThrustBoundsHoldAndBindWhenTheGoalIsFar) {
  const Variant v{Integrator::kEuler, true, true, true};
  MpcSettings s = smallSettings(v, 10, 5);
  s.s_diag = Vec8::Constant(1e-6);  // cheap increments: the optimum saturates thrusters
  const VehicleParams params;
  const MpcModel model{params, thesisModel()};
  Ipopt::SmartPtr<DockingNlp> nlp = new DockingNlp(s, model, CameraParams());
  Vec12 x0 = sceneStart(0);
  x0(0) = 12.0;  // far behind the DP
  fillScene(*nlp, model, x0, 6);
  ASSERT_EQ(solveOnce(nlp), Ipopt::Solve_Succeeded);
  const DockingNlp::Solution& sol = nlp->solution();
  double max_abs = 0.0;
  for (int j = 0; j < 8 * s.control_horizon; ++j) {
    EXPECT_GE(sol.z[j], params.thrust_min - 1e-7);
    EXPECT_LE(sol.z[j], params.thrust_max + 1e-7);
    max_abs = std::max(max_abs, std::abs(sol.z[j]));
  }
  EXPECT_NEAR(max_abs, 40.0, 1e-3) << "some thruster should saturate";
}

TEST(DockingNlpSolution, CostAtTheSolutionIsDocsOcpJ) {
  for (const Variant& v : {Variant{Integrator::kEuler, true, true, true},
                           Variant{Integrator::kRk4, false, true, true},
                           Variant{Integrator::kEuler, true, true, true, true, ModelKind::kThesis, true},
                           Variant{Integrator::kRk4, false, true, true, true, ModelKind::kThesis, true}}) {
    MpcSettings s = smallSettings(v, 8, 5);
    const MpcModel model{VehicleParams(), thesisModel()};
    Ipopt::SmartPtr<DockingNlp> nlp =
        new DockingNlp(s, model, CameraParams(), defaultCorridor(), kCorridorPoint);
    const Vec12 x0 = sceneStart(1);
    fillScene(*nlp, model, x0, 7);
    ASSERT_EQ(solveOnce(nlp), Ipopt::Solve_Succeeded) << variantName(v);
    const DockingNlp::Solution& sol = nlp->solution();
    // J of docs/ocp.md, recomputed here from the solution vector alone.
    const int ph = s.horizon, ch = s.control_horizon;
    std::vector<Vec8> u(ph);
    for (int i = 0; i < ph; ++i) u[i] = Eigen::Map<const Vec8>(sol.z.data() + 8 * std::min(i, ch - 1));
    // The references as set by fillScene.
    const DockingGeometry geo;
    Eigen::MatrixXd refs(12, ph);
    for (int i = 1; i <= ph; ++i) {
      Vec12 x_ds = Vec12::Zero();
      x_ds.segment<3>(0) = Vec3(0.02 * i, -0.01 * i, -2.0 + 0.03 * i);
      x_ds.segment<3>(3) = Vec3(0.02, -0.03, 0.05 + 0.01 * i);
      x_ds.segment<3>(6) = Vec3(0.1, -0.05, 0.15);
      x_ds.segment<3>(9) = Vec3(0.01, 0.0, 0.02);
      refs.col(i - 1) = dockedPoseState(x_ds, geo.dockedPoseInDs());
    }
    unwrapReferenceAngles(x0.segment<3>(3), refs);
    double J = 0.0;
    for (int i = 1; i <= ph; ++i) {
      const Vec12 e = nlp->stateOf(sol.z.data(), i) - refs.col(i - 1);
      J += (e.array() * e.array() * s.q_diag.array()).sum();
      if (i == ph) J += (e.array() * e.array() * s.qt_diag.array()).sum();
    }
    for (int i = 0; i + 1 < ph; ++i) {
      const Vec8 d = u[i + 1] - u[i];
      J += (d.array() * d.array() * s.s_diag.array()).sum();
    }
    for (int i = 0; i < ph; ++i) J += s.input_weight * u[i].squaredNorm();
    // ρ Σ s over the FOV slacks (soft mode), the corridor's penalty over its slacks (the last
    // two of each step's, in either mode).
    const int ns = nlp->slacksPerStep();
    for (int j = 0; j < ns * ph; ++j) {
      const bool corridor_slack = v.corridor && j % ns >= ns - 2;
      J += (corridor_slack ? s.approach_corridor.penalty : s.soft_penalty) * sol.z[nlp->slackIndex(1) + j];
    }
    EXPECT_NEAR(sol.objective, J, 1e-8 * std::max(1.0, J)) << variantName(v);
    EXPECT_NEAR(nlp->costDirect(sol.z.data()), J, 1e-8 * std::max(1.0, J));
    // Feasible: dynamics residuals at the solution are tiny, FOV rows ≤ 0 (with slacks).
    for (int i = 1; i <= ph; ++i) {
      for (int k = 0; k < 12; ++k) EXPECT_LT(std::abs(sol.g[nlp->rowIndex(i) + k]), 1e-7);
      for (int k = 0; k < nlp->inequalityRowsPerStep(); ++k) EXPECT_LT(sol.g[nlp->inequalityRow(i) + k], 1e-7);
    }
  }
}

namespace {

/** A DockingNlp whose Hessian is deliberately wrong in one entry: the negative control of the
 *  derivative-checker assertion above. */
class BrokenHessianNlp : public DockingNlp {
 public:
  using DockingNlp::DockingNlp;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    const bool ok = DockingNlp::eval_h(n, x, new_x, obj_factor, m, lambda, new_lambda, nele_hess,
                                       iRow, jCol, values);
    if (values) values[nele_hess / 2] += 0.5;
    return ok;
  }
};

}  // namespace

TEST(DockingNlpDerivativeChecker, FlagsAWrongHessianEntry) {
  const Variant v{Integrator::kEuler, true, true, true};
  const MpcModel model{VehicleParams(), thesisModel()};
  Ipopt::SmartPtr<BrokenHessianNlp> nlp = new BrokenHessianNlp(smallSettings(v), model, CameraParams());
  fillScene(*nlp, model, sceneStart(0), 99);
  const std::string out = test::runDerivativeChecker(nlp, "derivcheck_broken.txt");
  EXPECT_EQ(out.find("No errors detected by derivative checker."), std::string::npos);
  int flagged = 0;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line[0] == '*') ++flagged;
  }
  EXPECT_GE(flagged, 1);
}
