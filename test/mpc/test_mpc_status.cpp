// MpcController and DockingNlp status paths: the per-solve time budget
// (kBudgetHit), infeasible hard FOV constraints (and the same geometry with soft constraints),
// Ipopt's second-order derivative checker on the real ph = 25 problem with non-neutral buoyancy
// (g(Θ)'s Hessian terms nonzero), the L-BFGS Hessian in closed loop, and non-finite inputs in
// x_ds only / x_auv only. Settings are built in code (MpcSettings defaults = config/mpc.yaml as
// committed), so these tests do not move when the YAML is tuned.
#include <gtest/gtest.h>

#include <IpIpoptApplication.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/mpc/docking_nlp.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"
#include "auv_docking/mpc/stabilising_law.h"
#include "mpc_test_util.h"

using namespace auv_docking;

namespace {

VehicleConfig statusVehicle() {
  return loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
}

/** The real problem (ph 25, ch 15, dt 0.02, Euler, both FOVs), no wall-clock budget unless a
 *  test sets one: tests must not depend on the machine's speed. */
MpcSettings statusSettings(bool soft) {
  MpcSettings s;
  s.soft = soft;
  s.ds_fov = true;
  s.auv_fov = true;
  s.time_budget_ms = 0.0;
  return s;
}

/** Default static start (docs/scenarios.md#start-states): DS at rest at (0, 0, −2), yaw 0; AUV at
 *  rest at (3.5, 0.4, −2.3), yaw π. */
void statusStaticStart(Vec12* x_auv, Vec12* x_ds) {
  x_ds->setZero();
  (*x_ds)(2) = -2.0;
  x_auv->setZero();
  x_auv->head<3>() = Vec3(3.5, 0.4, -2.3);
  (*x_auv)(5) = M_PI;
}

/** An AUV at rest 3 m behind the DS (DS camera looks along DS +x from (0.25, 0, 0)), facing away
 *  from it (yaw π): it is outside the DS pyramid and the DS is outside its own. From rest, Euler
 *  gives p_1 = p_0 + dt R v_0 = p_0, so the DS-FOV rows of step 1 are violated by a fixed amount
 *  whatever the inputs: the hard problem has no feasible point. */
Vec12 behindTheDs() {
  Vec12 x = Vec12::Zero();
  x.head<3>() = Vec3(-3.0, 0.0, -2.0);
  x(5) = M_PI;
  return x;
}

void expectFiniteWithinBounds(const Vec8& u, const VehicleParams& p, const std::string& what) {
  EXPECT_TRUE(u.allFinite()) << what;
  for (int k = 0; k < 8; ++k) {
    EXPECT_GE(u(k), p.thrust_min) << what << " thruster " << k;
    EXPECT_LE(u(k), p.thrust_max) << what << " thruster " << k;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// 1. Time budget.

/** Each step of the plan follows the MPC model from the step before within tol (the dynamics
 *  rows that an interrupted iterate must meet to be used). */
void expectPlanFollowsTheModel(const MpcResult& r, const MpcSettings& s, const VehicleConfig& veh,
                               double tol, const std::string& what) {
  DiscreteModel dm(MpcModel(veh.params, s.model), s.dt, s.integrator);
  for (int i = 0; i < s.horizon; ++i) {
    const Vec12 x = dm.step(r.predicted_auv.col(i), r.planned_u.col(std::min(i, s.control_horizon - 1)));
    EXPECT_LT((x - r.predicted_auv.col(i + 1)).cwiseAbs().maxCoeff(), tol) << what << " step " << i;
  }
}

TEST(MpcStatus, TinyTimeBudgetStopsAtTheGuessWhichCountsAsAFallback) {
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(true);
  // 10 µs: far below Ipopt's own set-up before the first intermediate callback (evaluations and
  // a first KKT factorisation of a 700-variable NLP), so the callback always stops the solve
  // before its first iteration: the iterate is the unimproved guess.
  s.time_budget_ms = 0.01;
  MpcController mpc(s, veh, veh);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  for (int k = 0; k < 3; ++k) {  // no usable plan ever: the stabilising law from the start
    const MpcResult r = mpc.step(k * s.dt, x_auv, x_ds);
    const std::string what = "solve " + std::to_string(k);
    EXPECT_EQ(r.status, SolveStatus::kBudgetHit) << what << ": " << toString(r.status);
    EXPECT_STREQ(toString(r.status), "budget_hit");
    EXPECT_EQ(r.iterations, 0) << what;
    expectFiniteWithinBounds(r.command, veh.params, what);
    EXPECT_TRUE(r.used_fallback) << what;
    EXPECT_EQ(r.command_source, CommandSource::kStabilising) << what;
    EXPECT_TRUE(r.degraded()) << what;
    EXPECT_EQ(r.fallback_chain, k + 1) << what;
    EXPECT_TRUE(r.predicted_auv.allFinite()) << what;
  }
}

TEST(MpcStatus, TheBudgetCountsFromTheMeasurementsArrival) {
  // A generous budget (10 s, never reached by a converging solve) of which the period has
  // already spent all but 10 µs before step() (MpcInput::budget_used_ms, e.g. mpc_node waiting
  // for the estimator's answer): the solve stops before its first iteration, as with a 10 µs
  // budget. The same period with nothing spent converges.
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(true);
  s.time_budget_ms = 1e4;
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  MpcInput in;
  in.stamp = 0.0;
  in.x_auv = x_auv;
  in.x_ds = x_ds;
  {
    MpcController mpc(s, veh, veh);
    in.budget_used_ms = s.time_budget_ms - 0.01;
    const MpcResult r = mpc.step(in);
    EXPECT_EQ(r.status, SolveStatus::kBudgetHit) << toString(r.status);
    EXPECT_EQ(r.iterations, 0);
    EXPECT_TRUE(r.used_fallback);
    expectFiniteWithinBounds(r.command, veh.params, "spent budget");
    // More than the whole budget spent, or a non-finite figure: no negative or NaN deadline.
    for (double used : {2.0 * s.time_budget_ms, std::numeric_limits<double>::infinity()}) {
      in.budget_used_ms = used;
      const MpcResult q = mpc.step(in);
      EXPECT_TRUE(q.command.allFinite()) << used;
    }
  }
  {
    MpcController mpc(s, veh, veh);
    in.budget_used_ms = 0.0;
    const MpcResult r = mpc.step(in);
    EXPECT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable)
        << toString(r.status);
    EXPECT_GT(r.iterations, 0);
    EXPECT_FALSE(r.used_fallback);
  }
}

TEST(MpcStatus, TinyTimeBudgetWithAGuessOffTheDynamicsGivesTheShiftedPlan) {
  // Without the re-simulation of the guess (warm_start_rollout false), a measurement 0.3 m off
  // the last prediction leaves the shifted guess 0.3 m off the dynamics row of step 1. Stopped
  // before its first iteration, the iterate is that guess: not usable, so the command is the
  // fallback, the last plan's next input, and the plan reported is the last one shifted.
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(true);
  s.time_budget_ms = 0.0;
  s.warm_start_rollout = false;
  MpcController mpc(s, veh, veh);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  const MpcResult first = mpc.step(0.0, x_auv, x_ds);
  ASSERT_FALSE(first.used_fallback) << toString(first.status);
  mpc.setTimeBudget(0.01);
  Vec12 moved = first.predicted_auv.col(1);
  moved(0) += 0.3;
  const MpcResult r = mpc.step(s.dt, moved, x_ds);
  EXPECT_EQ(r.status, SolveStatus::kBudgetHit) << toString(r.status);
  EXPECT_TRUE(r.used_fallback);
  EXPECT_EQ(r.command_source, CommandSource::kPlan);
  EXPECT_EQ(r.fallback_chain, 1);
  EXPECT_EQ(r.command, first.planned_u.col(1));
  expectFiniteWithinBounds(r.command, veh.params, "fallback");
  for (int i = 1; i < s.horizon; ++i) {
    EXPECT_EQ(r.predicted_auv.col(i), first.predicted_auv.col(i + 1)) << "step " << i;
  }
  EXPECT_EQ(r.predicted_auv.col(0), moved);
}

TEST(MpcStatus, IterationLimitAlsoReportsBudgetHit) {
  // mpc_controller.cpp maps Ipopt's Maximum_Iterations_Exceeded to kBudgetHit as well (same
  // handling: the iterate is used only if dynamically consistent, else the fallback).
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(true);
  s.max_iter = 1;
  MpcController mpc(s, veh, veh);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  const MpcResult r = mpc.step(0.0, x_auv, x_ds);
  EXPECT_EQ(r.status, SolveStatus::kBudgetHit) << toString(r.status);
  EXPECT_EQ(r.iterations, 1);
  expectFiniteWithinBounds(r.command, veh.params, "max_iter 1");
  // From the consistent zero-thrust rollout, one Newton step on the nearly linear dynamics at
  // rest stays within the 1e-3 the controller asks of an interrupted iterate: it is used, and
  // it has moved from the zero-thrust guess.
  ASSERT_FALSE(r.used_fallback);
  EXPECT_LT((r.command - r.planned_u.col(0)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(r.command.cwiseAbs().maxCoeff(), 0.0);
  expectPlanFollowsTheModel(r, s, veh, 1e-3, "max_iter 1");
}

TEST(MpcStatus, InterruptedHardIterateOutsideTheFovIsNotUsed) {
  // Hard FOV rows, one iteration, the AUV behind the DS (no input can meet the DS-FOV rows of
  // step 1): the interrupted iterate may be dynamically consistent but it violates a hard row,
  // so the command is the fallback.
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(false);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  s.max_iter = 1;
  MpcController limited(s, veh, veh);
  ASSERT_EQ(limited.step(0.0, x_auv, x_ds).status, SolveStatus::kBudgetHit);
  const MpcResult r2 = limited.step(s.dt, behindTheDs(), x_ds);
  EXPECT_EQ(r2.status, SolveStatus::kBudgetHit) << toString(r2.status);
  EXPECT_TRUE(r2.used_fallback);
  expectFiniteWithinBounds(r2.command, veh.params, "hard, max_iter 1, behind the DS");
}

TEST(MpcStatus, BudgetStartsAnIterationOnlyIfOneAsLongAsTheLastStillFits) {
  using std::chrono::milliseconds;
  const std::chrono::steady_clock::time_point t0{};
  const auto deadline = t0 + milliseconds(12);
  EXPECT_TRUE(anotherIterationFits(t0 + milliseconds(2), deadline, milliseconds(2)));
  EXPECT_TRUE(anotherIterationFits(t0 + milliseconds(9), deadline, milliseconds(3)));   // ends at 12
  EXPECT_FALSE(anotherIterationFits(t0 + milliseconds(9), deadline, milliseconds(4)));  // 13 > 12
  EXPECT_FALSE(anotherIterationFits(t0 + milliseconds(13), deadline, milliseconds(0)));  // past it
}

TEST(MpcStatus, ZeroBudgetMeansNoBudget) {
  // time_budget_ms = 0 disables the budget (mpc_settings.h): the same first solve converges.
  const VehicleConfig veh = statusVehicle();
  MpcController mpc(statusSettings(true), veh, veh);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  const MpcResult r = mpc.step(0.0, x_auv, x_ds);
  EXPECT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable) << toString(r.status);
  EXPECT_FALSE(r.used_fallback);
  EXPECT_GT(r.iterations, 1);
}

// ---------------------------------------------------------------------------------------------
// 2. Infeasible hard constraints; the same geometry soft.

TEST(MpcStatus, HardFovWithTheAuvBehindTheDsIsInfeasibleAndGivesTheFallback) {
  const VehicleConfig veh = statusVehicle();
  const MpcSettings s = statusSettings(false);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  const Vec12 behind = behindTheDs();
  // The geometry really is infeasible at step 1: the AUV centre is ~3 m outside the DS pyramid.
  const FovPyramid ds_pyr = fovPyramid(poseOf(x_ds), veh.camera);
  ASSERT_GT(fovPlaneValues(ds_pyr, behind.head<3>()).maxCoeff(), 1.0);

  {  // No previous plan: the fallback is zero thrust.
    MpcController mpc(s, veh, veh);
    const MpcResult r = mpc.step(0.0, behind, x_ds);
    std::printf("[ info     ] hard behind-DS cold: %s after %d iterations\n", toString(r.status),
                r.iterations);
    EXPECT_TRUE(r.status == SolveStatus::kInfeasible || r.status == SolveStatus::kFailed)
        << toString(r.status);
    EXPECT_TRUE(r.used_fallback);
    expectFiniteWithinBounds(r.command, veh.params, "cold");
    EXPECT_EQ(r.command, Vec8::Zero());
    EXPECT_TRUE(std::isnan(r.cost));
  }
  {  // After a solved period the fallback is the previous plan's next input, u_1.
    MpcController mpc(s, veh, veh);
    const MpcResult r1 = mpc.step(0.0, x_auv, x_ds);
    ASSERT_TRUE(r1.status == SolveStatus::kSolved || r1.status == SolveStatus::kAcceptable) << toString(r1.status);
    const Vec8 next = r1.planned_u.col(1);
    const MpcResult r2 = mpc.step(s.dt, behind, x_ds);  // the AUV "teleported" behind the DS
    // Infeasible, failed, or stopped at max_iter from the warm start: no usable iterate either way.
    EXPECT_TRUE(r2.status == SolveStatus::kInfeasible || r2.status == SolveStatus::kFailed ||
                r2.status == SolveStatus::kBudgetHit)
        << toString(r2.status);
    EXPECT_TRUE(r2.used_fallback);
    expectFiniteWithinBounds(r2.command, veh.params, "warm");
    EXPECT_LT((r2.command - next).cwiseAbs().maxCoeff(), 1e-12);
    // The loop recovers when the measurement is feasible again.
    const MpcResult r3 = mpc.step(2 * s.dt, r1.predicted_auv.col(1), x_ds);
    EXPECT_TRUE(r3.status == SolveStatus::kSolved || r3.status == SolveStatus::kAcceptable)
        << toString(r3.status);
    EXPECT_FALSE(r3.used_fallback);
  }
}

TEST(MpcStatus, SoftFovWithTheAuvBehindTheDsSolvesWithTheViolationInTheSlacks) {
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(true);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  const Vec12 behind = behindTheDs();
  const FovPyramid ds_pyr = fovPyramid(poseOf(x_ds), veh.camera);
  const double h1 = fovPlaneValues(ds_pyr, behind.head<3>()).maxCoeff();  // step 1 is p_0
  // From this cold start the soft problem needs more than the default 50 iterations (measured:
  // at max_iter 50 the solve ends as budget_hit with a dynamically inconsistent iterate, so the
  // fallback is used); allow 500 here to test the solution itself.
  s.max_iter = 500;
  MpcController mpc(s, veh, veh);
  const MpcResult r = mpc.step(0.0, behind, x_ds);
  std::printf("[ info     ] soft behind-DS: %s after %d iterations, max FOV violation %.3f m\n",
              toString(r.status), r.iterations, r.max_fov_violation);
  EXPECT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable)
      << toString(r.status);
  EXPECT_FALSE(r.used_fallback);
  expectFiniteWithinBounds(r.command, veh.params, "soft");
  // The plan's step 1 is the (immovable) start, so the reported violation is at least h1; in
  // 0.5 s from rest the AUV cannot get back into both pyramids, so it stays of that order.
  EXPECT_GE(r.max_fov_violation, h1 - 1e-6);
  EXPECT_LT((r.predicted_auv.col(1).head<3>() - behind.head<3>()).norm(), 1e-9);
  EXPECT_TRUE(std::isfinite(r.cost));
  EXPECT_GT(r.cost, s.soft_penalty * h1) << "the L1 penalty of the step-1 slack is in J";
}

namespace {

/** Fill a DockingNlp with a static DS at (0, 0, −2) and the AUV at x0 (zero-input rollout guess). */
void fillStaticStatusScene(DockingNlp& nlp, const MpcSettings& s, const MpcModel& model,
                           const CameraParams& cam, const DockingGeometry& geo, const Vec12& x0,
                           const Vec12& x_ds) {
  const int ph = nlp.horizon(), ch = nlp.controlHorizon();
  Eigen::MatrixXd refs(kNx, ph);
  for (int i = 1; i <= ph; ++i) {
    refs.col(i - 1) = dockedPoseState(x_ds, geo.dockedPoseInDs());
    nlp.setDsPyramid(i, fovPyramid(poseOf(x_ds), cam));
    nlp.setDsPosition(i, x_ds.head<3>());
  }
  unwrapReferenceAngles(x0.segment<3>(3), refs);
  for (int i = 1; i <= ph; ++i) nlp.setReference(i, refs.col(i - 1));
  nlp.setInitialState(x0);
  DiscreteModel dm(model, s.dt, s.integrator);
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(kNu, ch), x(kNx, ph);
  Vec12 xi = x0;
  for (int i = 0; i < ph; ++i) x.col(i) = xi = dm.step(xi, Vec8::Zero());
  nlp.setPrimalGuess(u, x);
}

}  // namespace

TEST(MpcStatus, SoftSlacksAtTheSolutionAreThePositivePartsOfTheFovRows) {
  // The same geometry on the NLP itself: with the exact L1 penalty, every slack at the optimum is
  // max(0, row value) of its FOV row (docs/ocp.md), so the step-1 DS-FOV slacks are > 0.
  const VehicleConfig veh = statusVehicle();
  const MpcSettings s = statusSettings(true);
  const MpcModel model(veh.params, thesisModel());
  Ipopt::SmartPtr<DockingNlp> nlp = new DockingNlp(s, model, veh.camera);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  const Vec12 behind = behindTheDs();
  fillStaticStatusScene(*nlp, s, model, veh.camera, veh.docking, behind, x_ds);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetNumericValue("tol", 1e-8);
  app->Options()->SetIntegerValue("max_iter", 300);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  ASSERT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
  ASSERT_TRUE(st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level) << st;
  const DockingNlp::Solution& sol = nlp->solution();
  ASSERT_TRUE(sol.valid);
  std::printf("[ info     ] soft behind-DS NLP: %d iterations\n", sol.iterations);
  const FovPyramid ds_pyr = fovPyramid(poseOf(x_ds), veh.camera);
  const Eigen::Vector4d h1 = fovPlaneValues(ds_pyr, behind.head<3>());
  double max_slack = 0.0;
  for (int i = 1; i <= s.horizon; ++i) {
    // Row value without its slack: g = h − s for soft rows (h ≤ 0 enforced as g ≤ 0).
    for (int k = 0; k < nlp->inequalityRowsPerStep(); ++k) {
      const double slack = sol.z[nlp->slackIndex(i) + k];
      const double row = sol.g[nlp->inequalityRow(i) + k] + slack;
      EXPECT_GE(slack, -1e-8);
      EXPECT_NEAR(slack, std::max(0.0, row), 1e-5) << "step " << i << " row " << k;
      max_slack = std::max(max_slack, slack);
    }
  }
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(sol.z[nlp->slackIndex(1) + k], std::max(0.0, h1(k)), 1e-5) << "step 1 DS row " << k;
  EXPECT_GE(max_slack, h1.maxCoeff() - 1e-6);
}

// ---------------------------------------------------------------------------------------------
// 3. Ipopt's second-order derivative checker at ph = 25 with non-neutral buoyancy.

namespace {

/** 2 % positively buoyant, COG 2 cm below and COB 3 cm above the body origin, slightly off-axis:
 *  every term of g(Θ) (2.7) and of its Hessian is nonzero. */
VehicleParams nonNeutralParams() {
  VehicleParams p;
  p.weight = 112.815;
  p.buoyancy = 115.0;
  p.r_g = Vec3(0.004, -0.003, -0.02);
  p.r_b = Vec3(-0.002, 0.005, 0.03);
  return p;
}

/** A drifting, rotating DS (near (0, 0, −2)) over the horizon, the AUV at x0, and a perturbed
 *  rollout guess (same construction as test_docking_nlp.cpp's scene, for the settings' dt). */
void fillDriftingStatusScene(DockingNlp& nlp, const MpcSettings& s, const MpcModel& model,
                             const Vec12& x0, unsigned seed) {
  const CameraParams cam;
  const DockingGeometry geo;
  std::mt19937 rng(seed);
  const int ph = nlp.horizon(), ch = nlp.controlHorizon();
  Eigen::MatrixXd refs(kNx, ph);
  for (int i = 1; i <= ph; ++i) {
    Vec12 x_ds = Vec12::Zero();
    x_ds.segment<3>(0) = Vec3(0.004 * i, -0.002 * i, -2.0 + 0.006 * i);
    x_ds.segment<3>(3) = Vec3(0.02, -0.03, 0.05 + 0.002 * i);
    x_ds.segment<3>(6) = Vec3(0.1, -0.05, 0.15);
    x_ds.segment<3>(9) = Vec3(0.01, 0.0, 0.02);
    refs.col(i - 1) = dockedPoseState(x_ds, geo.dockedPoseInDs());
    nlp.setDsPyramid(i, fovPyramid(poseOf(x_ds), cam));
    nlp.setDsPosition(i, x_ds.head<3>());
  }
  unwrapReferenceAngles(x0.segment<3>(3), refs);
  for (int i = 1; i <= ph; ++i) nlp.setReference(i, refs.col(i - 1));
  nlp.setInitialState(x0);
  DiscreteModel dm(model, s.dt, s.integrator);
  test::setNoisyRolloutGuess(nlp, dm, x0, ch, ph, rng);
}


int countFlaggedLines(const std::string& out) {
  int flagged = 0;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line[0] == '*') ++flagged;
  }
  return flagged;
}

}  // namespace

