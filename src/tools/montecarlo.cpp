// montecarlo: one worker of the seeded robustness campaign (docs/scenarios.md#targets), in-process:
// the UnderwaterSimulator (full Fossen model) as the plant, MpcController as the controller, noisy
// and delayed odometry, one thread, no ROS. scripts/montecarlo runs two of these in parallel (one
// process per core, each with its own MpcController / Ipopt / MUMPS) and aggregates their output.
//
//   montecarlo --profile static|vertical|lateral|current --seeds FIRST:LAST[:STRIDE] --jsonl FILE
//              [--mismatch F] [--localization truth|camera] [--ds-odometry noisy|exact]
//   montecarlo --profile NAME --seed S --replay [--csv FILE] [--mismatch F]   one run, in detail
//
// A run with seed S is fully determined by (profile, S, F): the random start, the odometry noise,
// the current's direction and Gauss–Markov sequence and the plant mismatch factors all derive
// from it, and the MPC has no
// wall-clock budget (its iteration limit bounds it), so a replay reproduces a campaign run
// exactly. Starts: the DS at the scenario file's state; the AUV at rest, 1–5 m from the docked
// pose in a uniformly random direction, yaw π ± 30° (uniform), roll = pitch = 0, rejected until
// its centre is inside the DS camera pyramid and the DS centre inside its own, both with a 5 cm
// margin. Odometry (both vehicles): σ 1 cm position, 0.5° per Euler angle, 1 cm/s linear
// velocity, 0.5°/s angular rate, 50 ms delay, sampled at 100 Hz. MPC: config/mpc.yaml with
// ph = 25, ch = 15, dt = 0.02, the FOV constraints of the configuration (both on in
// config/mpc.yaml), soft, prediction on (disturbance-aware).
// Profiles: static (none), vertical and lateral (config/scenarios), current (the static scenario
// with a 0.2 m/s mean current in a random horizontal direction plus a Gauss–Markov part, σ 5 cm/s,
// τ 20 s, on both vehicles). Plant mismatch (--mismatch F, 0 < F < 1; off by default): the
// simulator's added mass, damping (linear and quadratic) and moments of inertia of both vehicles
// are scaled by factors drawn per run, independently, uniform in [1 − F, 1 + F]; the MPC keeps
// the nominal model. Without it the plant is the scenario file's (nominal in config/scenarios).
// Every run's line records the factors it ran with. --localization camera: the MPC's DS state
// comes from the camera chain (sim/camera_localization.h, ROOT/config/camera.yaml; the images'
// noise seeded from (profile, seed)), and the line gains a "camera" object (frames, detection
// rate, longest dropout, estimate error, detection time, stale periods); truth (default) as
// before. Exit code 0 when it ran, 1 on a ConfigError, 2 on bad arguments.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "auv_docking/config/command_line.h"
#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/common/config_error.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/kkt/ipopt_ldl.h"
#include "auv_docking/mpc/ipopt_clock.h"
#include "auv_docking/model/statistics.h"
#include "auv_docking/mpc/mpc_settings.h"
#include "auv_docking/sim/closed_loop.h"
#include "auv_docking/sim/closed_loop_mpc.h"
#include "auv_docking/sim/metrics_json.h"
#include "auv_docking/sim/run_csv.h"
#include "auv_docking/mpc/scenario.h"
#include "tool_util.h"

using namespace auv_docking;

