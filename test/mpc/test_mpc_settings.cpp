// MpcSettings: config/mpc.yaml holds the documented defaults (docs/ocp.md); bad values are
// ConfigErrors naming key and value.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/mpc/mpc_settings.h"

using namespace auv_docking;

namespace {

const std::string kFile = std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml";

/** Parse config/mpc.yaml after replacing `from` by `to` in its text; returns the error text or "".
 *  `line`, if given, receives the 1-based line where `from` starts. */
std::string errorOfEdited(const std::string& from, const std::string& to, int* line = nullptr) {
  std::ifstream in(kFile);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const size_t pos = text.find(from);
  if (pos == std::string::npos) return "pattern not found: " + from;
  if (line) *line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
  text.replace(pos, from.size(), to);
  try {
    YamlMap map(YAML::Load(text), "");
    parseMpcSettings(map.getMap("mpc"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MpcSettings, ConfigFileHoldsTheSpecDefaults) {
  const MpcSettings file = loadMpcSettings(kFile);
  const MpcSettings code;
  EXPECT_EQ(file.horizon, 25);
  EXPECT_EQ(file.control_horizon, 15);
  EXPECT_DOUBLE_EQ(file.dt, 0.02);
  EXPECT_EQ(file.integrator, Integrator::kEuler);
  // docs/decisions.md#optimal-control-problem: Q weighs the pose (pitch most), Q_t the final
  // velocity, S = I₈, ε = 1e-4.
  Vec12 q, qt;
  q << 1, 1, 1, 3, 8, 4, 0, 0, 0, 0, 0, 0;
  qt << 0, 0, 0, 0, 0, 0, 1.4, 1.4, 1.4, 1.4, 1.4, 1.4;
  EXPECT_EQ(file.q_diag, q);
  EXPECT_EQ(file.qt_diag, qt);
  EXPECT_EQ(file.s_diag, Vec8::Ones());
  EXPECT_DOUBLE_EQ(file.input_weight, 1e-6);
  EXPECT_EQ(file.model.kind, ModelKind::kFossen);
  EXPECT_DOUBLE_EQ(file.model.damping_smoothing, 0.01);
  EXPECT_TRUE(file.offset_free.enabled);
  EXPECT_DOUBLE_EQ(file.offset_free.estimation_window, 0.5);
  EXPECT_TRUE(file.ds_fov && file.auv_fov && file.soft && file.predict);
  EXPECT_EQ(file.hessian, HessianMode::kExact);
  EXPECT_EQ(file.linear_solver, defaultLinearSolver());  // auto: ldl where it is built in
  EXPECT_EQ(file.print_level, 0);
  // The file and the in-class defaults agree.
  EXPECT_EQ(file.q_diag, code.q_diag);
  EXPECT_EQ(file.qt_diag, code.qt_diag);
  EXPECT_DOUBLE_EQ(file.tol, code.tol);
  EXPECT_DOUBLE_EQ(file.acceptable_tol, code.acceptable_tol);
  EXPECT_EQ(file.acceptable_iter, code.acceptable_iter);
  EXPECT_EQ(file.max_iter, code.max_iter);
  EXPECT_EQ(file.mu_strategy, code.mu_strategy);
  EXPECT_DOUBLE_EQ(file.mu_init, code.mu_init);
  EXPECT_EQ(file.warm_start, code.warm_start);
  EXPECT_DOUBLE_EQ(file.soft_penalty, code.soft_penalty);
  EXPECT_DOUBLE_EQ(file.time_budget_ms, code.time_budget_ms);
  EXPECT_EQ(file.predictor.type, code.predictor.type);
  EXPECT_EQ(file.held_input_copies, code.held_input_copies);
  EXPECT_EQ(file.warm_start_rollout, code.warm_start_rollout);
  EXPECT_EQ(file.mumps_pivot_order, code.mumps_pivot_order);
  EXPECT_EQ(file.mumps_scaling, code.mumps_scaling);
  EXPECT_DOUBLE_EQ(file.bound_push, code.bound_push);
  EXPECT_DOUBLE_EQ(file.mult_bound_push, code.mult_bound_push);
  EXPECT_EQ(file.mumps_mem_percent, code.mumps_mem_percent);
  EXPECT_DOUBLE_EQ(file.bound_relax_factor, code.bound_relax_factor);
  EXPECT_EQ(file.fast_step_computation, code.fast_step_computation);
  EXPECT_EQ(file.stage_kkt, code.stage_kkt);
  EXPECT_EQ(file.ipopt_clock, code.ipopt_clock);
  // The approach corridor of physical docking: on in the file, off for settings built in code;
  // its numbers are the in-class defaults.
  EXPECT_TRUE(file.approach_corridor.enabled);
  EXPECT_FALSE(code.approach_corridor.enabled);
  EXPECT_DOUBLE_EQ(file.approach_corridor.throat_radius, 0.04);
  EXPECT_DOUBLE_EQ(file.approach_corridor.camera_throat_radius, 0.025);
  EXPECT_DOUBLE_EQ(file.approach_corridor.camera_throat_radius,
                   code.approach_corridor.camera_throat_radius);
  EXPECT_DOUBLE_EQ(file.approach_corridor.margin, 0.01);
  EXPECT_DOUBLE_EQ(file.approach_corridor.throat_speed, 0.15);
  EXPECT_DOUBLE_EQ(file.approach_corridor.speed_gain, 1.0);
  EXPECT_DOUBLE_EQ(file.approach_corridor.penalty, 1000.0);
  EXPECT_DOUBLE_EQ(file.approach_corridor.throat_radius, code.approach_corridor.throat_radius);
  EXPECT_DOUBLE_EQ(file.approach_corridor.margin, code.approach_corridor.margin);
  EXPECT_DOUBLE_EQ(file.approach_corridor.throat_speed, code.approach_corridor.throat_speed);
  EXPECT_DOUBLE_EQ(file.approach_corridor.speed_gain, code.approach_corridor.speed_gain);
  EXPECT_DOUBLE_EQ(file.approach_corridor.penalty, code.approach_corridor.penalty);
  EXPECT_DOUBLE_EQ(file.approach_corridor.insertion_depth, 0.03);
  EXPECT_DOUBLE_EQ(file.approach_corridor.insertion_depth, code.approach_corridor.insertion_depth);
  EXPECT_DOUBLE_EQ(file.approach_corridor.insertion_fade_radius, 0.05);
  EXPECT_DOUBLE_EQ(file.approach_corridor.insertion_fade_radius, code.approach_corridor.insertion_fade_radius);
  // The file constrains steps 0.2 s apart; settings built in code every step.
  EXPECT_DOUBLE_EQ(file.approach_corridor.step_spacing, 0.2);
  EXPECT_DOUBLE_EQ(code.approach_corridor.step_spacing, 0.0);
}

TEST(MpcSettings, IpoptOptionListCarriesEverySolverSetting) {
  // The one list the controller applies and bench_nmpc dumps for the comparator.
  MpcSettings s = loadMpcSettings(kFile);
  s.mumps_mem_percent = 37;
  s.bound_relax_factor = 2.5e-9;
  s.bound_push = 3e-3;
  const std::vector<IpoptOption> opts = ipoptOptions(s);
  auto find = [&opts](const std::string& name) -> const IpoptOption* {
    for (const IpoptOption& o : opts) {
      if (o.name == name) return &o;
    }
    return nullptr;
  };
  for (const char* name : {"tol", "acceptable_tol", "acceptable_iter", "max_iter", "mu_strategy",
                           "mu_init", "linear_solver", "mumps_pivot_order", "mumps_scaling",
                           "mumps_mem_percent", "bound_relax_factor", "honor_original_bounds",
                           "fast_step_computation",
                           "bound_push", "bound_frac", "warm_start_bound_push",
                           "warm_start_slack_bound_frac", "warm_start_mult_bound_push"}) {
    EXPECT_NE(find(name), nullptr) << name;
  }
  ASSERT_NE(find("mumps_mem_percent"), nullptr);
  EXPECT_EQ(find("mumps_mem_percent")->type, IpoptOption::Type::kInteger);
  EXPECT_EQ(find("mumps_mem_percent")->number, 37.0);
  EXPECT_EQ(find("bound_relax_factor")->type, IpoptOption::Type::kNumber);
  EXPECT_EQ(find("bound_relax_factor")->number, 2.5e-9);
  EXPECT_EQ(find("warm_start_bound_frac")->number, 3e-3);
  EXPECT_EQ(find("honor_original_bounds")->text, "yes");
  // Switched per solve by the controller, so never in the fixed list.
  EXPECT_EQ(find("warm_start_init_point"), nullptr);
}

// The values as the range checks print them (formatNumber: 0.00005 reads "5e-05").
TEST(MpcSettings, BadValuesNameTheKeyAndTheValue) {
  struct Case {
    const char* from;
    const char* to;
    const char* key;
    const char* value;
  };
  const Case cases[] = {
      {"horizon: 25", "horizon: -1", "mpc.horizon", "-1"},
      {"control_horizon: 15", "control_horizon: 30", "mpc.control_horizon", "30"},
      {"dt: 0.02", "dt: 0", "mpc.dt", "0"},
      {"integrator: euler", "integrator: rk5", "mpc.integrator", "rk5"},
      {"input_weight: 1.0e-6", "input_weight: -1", "mpc.weights.input_weight", "-1"},
      {"model: fossen", "model: fosen", "mpc.model", "fosen"},
      {"damping_smoothing: 0.01", "damping_smoothing: -0.5", "mpc.damping_smoothing", "-0.5"},
      {"estimation_window: 0.5\n    # Tikhonov regularisation of the estimate", "estimation_window: 0\n    # Tikhonov regularisation of the estimate", "mpc.offset_free.estimation_window", "0"},
      {"ds_fov: true", "ds_fov: maybe", "mpc.constraints.ds_fov", "maybe"},
      {"mu_strategy: adaptive", "mu_strategy: fast", "mpc.solver.mu_strategy", "fast"},
      {"linear_solver: auto", "linear_solver: ma27", "mpc.solver.linear_solver", "ma27"},
      {"ipopt_clock: wall", "ipopt_clock: tsc", "mpc.solver.ipopt_clock", "tsc"},
      {"predictor: disturbance_aware", "predictor: psychic", "mpc.prediction.predictor", "psychic"},
      {"tol: 1.0e-6", "tol: 2", "mpc.solver.tol", "2"},
      {"hessian: exact", "hessian: bfgs", "mpc.solver.hessian", "bfgs"},
      {"mumps_mem_percent: 10", "mumps_mem_percent: -5", "mpc.solver.mumps_mem_percent", "-5"},
      {"bound_relax_factor: 0.0", "bound_relax_factor: 2", "mpc.solver.bound_relax_factor", "2"},
      {"      enabled: true\n      # Radius at the throat", "      enabled: sometimes\n      # Radius at the throat",
       "mpc.constraints.approach_corridor.enabled", "sometimes"},
      {"throat_radius: 0.04", "throat_radius: 0.00005", "mpc.constraints.approach_corridor.throat_radius", "5e-05"},
      {"throat_radius: 0.04", "throat_radius: 1.25", "mpc.constraints.approach_corridor.throat_radius", "1.25"},
      {"throat_radius: 0.04", "throat_radius: .nan", "mpc.constraints.approach_corridor.throat_radius", "nan"},
      {"camera_throat_radius: 0.025", "camera_throat_radius: 1.5", "mpc.constraints.approach_corridor.camera_throat_radius", "1.5"},
      {"camera_throat_radius: 0.025", "camera_throat_radius: .nan", "mpc.constraints.approach_corridor.camera_throat_radius", "nan"},
      {"margin: 0.01", "margin: -0.02", "mpc.constraints.approach_corridor.margin", "-0.02"},
      {"margin: 0.01", "margin: 1.5", "mpc.constraints.approach_corridor.margin", "1.5"},
      {"throat_speed: 0.15", "throat_speed: 0.0005", "mpc.constraints.approach_corridor.throat_speed", "5e-04"},
      {"throat_speed: 0.15", "throat_speed: -0.15", "mpc.constraints.approach_corridor.throat_speed", "-0.15"},
      {"throat_speed: 0.15", "throat_speed: 12", "mpc.constraints.approach_corridor.throat_speed", "12"},
      {"speed_gain: 1.0", "speed_gain: -0.25", "mpc.constraints.approach_corridor.speed_gain", "-0.25"},
      {"speed_gain: 1.0", "speed_gain: 250", "mpc.constraints.approach_corridor.speed_gain", "250"},
      {"speed_gain: 1.0", "speed_gain: fast", "mpc.constraints.approach_corridor.speed_gain", "fast"},
      {"      penalty: 1000.0", "      penalty: -3", "mpc.constraints.approach_corridor.penalty", "-3"},
      {"      penalty: 1000.0", "      penalty: 0", "mpc.constraints.approach_corridor.penalty", "got 0"},
      {"step_spacing: 0.2", "step_spacing: -0.1", "mpc.constraints.approach_corridor.step_spacing", "-0.1"},
      {"step_spacing: 0.2", "step_spacing: 12", "mpc.constraints.approach_corridor.step_spacing", "12"},
      {"step_spacing: 0.2", "step_spacing: .nan", "mpc.constraints.approach_corridor.step_spacing", "nan"},
      {"step_spacing: 0.2", "step_spacing: often", "mpc.constraints.approach_corridor.step_spacing", "often"},
      // Attitude envelope and recovery (docs/ocp.md#attitude-envelope).
      {"max_roll_deg: 15.0", "max_roll_deg: -5", "constraints.attitude.max_roll_deg", "-5"},
      {"max_roll_deg: 15.0", "max_roll_deg: 90", "constraints.attitude.max_roll_deg", "90"},
      {"max_roll_deg: 15.0", "max_roll_deg: .nan", "constraints.attitude.max_roll_deg", "nan"},
      {"max_pitch_deg: 15.0", "max_pitch_deg: 120", "constraints.attitude.max_pitch_deg", "120"},
      {"max_pitch_deg: 15.0", "max_pitch_deg: 0", "constraints.attitude.max_pitch_deg", "got 0"},
      {"      penalty: 1000.0\n      # Where", "      penalty: -1\n      # Where", "constraints.attitude.penalty", "-1"},
      {"reference_margin_deg: 5.0", "reference_margin_deg: 45", "constraints.attitude.reference_margin_deg", "45"},
      {"follow_limit_deg: 25.0", "follow_limit_deg: 90", "constraints.attitude.follow_limit_deg", "90"},
      {"follow_limit_deg: 25.0", "follow_limit_deg: 10", "constraints.attitude.follow_limit_deg", "10"},
      {"follow_limit_deg: 25.0", "follow_limit_deg: .nan", "constraints.attitude.follow_limit_deg", "nan"},
      {"recovery: true", "recovery: sometimes", "constraints.attitude.recovery", "sometimes"},
      {"recovery_margin_deg: 3.0", "recovery_margin_deg: -1", "constraints.attitude.recovery_margin_deg", "-1"},
      {"recovery_margin_deg: 3.0", "recovery_margin_deg: .nan", "constraints.attitude.recovery_margin_deg", "nan"},
      // Delay compensation and degradation (docs/ocp.md#delay-compensation, #compute-pressure).
      {"extra_latency_ms: 0.0", "extra_latency_ms: -10", "delay_compensation.extra_latency_ms", "-10"},
      {"max_plan_age: 5", "max_plan_age: -1", "degradation.max_plan_age", "-1"},
      {"max_interrupted_error: 100.0", "max_interrupted_error: 0", "degradation.max_interrupted_error", "got 0"},
      {"reduce_after: 3", "reduce_after: 0", "degradation.reduce_after", "0"},
      {"attitude_gain: 40.0", "attitude_gain: -40", "degradation.attitude_gain", "-40"},
  };
  for (const Case& c : cases) {
    int line = 0;
    const std::string err = errorOfEdited(c.from, c.to, &line);
    EXPECT_NE(err.find(c.key), std::string::npos) << c.to << " -> " << err;
    EXPECT_NE(err.find(c.value), std::string::npos) << c.to << " -> " << err;
    // The range checks run on the filled struct, after the reading; their errors still point at
    // the line of the value, as the getters' do.
    EXPECT_NE(err.find("(line " + std::to_string(line) + ")"), std::string::npos)
        << c.to << " -> " << err;
  }
}

TEST(MpcSettings, UnknownAndMissingKeysAreErrors) {
  // A typo in a weight name.
  std::string err = errorOfEdited("qt_diag:", "qt_diagg:");
  EXPECT_NE(err.find("mpc.weights.qt_diag"), std::string::npos) << err;
  EXPECT_NE(err.find("qt_diagg"), std::string::npos) << err;
  // An extra, unknown key.
  err = errorOfEdited("    soft: true", "    soft: true\n    softness: 3");
  EXPECT_NE(err.find("mpc.constraints.softness"), std::string::npos) << err;
  // A wrong-sized weight vector.
  err = errorOfEdited("s_diag: [1, 1, 1, 1, 1, 1, 1, 1]", "s_diag: [1, 1]");
  EXPECT_NE(err.find("mpc.weights.s_diag"), std::string::npos) << err;
  // A missing file.
  EXPECT_THROW(loadMpcSettings("/nonexistent/mpc.yaml"), ConfigError);
}

TEST(MpcSettings, ApproachCorridorKeysAreRequiredAndChecked) {
  const char* const lines[] = {"      enabled: true\n", "      throat_radius: 0.04\n",
                               "      camera_throat_radius: 0.025\n",
                               "      margin: 0.01\n", "      throat_speed: 0.15\n",
                               "      speed_gain: 1.0\n", "      penalty: 1000.0\n",
                               "      step_spacing: 0.2\n", "      insertion_depth: 0.03\n",
                               "      insertion_fade_radius: 0.05\n"};
  for (const char* line : lines) {
    const std::string text(line);
    const std::string key = text.substr(6, text.find(':') - 6);
    // Missing.
    std::string err = errorOfEdited(text, "");
    EXPECT_NE(err.find("mpc.constraints.approach_corridor." + key), std::string::npos) << err;
    EXPECT_NE(err.find("missing"), std::string::npos) << err;
    // Misspelt: the missing key is named, and the typo pointed at.
    const std::string typo = key.substr(0, key.size() - 1) + "x" + key.back();
    err = errorOfEdited(text, "      " + typo + text.substr(6 + key.size()));
    EXPECT_NE(err.find("mpc.constraints.approach_corridor." + key), std::string::npos) << err;
    EXPECT_NE(err.find(typo), std::string::npos) << err;
  }
  // An extra key next to them.
  std::string err = errorOfEdited("      margin: 0.01\n", "      margin: 0.01\n      margins: 0.02\n");
  EXPECT_NE(err.find("mpc.constraints.approach_corridor.margins"), std::string::npos) << err;
  EXPECT_NE(err.find("0.02"), std::string::npos) << err;
  // The whole map missing (approach_corridor renamed).
  err = errorOfEdited("    approach_corridor:\n", "    approach_corridors:\n");
  EXPECT_NE(err.find("mpc.constraints.approach_corridor"), std::string::npos) << err;
  EXPECT_NE(err.find("approach_corridors"), std::string::npos) << err;
  // Settings built in code are checked by validateMpcSettings, naming the key and the value.
  for (int which = 0; which < 8; ++which) {
    MpcSettings s;
    std::string key;
    if (which == 7) s.approach_corridor.camera_throat_radius = -0.5, key = "camera_throat_radius";
    if (which == 6) s.approach_corridor.insertion_fade_radius = -0.5, key = "insertion_fade_radius";
    if (which == 5) s.approach_corridor.insertion_depth = -0.5, key = "insertion_depth";
    if (which == 0) s.approach_corridor.throat_radius = -0.5, key = "throat_radius";
    if (which == 1) s.approach_corridor.margin = -0.5, key = "margin";
    if (which == 2) s.approach_corridor.penalty = -0.5, key = "penalty";
    if (which == 3) s.approach_corridor.throat_speed = -0.5, key = "throat_speed";
    if (which == 4) s.approach_corridor.speed_gain = -0.5, key = "speed_gain";
    try {
      validateMpcSettings(s);
      ADD_FAILURE() << key << ": no error";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("mpc.constraints.approach_corridor." + key), std::string::npos) << what;
      EXPECT_NE(what.find("-0.5"), std::string::npos) << what;
    }
  }
  // insertion_depth: at most 0.1 m, and shallow enough that the closing-speed row still allows
  // an approach at the aim point (throat_speed − speed_gain · depth > 0).
  for (const double v : {0.2, std::nan("")}) {
    MpcSettings s;
    s.approach_corridor.insertion_depth = v;
    try {
      validateMpcSettings(s);
      ADD_FAILURE() << "insertion_depth " << v << ": no error";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("mpc.constraints.approach_corridor.insertion_depth"), std::string::npos) << what;
      EXPECT_NE(what.find("got " + formatNumber(v)), std::string::npos) << what;
    }
  }
  {
    MpcSettings s;
    s.approach_corridor.speed_gain = 2.0;  // throat_speed 0.15: the allowance ends at 0.075 m
    s.approach_corridor.insertion_depth = 0.08;
    try {
      validateMpcSettings(s);
      ADD_FAILURE() << "insertion_depth 0.08 with speed_gain 2: no error";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("mpc.constraints.approach_corridor.insertion_depth"), std::string::npos) << what;
      EXPECT_NE(what.find("0.075"), std::string::npos) << what;
      EXPECT_NE(what.find("got 0.08"), std::string::npos) << what;
    }
    s.approach_corridor.insertion_depth = 0.07;
    EXPECT_NO_THROW(validateMpcSettings(s));
  }
  // step_spacing: finite and >= 0 (0 = every step; beyond the horizon = the last step only).
  for (const double v : {-0.25, std::nan(""), std::numeric_limits<double>::infinity()}) {
    MpcSettings s;
    s.approach_corridor.step_spacing = v;
    try {
      validateMpcSettings(s);
      ADD_FAILURE() << "step_spacing " << v << ": no error";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("mpc.constraints.approach_corridor.step_spacing"), std::string::npos) << what;
      EXPECT_NE(what.find("got " + formatNumber(v)), std::string::npos) << what;
    }
  }
  for (const double v : {0.0, 0.1, 3.0}) {
    MpcSettings s;
    s.approach_corridor.enabled = true;
    s.approach_corridor.step_spacing = v;
    EXPECT_NO_THROW(validateMpcSettings(s)) << v;
  }
}