TEST(MpcStatus, RestoringWrenchHessianTermsAreNonzeroForTheNonNeutralVehicle) {
  // Guard of the checker test below: with W ≠ B and r_b ≠ r_g the contracted model Hessian
  // differs from the neutral one (the g(Θ) terms), and the NLP's Hessian has more structural
  // nonzeros (they are pruned when they vanish identically).
  const MpcSettings s = statusSettings(true);
  const DiscreteModel neutral(MpcModel(VehicleParams(), thesisModel()), s.dt, s.integrator);
  const DiscreteModel heavy(MpcModel(nonNeutralParams(), thesisModel()), s.dt, s.integrator);
  Vec12 x, lam;
  x << 0.3, -0.2, -2.1, 0.3, -0.25, 2.0, 0.2, 0.1, -0.1, 0.05, -0.1, 0.2;
  lam << 0.5, -0.4, 0.3, 0.7, -0.6, 0.2, 0.9, -0.8, 0.6, -0.7, 0.5, 0.4;
  const Vec8 u = Vec8::Constant(5.0);
  Mat12 H0, H1;
  Mat12x8 Hxu0, Hxu1;
  Eigen::Matrix<double, 8, 8> Huu0, Huu1;
  H0.setZero();
  H1.setZero();
  Hxu0.setZero();
  Hxu1.setZero();
  Huu0.setZero();
  Huu1.setZero();
  neutral.hessianContracted(x, u, lam, &H0, &Hxu0, &Huu0);
  heavy.hessianContracted(x, u, lam, &H1, &Hxu1, &Huu1);
  EXPECT_GT((H1 - H0).cwiseAbs().maxCoeff(), 1e-4);
  // (The NLP's Hessian structure is the same for both: g(Θ) only adds values inside the Θ-Θ
  // block that R(Θ) v and J(Θ) ω already make structurally nonzero.)
}

