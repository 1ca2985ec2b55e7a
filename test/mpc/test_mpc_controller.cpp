// MpcController in closed loop with its own model as the plant (ModelPlant: RK4 at 2 ms), the
// static scenario of docs/scenarios.md, every constraint on; and its fallback behaviour.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/collision_geometry.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/mpc_model.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"

using namespace auv_docking;

namespace {

VehicleConfig vehicle() {
  return loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
}

MpcSettings loopSettings(int ph, int ch, double dt, bool soft) {
  MpcSettings s = loadMpcSettings(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml");
  s.horizon = ph;
  s.control_horizon = ch;
  s.dt = dt;
  s.soft = soft;
  s.ds_fov = true;
  s.auv_fov = true;
  s.predict = true;
  // Tests must not depend on the machine's speed: no wall-clock budget (max_iter still bounds).
  s.time_budget_ms = 0.0;
  return s;
}

/** Default start (docs/scenarios.md#start-states): DS at rest at (0, 0, −2), yaw 0; AUV at rest at
 *  (3.5, 0.4, −2.3), yaw π. */
void staticStart(Vec12* x_auv, Vec12* x_ds) {
  x_ds->setZero();
  (*x_ds)(2) = -2.0;
  x_auv->setZero();
  x_auv->head<3>() = Vec3(3.5, 0.4, -2.3);
  (*x_auv)(5) = M_PI;
}

struct LoopOutcome {
  double docked_at = -1.0;
  int solves = 0, not_converged = 0;
  bool finite = true;
  double max_abs_thrust = 0.0;
  double worst_fov = -1e9;  ///< largest FOV plane value actually reached by the plant [m]
  double attitude_error_at_dock = 0.0;
};

LoopOutcome runStatic(const MpcSettings& s, double t_max) {
  const VehicleConfig veh = vehicle();
  Vec12 x_auv0, x_ds0;
  staticStart(&x_auv0, &x_ds0);
  ModelPlant plant(veh, veh, x_auv0, x_ds0, 0.002);
  MpcController mpc(s, veh, veh);
  const FovPyramidBody auv_pyr = fovPyramidInBody(veh.camera);
  LoopOutcome out;
  const int steps = static_cast<int>(std::lround(t_max / s.dt));
  for (int k = 0; k < steps; ++k) {
    const Vec12 x_auv = plant.auvState(), x_ds = plant.dsState();
    if (isDocked(x_auv, x_ds, veh.docking)) {
      out.docked_at = plant.time();
      const Pose dp = compose(poseOf(x_ds), veh.docking.dockedPoseInDs());
      out.attitude_error_at_dock = rotationAngleBetween(dp.R(), rotation(x_auv.segment<3>(3)));
      break;
    }
    const MpcResult r = mpc.step(plant.time(), x_auv, x_ds);
    ++out.solves;
    if (r.status != SolveStatus::kSolved && r.status != SolveStatus::kAcceptable) ++out.not_converged;
    out.finite = out.finite && r.command.allFinite();
    out.max_abs_thrust = std::max(out.max_abs_thrust, r.command.cwiseAbs().maxCoeff());
    // Co-visibility of the actual states: the AUV in the DS pyramid, the DS in the AUV pyramid.
    const FovPyramid ds_pyr = fovPyramid(poseOf(x_ds), veh.camera);
    out.worst_fov = std::max(out.worst_fov, fovPlaneValues(ds_pyr, x_auv.head<3>()).maxCoeff());
    Eigen::Vector4d h;
    fovConstraintOnObserver(x_auv.head<3>(), x_auv.segment<3>(3), x_ds.head<3>(), auv_pyr, &h,
                            nullptr, nullptr, nullptr);
    out.worst_fov = std::max(out.worst_fov, h.maxCoeff());
    plant.advance(s.dt, r.command, Vec6::Zero());
  }
  return out;
}

}  // namespace

// Time limits: on this formulation (S = I₈ on the thrust increments in N) the loop on its
// own model docks the static scenario in 6.2 s at ph = 25, dt = 0.02 and in 14.5 s at ph = ch = 5,
// dt = 0.1 (measured with this test's plant). The limits leave ~30 % margin; the thesis's 2.29 s
// was in Gazebo with its own plant and is not comparable to a test on the MPC's own model.
TEST(MpcControllerClosedLoop, DocksStaticScenarioPh25SoftWithEveryConstraint) {
  const LoopOutcome o = runStatic(loopSettings(25, 15, 0.02, true), 8.0);
  EXPECT_GT(o.docked_at, 0.0) << "not docked within 8 s";
  EXPECT_TRUE(o.finite);
  EXPECT_LE(o.max_abs_thrust, 40.0);
  EXPECT_EQ(o.not_converged, 0);
  EXPECT_LT(o.worst_fov, 0.0) << "left a camera's FOV";
  EXPECT_LT(o.attitude_error_at_dock, 0.1);
}

TEST(MpcControllerClosedLoop, DocksStaticScenarioPh25HardWithEveryConstraint) {
  const LoopOutcome o = runStatic(loopSettings(25, 15, 0.02, false), 8.0);
  EXPECT_GT(o.docked_at, 0.0) << "not docked within 8 s";
  EXPECT_TRUE(o.finite);
  EXPECT_LE(o.max_abs_thrust, 40.0);
  EXPECT_EQ(o.not_converged, 0);
  EXPECT_LT(o.worst_fov, 0.0);
}

TEST(MpcControllerClosedLoop, DocksStaticScenarioThesisPh5SoftAndHard) {
  for (bool soft : {true, false}) {
    const LoopOutcome o = runStatic(loopSettings(5, 5, 0.1, soft), 19.0);
    EXPECT_GT(o.docked_at, 0.0) << (soft ? "soft" : "hard") << ": not docked within 19 s";
    EXPECT_TRUE(o.finite);
    EXPECT_LE(o.max_abs_thrust, 40.0);
    EXPECT_EQ(o.not_converged, 0);
    EXPECT_LT(o.worst_fov, 0.0);
  }
}

TEST(MpcControllerClosedLoop, Rk4ModelAlsoDocks) {
  MpcSettings s = loopSettings(25, 15, 0.02, true);
  s.integrator = Integrator::kRk4;
  const LoopOutcome o = runStatic(s, 8.0);
  EXPECT_GT(o.docked_at, 0.0);
  EXPECT_TRUE(o.finite);
}

TEST(MpcController, PrepareLeavesTheControllerAsAFreshOne) {
  // prepare() solves once on other states and resets: the first period afterwards starts cold
  // (no warm start, no DS history) and gives the command of a fresh controller.
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  MpcSettings s = loadMpcSettings(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml");
  s.time_budget_ms = 0.0;
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(2.5, -0.3, -2.1);
  x_auv(5) = M_PI - 0.1;
  Vec12 other_auv = x_auv, other_ds = x_ds;
  other_auv.head<3>() = Vec3(4.0, 0.8, -2.6);
  other_ds(8) = 0.2;  // a sinking DS: a history the predictor must forget
  MpcController fresh(s, veh, veh), prepared(s, veh, veh);
  EXPECT_GT(prepared.prepare(other_auv, other_ds), 0.0);
  const MpcResult a = fresh.step(0.0, x_auv, x_ds);
  const MpcResult b = prepared.step(0.0, x_auv, x_ds);
  ASSERT_TRUE(a.status == SolveStatus::kSolved || a.status == SolveStatus::kAcceptable) << toString(a.status);
  ASSERT_TRUE(b.status == SolveStatus::kSolved || b.status == SolveStatus::kAcceptable) << toString(b.status);
  EXPECT_TRUE(b.guess_lambda.empty());  // cold: no dual warm start
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_LT((a.command - b.command).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((a.predicted_ds - b.predicted_ds).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(MpcController, NonFiniteStatesGiveTheFiniteFallback) {
  const VehicleConfig veh = vehicle();
  MpcController mpc(loopSettings(10, 6, 0.02, true), veh, veh);
  Vec12 x_auv, x_ds;
  staticStart(&x_auv, &x_ds);
  // No previous solution: the fallback is zero thrust.
  Vec12 bad = x_auv;
  bad(4) = std::nan("");
  MpcResult r = mpc.step(0.0, bad, x_ds);
  EXPECT_TRUE(r.used_fallback);
  EXPECT_EQ(r.status, SolveStatus::kFailed);
  EXPECT_EQ(r.command, Vec8::Zero());
  // After a solve, the fallback is the plan's next input.
  r = mpc.step(0.02, x_auv, x_ds);
  ASSERT_EQ(r.status, SolveStatus::kSolved);
  EXPECT_FALSE(r.used_fallback);
  const Vec8 next = r.planned_u.col(1);
  Vec12 bad_ds = x_ds;
  bad_ds(0) = std::numeric_limits<double>::infinity();
  const MpcResult f = mpc.step(0.04, x_auv, bad_ds);
  EXPECT_TRUE(f.used_fallback);
  EXPECT_TRUE(f.command.allFinite());
  EXPECT_LT((f.command - next).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE(f.command.cwiseAbs().maxCoeff(), 40.0);
  // And the loop recovers on the next finite measurement.
  EXPECT_EQ(mpc.step(0.06, x_auv, x_ds).status, SolveStatus::kSolved);
}

TEST(MpcController, TheReferencesAimInsertionDepthPastTheConnector) {
  // approach_corridor.insertion_depth (docs/physical_docking.md#insertion): with the corridor on,
  // the references are the docked pose moved that far along the DS's −x, into the funnel; the
  // DS turned 90° in yaw makes that the world's −y. With the corridor off they are the docked
  // pose itself.
  const VehicleConfig veh = vehicle();
  Vec12 x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_ds(5) = M_PI / 2.0;
  const Vec12 dp = dockedPoseState(x_ds, veh.docking.dockedPoseInDs());
  Vec12 x_auv = dp;
  x_auv.head<3>() += Vec3(0.2, 1.5, -0.1);  // out in front of the DS (its +x is the world's +y)
  for (const bool corridor : {true, false}) {
    MpcSettings s = loopSettings(10, 6, 0.02, true);
    s.approach_corridor.enabled = corridor;
    s.approach_corridor.insertion_depth = 0.05;
    s.approach_corridor.insertion_fade_radius = 0.0;  // the full depth off the axis too
    MpcController mpc(s, veh, veh);
    const MpcResult r = mpc.step(0.0, x_auv, x_ds);
    ASSERT_EQ(r.reference.cols(), s.horizon);
    const Vec3 expected = dp.head<3>() - (corridor ? Vec3(0.0, 0.05, 0.0) : Vec3::Zero());
    for (int i = 0; i < s.horizon; ++i) {
      EXPECT_LT((r.reference.col(i).head<3>() - expected).norm(), 1e-9)
          << "corridor " << corridor << " step " << i << ": " << r.reference.col(i).head<3>().transpose();
      EXPECT_LT((r.reference.col(i).segment<3>(3) - dp.segment<3>(3)).norm(), 1e-9);  // attitude kept
    }
    EXPECT_LT((mpc.dockedPoseInDs().p - veh.docking.dockedPoseInDs().p -
               (corridor ? Vec3(-0.05, 0.0, 0.0) : Vec3::Zero())).norm(), 1e-12);
  }
}

TEST(MpcController, TheInsertionDepthFadesWithTheConnectorsDistanceFromTheFunnelAxis) {
  // approach_corridor.insertion_fade_radius (docs/physical_docking.md#insertion): the depth is
  // insertion_depth · max(0, 1 − ρ/ρ_f), ρ the AUV connector's distance from the funnel's axis
  // (the DS's body x through its connector), on the MPC's own states. The DS is turned 90° in
  // yaw and the AUV kept at the docked attitude, 0.3 m out along the axis and ρ off it.
  const VehicleConfig veh = vehicle();
  Vec12 x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_ds(5) = M_PI / 2.0;
  const Pose dp = veh.docking.dockedPoseInDs();
  const double depth = 0.04, fade = 0.03;
  struct Case {
    double fade_radius;
    Vec3 offset;  // of the AUV connector from the DS connector, DS frame
    double expected;
  };
  const Case cases[] = {
      {fade, Vec3(0.3, 0.0, 0.0), depth},                              // on the axis
      {fade, Vec3(0.3, 0.0, 0.015), depth / 2.0},                      // half way out
      {fade, Vec3(0.3, -0.009, 0.012), depth * (1.0 - 0.015 / fade)},  // the radius, not y or z
      {fade, Vec3(0.3, 0.03, 0.0), 0.0},                               // at ρ_f
      {fade, Vec3(0.3, 0.0, -0.2), 0.0},                               // far off it
      {0.0, Vec3(0.3, 0.0, -0.2), depth},                              // no fade
  };
  for (const Case& c : cases) {
    MpcSettings s = loopSettings(10, 6, 0.02, true);
    s.approach_corridor.enabled = true;
    s.approach_corridor.insertion_depth = depth;
    s.approach_corridor.insertion_fade_radius = c.fade_radius;
    s.delay_compensation.enabled = false;  // ρ of the state as given
    Pose at = dp;
    at.p += c.offset;  // the AUV moved in the DS frame moves its connector alike
    const Vec12 x_auv = dockedPoseState(x_ds, at);
    MpcController mpc(s, veh, veh);
    const MpcResult r = mpc.step(0.0, x_auv, x_ds);
    EXPECT_NEAR(r.insertion_depth, c.expected, 1e-9) << c.offset.transpose() << " fade " << c.fade_radius;
    // The references aim that far in: along the DS's −x, the world's −y.
    const Vec3 expected = dockedPoseState(x_ds, dp).head<3>() - Vec3(0.0, c.expected, 0.0);
    EXPECT_LT((r.reference.col(0).head<3>() - expected).norm(), 1e-9) << c.offset.transpose();
    EXPECT_NEAR(dp.p.x() - mpc.dockedPoseInDs().p.x(), c.expected, 1e-9);
  }
}

TEST(MpcController, ResultHoldsPathsReferencesAndTheShiftedWarmStart) {
  const VehicleConfig veh = vehicle();
  MpcSettings s = loopSettings(12, 8, 0.02, true);
  s.warm_start_rollout = false;  // the plain shift (the rollout is tested below)
  MpcController mpc(s, veh, veh);
  Vec12 x_auv, x_ds;
  staticStart(&x_auv, &x_ds);
  const MpcResult r1 = mpc.step(0.0, x_auv, x_ds);
  ASSERT_EQ(r1.status, SolveStatus::kSolved);
  EXPECT_EQ(r1.predicted_auv.cols(), s.horizon + 1);
  EXPECT_EQ(r1.predicted_auv.col(0), x_auv);
  EXPECT_EQ(r1.reference.cols(), s.horizon);
  EXPECT_EQ(r1.predicted_ds.cols(), s.horizon);
  // The DS at rest is predicted at rest; the reference is the DP (1, 0, 0, 0, 0, π) in the DS
  // frame, (1, 0, −2) yaw π in the world, unwrapped next to the AUV's yaw π. The corridor is
  // on, but the AUV connector starts far off the funnel's axis, where the insertion depth has
  // faded to 0 (tested above).
  ASSERT_TRUE(s.approach_corridor.enabled);
  ASSERT_GT(s.approach_corridor.insertion_fade_radius, 0.0);
  const double depth = r1.insertion_depth;
  EXPECT_EQ(depth, 0.0);
  for (int i = 0; i < s.horizon; ++i) {
    EXPECT_LT((r1.reference.col(i).head<3>() - Vec3(1.0 - depth, 0.0, -2.0)).norm(), 1e-9);
    EXPECT_NEAR(r1.reference(5, i), M_PI, 1e-9);
  }
  EXPECT_LT(r1.max_fov_violation, 0.0);
  EXPECT_TRUE(std::isfinite(r1.cost));
  // The next solve starts from the shifted plan.
  const MpcResult r2 = mpc.step(s.dt, r1.predicted_auv.col(1), x_ds);
  ASSERT_EQ(r2.guess_u.cols(), s.control_horizon);
  for (int k = 0; k + 1 < s.control_horizon; ++k)
    EXPECT_LT((r2.guess_u.col(k) - r1.planned_u.col(k + 1)).norm(), 1e-12);
  for (int i = 0; i + 1 < s.horizon; ++i)
    EXPECT_LT((r2.guess_x.col(i) - r1.predicted_auv.col(i + 2)).norm(), 1e-12);
  // Started from a consistent shifted plan, the solve needs few iterations.
  EXPECT_LE(r2.iterations, r1.iterations);
}

TEST(MpcController, RolloutWarmStartMeetsTheDynamicsFromTheMeasuredState) {
  // warm_start_rollout: the guess's states are the MPC model run from the measured x_0 under the
  // shifted inputs, even when the measurement is not where the last plan predicted it.
  const VehicleConfig veh = vehicle();
  MpcSettings s = loopSettings(12, 8, 0.02, true);
  s.warm_start_rollout = true;
  MpcController mpc(s, veh, veh);
  Vec12 x_auv, x_ds;
  staticStart(&x_auv, &x_ds);
  const MpcResult r1 = mpc.step(0.0, x_auv, x_ds);
  ASSERT_EQ(r1.status, SolveStatus::kSolved);
  Vec12 x_meas = r1.predicted_auv.col(1);
  x_meas(0) += 0.05;   // 5 cm off in x
  x_meas(8) -= 0.1;    // heave rate off by 0.1 m/s
  const MpcResult r2 = mpc.step(s.dt, x_meas, x_ds);
  for (int k = 0; k + 1 < s.control_horizon; ++k)
    EXPECT_LT((r2.guess_u.col(k) - r1.planned_u.col(k + 1)).norm(), 1e-12);
  MpcModel model(veh.params, s.model);
  model.setWrenchOffset(r2.wrench_estimate);  // the rollout is on the model with this period's τ̂
  const DiscreteModel step(model, s.dt, s.integrator);
  Vec12 x = x_meas;
  for (int i = 0; i < s.horizon; ++i) {
    x = step.step(x, r2.guess_u.col(std::min(i, s.control_horizon - 1)));
    EXPECT_LT((r2.guess_x.col(i) - x).norm(), 1e-12) << "step " << i + 1;
  }
  // The shifted plan alone would start 5 cm and 0.1 m/s off the dynamics.
  EXPECT_GT((r2.guess_x.col(0) - r1.predicted_auv.col(2)).norm(), 0.01);
  EXPECT_EQ(r2.status, SolveStatus::kSolved);
}

TEST(MpcController, YawNearMinusPiDoesNotSpinTheAuv) {
  // The AUV's yaw is reported as −π + 0.05 while the DP yaw is π: the 2π jump must not show.
  const VehicleConfig veh = vehicle();
  MpcController mpc(loopSettings(12, 8, 0.02, true), veh, veh);
  Vec12 x_auv, x_ds;
  staticStart(&x_auv, &x_ds);
  x_auv(5) = -M_PI + 0.05;
  const MpcResult r = mpc.step(0.0, x_auv, x_ds);
  ASSERT_EQ(r.status, SolveStatus::kSolved);
  for (int i = 0; i < r.reference.cols(); ++i) EXPECT_NEAR(r.reference(5, i), -M_PI, 1e-9);
  // The planned yaw stays within a small turn of the start (no 2π excursion).
  for (int i = 0; i < r.predicted_auv.cols(); ++i)
    EXPECT_LT(std::abs(r.predicted_auv(5, i) - x_auv(5)), 0.2);
}

TEST(MpcController, ImpossibleApproachCorridorIsAConfigErrorNamingTheSetting) {
  // The corridor is built from the DS's funnel and the AUV's probe: at the mouth it may be at most
  // mouth_radius − probe_radius − margin wide, and must be wider there than at the throat.
  const VehicleConfig veh = vehicle();
  auto errorOf = [](const MpcSettings& s, const VehicleConfig& auv, const VehicleConfig& ds) {
    try {
      MpcController mpc(s, auv, ds);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const MpcSettings s = loopSettings(10, 6, 0.02, true);
  ASSERT_TRUE(s.approach_corridor.enabled);  // config/mpc.yaml
  ASSERT_EQ(errorOf(s, veh, veh), "no error");

  // A DS whose funnel is too narrow for the corridor's throat: r_m = 0.06 − 0.015 − 0.01.
  VehicleConfig narrow = veh;
  narrow.collision.geometry.receptacle.mouth_radius = 0.06;
  std::string e = errorOf(s, veh, narrow);
  EXPECT_NE(e.find("mpc.constraints.approach_corridor.throat_radius"), std::string::npos) << e;
  EXPECT_NE(e.find("0.035"), std::string::npos) << e;  // the corridor's radius at the mouth
  EXPECT_NE(e.find("got 0.04"), std::string::npos) << e;
  // It is the DS's funnel that counts, not the AUV's.
  EXPECT_EQ(errorOf(s, narrow, veh), "no error");
  // A fat probe does the same from the AUV's side: r_m = 0.12 − 0.075 − 0.01.
  VehicleConfig fat = veh;
  fat.collision.geometry.probe_radius = 0.075;
  e = errorOf(s, fat, veh);
  EXPECT_NE(e.find("mpc.constraints.approach_corridor.throat_radius"), std::string::npos) << e;
  // The corridor off: the same vehicles are accepted.
  MpcSettings off = s;
  off.approach_corridor.enabled = false;
  EXPECT_EQ(errorOf(off, veh, narrow), "no error");

  // The margin so large that nothing is left inside the rim.
  MpcSettings wide = s;
  wide.approach_corridor.margin = 0.2;
  e = errorOf(wide, veh, veh);
  EXPECT_NE(e.find("mpc.constraints.approach_corridor.margin"), std::string::npos) << e;
  EXPECT_NE(e.find("0.2"), std::string::npos) << e;
  // Closing-speed settings built in code.
  MpcSettings slow = s;
  slow.approach_corridor.throat_speed = -0.1;
  e = errorOf(slow, veh, veh);
  EXPECT_NE(e.find("mpc.constraints.approach_corridor.throat_speed"), std::string::npos) << e;
  EXPECT_NE(e.find("-0.1"), std::string::npos) << e;
  MpcSettings gain = s;
  gain.approach_corridor.speed_gain = -2.0;
  e = errorOf(gain, veh, veh);
  EXPECT_NE(e.find("mpc.constraints.approach_corridor.speed_gain"), std::string::npos) << e;
  EXPECT_NE(e.find("-2"), std::string::npos) << e;
}

TEST(MpcController, ApproachCorridorNeedsAFunnelOpeningAlongDsX) {
  // The corridor's rows measure the approach along the DS body +x axis; a DS whose connector (and
  // so its funnel, collision_geometry.h funnelAxis) is on the rear face is named, not run with
  // the closing-speed row's sign reversed.
  const VehicleConfig veh = vehicle();
  VehicleConfig rear = veh;
  rear.docking.ds_connector_in_ds.p = Vec3(-0.5, -0.2, 0.0);
  ASSERT_LT(funnelAxis(rear.collision.geometry, rear.docking.ds_connector_in_ds.p).direction.x(), 0.0);
  MpcSettings s = loopSettings(10, 6, 0.02, true);
  ASSERT_TRUE(s.approach_corridor.enabled);
  try {
    MpcController mpc(s, veh, rear);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("mpc.constraints.approach_corridor.enabled"), std::string::npos) << what;
    EXPECT_NE(what.find("ds_connector_in_ds x = -0.5"), std::string::npos) << what;
  }
  s.approach_corridor.enabled = false;
  EXPECT_NO_THROW(MpcController(s, veh, rear));
  // The shipped DS's funnel opens along +x.
  EXPECT_GT(funnelAxis(veh.collision.geometry, veh.docking.ds_connector_in_ds.p).direction.x(), 0.0);
}