namespace {

using tools::defaultRoot;
using Json = nlohmann::ordered_json;
constexpr double kDeg = 180.0 / M_PI;

struct Options {
  std::string root = defaultRoot();
  std::string profile;
  long first = 1, last = 0, stride = 1;
  bool replay = false;
  std::string jsonl;
  std::string csv;
  double timeout = 20.0;
  double settle = 1.0;
  /** --physical: "" the scenario file's physical_docking, else "true" / "false". */
  std::string physical;
  double min_distance = 1.0, max_distance = 5.0;
  double max_yaw_offset_deg = 30.0;
  double fov_margin = 0.05;
  double current_speed = 0.2;
  /** Half-width F of the plant-mismatch factors' uniform range [1 − F, 1 + F]; 0 = off. */
  double mismatch = 0.0;
  /** Odometry delay of both vehicles [ms], a whole number of odometry periods (10 ms). */
  double delay_ms = 50.0;
  /** Wall-clock budget per solve [ms], enforced as mpc_node does; 0 = none (deterministic). */
  double budget_ms = 0.0;
  /** Where the MPC's DS state comes from: "truth" (the DS's odometry) or "camera" (the rendered
   *  image, the tag detector and the DS estimator of ROOT/config/camera.yaml). */
  std::string localization = "truth";
  /** --ds-odometry: "noisy" (default) or "exact" (the DS's odometry sample without its noise). */
  std::string ds_odometry = "noisy";
};

/** The campaign's fixed odometry imperfections (docs/scenarios.md, beyond the thesis). */
OdometryNoiseSettings campaignNoise(unsigned seed, double delay_ms) {
  OdometryNoiseSettings n;
  n.position_sigma = 0.01;
  n.attitude_sigma = 0.5 * M_PI / 180.0;
  n.linear_velocity_sigma = 0.01;
  n.angular_velocity_sigma = 0.5 * M_PI / 180.0;
  n.delay = delay_ms * 1e-3;
  n.seed = seed;
  return n;
}

/** A stream-separated generator for (profile, seed, purpose). */
std::mt19937 rngFor(const std::string& profile, unsigned seed, unsigned purpose) {
  std::seed_seq seq{seed, purpose, static_cast<unsigned>(std::hash<std::string>{}(profile))};
  return std::mt19937(seq);
}

struct Start {
  Vec12 x_auv0 = Vec12::Zero();
  double distance = 0.0;
  double yaw_offset = 0.0;
  int rejected = 0;
};

Start sampleStart(const Options& o, const std::string& profile, unsigned seed, const Vec12& x_ds0,
                  const VehicleConfig& v) {
  std::mt19937 rng = rngFor(profile, seed, 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Vec12 dp = dockedPoseState(x_ds0, v.docking.dockedPoseInDs());
  const FovPyramid ds_pyr = fovPyramid(poseOf(x_ds0), v.camera);
  Start s;
  for (int attempt = 0; attempt < 100000; ++attempt) {
    Vec3 dir(gauss(rng), gauss(rng), gauss(rng));
    dir.normalize();
    // Uniform in the spherical shell's radius (not volume): every distance 1-5 m equally likely.
    const double r = o.min_distance + (o.max_distance - o.min_distance) * u01(rng);
    const double yaw_off = (2.0 * u01(rng) - 1.0) * o.max_yaw_offset_deg * M_PI / 180.0;
    Vec12 x = Vec12::Zero();
    x.segment<3>(idx::kPos) = dp.segment<3>(idx::kPos) + r * dir;
    x(idx::kAtt + 2) = wrapAngle(dp(idx::kAtt + 2) + yaw_off);
    const FovPyramid auv_pyr = fovPyramid(poseOf(x), v.camera);
    if (fovMargin(ds_pyr, x.segment<3>(idx::kPos)) >= o.fov_margin &&
        fovMargin(auv_pyr, x_ds0.segment<3>(idx::kPos)) >= o.fov_margin) {
      s.x_auv0 = x;
      s.distance = r;
      s.yaw_offset = yaw_off;
      return s;
    }
    ++s.rejected;
  }
  throw ConfigError("montecarlo: no start inside both FOVs found in 100000 samples");
}

struct Profile {
  std::string scenario_file;
  /** The scenario's physical_docking (contacts and latch in the plant), or --physical. */
  bool physical_docking = false;
  DisturbanceSettings disturbance;
  Vec12 x_ds0;
  /** The scenario file's plant mismatch. */
  PlantMismatch plant;
};

Profile profileFor(const Options& o, const std::string& name, unsigned seed) {
  Profile p;
  const std::string scenario = name == "current" ? "static" : name;
  if (scenario != "static" && scenario != "vertical" && scenario != "lateral") {
    throw ConfigError("montecarlo --profile: must be static, vertical, lateral or current, got '" +
                      name + "'");
  }
  p.scenario_file = o.root + "/config/scenarios/" + scenario + ".yaml";
  const ScenarioConfig sc = loadScenario(p.scenario_file);
  p.disturbance = sc.disturbance;
  p.x_ds0 = sc.x_ds0;
  p.physical_docking = o.physical.empty() ? sc.physical_docking : o.physical == "true";
  p.plant = sc.plant;
  if (name == "current") {
    std::mt19937 rng = rngFor(name, seed, 3);
    std::uniform_real_distribution<double> angle(-M_PI, M_PI);
    const double a = angle(rng);
    p.disturbance = DisturbanceSettings{};
    p.disturbance.type = DisturbanceType::kCurrent;
    p.disturbance.current_mean = Vec3(o.current_speed * std::cos(a), o.current_speed * std::sin(a), 0.0);
    p.disturbance.current_sigma = 0.05;
    p.disturbance.current_time_constant = 20.0;
    p.disturbance.seed = seed;
  }
  return p;
}

MpcSettings campaignMpc(const Options& o) {
  MpcSettings m = loadMpcSettings(o.root + "/config/mpc.yaml");
  setIpoptClock(ipoptClockFromName(m.ipopt_clock));  // opt-in (ipopt_clock.h): the configured one
  m.horizon = 25;
  m.control_horizon = 15;
  m.dt = 0.02;
  // The FOV constraints are the configuration's (constraints.ds_fov / auv_fov; both on in
  // config/mpc.yaml): a --config copy can turn them off.
  m.soft = true;
  m.predict = true;
  m.predictor.type = PredictorType::kDisturbanceAware;
  // No budget by default: deterministic (replayable), max_iter bounds each solve. --budget-ms
  // enforces one as mpc_node does (a real-time campaign; not replayable exactly).
  m.time_budget_ms = o.budget_ms;
  validateMpcSettings(m);
  return m;
}

/** The run's plant: factors drawn uniform in [1 − F, 1 + F], each from its own draw of the
 *  (profile, seed) stream 4, or the scenario's plant when F = 0. */
PlantMismatch plantFor(const Options& o, const Profile& p, unsigned seed) {
  if (!(o.mismatch > 0.0)) return p.plant;
  std::mt19937 rng = rngFor(o.profile, seed, 4);
  std::uniform_real_distribution<double> factor(1.0 - o.mismatch, 1.0 + o.mismatch);
  PlantMismatch m;
  m.added_mass = factor(rng);
  m.damping = factor(rng);
  m.inertia = factor(rng);
  return m;
}

/** A JSON number; null when not finite (JSON has no NaN). */
Json jnum(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

/** Why a run counts as failed ("" for a success). */
std::string failureReason(const EpisodeResult& r) {
  if (r.end_reason == "controller_exception") return "crash: controller exception: " + r.error;
  if (r.end_reason == "non_finite_state") return "crash: non-finite state";
  if (r.nan_commands > 0) return "NaN command (" + std::to_string(r.nan_commands) + ")";
  if (r.thrust_bound_violations > 0) {
    return "thrust-bound violation (" + std::to_string(r.thrust_bound_violations) + ")";
  }
  if (!r.metrics.docked) return "not docked within the timeout (" + r.end_reason + ")";
  return "";
}

struct RunOutput {
  unsigned seed;
  Start start;
  Profile profile;
  PlantMismatch plant;
  EpisodeResult r;
  double wall_s;
  /** The MPC's FOV constraints (the configuration's). */
  bool ds_fov = true, auv_fov = true;
  /** The approach corridor's radius at the throat the MPC ran with [m] (with --localization
   *  camera, approach_corridor.camera_throat_radius). */
  double corridor_throat_radius = 0.0;
  /** The KKT solver's factorisations in this run, those whose verification failed and those
   *  that needed a threshold repair (kkt/ipopt_ldl.h; 0 with MUMPS). */
  std::int64_t kkt_factorizations = 0, kkt_verify_failures = 0, kkt_threshold_repairs = 0;
  double control_period = 0.02;  ///< [s], the MPC's
};

RunOutput runOne(const Options& o, const VehicleConfig& v, const MpcSettings& mpc,
                 const LocalizationSettings& loc, unsigned seed, bool record) {
  RunOutput out;
  out.seed = seed;
  out.ds_fov = mpc.ds_fov;
  out.auv_fov = mpc.auv_fov;
  out.corridor_throat_radius = mpc.approach_corridor.throat_radius;
  out.control_period = mpc.dt;
  out.profile = profileFor(o, o.profile, seed);
  out.start = sampleStart(o, o.profile, seed, out.profile.x_ds0, v);
  EpisodeSettings es;
  es.control_period = mpc.dt;
  es.odometry_period = 0.01;
  es.timeout = o.timeout;
  es.settle_window = o.settle;
  es.noise = campaignNoise(seed, o.delay_ms);
  es.noise.ds_noise = o.ds_odometry != "exact";
  out.plant = plantFor(o, out.profile, seed);
  es.sim.plant_mismatch = out.plant;
  es.record_trajectory = record;
  es.sim.physical_docking = out.profile.physical_docking;
  es.localization = loc;
  // The rendered images' noise: the (profile, seed) stream 5.
  es.localization.seed = static_cast<unsigned>(rngFor(o.profile, seed, 5)());
  // Without physical docking there is no seat to stop the probe: aim at the connector itself
  // (docs/physical_docking.md#insertion).
  MpcSettings run_mpc = mpc;
  if (!es.sim.physical_docking) run_mpc.approach_corridor.insertion_depth = 0.0;
  MpcEpisodeController ctrl(run_mpc, v, v);
  const auto w0 = std::chrono::steady_clock::now();
  const SparseLdlIpoptCounters k0 = sparseLdlIpoptCounters();
  out.r = runEpisode(es, v, v, out.start.x_auv0, out.profile.x_ds0, out.profile.disturbance, ctrl);
  const SparseLdlIpoptCounters k1 = sparseLdlIpoptCounters();
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  // What the KKT solver did in this run (a worker runs its runs one after another).
  out.kkt_factorizations = k1.factorizations - k0.factorizations;
  out.kkt_verify_failures = k1.verify_failures - k0.verify_failures;
  out.kkt_threshold_repairs = k1.threshold_repairs - k0.threshold_repairs;
  return out;
}

std::string jsonLine(const Options& o, const RunOutput& x) {
  const EpisodeResult& r = x.r;
  const RunMetrics& m = r.metrics;
  const std::string reason = failureReason(r);
  const Vec3 p = x.start.x_auv0.segment<3>(idx::kPos);
  Json j;
  j["profile"] = o.profile;
  j["seed"] = x.seed;
  j["success"] = reason.empty();
  j["reason"] = reason;
  j["docked"] = m.docked;
  j["docking_time_s"] = jnum(m.docked ? m.docking_time : std::nan(""));
  j["end_reason"] = r.end_reason;
  j["start_position"] = {p(0), p(1), p(2)};
  j["start_distance_m"] = x.start.distance;
  j["start_yaw_offset_rad"] = x.start.yaw_offset;
  j["current_mean"] = {x.profile.disturbance.current_mean(0), x.profile.disturbance.current_mean(1)};
  j["plant_mismatch"] = {{"added_mass", x.plant.added_mass},
                         {"damping", x.plant.damping},
                         {"inertia", x.plant.inertia}};
  j["settle_position_rms_m"] = jnum(m.settle_position_rms);
  j["settle_attitude_rms_rad"] = jnum(m.settle_attitude_rms);
  j["settle_docked_fraction"] = jnum(m.settle_docked_fraction);
  j["relative_speed_at_docking_mps"] = jnum(m.docked ? m.at_docking.relative_speed : std::nan(""));
  j["periods"] = r.periods;
  j["odometry_delay_ms"] = o.delay_ms;
  j["ds_odometry"] = o.ds_odometry;
  j["budget_ms"] = o.budget_ms;
  j["solver_failures"] = r.solver_failures;
  j["fallbacks"] = r.fallbacks;
  j["budget_hits"] = r.budget_hits;
  j["kkt_factorizations"] = x.kkt_factorizations;
  j["kkt_verify_failures"] = x.kkt_verify_failures;
  j["kkt_threshold_repairs"] = x.kkt_threshold_repairs;
  j["longest_fallback_chain"] = r.longest_fallback_chain;
  j["degraded_periods"] = r.degraded_periods;
  j["recovery_periods"] = r.recovery_periods;
  j["thrust_bound_violations"] = r.thrust_bound_violations;
  j["nan_commands"] = r.nan_commands;
  j["max_abs_command_n"] = jnum(r.max_abs_command);
  j["deadline_misses_wall"] = r.deadline_misses;
  j["deadline_misses_cpu"] = r.cpu_deadline_misses;
  j["solve_ms_median"] = jnum(quantile(r.solve_ms, 0.5));
  j["solve_ms_max"] = jnum(maxOf(r.solve_ms));
  j["cpu_ms_median"] = jnum(quantile(r.call_cpu_ms, 0.5));
  j["cpu_ms_p99"] = jnum(quantile(r.call_cpu_ms, 0.99));
  j["cpu_ms_max"] = jnum(maxOf(r.call_cpu_ms));
  {
    std::vector<double> it(r.iterations.begin(), r.iterations.end());
    j["iterations_median"] = jnum(quantile(it, 0.5));
    j["iterations_p90"] = jnum(quantile(it, 0.9));
    j["iterations_max"] = jnum(maxOf(it));
    // The distribution of iterations per solve, with the CPU time of each bucket's periods, the
    // periods over a control period of CPU, and where in the run the long solves fall.
    const std::vector<int> edges = {1, 3, 5, 7, 11, 21, 50};  // bucket b: [edges[b-1], edges[b])
    const int nbucket = static_cast<int>(edges.size()) + 1;
    std::vector<long> periods(nbucket, 0), over(nbucket, 0);
    std::vector<double> cpu(nbucket, 0.0);
    long long_solves = 0, long_first_s = 0;
    const double dt = x.control_period;
    for (std::size_t k = 0; k < r.iterations.size(); ++k) {
      const int n = r.iterations[k];
      const int b = static_cast<int>(std::upper_bound(edges.begin(), edges.end(), n) - edges.begin());
      ++periods[b];
      const double c = k < r.call_cpu_ms.size() ? r.call_cpu_ms[k] : 0.0;
      cpu[b] += c;
      if (c > 1e3 * dt) ++over[b];
      if (n >= 11) {
        ++long_solves;
        if (static_cast<double>(k) * dt < 1.0) ++long_first_s;
      }
    }
    Json cpu_j = Json::array();
    for (double c : cpu) cpu_j.push_back(jnum(c));
    j["iterations_histogram"] = {{"edges", edges}, {"periods", periods}};
    // Timing (machine-dependent), apart from the deterministic counts.
    j["iterations_histogram_cpu"] = {{"cpu_ms", cpu_j}, {"over_period_cpu", over}};
    j["solves_11plus_iterations"] = long_solves;
    j["solves_11plus_iterations_first_s"] = long_first_s;
  }
  // Ground truth before the first docking (model/docking_metrics.h).
  addGroundTruthJson(j, m);
  j["mpc_ds_fov"] = x.ds_fov;
  j["mpc_auv_fov"] = x.auv_fov;
  j["mpc_corridor_throat_radius_m"] = x.corridor_throat_radius;
  j["localization"] = o.localization;
  j["hold_periods"] = r.hold_periods;
  j["camera"] = r.localization == LocalizationMode::kCamera ? localizationJson(r.localization_metrics)
                                                            : Json(nullptr);
  j["physical_docking"] =
      x.profile.physical_docking ? Json::parse(contactReportJson(r.contact)) : Json(nullptr);
  j["wall_time_s"] = jnum(x.wall_s);
  return j.dump();
}

Options parseArgs(int argc, char** argv) {
  Options o;
  long seed = -1;
  CommandLine cl("montecarlo",
                 "--profile NAME (--seeds FIRST:LAST[:STRIDE] --jsonl FILE | --seed S --replay "
                 "[--csv FILE]) [options]",
                 "One worker of the seeded campaign; scripts/montecarlo runs and aggregates these.");
  cl.text("--profile", &o.profile, "NAME", "disturbance profile",
          {"static", "vertical", "lateral", "current"})
      .custom("--seeds", "FIRST:LAST[:STRIDE]", "the seeds to run, one JSON line each",
              [&o](const std::string& v) {
                std::vector<long> parts;
                std::stringstream ss(v);
                std::string part;
                while (std::getline(ss, part, ':')) {
                  char* end = nullptr;
                  const long x = std::strtol(part.c_str(), &end, 10);
                  if (part.empty() || *end != '\0' || x < 0) {
                    throw CommandLineError("expected FIRST:LAST[:STRIDE] of whole numbers >= 0");
                  }
                  parts.push_back(x);
                }
                if (parts.size() < 2 || parts.size() > 3) {
                  throw CommandLineError("expected FIRST:LAST[:STRIDE]");
                }
                if (parts.size() == 3 && parts[2] < 1) throw CommandLineError("STRIDE must be >= 1");
                o.first = parts[0];
                o.last = parts[1];
                o.stride = parts.size() == 3 ? parts[2] : 1;
              })
      .integer("--seed", &seed, "S", "one seed (with --replay)", 0)
      .flag("--replay", &o.replay, "run the one seed and print it in detail")
      .text("--jsonl", &o.jsonl, "FILE", "append one JSON line per run to FILE")
      .text("--csv", &o.csv, "FILE", "with --replay: write the trajectory to FILE")
      .text("--root", &o.root, "DIR", "package root holding config/ (default: found)")
      .number("--timeout", &o.timeout, "S", "simulated timeout per run (default 20)", 0.0, true)
      .number("--settle", &o.settle, "S", "settle window after docking (default 1)", 0.0, true)
      .number("--mismatch", &o.mismatch, "F",
              "plant mismatch: the simulator's added mass, damping and inertia times factors drawn "
              "per run uniform in [1-F, 1+F], F < 1 (default 0: off)",
              0.0)
      .number("--delay-ms", &o.delay_ms, "D",
              "odometry delay of both vehicles [ms], a multiple of 10 (default 50)", 0.0)
      .number("--budget-ms", &o.budget_ms, "B",
              "wall-clock budget per solve [ms], enforced as mpc_node does (default 0: none, "
              "deterministic)",
              0.0)
      .text("--localization", &o.localization, "truth|camera",
            "the MPC's DS state: the DS's odometry (truth, default) or the camera, the tag detector "
            "and the DS estimator of ROOT/config/camera.yaml",
            {"truth", "camera"})
      .text("--ds-odometry", &o.ds_odometry, "noisy|exact",
            "the DS's odometry sample: with the campaign's noise (default) or the DS's true state "
            "(still delayed; the AUV's noise unchanged)",
            {"noisy", "exact"})
      .text("--physical", &o.physical, "true|false",
            "override the scenario file's physical_docking (contacts, funnel and latch)",
            {"true", "false"})
      .required("--profile");
  cl.parseOrExit(argc, argv);
  auto fail = [&](const std::string& why) {
    std::fprintf(stderr, "montecarlo: %s\n(montecarlo --help lists the options)\n", why.c_str());
    std::exit(2);
  };
  if (cl.given("--seed") && cl.given("--seeds")) fail("--seed and --seeds exclude each other");
  if (!(o.mismatch < 1.0)) {
    fail("--mismatch: expected a factor half-width F in [0, 1) (0.2 = +-20 %), got " +
         std::to_string(o.mismatch));
  }
  if (o.ds_odometry != "noisy" && o.localization != "truth") {
    fail("--ds-odometry " + o.ds_odometry +
         ": the DS's odometry is the MPC's DS state only with --localization truth");
  }
  if (cl.given("--seed")) o.first = o.last = seed;
  if (!cl.given("--seed") && !cl.given("--seeds")) fail("--seeds FIRST:LAST or --seed S is required");
  if (!o.replay && o.jsonl.empty()) fail("--jsonl FILE is required (or --replay)");
  if (o.replay && !cl.given("--seed")) fail("--replay runs one seed: give --seed S");
  return o;
}

void printReplay(const Options& o, const VehicleConfig& v, const RunOutput& x) {
  const EpisodeResult& r = x.r;
  const Vec3 p = x.start.x_auv0.segment<3>(idx::kPos);
  std::printf("profile %s, seed %u (in-process C++, lockstep, deterministic)\n", o.profile.c_str(),
              x.seed);
  std::printf("  start: AUV at (%.3f, %.3f, %.3f) m, yaw %.1f deg (offset %+.1f deg), %.2f m from "
              "the DP (%d rejected samples)\n",
              p(0), p(1), p(2), x.start.x_auv0(idx::kAtt + 2) * 180 / M_PI,
              x.start.yaw_offset * 180 / M_PI, x.start.distance, x.start.rejected);
  if (x.profile.disturbance.type == DisturbanceType::kCurrent) {
    std::printf("  current: mean (%.3f, %.3f) m/s + Gauss-Markov sigma %.2f m/s\n",
                x.profile.disturbance.current_mean(0), x.profile.disturbance.current_mean(1),
                x.profile.disturbance.current_sigma);
  }
  const std::string reason = failureReason(r);
  std::printf("  result: %s%s\n", reason.empty() ? "success" : "FAILURE: ", reason.c_str());
  std::printf("  plant mismatch: added mass x%.4f, damping x%.4f, inertia x%.4f\n",
              x.plant.added_mass, x.plant.damping, x.plant.inertia);
  const RunMetrics& m = r.metrics;
  if (m.docked) {
    std::printf("  docked at %.2f s; settle RMS %.1f mm / %.2f deg; docked share of window %.0f %%\n",
                m.docking_time, 1e3 * m.settle_position_rms, m.settle_attitude_rms * kDeg,
                100 * m.settle_docked_fraction);
  }
  if (x.profile.physical_docking) {
    const ContactReport& k = r.contact;
    if (k.latched) {
      std::printf("  latched at %.2f s (%.3f m/s)", k.latch_time, k.latch_speed);
    } else {
      std::printf("  NOT latched");
    }
    std::printf("; impact %.3f m/s, peak contact force %.1f N, %d contact episodes, %d latch trips\n",
                k.impact_speed, k.peak_contact_force, k.contact_episodes, k.latch_trips);
  }
  std::printf("  ground truth before docking (%d samples): FOV exits AUV camera %d (%.1f %%, worst "
              "%.2f deg), DS camera %d (%.1f %%, worst %.2f deg); peak |roll| %.2f deg, |pitch| "
              "%.2f deg\n",
              m.pre_docking_samples, m.fov_exit_samples_auv_camera,
              100 * m.fov_exit_share_auv_camera, kDeg * m.fov_worst_excess_auv_camera,
              m.fov_exit_samples_ds_camera, 100 * m.fov_exit_share_ds_camera,
              kDeg * m.fov_worst_excess_ds_camera, kDeg * m.peak_roll, kDeg * m.peak_pitch);
  if (r.localization == LocalizationMode::kCamera) {
    const LocalizationMetrics& c = r.localization_metrics;
    std::printf("  camera: %d frames, %d with a detection (%.1f %%), longest dropout %.2f s; estimate "
                "error RMS %.1f mm / %.2f deg, at docking %.1f mm / %.2f deg; detection median %.2f "
                "ms p99 %.2f ms; image to command (simulated) median %.0f ms max %.0f ms; acquired at %.2f s; %d stale periods (longest %.2f s; %d control periods "
                "held in all, %d of them flying to an acoustic fix), %d re-initialisations, %d poses from the planar ambiguity's alternative\n",
                c.frames, c.frames_detected, 100 * c.detectionRate(), c.longest_dropout,
                1e3 * c.position_error_rms, kDeg * c.attitude_error_rms,
                1e3 * c.position_error_at_docking, kDeg * c.attitude_error_at_docking,
                quantile(c.detection_ms, 0.5), quantile(c.detection_ms, 0.99),
                quantile(c.image_to_command_ms, 0.5), maxOf(c.image_to_command_ms), c.acquisition_time,
                c.stale_periods, c.longest_stale, c.hold_control_periods, c.acoustic_search_periods,
                c.reinitialisations, c.alternative_poses);
  }
  std::printf("  odometry delay %.0f ms, budget %s\n", o.delay_ms,
              o.budget_ms > 0.0 ? (std::to_string(o.budget_ms).substr(0, 5) + " ms").c_str() : "none");
  std::printf("  %d periods, solver failures %d, fallbacks %d (longest chain %d, budget hits %d, "
              "degraded %d, attitude recovery %d), thrust-bound violations %d, NaN commands %d, max |f| "
              "%.2f N\n",
              r.periods, r.solver_failures, r.fallbacks, r.longest_fallback_chain, r.budget_hits,
              r.degraded_periods, r.recovery_periods, r.thrust_bound_violations, r.nan_commands, r.max_abs_command);
  std::printf("  solve median %.2f ms max %.2f ms; CPU per call p99 %.2f ms max %.2f ms; deadline "
              "misses wall %d CPU %d; wall %.1f s\n",
              quantile(r.solve_ms, 0.5), maxOf(r.solve_ms), quantile(r.call_cpu_ms, 0.99),
              maxOf(r.call_cpu_ms), r.deadline_misses, r.cpu_deadline_misses, x.wall_s);
  if (!o.csv.empty()) {
    // The run CSV of every runner (sim/run_csv.h), then the controller's per-period flags and
    // the DS state it saw last.
    std::ofstream f(o.csv);
    writeRunCsvHeader(f, {"fallback", "degraded", "budget_hit", "iterations", "recovery", "hold",
                          "ds_seen_x", "ds_seen_y", "ds_seen_z", "ds_seen_roll", "ds_seen_pitch",
                          "ds_seen_yaw"});
    for (const EpisodeSample& smp : r.trajectory) {
      RunCsvRow row = runCsvRowFromStates(smp.t, smp.x_auv, smp.x_ds, v, v);
      row.command = smp.command;
      row.applied = smp.applied;
      // The replay's controller output does not carry the wrench estimate.
      row.wrench_estimate.setConstant(std::nan(""));
      row.in_contact = smp.in_contact;
      row.latched = smp.latched;
      row.extra = {double(smp.used_fallback), double(smp.degraded), double(smp.budget_hit),
                   double(smp.iterations),    double(smp.recovery), double(smp.hold)};
      for (int k = 0; k < 6; ++k) row.extra.push_back(smp.x_ds_measured(k));
      writeRunCsvRow(f, row);
    }
    std::printf("  trajectory written to %s\n", o.csv.c_str());
  }
  std::printf("%s\n", jsonLine(o, x).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parseArgs(argc, argv);
  try {
    const VehicleConfig v = loadVehicleConfig(o.root + "/config/bluerov2_heavy.yaml");
    LocalizationSettings loc;
    loc.mode = localizationModeFromName(o.localization, "montecarlo --localization");
    if (loc.mode == LocalizationMode::kCamera) {
      loc.config = loadLocalizationConfig(o.root + "/config/camera.yaml");
    }
    // On the camera's estimate the corridor's throat is approach_corridor.camera_throat_radius.
    const MpcSettings mpc = loc.mode == LocalizationMode::kCamera ? withCameraEstimate(campaignMpc(o))
                                                                  : campaignMpc(o);
    if (o.replay) {
      printReplay(o, v, runOne(o, v, mpc, loc, static_cast<unsigned>(o.first), !o.csv.empty()));
      return 0;
    }
    std::ofstream out(o.jsonl, std::ios::app);
    if (!out) {
      std::fprintf(stderr, "montecarlo: cannot write %s\n", o.jsonl.c_str());
      return 1;
    }
    for (long seed = o.first; seed <= o.last; seed += o.stride) {
      const RunOutput x = runOne(o, v, mpc, loc, static_cast<unsigned>(seed), false);
      out << jsonLine(o, x) << "\n";
      out.flush();
      const std::string reason = failureReason(x.r);
      std::fprintf(stderr, "[montecarlo] %s seed %ld: %s%s (%.1f s wall)\n", o.profile.c_str(), seed,
                   reason.empty() ? "docked at " : "FAILED: ",
                   reason.empty() ? (std::to_string(x.r.metrics.docking_time).substr(0, 5) + " s").c_str()
                                  : reason.c_str(),
                   x.wall_s);
    }
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "montecarlo: %s\n", e.what());
    return 1;
  }
  return 0;
}