// Ipopt 3.11's second-order checker costs ~0.4 s per checked constraint at ph = 25 (dense loops
// inside TNLPAdapter::CheckDerivatives: a full run is ~3 min), so here it checks the Hessians of
// the rows of the last step (derivative_test_first_index = first row of step ph; with the held
// inputs eliminated no linear rows follow): the 12 dynamics rows x_ph − Φ(x_{ph−1}, u_{ch−1})
// with g(Θ)'s second derivatives and the 8 FOV rows, soft and hard. The full Lagrangian Hessian
// (every row, every column, both integrators) is checked against finite differences by the next
// test, and the checker over all rows at small ph by test_docking_nlp.cpp.
TEST(MpcStatus, IpoptSecondOrderCheckerPh25NonNeutralBuoyancyBothFovsSoftAndHard) {
  const MpcModel model{nonNeutralParams(), thesisModel()};
  Vec12 x0;
  x0 << 2.0, -0.3, -1.8, 0.1, -0.15, -3.0, 0.3, -0.1, 0.2, 0.05, -0.1, 0.2;  // moving, yaw near −π
  for (bool soft : {true, false}) {
    MpcSettings s = statusSettings(soft);  // ph 25, ch 15, dt 0.02, Euler, both FOVs
    s.held_input_copies = false;
    ASSERT_EQ(s.horizon, 25);
    Ipopt::SmartPtr<DockingNlp> nlp = new DockingNlp(s, model, CameraParams());
    fillDriftingStatusScene(*nlp, s, model, x0, soft ? 11u : 12u);
    const std::string name = soft ? "soft" : "hard";
    const int first = nlp->rowIndex(s.horizon);
    ASSERT_EQ(nlp->numConstraints() - first, kNx + 8 + 2);  // dynamics, FOV, attitude
    const std::string out =
        test::runDerivativeChecker(nlp, "derivcheck_" + name + ".txt", first);
    ASSERT_NE(out.find("Starting derivative checker for second derivatives"), std::string::npos)
        << name << "\n" << out.substr(0, 2000);
    EXPECT_NE(out.find("No errors detected by derivative checker."), std::string::npos)
        << name << "\n" << out.substr(0, 4000);
    EXPECT_EQ(countFlaggedLines(out), 0) << name;
  }
}

