// The offset-free MPC: the WrenchEstimator (one estimator for the DS predictor and the AUV's τ̂)
// recovers a constant wrench and a current's effect, and the closed loop with τ̂ removes a steady
// heave offset that the MPC without it keeps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/estimation/wrench_estimator.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fossen_model.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"

using namespace auv_docking;

namespace {

/** RK4 with a fine step of an ẋ functional over `duration`. */
template <typename F>
Vec12 integrate(const F& f, Vec12 x, double duration, double h = 0.001) {
  const int n = static_cast<int>(std::lround(duration / h));
  for (int k = 0; k < n; ++k) {
    const Vec12 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

Vec8 randomThrust(std::mt19937& rng, double amplitude) {
  std::uniform_real_distribution<double> uni(-amplitude, amplitude);
  Vec8 u;
  for (int i = 0; i < 8; ++i) u(i) = uni(rng);
  return u;
}

TEST(WrenchEstimator, RecoversAConstantBodyWrenchUnderChangingThrust) {
  VehicleParams p;
  p.r_g = Vec3(0.01, -0.01, 0.02);  // full mass matrix
  const MpcModel model(p, fossenModel());
  Vec6 tau;
  tau << 2.0, -1.5, -3.0, 0.2, -0.1, 0.3;
  WrenchEstimatorSettings s;
  s.frame = WrenchFrame::kBody;
  WrenchEstimator est(s, model);
  std::mt19937 rng(3);
  Vec12 x = Vec12::Zero();
  Vec8 u = Vec8::Zero();
  double t = 0.0;
  est.observe(t, x, u);
  EXPECT_FALSE(est.valid());
  for (int k = 0; k < 60; ++k) {  // 50 Hz, a new thrust every period (the MPC's pattern)
    u = randomThrust(rng, 8.0);
    x = integrate([&](const Vec12& s) { return model.f(s, u, tau); }, x, 0.02);
    t += 0.02;
    est.observe(t, x, u);
  }
  ASSERT_TRUE(est.valid());
  EXPECT_LT((est.wrench() - tau).cwiseAbs().maxCoeff(), 0.02 * tau.cwiseAbs().maxCoeff())
      << est.wrench().transpose();
}

TEST(WrenchEstimator, WorldFrameWrenchOnATurningBody) {
  // The DS predictor's use: a world-fixed push on a body that yaws under it.
  VehicleParams p;
  const MpcModel model(p, fossenModel());
  Vec6 w;
  w << -1.0, 4.0, 0.5, 0.0, 0.0, 1.0;
  auto f = [&](const Vec12& s) {
    const Mat3 Rt = rotation(s.segment<3>(idx::kAtt)).transpose();
    Vec6 tb;
    tb << Rt * w.head<3>(), Rt * w.tail<3>();
    return model.f(s, Vec8::Zero(), tb);
  };
  WrenchEstimatorSettings s;
  s.frame = WrenchFrame::kWorld;
  WrenchEstimator est(s, model);
  Vec12 x = Vec12::Zero();
  for (int k = 0; k <= 100; ++k) {
    est.observe(0.01 * k, x);
    x = integrate(f, x, 0.01);
  }
  ASSERT_TRUE(est.valid());
  EXPECT_GT(std::abs(x(idx::kAtt + 2)), 0.1);  // it did turn
  EXPECT_LT((est.wrench() - w).cwiseAbs().maxCoeff(), 0.02 * w.cwiseAbs().maxCoeff())
      << est.wrench().transpose();
}

TEST(WrenchEstimator, RecoversTheWrenchOfACurrent) {
  // The plant (2.5) with an ocean current the MPC model does not know: the unmodelled wrench is
  // τ_c(x, u) = M (ν̇_plant − f_ν(x, u)), mostly the relative-velocity drag. It varies as the
  // vehicle moves, so the estimate must match its average over the estimation window.
  VehicleParams p;
  const FossenModel plant(p);
  const MpcModel model(p, fossenModel());
  const Vec3 current(0.25, -0.15, 0.05);
  WrenchEstimatorSettings s;
  s.frame = WrenchFrame::kBody;
  WrenchEstimator est(s, model);
  Vec12 x = Vec12::Zero();
  x(idx::kAtt + 2) = M_PI;
  Vec8 u = Vec8::Zero();
  u.head<4>() << 2.0, 2.0, -2.0, -2.0;  // a gentle surge push
  auto trueWrench = [&](const Vec12& sx) {
    const Vec6 nu_dot = plant.acceleration(sx, p.tcm * u, current);
    return Vec6(model.massMatrix() * (nu_dot - model.f(sx, u, Vec6::Zero()).segment<6>(idx::kLin)));
  };
  Vec6 window_sum = Vec6::Zero();
  int window_n = 0;
  const int steps = 100;  // 2 s at 50 Hz
  for (int k = 0; k <= steps; ++k) {
    est.observe(0.02 * k, x, k == 0 ? Vec8::Zero() : u);
    if (k > steps - 25) {  // the last 0.5 s: the estimator's window
      window_sum += trueWrench(x);
      ++window_n;
    }
    x = integrate([&](const Vec12& sx) { return plant.stateDerivative(sx, p.tcm * u, current); }, x, 0.02);
  }
  ASSERT_TRUE(est.valid());
  const Vec6 truth = window_sum / window_n;
  EXPECT_GT(truth.head<3>().norm(), 1.0);  // the current's drag is felt
  EXPECT_LT((est.wrench() - truth).head<3>().norm(), 0.1 * truth.head<3>().norm())
      << "estimate " << est.wrench().transpose() << "\ntruth    " << truth.transpose();
}

TEST(WrenchEstimator, RejectsBadSettingsAndIgnoresNonFiniteSamples) {
  const MpcModel model(VehicleParams(), fossenModel());
  WrenchEstimatorSettings s;
  s.window = 0.0;
  EXPECT_THROW(WrenchEstimator(s, model), std::invalid_argument);
  s = WrenchEstimatorSettings();
  s.regularisation = -1.0;
  EXPECT_THROW(WrenchEstimator(s, model), std::invalid_argument);
  WrenchEstimator est(WrenchEstimatorSettings(), model);
  Vec12 x = Vec12::Zero();
  for (int k = 0; k < 30; ++k) est.observe(0.02 * k, x);
  ASSERT_TRUE(est.valid());
  x(7) = std::nan("");
  est.observe(0.62, x);
  EXPECT_TRUE(est.wrench().allFinite());
  EXPECT_LT(est.wrench().norm(), 1e-9);
}

// ---- closed loop ----

VehicleConfig vehicle() {
  return loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
}

/** config/mpc.yaml on the fossen model with τ̂ on or off, without a wall-clock budget (no
 *  dependence on the machine's speed). */
MpcSettings settingsWithOffsetFree(bool offset_free) {
  MpcSettings s = loadMpcSettings(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml");
  s.model = fossenModel();
  s.offset_free.enabled = offset_free;
  s.time_budget_ms = 0.0;
  // The model plant has no funnel or seat: aim at the connector itself, so that the offset
  // measured is the controller's (docs/physical_docking.md#insertion).
  s.approach_corridor.insertion_depth = 0.0;
  return s;
}

/** The ModelPlant with the DS at rest at (0, 0, −2) and the AUV facing it from `p_auv`. */
ModelPlant staticStart(const VehicleConfig& veh, const MpcSettings& s, const Vec3& p_auv) {
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = p_auv;
  x_auv(5) = M_PI;
  return ModelPlant(veh, veh, x_auv, x_ds, 0.002, s.model);
}

/** Static docking on the fossen ModelPlant with an unknown constant body wrench on the AUV;
 *  returns the mean connector error over the last second of `t_end` seconds and τ̂ at the end. */
Vec3 finalConnectorError(bool offset_free, const Vec6& unknown, Vec6* tau_hat) {
  const MpcSettings s = settingsWithOffsetFree(offset_free);
  const VehicleConfig veh = vehicle();
  ModelPlant plant = staticStart(veh, s, Vec3(2.0, 0.1, -2.1));
  plant.setAuvWrench(unknown);
  MpcController mpc(s, veh, veh);
  Vec3 acc = Vec3::Zero();
  int n = 0;
  const int steps = 400;  // 8 s
  for (int k = 0; k < steps; ++k) {
    const MpcResult r = mpc.step(plant.time(), plant.auvState(), plant.dsState());
    EXPECT_TRUE(r.command.allFinite());
    if (tau_hat) *tau_hat = r.wrench_estimate;
    plant.advance(s.dt, r.command, Vec6::Zero());
    if (k >= steps - 50) {
      acc += connectorError(plant.auvState(), plant.dsState(), veh.docking);
      ++n;
    }
  }
  return acc / n;
}

TEST(OffsetFreeMpc, SteadyHeaveOffsetGoesToZero) {
  // The AUV is 4 N heavy in the water, which the MPC's model does not know.
  Vec6 heavy = Vec6::Zero();
  heavy(2) = -4.0;
  Vec6 tau_hat;
  const Vec3 e_without = finalConnectorError(false, heavy, nullptr);
  const Vec3 e_with = finalConnectorError(true, heavy, &tau_hat);
  RecordProperty("heave_offset_without_mm", std::to_string(1e3 * e_without.z()));
  RecordProperty("heave_offset_with_mm", std::to_string(1e3 * e_with.z()));
  // connectorError is per axis and absolute: the offset the AUV keeps in heave.
  EXPECT_GT(e_without.z(), 0.01);  // it hangs off without τ̂ ...
  EXPECT_LT(std::abs(e_with.z()), 0.002);  // ... and not with it
  EXPECT_NEAR(tau_hat(2), -4.0, 0.2);
  EXPECT_LT(e_with.head<2>().cwiseAbs().maxCoeff(), 0.01);
}

/** Static docking on the fossen ModelPlant, 4 N heavy, with each command landing `late` of a
 *  period after the odometry it answers (the previous command acts until then, as through ROS
 *  in real time). Returns the largest |τ̂_z − (−4 N)| after the first second; with `feedback`
 *  the controller is given the mean thrust that acted over each interval. */
double worstHeaveEstimateError(bool feedback, double late, double* final_offset) {
  const MpcSettings s = settingsWithOffsetFree(true);
  const VehicleConfig veh = vehicle();
  ModelPlant plant = staticStart(veh, s, Vec3(2.0, 0.3, -2.3));
  Vec6 heavy = Vec6::Zero();
  heavy(2) = -4.0;
  plant.setAuvWrench(heavy);
  MpcController mpc(s, veh, veh);
  Vec8 applied = Vec8::Zero(), mean = Vec8::Zero();
  double worst = 0.0;
  for (int k = 0; k < 300; ++k) {  // 6 s
    const MpcResult r = feedback ? mpc.step(plant.time(), plant.auvState(), plant.dsState(), mean)
                                 : mpc.step(plant.time(), plant.auvState(), plant.dsState());
    EXPECT_TRUE(r.command.allFinite());
    if (plant.time() >= 1.0) worst = std::max(worst, std::abs(r.wrench_estimate(2) + 4.0));
    plant.advance(late * s.dt, applied, Vec6::Zero());
    plant.advance((1.0 - late) * s.dt, r.command, Vec6::Zero());
    mean = late * applied + (1.0 - late) * r.command;
    applied = r.command;
  }
  *final_offset = connectorError(plant.auvState(), plant.dsState(), veh.docking).z();
  return worst;
}

TEST(OffsetFreeMpc, ThrustFeedbackKeepsTheEstimateWhenCommandsLandLate) {
  double offset_with = 0.0, offset_without = 0.0;
  const double with = worstHeaveEstimateError(true, 0.6, &offset_with);
  const double without = worstHeaveEstimateError(false, 0.6, &offset_without);
  RecordProperty("worst_tau_z_error_with_feedback_n", std::to_string(with));
  RecordProperty("worst_tau_z_error_without_feedback_n", std::to_string(without));
  EXPECT_LT(with, 0.2 * without);
  EXPECT_LT(with, 0.05);
  EXPECT_LT(std::abs(offset_with), 0.002);
}

TEST(OffsetFreeMpc, SwitchedOffTheEstimateStaysZero) {
  Vec6 tau_hat = Vec6::Constant(1.0);
  finalConnectorError(false, Vec6::Zero(), &tau_hat);
  EXPECT_EQ(tau_hat, Vec6::Zero());
}

}  // namespace
