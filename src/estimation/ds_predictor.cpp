// Docking-station motion predictors (docs/ocp.md#pipeline step 3, thesis (3.2)-(3.3), and the
// disturbance-aware predictor of docs/ocp.md#ds-prediction).
#include "auv_docking/estimation/ds_predictor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "auv_docking/common/config_error.h"
#include "auv_docking/common/enum_names.h"
#include "auv_docking/estimation/wrench_estimator.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {

namespace {

void validate(const PredictorSettings& s) {
  if (s.substeps < 1)
    throw ConfigError("predictor.substeps: must be a positive integer, got " +
                      std::to_string(s.substeps));
  if (!(s.estimation_window > 0.0) || !std::isfinite(s.estimation_window))
    throw ConfigError("predictor.estimation_window: must be a positive number of seconds, got " +
                      valueText(s.estimation_window));
  if (!(s.estimation_regularisation >= 0.0) || !std::isfinite(s.estimation_regularisation))
    throw ConfigError("predictor.estimation_regularisation: must be a non-negative number, got " +
                      valueText(s.estimation_regularisation));
  if (!(s.min_estimation_span >= 0.0) || !std::isfinite(s.min_estimation_span))
    throw ConfigError("predictor.min_estimation_span: must be a non-negative number of seconds, got " +
                      valueText(s.min_estimation_span));
  if (!(s.max_sample_gap > 0.0) || !std::isfinite(s.max_sample_gap))
    throw ConfigError("predictor.max_sample_gap: must be a positive number of seconds, got " +
                      valueText(s.max_sample_gap));
}

void checkHorizon(int steps, double dt) {
  if (steps < 0) throw std::invalid_argument("DsPredictor::predict: steps must be >= 0, got " + valueText(steps));
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("DsPredictor::predict: dt must be positive, got " + valueText(dt));
}

/** ẋ of the DS: its MPC model with zero thrust, driven by a world-frame external wrench
 *  w = (F, M) mapped to the body, τ_ext = [Rᵀ F; Rᵀ M]. */
Vec12 dsDerivative(const MpcModel& model, const Vec12& x, const Vec6& w_world) {
  const Mat3 Rt = rotation(x.segment<3>(idx::kAtt)).transpose();
  Vec6 tau_body;
  tau_body.head<3>() = Rt * w_world.head<3>();
  tau_body.tail<3>() = Rt * w_world.tail<3>();
  return model.f(x, Vec8::Zero(), tau_body);
}

/** Classic RK4 roll-out of the DS over `steps` steps of dt, each split into `substeps`. */
Eigen::MatrixXd rollOut(const MpcModel& model, const Vec12& x0, int steps, double dt,
                        int substeps, const Vec6& w_world) {
  const double h = dt / substeps;
  Eigen::MatrixXd out(kNx, steps);
  Vec12 x = x0;
  for (int k = 0; k < steps; ++k) {
    for (int s = 0; s < substeps; ++s) {
      const Vec12 k1 = dsDerivative(model, x, w_world);
      const Vec12 k2 = dsDerivative(model, x + 0.5 * h * k1, w_world);
      const Vec12 k3 = dsDerivative(model, x + 0.5 * h * k2, w_world);
      const Vec12 k4 = dsDerivative(model, x + h * k3, w_world);
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    out.col(k) = x;
  }
  return out;
}

/** Fixed goal (3.2): the current DS state repeated over the horizon. */
class FixedPredictor : public DsPredictor {
 public:
  void observe(double, const Vec12&) override {}
  Eigen::MatrixXd predict(const Vec12& x_ds_now, int steps, double dt) const override {
    checkHorizon(steps, dt);
    return x_ds_now.replicate(1, steps);
  }
  void reset() override {}
};

/** Dynamic goal (3.3), the thesis's: the DS's MPC model with zero input. */
class FreeDriftPredictor : public DsPredictor {
 public:
  FreeDriftPredictor(const PredictorSettings& settings, const MpcModel& model)
      : settings_(settings), model_(model) {}
  void observe(double, const Vec12&) override {}
  Eigen::MatrixXd predict(const Vec12& x_ds_now, int steps, double dt) const override {
    checkHorizon(steps, dt);
    return rollOut(model_, x_ds_now, steps, dt, settings_.substeps, Vec6::Zero());
  }
  void reset() override {}

 private:
  PredictorSettings settings_;
  MpcModel model_;
};

/** Dynamic goal driven by the external wrench estimated from the DS's recent odometry
 *  (WrenchEstimator, world frame, zero input: the DS has no thrusters), held constant over the
 *  horizon in the world frame and rolled out with RK4 on the DS's MPC model.
 *
 *  Why a world-frame wrench: the disturbances that push a hanging DS (the scenario forces of the
 *  thesis's chapter 6, a tow by the vessel, the drag of a current) are fixed in the world while
 *  the DS turns under them; a body-frame constant would rotate with the DS, e.g. in the lateral
 *  scenario where Mz yaws it.
 *
 *  The estimate is the wrench seen through the MPC model: it also absorbs what that model leaves
 *  out (for the thesis model the quadratic damping and Coriolis terms, for both a current's
 *  drag), which is what the roll-out needs to continue the DS's observed motion. With too short a
 *  history it is zero (free drift). */
class DisturbanceAwarePredictor : public DsPredictor {
 public:
  DisturbanceAwarePredictor(const PredictorSettings& settings, const MpcModel& model)
      : settings_(settings), model_(model), estimator_(estimatorSettings(settings), model) {}

  void observe(double t, const Vec12& x_ds) override { estimator_.observe(t, x_ds); }

  Eigen::MatrixXd predict(const Vec12& x_ds_now, int steps, double dt) const override {
    checkHorizon(steps, dt);
    return rollOut(model_, x_ds_now, steps, dt, settings_.substeps, estimator_.wrench());
  }

  void reset() override { estimator_.reset(); }

  Vec6 estimatedWrench() const override { return estimator_.wrench(); }

 private:
  static WrenchEstimatorSettings estimatorSettings(const PredictorSettings& s) {
    WrenchEstimatorSettings e;
    e.frame = WrenchFrame::kWorld;
    e.window = s.estimation_window;
    e.regularisation = s.estimation_regularisation;
    e.min_span = s.min_estimation_span;
    e.max_sample_gap = s.max_sample_gap;
    return e;
  }

  PredictorSettings settings_;
  MpcModel model_;
  WrenchEstimator estimator_;
};

}  // namespace

namespace {

constexpr EnumName<PredictorType> kPredictorNames[] = {
    {PredictorType::kFixed, "fixed"},
    {PredictorType::kFreeDrift, "free_drift"},
    {PredictorType::kDisturbanceAware, "disturbance_aware"},
};

}  // namespace

PredictorType predictorFromString(const std::string& name) {
  PredictorType type{};
  if (!enumFromName(kPredictorNames, name, &type))
    throw ConfigError("predictor.type: unknown predictor '" + name + "', expected one of " +
                      enumNames(kPredictorNames));
  return type;
}

const char* toString(PredictorType type) { return enumName(kPredictorNames, type); }

std::unique_ptr<DsPredictor> makePredictor(const PredictorSettings& settings,
                                           const MpcModel& ds_model) {
  validate(settings);
  switch (settings.type) {
    case PredictorType::kFixed:
      return std::make_unique<FixedPredictor>();
    case PredictorType::kFreeDrift:
      return std::make_unique<FreeDriftPredictor>(settings, ds_model);
    case PredictorType::kDisturbanceAware:
      return std::make_unique<DisturbanceAwarePredictor>(settings, ds_model);
  }
  throw ConfigError("predictor.type: invalid enum value " +
                    std::to_string(static_cast<int>(settings.type)));
}

}  // namespace auv_docking