namespace {

/** ∇L = σ∇f + Jᵀλ with the sparse Jacobian (cheap enough for a full FD Hessian at ph = 25). */
Eigen::VectorXd statusGradLagrangian(DockingNlp& nlp, const std::vector<double>& z, double sigma,
                                     const Eigen::VectorXd& lambda,
                                     const std::vector<Ipopt::Index>& jr,
                                     const std::vector<Ipopt::Index>& jc) {
  const int n = nlp.numVariables(), m = nlp.numConstraints(), nnz = nlp.numJacobianNonzeros();
  Eigen::VectorXd g(n);
  nlp.eval_grad_f(n, z.data(), true, g.data());
  g *= sigma;
  std::vector<double> v(nnz);
  nlp.eval_jac_g(n, z.data(), true, m, nnz, nullptr, nullptr, v.data());
  for (int k = 0; k < nnz; ++k) g(jc[k]) += v[k] * lambda(jr[k]);
  return g;
}

}  // namespace

TEST(MpcStatus, FullLagrangianHessianMatchesFiniteDifferencesPh25NonNeutralSoftAndHard) {
  const MpcModel model{nonNeutralParams(), thesisModel()};
  Vec12 x0;
  x0 << 2.0, -0.3, -1.8, 0.1, -0.15, -3.0, 0.3, -0.1, 0.2, 0.05, -0.1, 0.2;
  for (Integrator integ : {Integrator::kEuler, Integrator::kRk4}) {
    for (bool soft : {true, false}) {
      MpcSettings s = statusSettings(soft);
      s.integrator = integ;
      DockingNlp nlp(s, model, CameraParams());
      fillDriftingStatusScene(nlp, s, model, x0, soft ? 21u : 22u);
      const std::string name = std::string(integratorName(integ)) + (soft ? "_soft" : "_hard");
      const int n = nlp.numVariables(), m = nlp.numConstraints();
      const int jnnz = nlp.numJacobianNonzeros(), hnnz = nlp.numHessianNonzeros();
      std::vector<Ipopt::Index> jr(jnnz), jc(jnnz), hr(hnnz), hc(hnnz);
      nlp.eval_jac_g(n, nullptr, true, m, jnnz, jr.data(), jc.data(), nullptr);
      nlp.eval_h(n, nullptr, true, 1.0, m, nullptr, true, hnnz, hr.data(), hc.data(), nullptr);
      // The starting point (rollout + noise), slacks set positive, random multipliers.
      std::vector<double> z(n), zl(n), zu(n), lamv(m);
      nlp.get_starting_point(n, true, z.data(), false, zl.data(), zu.data(), m, false, lamv.data());
      std::mt19937 rng(soft ? 31 : 32);
      std::uniform_real_distribution<double> uni(-1.0, 1.0);
      if (soft) {
        for (int j = nlp.slackIndex(1); j < n; ++j) z[j] = 0.1 + 0.05 * uni(rng);
      }
      Eigen::VectorXd lambda(m);
      for (int k = 0; k < m; ++k) lambda(k) = uni(rng);
      const double sigma = 0.7;
      std::vector<double> vals(hnnz);
      nlp.eval_h(n, z.data(), true, sigma, m, lambda.data(), true, hnnz, nullptr, nullptr, vals.data());
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
      for (int k = 0; k < hnnz; ++k) {
        H(hr[k], hc[k]) += vals[k];
        if (hr[k] != hc[k]) H(hc[k], hr[k]) += vals[k];
      }
      double err = 0.0;
      for (int j = 0; j < n; ++j) {
        const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
        std::vector<double> zp = z, zm = z;
        zp[j] += h;
        zm[j] -= h;
        const Eigen::VectorXd col = (statusGradLagrangian(nlp, zp, sigma, lambda, jr, jc) -
                                     statusGradLagrangian(nlp, zm, sigma, lambda, jr, jc)) /
                                    (2 * h);
        err = std::max(err, (H.col(j) - col).cwiseAbs().maxCoeff());
      }
      EXPECT_LT(err, 1e-5 * std::max(1.0, H.cwiseAbs().maxCoeff())) << name;
    }
  }
}