TEST(MpcSettings, TheCameraEstimateNarrowsOnlyTheCorridorsThroat) {
  const MpcSettings file = loadMpcSettings(kFile);
  const MpcSettings camera = withCameraEstimate(file);
  EXPECT_DOUBLE_EQ(camera.approach_corridor.throat_radius,
                   file.approach_corridor.camera_throat_radius);
  EXPECT_LT(camera.approach_corridor.throat_radius, file.approach_corridor.throat_radius);
  // Everything else as configured.
  EXPECT_DOUBLE_EQ(camera.approach_corridor.margin, file.approach_corridor.margin);
  EXPECT_DOUBLE_EQ(camera.approach_corridor.insertion_depth, file.approach_corridor.insertion_depth);
  EXPECT_EQ(camera.ds_fov, file.ds_fov);
  EXPECT_EQ(camera.auv_fov, file.auv_fov);
  EXPECT_EQ(camera.horizon, file.horizon);
}

TEST(MpcSettings, ValidationRejectsInconsistentSettingsBuiltInCode) {
  MpcSettings s;
  s.control_horizon = 30;
  EXPECT_THROW(validateMpcSettings(s), ConfigError);
  s = MpcSettings();
  s.q_diag(4) = -1.0;
  try {
    validateMpcSettings(s);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("q_diag[4]"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(validateMpcSettings(MpcSettings()));
}

TEST(MpcSettings, OffsetFreeNeedsTheFossenModel) {
  MpcSettings s;
  s.model = thesisModel();
  s.offset_free.enabled = true;
  try {
    validateMpcSettings(s);
    FAIL() << "offset_free with the thesis model must be rejected";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("mpc.offset_free.enabled"), std::string::npos) << what;
    EXPECT_NE(what.find("thesis"), std::string::npos) << what;
  }
  s.offset_free.enabled = false;
  EXPECT_NO_THROW(validateMpcSettings(s));
}

TEST(MpcSettings, FovMarginNarrowsTheMpcCamerasOnly) {
  MpcSettings s;
  s.fov_margin = 2.0 * M_PI / 180.0;
  const CameraParams real;
  const CameraParams mpc = mpcCamera(real, s);
  EXPECT_NEAR(mpc.half_angle_horizontal, real.half_angle_horizontal - s.fov_margin, 1e-15);
  EXPECT_NEAR(mpc.half_angle_vertical, real.half_angle_vertical - s.fov_margin, 1e-15);
  EXPECT_EQ(mpc.position_in_body, real.position_in_body);
  // A point just inside the real pyramid's edge is outside the MPC's.
  const Pose at_origin = poseOf(Vec12::Zero());
  const double edge = real.half_angle_horizontal - 0.5 * s.fov_margin;
  const Vec3 p = real.position_in_body + Vec3(1.0, std::tan(edge), 0.0);
  EXPECT_LT(fovPlaneValues(fovPyramid(at_origin, real), p).maxCoeff(), 0.0);
  EXPECT_GT(fovPlaneValues(fovPyramid(at_origin, mpc), p).maxCoeff(), 0.0);
  s.fov_margin = 40.0 * M_PI / 180.0;  // as wide as a half-angle: nothing left
  EXPECT_THROW(mpcCamera(real, s), ConfigError);
}