namespace {

/** Negative control at ph = 25: one Hessian entry off by 0.5 (whatever the multipliers) must be
 *  flagged by the same restricted assertion (so it is not vacuous). */
class DropOneHessianEntryNlp : public DockingNlp {
 public:
  using DockingNlp::DockingNlp;
  int drop = 0;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    const bool ok = DockingNlp::eval_h(n, x, new_x, obj_factor, m, lambda, new_lambda, nele_hess,
                                       iRow, jCol, values);
    if (values) values[drop] += 0.5;
    return ok;
  }
};

}  // namespace

TEST(MpcStatus, CheckerAssertionFlagsAWrongHessianEntryAtPh25) {
  const MpcModel model{nonNeutralParams(), thesisModel()};
  MpcSettings s = statusSettings(false);
  s.held_input_copies = false;
  Ipopt::SmartPtr<DropOneHessianEntryNlp> nlp = new DropOneHessianEntryNlp(s, model, CameraParams());
  const int first = nlp->numConstraints() - 1;  // the last row only: the entry is off in every row
  {  // a diagonal Hessian entry of x_ph
    const int nnz = nlp->numHessianNonzeros();
    std::vector<Ipopt::Index> r(nnz), c(nnz);
    nlp->eval_h(nlp->numVariables(), nullptr, true, 1.0, nlp->numConstraints(), nullptr, true, nnz,
                r.data(), c.data(), nullptr);
    nlp->drop = -1;
    for (int k = 0; k < nnz; ++k)
      if (r[k] == c[k] && r[k] == nlp->xIndex(s.horizon) + 4) nlp->drop = k;  // pitch of x_ph
    ASSERT_GE(nlp->drop, 0);
  }
  Vec12 x0;
  x0 << 2.0, -0.3, -1.8, 0.1, -0.15, -3.0, 0.3, -0.1, 0.2, 0.05, -0.1, 0.2;
  fillDriftingStatusScene(*nlp, s, model, x0, 13u);
  const std::string out =
      test::runDerivativeChecker(nlp, "derivcheck_broken.txt", first);
  EXPECT_EQ(out.find("No errors detected by derivative checker."), std::string::npos);
  EXPECT_GE(countFlaggedLines(out), 1);
}

// ---------------------------------------------------------------------------------------------
// 4. L-BFGS in closed loop on the MPC's own model.

namespace {

struct StatusLoop {
  double docked_at = -1.0;
  double d0 = 0.0, d_end = 0.0;  ///< connector distance at start and end [m]
  double max_abs_thrust = 0.0;
  bool finite = true;
  int solves = 0, fallbacks = 0, not_converged = 0, iterations = 0;
};

/** The static scenario (docs/scenarios.md) on the MPC's own model (ModelPlant, RK4 at 2 ms) until
 *  docked or t_max [s]. */
StatusLoop runStatusStatic(const MpcSettings& s, double t_max) {
  const VehicleConfig veh = statusVehicle();
  Vec12 x_auv0, x_ds0;
  statusStaticStart(&x_auv0, &x_ds0);
  ModelPlant plant(veh, veh, x_auv0, x_ds0, 0.002);
  MpcController mpc(s, veh, veh);
  StatusLoop o;
  o.d0 = connectorError(x_auv0, x_ds0, veh.docking).norm();
  const int steps = static_cast<int>(std::lround(t_max / s.dt));
  for (int k = 0; k < steps; ++k) {
    const Vec12 x_auv = plant.auvState(), x_ds = plant.dsState();
    if (isDocked(x_auv, x_ds, veh.docking)) {
      o.docked_at = plant.time();
      break;
    }
    const MpcResult r = mpc.step(plant.time(), x_auv, x_ds);
    ++o.solves;
    o.iterations += r.iterations;
    if (r.used_fallback) ++o.fallbacks;
    if (r.status != SolveStatus::kSolved && r.status != SolveStatus::kAcceptable) ++o.not_converged;
    o.finite = o.finite && r.command.allFinite();
    o.max_abs_thrust = std::max(o.max_abs_thrust, r.command.cwiseAbs().maxCoeff());
    plant.advance(s.dt, r.command, Vec6::Zero());
  }
  o.d_end = connectorError(plant.auvState(), plant.dsState(), veh.docking).norm();
  return o;
}

}  // namespace

// L-BFGS (Ipopt's limited-memory Hessian) on the static scenario, every constraint on, soft. At the
// real ph = 25, dt = 0.02 it docks within 8 s too, but nearly every solve runs into max_iter (50)
// and the loop took ~70 s (on a loaded 2-core machine), beyond this file's budget; with max_iter 10 (≈ a 15 ms budget) it does not dock
// in 8 s (0.32 m left). So this runs the same 0.5 s look-ahead at ph = 10, ch = 6, dt = 0.05:
// measured docked at 7.9 s (exact Hessian at ph = 25: 6.2 s, test_mpc_controller.cpp), ~60 % of
// the solves ending at max_iter; the 10 s limit leaves ~25 % margin.
TEST(MpcStatus, LbfgsHessianDocksTheStaticScenarioInClosedLoop) {
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(true);
  s.hessian = HessianMode::kLbfgs;
  s.horizon = 10;
  s.control_horizon = 6;
  s.dt = 0.05;
  // Without the margin inside the pyramids: with it the start lies just outside the narrowed DS
  // pyramid, and L-BFGS then stops at max_iter in every period (the exact Hessian does not).
  s.fov_margin = 0.0;
  // L-BFGS's memory is lost at every solve, so the warm start's multipliers fit its first
  // iterations less well than the exact Hessian's: the floor of 1e-4 on them (rather than the
  // exact Hessian's 1e-6, config/mpc.yaml) keeps its fallbacks rare.
  s.mult_bound_push = 1e-4;
  const StatusLoop o = runStatusStatic(s, 10.0);
  std::printf("[ info     ] lbfgs ph 10: docked at %.2f s, %d solves, %d not converged, %d fallbacks\n",
              o.docked_at, o.solves, o.not_converged, o.fallbacks);
  EXPECT_GT(o.docked_at, 0.0) << "not docked within 10 s; connector distance " << o.d0 << " -> "
                              << o.d_end << " m";
  EXPECT_LT(o.d_end, 0.04 * std::sqrt(3.0)) << "docked means every axis below 4 cm";
  EXPECT_TRUE(o.finite);
  EXPECT_LE(o.max_abs_thrust, veh.params.thrust_max);
  EXPECT_GT(o.max_abs_thrust, 1.0) << "the loop actually commanded thrust";
  // The fallback (the previous plan's next input) is the exception, not the rule.
  EXPECT_LT(o.fallbacks, o.solves / 5);
}

// ---------------------------------------------------------------------------------------------
// 5. Non-finite inputs in one state only.

TEST(MpcStatus, NanInTheDsStateOnlyGivesTheFallbackAndIsNotRecorded) {
  const VehicleConfig veh = statusVehicle();
  const MpcSettings s = statusSettings(true);
  MpcController mpc(s, veh, veh);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  Vec12 bad_ds = x_ds;
  bad_ds(7) = std::numeric_limits<double>::quiet_NaN();  // a DS velocity
  // No previous plan: zero thrust.
  MpcResult r = mpc.step(0.0, x_auv, bad_ds);
  EXPECT_EQ(r.status, SolveStatus::kFailed);
  EXPECT_TRUE(r.used_fallback);
  EXPECT_EQ(r.command, Vec8::Zero());
  // The NaN was not recorded in the DS history: the next finite period predicts a finite DS path
  // (the DS at rest stays at rest) and solves.
  r = mpc.step(s.dt, x_auv, x_ds);
  ASSERT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable) << toString(r.status);
  EXPECT_TRUE(r.predicted_ds.allFinite());
  EXPECT_LT((r.predicted_ds.col(s.horizon - 1).head<3>() - x_ds.head<3>()).norm(), 1e-6);
  const Vec8 next = r.planned_u.col(1);
  // With a previous plan: its next input, finite and within the bounds.
  bad_ds = x_ds;
  bad_ds(3) = std::numeric_limits<double>::quiet_NaN();  // the DS roll
  const MpcResult f = mpc.step(2 * s.dt, x_auv, bad_ds);
  EXPECT_EQ(f.status, SolveStatus::kFailed);
  EXPECT_TRUE(f.used_fallback);
  expectFiniteWithinBounds(f.command, veh.params, "nan x_ds");
  EXPECT_LT((f.command - next).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(MpcStatus, InfInTheAuvStateOnlyGivesTheFallback) {
  const VehicleConfig veh = statusVehicle();
  const MpcSettings s = statusSettings(true);
  MpcController mpc(s, veh, veh);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);
  Vec12 bad = x_auv;
  bad(0) = std::numeric_limits<double>::infinity();
  MpcResult r = mpc.step(0.0, bad, x_ds);
  EXPECT_EQ(r.status, SolveStatus::kFailed);
  EXPECT_TRUE(r.used_fallback);
  EXPECT_EQ(r.command, Vec8::Zero());
  r = mpc.step(s.dt, x_auv, x_ds);
  ASSERT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable) << toString(r.status);
  const Vec8 u1 = r.planned_u.col(1), u2 = r.planned_u.col(2);
  // Two consecutive bad periods: each returns the next input of the (shifted) plan.
  bad = x_auv;
  bad(9) = -std::numeric_limits<double>::infinity();  // roll rate
  MpcResult f = mpc.step(2 * s.dt, bad, x_ds);
  EXPECT_EQ(f.status, SolveStatus::kFailed);
  EXPECT_TRUE(f.used_fallback);
  expectFiniteWithinBounds(f.command, veh.params, "inf x_auv 1");
  EXPECT_LT((f.command - u1).cwiseAbs().maxCoeff(), 1e-12);
  f = mpc.step(3 * s.dt, bad, x_ds);
  EXPECT_TRUE(f.used_fallback);
  expectFiniteWithinBounds(f.command, veh.params, "inf x_auv 2");
  EXPECT_LT((f.command - u2).cwiseAbs().maxCoeff(), 1e-12);
  // Recovery.
  r = mpc.step(4 * s.dt, x_auv, x_ds);
  EXPECT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable)
      << toString(r.status);
  EXPECT_TRUE(r.command.allFinite());
}

// Attitude recovery (docs/ocp.md#attitude-recovery): beyond the envelope's bound plus
// recovery_margin the stabilising law's command replaces the solver's, until both angles are
// back within the bound (hysteresis); the solver's own outcome is still reported; a station
// tilted beyond the limit moves the bound; with recovery off the solver's command stands.
TEST(MpcStatus, AttitudeRecoveryTakesOverBeyondTheEnvelopeAndHandsBackWithinIt) {
  const VehicleConfig veh = statusVehicle();
  MpcSettings s = statusSettings(true);
  ASSERT_TRUE(s.attitude.enabled && s.attitude.recovery);
  const double deg = M_PI / 180.0;
  const double limit = s.attitude.max_roll, margin = s.attitude.recovery_margin;
  ASSERT_DOUBLE_EQ(limit, s.attitude.max_pitch);
  const StabilisingLaw law(s.degradation, veh.params);
  Vec12 x_auv, x_ds;
  statusStaticStart(&x_auv, &x_ds);

  auto run = [&](MpcController& mpc, const std::vector<std::pair<int, double>>& angles, const Vec12& ds) {
    std::vector<MpcResult> out;
    for (size_t k = 0; k < angles.size(); ++k) {
      Vec12 x = x_auv;
      x(idx::kAtt + angles[k].first) = angles[k].second;
      out.push_back(mpc.step(k * s.dt, x, ds));
      const MpcResult& r = out.back();
      expectFiniteWithinBounds(r.command, veh.params, "step " + std::to_string(k));
      EXPECT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable)
          << "step " << k << ": " << toString(r.status);
      EXPECT_FALSE(r.used_fallback) << "the solver's outcome is reported as it was, step " << k;
      if (r.recovery()) {
        EXPECT_TRUE(r.degraded());
        EXPECT_STREQ(toString(r.command_source), "recovery");
        const Vec8 expected = law.thrust(x, r.wrench_estimate);
        EXPECT_LT((r.command - expected).cwiseAbs().maxCoeff(), 1e-9) << "step " << k;
      }
    }
    return out;
  };
  {
    MpcController mpc(s, veh, veh);
    // roll: inside; beyond bound + margin (enter); between bound and bound + margin (stay);
    // within the bound (leave); between again (not re-entered); pitch beyond (enter).
    const std::vector<std::pair<int, double>> angles = {
        {0, 0.5 * limit}, {0, limit + margin + 2 * deg}, {0, limit + 0.5 * margin},
        {0, limit - 1 * deg}, {0, limit + 0.5 * margin}, {1, limit + margin + 2 * deg}};
    const std::vector<bool> expect = {false, true, true, false, false, true};
    const std::vector<MpcResult> r = run(mpc, angles, x_ds);
    for (size_t k = 0; k < r.size(); ++k) {
      EXPECT_EQ(r[k].recovery(), expect[k]) << "step " << k << ": " << toString(r[k].command_source);
      if (!expect[k]) {
        EXPECT_EQ(r[k].command_source, CommandSource::kSolution) << "step " << k;
      }
    }
    // Recovery levels the AUV: the commanded roll moment opposes the roll.
    const Vec6 tau = veh.params.tcm * r[1].command;
    EXPECT_LT(tau(3), 0.0);
  }
  {
    // The station rolled 18 deg: the bound is 18 + reference_margin (below the follow limit), so
    // 21 deg is no recovery and 18 + reference_margin + margin + 2 deg is.
    Vec12 ds = x_ds;
    ds(idx::kAtt) = 18.0 * deg;
    const double bound = 18.0 * deg + s.attitude.reference_margin;
    ASSERT_LT(bound, s.attitude.follow_limit);
    MpcController mpc(s, veh, veh);
    const std::vector<MpcResult> r = run(mpc, {{0, 21.0 * deg}, {0, bound + margin + 2 * deg}}, ds);
    EXPECT_FALSE(r[0].recovery());
    EXPECT_TRUE(r[1].recovery());
  }
  {
    // A station knocked to 70 deg of roll is followed only to the follow limit: an AUV rolled
    // with it beyond the limit plus the margin is recovered, one within the limit is not.
    Vec12 ds = x_ds;
    ds(idx::kAtt) = 70.0 * deg;
    const double bound = s.attitude.follow_limit;
    MpcController mpc(s, veh, veh);
    const std::vector<MpcResult> r =
        run(mpc, {{0, bound - 2 * deg}, {0, bound + margin + 2 * deg}}, ds);
    EXPECT_FALSE(r[0].recovery());
    EXPECT_TRUE(r[1].recovery());
  }
  {
    MpcSettings off = s;
    off.attitude.recovery = false;
    MpcController mpc(off, veh, veh);
    const std::vector<MpcResult> r = run(mpc, {{0, 40.0 * deg}}, x_ds);
    EXPECT_EQ(r[0].command_source, CommandSource::kSolution);
  }
}
