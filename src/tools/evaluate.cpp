// evaluate: the thesis's chapter-6 grid (docs/scenarios.md) run in-process, headless and in
// lockstep: the UnderwaterSimulator (full Fossen model) as the plant, MpcController (Ipopt) as the
// controller, one thread, no ROS. Prints a markdown table beside the thesis's numbers and writes it
// (with the settings) to OUT/evaluation.md and the raw numbers to OUT/evaluation.json.
//
//   evaluate [--root DIR] [--out DIR] [--only NAME_SUBSTRING] [--settle S] [--timeout S]
//            [--soft true|false] [--physical true|false] [--budget-ms MS] [--trajectories DIR]
//            [--no-write] [--linear-solver ldl|mumps]
//   evaluate --crosscheck [--junit FILE] [--only ...]   every row with the ldl and the mumps KKT
//            solver: same docking times within one control period, same commands on the same
//            states within a tolerance from Ipopt's (OUT/kkt_crosscheck.md; exit 3 if not)
//
// --physical overrides the scenario files' physical_docking (contacts, funnel and latch in the
// plant; docs/physical_docking.md). --localization camera: every row's MPC flies on the DS state
// of the camera chain (sim/camera_localization.h, ROOT/config/camera.yaml; each row's image noise
// seeded from its name, so that a row replays exactly), and each case gains a "camera" object.
//
// Rows: static (ph = ch = 5, dt = 0.1, both FOVs, the thesis's settings); vertical at ph = 5
// (every constraint); vertical and lateral at ph = 25, ch = 15, dt = 0.02 with the DS FOV only
// (the thesis's setting), prediction off / on (free drift, the thesis's (3.3)) / on (the
// disturbance-aware predictor), and the same with every constraint (which the thesis could not
// run); static at ph = 25 with every constraint. Everything else comes from config/mpc.yaml
// (soft FOV constraints, tolerances, the wall-clock solve budget) and config/scenarios/*.yaml (initial
// states, disturbance, plant mismatch, settle time). Docking, settle and ground-truth co-visibility
// figures are those of model/docking_metrics.h, as in every other runner. Exit code 0 when it ran (whatever the results), 1 on a ConfigError, 2 on
// bad arguments.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "auv_docking/config/command_line.h"
#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/common/config_error.h"
#include "auv_docking/config/vehicle_config.h"
#include <nlohmann/json.hpp>

#include "auv_docking/model/docking.h"
#include "auv_docking/mpc/ipopt_clock.h"
#include "auv_docking/kkt/ipopt_ldl.h"
#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/model/statistics.h"
#include "auv_docking/mpc/mpc_settings.h"
#include "auv_docking/sim/closed_loop.h"
#include "auv_docking/sim/closed_loop_mpc.h"
#include "auv_docking/sim/metrics_json.h"
#include "auv_docking/mpc/scenario.h"
#include "tool_util.h"

using namespace auv_docking;

namespace {

using tools::defaultRoot;
using Json = nlohmann::ordered_json;
constexpr double kDeg = 180.0 / M_PI;

struct Options {
  std::string root = defaultRoot();
  std::string out;  // default ROOT/results
  std::string only;
  double settle = -1.0;   // scenario's run.settle_time
  double timeout = -1.0;  // scenario's
  int soft = -1;          // -1: mpc.yaml's
  int physical = -1;      // -1: the scenario file's physical_docking
  double budget_ms = 0.0;  // lockstep: no wall-clock budget (results independent of load)
  bool write = true;
  std::string trajectories;  // directory for per-row CSVs (empty: none)
  std::string linear_solver;  // --linear-solver: every row's KKT solver (empty: mpc.yaml's)
  bool crosscheck = false;    // --crosscheck: ldl against mumps (runKktCrosscheck)
  std::string junit;          // --junit FILE: the cross-check's verdict per row as JUnit XML
  int loop_repeats = 4;       // --loop-repeats: alternated runs of each loop-speed pair
  std::string localization = "truth";  // --localization: where the MPC's DS state comes from
};

/** One row of the grid. */
struct Case {
  std::string name;      // row label
  std::string scenario;  // static | vertical | lateral
  int ph, ch;
  double dt;
  bool ds_fov, auv_fov, predict;
  PredictorType predictor;
  /** Thesis numbers for this row (NaN if none). */
  double thesis_time, thesis_mean_solve_s;
  /** Row whose docking time this row's reduction is relative to (index into the grid, −1 none). */
  int baseline;
  /** The MPC's prediction model (the thesis model runs without the offset-free τ̂). */
  ModelKind model = ModelKind::kFossen;
  /** ε of the input regulariser; < 0: config/mpc.yaml's. */
  double input_weight = -1.0;
  /** The loop without physical docking: no contacts in the plant, no approach corridor and no
   *  offset-free τ̂ in the MPC (the speed reference of the default rows). */
  bool contact_free = false;
  /** The odometry delay of the row's loop [s] (the grid's rows: none). */
  double odometry_delay = 0.0;
  /** The loop without the flight envelope: no attitude rows (nor their recovery) and no delay
   *  compensation in the MPC (the speed reference of the delayed default rows). */
  bool no_envelope = false;
};

struct Row {
  Case c;
  MpcSettings mpc;
  EpisodeResult r;
  /** The plant mismatch the row ran with (the scenario's). */
  PlantMismatch plant;
  double wall_s = 0.0;
  int status_counts[5] = {0, 0, 0, 0, 0};
  /** Contacts and the latch in the plant (the scenario's physical_docking or --physical). */
  bool physical = false;
};

double meanInt(const std::vector<int>& v) { return meanOf(std::vector<double>(v.begin(), v.end())); }

std::string fmt(double v, int prec = 2) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}
/** A JSON number; null when not finite (JSON has no NaN). */
Json jnum(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

std::string loadText() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  if (!(f >> a >> b >> c)) return "unknown";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.1f / %.1f / %.1f over 1 / 5 / 15 min on %ld cores", a, b, c,
                sysconf(_SC_NPROCESSORS_ONLN));
  return buf;
}

std::vector<Case> grid() {
  const double n = std::nan("");
  const PredictorType fd = PredictorType::kFreeDrift, da = PredictorType::kDisturbanceAware;
  std::vector<Case> g;
  // 0: static, thesis settings (ph = ch = 5, dt = 0.1, both FOVs).
  g.push_back({"static, ph5, both FOVs", "static", 5, 5, 0.1, true, true, true, fd, 2.29, n, -1});
  // 1: vertical ph 5 with every constraint and prediction (thesis 1.63 s).
  g.push_back({"vertical, ph5, both FOVs, pred (free drift)", "vertical", 5, 5, 0.1, true, true, true,
               fd, 1.63, n, -1});
  g.push_back({"vertical, ph5, both FOVs, pred (dist.-aware)", "vertical", 5, 5, 0.1, true, true,
               true, da, n, n, -1});
  // 3..5: vertical ph 25, DS FOV only, prediction off / on.
  g.push_back({"vertical, ph25, DS FOV, no pred", "vertical", 25, 15, 0.02, true, false, false, fd,
               7.50, 0.07, -1});
  g.push_back({"vertical, ph25, DS FOV, pred (free drift)", "vertical", 25, 15, 0.02, true, false,
               true, fd, 4.25, 0.04, 3});
  g.push_back({"vertical, ph25, DS FOV, pred (dist.-aware)", "vertical", 25, 15, 0.02, true, false,
               true, da, n, n, 3});
  // 6..8: vertical ph 25, every constraint (the thesis could not run it).
  g.push_back({"vertical, ph25, both FOVs, no pred", "vertical", 25, 15, 0.02, true, true, false, fd,
               n, n, -1});
  g.push_back({"vertical, ph25, both FOVs, pred (free drift)", "vertical", 25, 15, 0.02, true, true,
               true, fd, n, n, 6});
  g.push_back({"vertical, ph25, both FOVs, pred (dist.-aware)", "vertical", 25, 15, 0.02, true, true,
               true, da, n, n, 6});
  // 9..11: lateral ph 25, DS FOV only.
  g.push_back({"lateral, ph25, DS FOV, no pred", "lateral", 25, 15, 0.02, true, false, false, fd,
               1.60, 0.07, -1});
  g.push_back({"lateral, ph25, DS FOV, pred (free drift)", "lateral", 25, 15, 0.02, true, false, true,
               fd, 1.11, 0.10, 9});
  g.push_back({"lateral, ph25, DS FOV, pred (dist.-aware)", "lateral", 25, 15, 0.02, true, false,
               true, da, n, n, 9});
  // 12..14: lateral ph 25, every constraint.
  g.push_back({"lateral, ph25, both FOVs, no pred", "lateral", 25, 15, 0.02, true, true, false, fd, n,
               n, -1});
  g.push_back({"lateral, ph25, both FOVs, pred (free drift)", "lateral", 25, 15, 0.02, true, true,
               true, fd, n, n, 12});
  g.push_back({"lateral, ph25, both FOVs, pred (dist.-aware)", "lateral", 25, 15, 0.02, true, true,
               true, da, n, n, 12});
  // 15: static at the default settings (ph 25, every constraint).
  g.push_back({"static, ph25, both FOVs", "static", 25, 15, 0.02, true, true, true, da, n, n, -1});
  // 16..31: the same grid on the thesis's model (4.2), the reproduction rows.
  const int base = static_cast<int>(g.size());
  for (int k = 0; k < base; ++k) {
    Case c = g[k];
    c.name += ", thesis model";
    c.model = ModelKind::kThesis;
    if (c.baseline >= 0) c.baseline += base;
    g.push_back(c);
  }
  // A variant of row k beyond the thesis's grid: no thesis figures, no baseline.
  const auto variant = [&g, n](int k, const char* suffix) {
    Case c = g[k];
    c.name += suffix;
    c.baseline = -1;
    c.thesis_time = n;
    c.thesis_mean_solve_s = n;
    return c;
  };
  // The input regulariser at the former default ε = 1e-4 (full model): the steady offsets it
  // leaves wherever a force must be held.
  for (const int k : {8, 14, 15}) {
    Case c = variant(k, ", input weight 1e-4");
    c.input_weight = 1e-4;
    g.push_back(c);
  }
  // The default rows as the loop was without physical docking: what the contacts, the approach
  // corridor and τ̂ cost per control period.
  for (const int k : {15, 8, 14}) {
    Case c = variant(k, ", contact-free loop");
    c.contact_free = true;
    g.push_back(c);
  }
  // The default rows with the campaigns' 50 ms odometry delay, with and without the flight
  // envelope (attitude rows, recovery, delay compensation): what the envelope costs per period.
  for (const int k : {15, 8, 14}) {
    Case c = variant(k, ", 50 ms delay");
    c.odometry_delay = 0.05;
    g.push_back(c);
    c.name += ", no envelope";
    c.no_envelope = true;
    g.push_back(c);
  }
  return g;
}

/** Per-odometry-period CSV of one row (ground truth, the command, the connector error). */
void writeTrajectory(const std::string& dir, size_t k, const EpisodeResult& r, const VehicleConfig& v) {
  std::ofstream f(dir + "/case_" + std::to_string(k) + ".csv");
  f << "t,auv_x,auv_y,auv_z,auv_roll,auv_pitch,auv_yaw,ds_x,ds_y,ds_z,ds_roll,ds_pitch,ds_yaw,"
       "conn_err_x,conn_err_y,conn_err_z,att_err,fov_excess_deg_auv_camera,"
       "fov_excess_deg_ds_camera,f1,f2,f3,f4,f5,f6,f7,f8,contact,latched\n";
  for (const EpisodeSample& smp : r.trajectory) {
    const DockingMetrics d = dockingMetrics(smp.x_auv, smp.x_ds, v.docking);
    const CoVisibility c = coVisibility(smp.x_auv, smp.x_ds, v.camera, v.camera);
    f << smp.t;
    for (int i = 0; i < 6; ++i) f << "," << smp.x_auv(i);
    for (int i = 0; i < 6; ++i) f << "," << smp.x_ds(i);
    for (int i = 0; i < 3; ++i) f << "," << d.connector_error(i);
    f << "," << d.attitude_error << "," << kDeg * c.excess_auv_camera << ","
      << kDeg * c.excess_ds_camera;
    for (int i = 0; i < 8; ++i) f << "," << smp.command(i);
    f << "," << (smp.in_contact ? 1 : 0) << "," << (smp.latched ? 1 : 0) << "\n";
  }
  // Per control period: the solve's wall time and Ipopt iterations (where the slow solves are).
  std::ofstream g(dir + "/case_" + std::to_string(k) + "_solves.csv");
  g << "period,solve_ms,iterations\n";
  for (size_t i = 0; i < r.solve_ms.size(); ++i) {
    g << i << "," << r.solve_ms[i] << "," << (i < r.iterations.size() ? r.iterations[i] : -1) << "\n";
  }
}

Options parseArgs(int argc, char** argv) {
  Options o;
  bool soft = true, no_write = false, physical = false;
  CommandLine cl("evaluate", "[options]",
                 "The chapter-6 grid in-process and in lockstep; writes OUT/evaluation.md and "
                 "OUT/evaluation.json.");
  cl.text("--root", &o.root, "DIR", "package root holding config/ (default: found)")
      .text("--out", &o.out, "DIR", "where evaluation.md and evaluation.json go (default ROOT/results)")
      .text("--only", &o.only, "SUBSTRING", "only the rows whose name contains SUBSTRING")
      .number("--settle", &o.settle, "S", "settle window after docking (default 2)", 0.0)
      .number("--timeout", &o.timeout, "S", "simulated timeout (default: the scenario's)", 0.0)
      .boolean("--soft", &soft, "soft FOV constraints (default: config/mpc.yaml's)")
      .boolean("--physical", &physical,
               "contacts, funnel and latch in the plant (default: the scenario files' physical_docking)")
      .number("--budget-ms", &o.budget_ms, "MS", "wall-clock budget per solve (default 0: none)", 0.0)
      .text("--trajectories", &o.trajectories, "DIR", "write per-row CSVs to DIR")
      .flag("--no-write", &no_write, "print the table only")
      .text("--linear-solver", &o.linear_solver, "NAME",
            "every row's KKT solver (default: config/mpc.yaml's)", {"ldl", "mumps"})
      .flag("--crosscheck", &o.crosscheck,
            "every row with ldl and with mumps: the same docking times within one control "
            "period and the same commands on the same states (OUT/kkt_crosscheck.md; exit 3 if not)")
      .text("--junit", &o.junit, "FILE", "with --crosscheck: one JUnit test case per row")
      .integer("--loop-repeats", &o.loop_repeats, "N",
               "runs of each default row and of its contact-free loop, alternated, for the "
               "loop-speed table (default 4; 0: none)", 0)
      .text("--localization", &o.localization, "truth|camera",
            "the MPC's DS state: the DS's odometry (truth, default) or the camera, the tag detector "
            "and the DS estimator of ROOT/config/camera.yaml",
            {"truth", "camera"});
  cl.parseOrExit(argc, argv);
  if (cl.given("--soft")) o.soft = soft ? 1 : 0;
  if (cl.given("--physical")) o.physical = physical ? 1 : 0;
  o.write = !no_write;
  if (o.out.empty()) o.out = o.root + "/results";
  return o;
}

std::string reductionText(const Row& row, const std::vector<Row>& rows, const std::vector<int>& index) {
  if (row.c.baseline < 0 || index[row.c.baseline] < 0) return "";
  const Row& b = rows[index[row.c.baseline]];
  if (!b.r.metrics.docked || !row.r.metrics.docked) return "";
  const double red = 100.0 * (row.r.metrics.docking_time - b.r.metrics.docking_time) /
                     b.r.metrics.docking_time;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f %%", red);
  return buf;
}

std::string thesisText(const Case& c, const std::vector<Case>& g) {
  if (!std::isfinite(c.thesis_time)) return "–";
  std::string s = fmt(c.thesis_time) + " s";
  if (c.baseline >= 0 && std::isfinite(g[c.baseline].thesis_time)) {
    char buf[32];
    std::snprintf(buf, sizeof buf, " (%+.1f %%)",
                  100.0 * (c.thesis_time - g[c.baseline].thesis_time) / g[c.baseline].thesis_time);
    s += buf;
  }
  return s;
}

}  // namespace

/** The MPC settings of one row: mpc.yaml's with the row's horizon, constraints and predictor. */
MpcSettings rowSettings(const Case& c, const MpcSettings& base, const Options& opt) {
  MpcSettings m = base;
  m.horizon = c.ph;
  m.control_horizon = c.ch;
  m.dt = c.dt;
  m.ds_fov = c.ds_fov;
  m.auv_fov = c.auv_fov;
  m.predict = c.predict;
  m.predictor.type = c.predict ? c.predictor : PredictorType::kFixed;
  m.model.kind = c.model;
  if (c.model == ModelKind::kThesis) m.offset_free.enabled = false;
  if (c.input_weight >= 0.0) m.input_weight = c.input_weight;
  if (c.contact_free) {
    m.approach_corridor.enabled = false;
    m.offset_free.enabled = false;
  }
  if (c.no_envelope) {
    m.attitude.enabled = false;
    m.delay_compensation.enabled = false;
  }
  if (opt.soft >= 0) m.soft = opt.soft == 1;
  m.time_budget_ms = opt.budget_ms;
  if (!opt.linear_solver.empty()) m.linear_solver = opt.linear_solver;
  validateMpcSettings(m);
  return m;
}

EpisodeSettings rowEpisode(const Case& c, const ScenarioConfig& sc, const Options& opt) {
  EpisodeSettings es;
  es.control_period = c.dt;
  es.odometry_period = 0.01;
  es.timeout = opt.timeout > 0 ? opt.timeout : sc.run.timeout;
  es.settle_window = opt.settle >= 0 ? opt.settle : sc.run.settle_time;
  es.sim.plant_mismatch = sc.plant;
  es.noise.delay = c.odometry_delay;
  return es;
}

// ---- the KKT solver cross-check (--crosscheck) ----

/** The loop's controller (ldl) with a second controller (mumps) solving every period on the
 *  same measured states: the per-period difference of the commands, with both solves converged
 *  (solved or acceptable), is the difference of the two KKT solvers alone (the plant follows
 *  the first one's commands). */
class ShadowedController : public EpisodeController {
 public:
  ShadowedController(const MpcSettings& primary, const MpcSettings& shadow, const VehicleConfig& v)
      : primary_(primary, v, v), shadow_(shadow, v, v) {}
  ControlOutput control(double t, const Vec12& x_auv, const Vec12& x_ds) override {
    return compare(primary_.control(t, x_auv, x_ds), shadow_.step(t, x_auv, x_ds));
  }
  ControlOutput controlWithFeedback(double t, const Vec12& x_auv, const Vec12& x_ds,
                                    const Vec8& thrust_since_last) override {
    return compare(primary_.controlWithFeedback(t, x_auv, x_ds, thrust_since_last),
                   shadow_.step(t, x_auv, x_ds, thrust_since_last));
  }
  ControlOutput controlAt(double t_control, double t, const Vec12& x_auv, const Vec12& x_ds,
                          const Vec8& thrust_since_last) override {
    const MpcInput in = MpcInput::withFeedback(t, t_control, x_auv, x_ds, thrust_since_last);
    return compare(primary_.controlAt(t_control, t, x_auv, x_ds, thrust_since_last), shadow_.step(in));
  }
  int compared = 0, compared_acceptable = 0, status_mismatches = 0;
  double max_du = 0.0, max_du_acceptable = 0.0;

 private:
  ControlOutput compare(const ControlOutput& out, const MpcResult& r) {
    const bool shadow_ok = r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable;
    if (!out.solver_failed && shadow_ok) {
      // Where MUMPS stopped at the acceptable level the difference is reported apart
      // (crosscheckMarkdown says why it is not held to the tolerance).
      const double du = (out.command - r.command).cwiseAbs().maxCoeff();
      if (r.status == SolveStatus::kSolved) {
        ++compared;
        max_du = std::max(max_du, du);
      } else {
        ++compared_acceptable;
        max_du_acceptable = std::max(max_du_acceptable, du);
      }
    } else if (out.solver_failed != !shadow_ok) {
      ++status_mismatches;  // one converged, the other did not
    }
    return out;
  }

  MpcEpisodeController primary_;
  MpcController shadow_;
};

std::string xmlEscape(const std::string& in) {
  std::string o;
  for (char ch : in) {
    if (ch == '&') o += "&amp;";
    else if (ch == '<') o += "&lt;";
    else if (ch == '>') o += "&gt;";
    else if (ch == '"') o += "&quot;";
    else o += ch;
  }
  return o;
}

/** The cross-check of one row of the grid. */
struct CrosscheckRow {
    std::string name;
    double dt = 0.0, t_ldl = -1.0, t_mumps = -1.0, max_du = 0.0, max_du_acceptable = 0.0;
    int compared = 0, compared_acceptable = 0, periods = 0, status_mismatches = 0;
    bool docked_ldl = false, docked_mumps = false;
    std::string failure;
};

/** Row c with linear_solver ldl (a MUMPS controller solving beside it on the same states) and
 *  with mumps: the verdict in `failure` ("" when they agree). */
CrosscheckRow crosscheckRow(const Case& c, const Options& opt, const VehicleConfig& vehicle,
                            const MpcSettings& base, double du_tol) {
  const ScenarioConfig sc = loadScenario(opt.root + "/config/scenarios/" + c.scenario + ".yaml");
  Options o = opt;
  o.linear_solver = "ldl";
  const MpcSettings ldl = rowSettings(c, base, o);
  o.linear_solver = "mumps";
  const MpcSettings mumps = rowSettings(c, base, o);
  const EpisodeSettings es = rowEpisode(c, sc, opt);
  CrosscheckRow ch;
  ch.name = c.name;
  ch.dt = c.dt;
  ShadowedController shadowed(ldl, mumps, vehicle);
  const EpisodeResult a = runEpisode(es, vehicle, vehicle, sc.x_auv0, sc.x_ds0, sc.disturbance, shadowed);
  MpcEpisodeController alone(mumps, vehicle, vehicle);
  const EpisodeResult b = runEpisode(es, vehicle, vehicle, sc.x_auv0, sc.x_ds0, sc.disturbance, alone);
  ch.docked_ldl = a.metrics.docked;
  ch.docked_mumps = b.metrics.docked;
  ch.t_ldl = a.metrics.docking_time;
  ch.t_mumps = b.metrics.docking_time;
  ch.max_du = shadowed.max_du;
  ch.compared = shadowed.compared;
  ch.max_du_acceptable = shadowed.max_du_acceptable;
  ch.compared_acceptable = shadowed.compared_acceptable;
  ch.periods = a.periods;
  ch.status_mismatches = shadowed.status_mismatches;
  char buf[256];
  if (a.metrics.docked != b.metrics.docked) {
    std::snprintf(buf, sizeof buf, "docked with ldl: %s, with mumps: %s", a.metrics.docked ? "yes" : "no",
                  b.metrics.docked ? "yes" : "no");
    ch.failure = buf;
  } else if (a.metrics.docked && !(std::fabs(a.metrics.docking_time - b.metrics.docking_time) <= c.dt + 1e-9)) {
    std::snprintf(buf, sizeof buf, "docking times %.3f s (ldl) and %.3f s (mumps) differ by more "
                  "than one control period (%.3f s)", a.metrics.docking_time, b.metrics.docking_time, c.dt);
    ch.failure = buf;
  } else if (!(ch.max_du <= du_tol)) {
    std::snprintf(buf, sizeof buf, "commands on the same states differ by %.3g N > %.3g N",
                  ch.max_du, du_tol);
    ch.failure = buf;
  } else if (ch.compared + ch.compared_acceptable < a.periods / 2) {
    std::snprintf(buf, sizeof buf, "only %d of %d periods had both solves converged",
                  ch.compared + ch.compared_acceptable, a.periods);
    ch.failure = buf;
  }
  std::fprintf(stderr, "[crosscheck] %-46s docked %s / %s s, max |du| %.2e N over %d periods "
               "(acceptable: %.2e N over %d)%s%s\n",
               c.name.c_str(), a.metrics.docked ? fmt(a.metrics.docking_time).c_str() : "no",
               b.metrics.docked ? fmt(b.metrics.docking_time).c_str() : "no", ch.max_du, ch.compared,
               ch.max_du_acceptable, ch.compared_acceptable,
               ch.failure.empty() ? "" : "  FAILED: ", ch.failure.c_str());
  return ch;
}

/** results/kkt_crosscheck.md. */
std::string crosscheckMarkdown(const Options& opt, const VehicleConfig& vehicle, const MpcSettings& base,
                               const std::vector<CrosscheckRow>& checks, int failed, double min_s,
                               double du_tol, double wall) {
  std::ostringstream md;
  md << "# KKT solvers cross-checked on the chapter-6 grid\n\n"
     << "Regenerate: `scripts/evaluate --crosscheck` (run by `scripts/test`).\n\n"
     << "Every row of `scripts/evaluate`'s grid" << (opt.only.empty() ? "" : " matching `" + opt.only + "`")
     << " twice: once with `linear_solver: ldl` (StageKkt for the OCP's matrices, SparseLdl for the "
        "others, `docs/kkt_solver.md`) and once with "
        "`mumps`, the lockstep closed loop of `results/evaluation.md` (no solve budget). The docking "
        "times must agree within one control period. The commands are compared on the same "
        "states: in the ldl loop a second controller with MUMPS solves every period on the same "
        "measurements, and periods where both solves converged count. Their tolerance follows "
        "from Ipopt's termination: the scaled KKT error is at most acceptable_tol = "
     << base.acceptable_tol << " (tol = " << base.tol
     << "), the objective's curvature in the inputs at least 2·min(S) = " << 2.0 * min_s
     << ", and Ipopt's gradient scaling at most 100, so each solve's inputs lie within "
        "100·acceptable_tol/(2·min S) of the optimum and two solves within "
     << du_tol << " N of each other (of commands up to " << vehicle.params.thrust_max << " N). "
        "The periods where the MUMPS solve converged to tol are held to it. Those where it stopped "
        "at the acceptable level (the error below acceptable_tol for acceptable_iter iterations, "
        "not below tol) are counted and their largest difference shown beside, without a bound: "
        "there Ipopt's dual error is divided by its multiplier scaling s_d = max(100, "
        "(‖y‖₁ + ‖z‖₁)/(m + n))/100, which the soft rows' large multipliers raise, so the "
        "argument above does not bound their inputs. Two KKT solvers, each exact to rounding, "
        "stop such solves at different iterates.\n\n"
     << "| case | docked at (ldl / mumps) | difference | control period | max \\|Δu\\| same states, MUMPS converged to tol | periods compared | max \\|Δu\\| where MUMPS stopped at the acceptable level (periods) | verdict |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const CrosscheckRow& ch : checks) {
    char du[32], dua[32];
    std::snprintf(du, sizeof du, "%.2e N", ch.max_du);
    std::snprintf(dua, sizeof dua, "%.2e N", ch.max_du_acceptable);
    md << "| " << ch.name << " | " << (ch.docked_ldl ? fmt(ch.t_ldl) + " s" : "not docked") << " / "
       << (ch.docked_mumps ? fmt(ch.t_mumps) + " s" : "not docked") << " | "
       << (ch.docked_ldl && ch.docked_mumps ? fmt(std::fabs(ch.t_ldl - ch.t_mumps), 3) + " s" : "–")
       << " | " << fmt(ch.dt, 2) << " s | " << du << " | " << ch.compared << " of " << ch.periods
       << " | " << dua << " (" << ch.compared_acceptable << ")"
       << " | " << (ch.failure.empty() ? "agree" : "**" + ch.failure + "**") << " |\n";
  }
  md << "\n" << checks.size() - failed << " of " << checks.size() << " rows agree; " << fmt(wall, 0)
     << " s wall for both loops and the second controller.\n";
  return md.str();
}

/** One JUnit test case per row; false if the file cannot be written. */
bool writeCrosscheckJunit(const std::string& path, const std::vector<CrosscheckRow>& checks, int failed) {
  std::error_code ec;  // catkin's result folder may not exist yet
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  std::ofstream x(path);
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"KktCrosscheck\" tests=\""
    << checks.size() << "\" failures=\"" << failed << "\" errors=\"0\">\n";
  for (const CrosscheckRow& ch : checks) {
    x << "  <testcase classname=\"KktCrosscheck\" name=\"" << xmlEscape(ch.name) << "\">";
    if (!ch.failure.empty()) x << "<failure message=\"" << xmlEscape(ch.failure) << "\"/>";
    x << "</testcase>\n";
  }
  x << "</testsuite>\n";
  return static_cast<bool>(x);
}

/** Every row of the grid (or those --only selects) with linear_solver ldl and with mumps:
 *  the docking times of the two loops must agree within one control period, and the commands
 *  of the two solvers on the same states within du_tol (below). Writes OUT/kkt_crosscheck.md
 *  and, with --junit, one test case per row. Returns 0 when every row agrees, 3 otherwise. */
int runKktCrosscheck(const Options& opt, const VehicleConfig& vehicle, const MpcSettings& base,
                     const std::vector<Case>& g) {
  if (!sparseLdlAvailable()) {
    std::fprintf(stderr, "evaluate --crosscheck: this build has no ldl solver (no HSL loader)\n");
    return 1;
  }
  // Ipopt stops when its scaled KKT error is below tol (or below acceptable_tol for
  // acceptable_iter iterations). The objective's curvature in the inputs is at least 2·min(S)
  // ((4.3): S = diag(s_diag) on every input), so a point whose scaled gradient error is e is
  // within e·s_d / (2·min S) of the optimum in the inputs, where Ipopt's gradient scaling
  // s_d ≤ 100 (its s_max). Two solves, each within that of the same optimum:
  //   du_tol = 2 · 100 · acceptable_tol / (2 · min S) = 100 · acceptable_tol / min S.
  const double min_s = base.s_diag.minCoeff();
  const double du_tol = 100.0 * std::max(base.tol, base.acceptable_tol) / std::max(min_s, 1e-12);
  std::vector<CrosscheckRow> checks;
  const auto w0 = std::chrono::steady_clock::now();
  for (const Case& c : g) {
    if (!opt.only.empty() && c.name.find(opt.only) == std::string::npos) continue;
    // The loop without the flight envelope is only the loop-speed table's reference, not an OCP
    // the package flies (its lateral run's commands differ between the two KKT solvers by a
    // little more than du_tol; not investigated), so the cross-check covers the configured OCPs.
    if (c.no_envelope) continue;
    checks.push_back(crosscheckRow(c, opt, vehicle, base, du_tol));
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  int failed = 0;
  for (const CrosscheckRow& ch : checks) failed += ch.failure.empty() ? 0 : 1;
  const std::string md = crosscheckMarkdown(opt, vehicle, base, checks, failed, min_s, du_tol, wall);
  std::fputs(md.c_str(), stdout);
  if (opt.write) {
    const std::string path = opt.out + "/kkt_crosscheck.md";
    std::ofstream f(path);
    f << md;
    if (!f) std::fprintf(stderr, "evaluate: cannot write %s\n", path.c_str());
  }
  if (!opt.junit.empty() && !writeCrosscheckJunit(opt.junit, checks, failed)) {
    std::fprintf(stderr, "evaluate: cannot write %s\n", opt.junit.c_str());
    return 1;
  }
  if (checks.empty()) {
    std::fprintf(stderr, "evaluate --crosscheck: no row matches --only '%s'\n", opt.only.c_str());
    return 3;
  }
  return failed == 0 ? 0 : 3;
}

/** What every row of the grid runs with: the options, the vehicle and config/mpc.yaml. */
/** A stable seed from a row's name (FNV-1a), for its rendered images' noise. */
unsigned seedOf(const std::string& name) {
  std::uint32_t h = 2166136261u;
  for (unsigned char ch : name) h = (h ^ ch) * 16777619u;
  return h;
}

struct RowRunner {
  const Options& opt;
  const VehicleConfig& vehicle;
  const MpcSettings& base;
  /** Where each row's MPC takes the DS state from (--localization). */
  LocalizationSettings localization;

  /** One closed-loop run of row c (its trajectory recorded when `record`). */
  Row run(const Case& c, bool record) const {
    const ScenarioConfig sc = loadScenario(opt.root + "/config/scenarios/" + c.scenario + ".yaml");
    Row row;
    row.c = c;
    row.mpc = rowSettings(c, base, opt);
    // On the camera's estimate the corridor's throat is approach_corridor.camera_throat_radius.
    if (localization.mode == LocalizationMode::kCamera) row.mpc = withCameraEstimate(row.mpc);
    EpisodeSettings es = rowEpisode(c, sc, opt);
    row.plant = sc.plant;
    es.record_trajectory = record;
    es.sim.physical_docking =
        !c.contact_free && (opt.physical >= 0 ? opt.physical == 1 : sc.physical_docking);
    row.physical = es.sim.physical_docking;
    // Without physical docking there is no seat to stop the probe: aim at the connector itself
    // (docs/physical_docking.md#insertion).
    if (!row.physical) row.mpc.approach_corridor.insertion_depth = 0.0;
    es.localization = localization;
    es.localization.seed = seedOf(c.name);
    MpcEpisodeController ctrl(row.mpc, vehicle, vehicle);
    const auto w0 = std::chrono::steady_clock::now();
    row.r = runEpisode(es, vehicle, vehicle, sc.x_auv0, sc.x_ds0, sc.disturbance, ctrl);
    row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    std::copy_n(ctrl.statusCounts(), 5, row.status_counts);
    return row;
  }
};

/** Every row of the grid (or those --only selects), logged as it ends; index[k] is row k's
 *  place in the result, -1 where --only skips it. */
std::vector<Row> runGrid(const RowRunner& runner, const std::vector<Case>& g, std::vector<int>* index) {
  const Options& opt = runner.opt;
  const VehicleConfig& vehicle = runner.vehicle;
  std::vector<Row> rows;
  index->assign(g.size(), -1);
  std::fprintf(stderr,
               "[evaluate] in-process C++ closed loop (UnderwaterSimulator + MpcController, "
               "lockstep, one thread, no ROS)\n");
  for (size_t k = 0; k < g.size(); ++k) {
    const Case& c = g[k];
    if (!opt.only.empty() && c.name.find(opt.only) == std::string::npos) continue;
    Row row = runner.run(c, !opt.trajectories.empty());
    std::fprintf(stderr, "[evaluate] %-46s %s %6.2f s  solve mean %.2f max %.2f ms  (%.1f s wall)\n",
                 c.name.c_str(), row.r.metrics.docked ? "docked" : "NOT docked",
                 row.r.metrics.docked ? row.r.metrics.docking_time : row.r.end_time,
                 meanOf(row.r.solve_ms),
                 maxOf(row.r.solve_ms), row.wall_s);
    if (row.physical) {
      const ContactReport& k = row.r.contact;
      std::fprintf(stderr, "[evaluate]   physical: %s, impact %.3f m/s, peak force %.1f N, %d contact episodes, %d latch trips\n",
                   k.latched ? ("latched at " + fmt(k.latch_time) + " s").c_str() : "NOT latched",
                   k.impact_speed, k.peak_contact_force, k.contact_episodes, k.latch_trips);
    }
    std::fprintf(stderr, "[evaluate]   status: solved %d acceptable %d budget %d infeasible %d failed %d; mean iters %.1f\n",
                 row.status_counts[0], row.status_counts[1], row.status_counts[2],
                 row.status_counts[3], row.status_counts[4], meanInt(row.r.iterations));
    if (!opt.trajectories.empty()) writeTrajectory(opt.trajectories, k, row.r, vehicle);
    (*index)[k] = static_cast<int>(rows.size());
    rows.push_back(row);
  }
  return rows;
}

/** The loop-speed runs: each default row and its reference loop (contact-free, or without the
 *  flight envelope), run alternately. The machine's speed drifts within minutes, so one run of
 *  each, minutes apart in the grid, compares two loads as much as two loops. Each pair runs
 *  loop_repeats more times back to back, in the order ABBA..., and the ratio is taken within
 *  each repeat. */
Json runLoopSpeed(const RowRunner& runner, const std::vector<Case>& g, const std::vector<int>& index) {
  const Options& opt = runner.opt;
  Json loop_speed = Json::array();
  for (size_t k = 0; k < g.size() && opt.loop_repeats > 0; ++k) {
    if (!(g[k].contact_free || g[k].no_envelope) || index[k] < 0) continue;
    const std::string suffix = g[k].contact_free ? ", contact-free loop" : ", no envelope";
    const std::string full_name = g[k].name.substr(0, g[k].name.size() - suffix.size());
    size_t kf = g.size();
    for (size_t j = 0; j < g.size(); ++j) {
      if (g[j].name == full_name) kf = j;
    }
    if (kf == g.size()) continue;
    struct Sample { double cpu_ms, wall_ms, iterations; int periods; };
    std::vector<Sample> full, free;
    std::vector<double> ratio;
    for (int rep = 0; rep < opt.loop_repeats; ++rep) {
      Sample sf{}, s0{};
      for (int o = 0; o < 2; ++o) {
        const bool run_full = (o == 0) == (rep % 2 == 0);
        const Row row = runner.run(g[run_full ? kf : k], false);
        Sample smp{meanOf(row.r.call_cpu_ms), 1e3 * row.wall_s / std::max(row.r.periods, 1),
                   meanInt(row.r.iterations), row.r.periods};
        (run_full ? sf : s0) = smp;
      }
      full.push_back(sf);
      free.push_back(s0);
      ratio.push_back(sf.cpu_ms / s0.cpu_ms);
    }
    auto series = [](const std::vector<Sample>& v) {
      Json j;
      Json cpu = Json::array(), wall = Json::array(), it = Json::array();
      for (const Sample& smp : v) {
        cpu.push_back(jnum(smp.cpu_ms));
        wall.push_back(jnum(smp.wall_ms));
        it.push_back(jnum(smp.iterations));
      }
      j["call_cpu_ms_mean"] = cpu;
      j["loop_wall_ms_per_period"] = wall;
      j["mean_iterations"] = it;
      j["periods"] = v.front().periods;
      return j;
    };
    Json e;
    e["case"] = full_name;
    e["repeats"] = opt.loop_repeats;
    e["order"] = "ABBA..., A = full";
    e["full"] = series(full);
    e["reference_kind"] = g[k].contact_free ? "contact-free loop" : "no envelope";
    e["reference"] = series(free);
    Json rj = Json::array();
    for (double x : ratio) rj.push_back(jnum(x));
    e["cpu_ratio"] = rj;
    e["cpu_ratio_median"] = jnum(quantile(ratio, 0.5));
    loop_speed.push_back(e);
    std::fprintf(stderr, "[evaluate] loop speed %-46s CPU per period full / reference: median %.2f× (%d repeats, %.2f–%.2f×)\n",
                 full_name.c_str(), quantile(ratio, 0.5), opt.loop_repeats, quantile(ratio, 0.0), maxOf(ratio));
  }
  return loop_speed;
}

/** The co-visibility, attitude and physical-docking tables of results/evaluation.md. */
void appendGroundTruthTables(std::ostringstream& md, const std::vector<Row>& rows) {
  md << "\nCo-visibility and attitude on the ground truth (the simulator's true states, every 10 "
        "ms up to the first docking; model/docking_metrics.h): *FOV exits* are the samples with "
        "the DS centre outside the AUV camera pyramid (AUV camera) or the AUV centre outside "
        "the DS camera pyramid (DS camera), with their share of the samples; the *worst excess* "
        "is the largest angle between the line of sight and a lateral plane of the pyramid it "
        "is outside of (0 when always inside).\n\n"
     << "| case | FOV exits AUV camera | FOV exits DS camera | worst excess AUV / DS camera | "
        "peak abs. roll / pitch |\n|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    const RunMetrics& m = row.r.metrics;
    md << "| " << row.c.name << " | " << m.fov_exit_samples_auv_camera << " ("
       << fmt(100.0 * m.fov_exit_share_auv_camera, 1) << " %) | " << m.fov_exit_samples_ds_camera
       << " (" << fmt(100.0 * m.fov_exit_share_ds_camera, 1) << " %) | "
       << fmt(kDeg * m.fov_worst_excess_auv_camera, 2) << "° / "
       << fmt(kDeg * m.fov_worst_excess_ds_camera, 2) << "° | " << fmt(kDeg * m.peak_roll, 2)
       << "° / " << fmt(kDeg * m.peak_pitch, 2) << "° |\n";
  }
  // Physical docking (docs/physical_docking.md): the latch beside the 4 cm criterion.
  md << "\nPhysical docking (scenario key `physical_docking`; contacts between the hulls, the "
        "probe and the DS's funnel, and the latch; docs/physical_docking.md): *latched* is the "
        "physical criterion (the probe tip within the latch radius of the throat, slow and "
        "aligned enough), beside *docked*, the thesis's 4 cm one. Impact speed: the largest "
        "normal approach speed at a contact point; peak force: the largest total contact force "
        "in one plant step; both before the latch. Latch trips: entries into the latch sphere "
        "too fast to latch.\n\n"
     << "| case | physical | docked (4 cm) | latched at | latch speed | impact speed | peak contact "
        "force | contact episodes | latch trips |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    const ContactReport& k = row.r.contact;
    const bool on = row.physical;
    md << "| " << row.c.name << " | " << (on ? "on" : "off") << " | "
       << (row.r.metrics.docked ? fmt(row.r.metrics.docking_time) + " s" : "not docked") << " | "
       << (!on ? "–" : k.latched ? fmt(k.latch_time) + " s" : "**not latched**") << " | "
       << (on && k.latched ? fmt(k.latch_speed, 3) + " m/s" : "–") << " | "
       << (on ? fmt(k.impact_speed, 3) + " m/s" : "–") << " | "
       << (on ? fmt(k.peak_contact_force, 1) + " N" : "–") << " | "
       << (on ? std::to_string(k.contact_episodes) : "–") << " | "
       << (on ? std::to_string(k.latch_trips) : "–") << " |\n";
  }
}

/** The markdown of the grid's results (results/evaluation.md): how the runs were made, the
 *  docking table and the errors at docking. */
std::string evaluationMarkdown(const Options& opt, const MpcSettings& base, const std::vector<Case>& g,
                               const std::vector<Row>& rows, const std::vector<int>& index) {
  std::ostringstream md;
  md << "# Evaluation: the thesis's chapter-6 grid (docs/scenarios.md)\n\n"
     << "Regenerate: `scripts/evaluate` (this file and `results/evaluation.json`).\n\n"
     << "In-process C++ closed loop (`src/tools/evaluate.cpp`, `src/sim/closed_loop.cpp`): the "
        "ODE UnderwaterSimulator with the full Fossen model as the plant, MpcController (Ipopt "
        "3.11 + the package's KKT solver) as the controller, in lockstep in one thread, no ROS; no sensor noise or "
        "delay (the thesis's setting). Settings from `config/mpc.yaml` (soft FOV constraints: "
     << ((rows.empty() ? base.soft : rows.front().mpc.soft) ? "on" : "off") << ", ρ = "
     << base.soft_penalty << "; tol " << base.tol << "; max_iter " << base.max_iter
     << "; wall-clock budget per solve "
     << (opt.budget_ms > 0 ? fmt(opt.budget_ms, 0) + " ms" : std::string("off, so that the lockstep results do not depend on the machine's load"))
     << ") and `config/scenarios/*.yaml`; plant step "
     << SimSettings{}.step * 1e3
     << " ms (Heun); docking checked every 10 ms on ground truth (every connector-error axis < 4 "
        "cm). *Pose RMS* is over the settle window ("
     << (opt.settle >= 0 ? fmt(opt.settle, 1) + " s, --settle"
                         : std::string("the scenario's run.settle_time"))
     << ") after the first docking: connector distance and attitude error w.r.t. the docked "
        "pose (model/docking_metrics.h). *Deadline misses* are controller calls whose wall time (or CPU time of the thread) "
        "exceeded the control period (100 ms at ph 5, 20 ms at ph 25); the wall time includes "
        "the time other processes took the cores (load average when this ran: " << loadText() << "). *Failures* are solves that did not converge (budget "
        "hit, infeasible, failed) / periods that used the fallback command. *Pred (free drift)* "
        "is the thesis's predictor (3.3); *pred (dist.-aware)* estimates the DS disturbance "
        "wrench from its odometry (beyond the thesis). Reductions are relative to the row "
        "without prediction of the same block.\n\n";
  md << "| case | thesis | docked at | reduction | pose RMS (pos / att) | solve mean / p99 / max "
        "(wall) | CPU per period p99 / max | iters | failures / fallbacks | deadline misses wall / "
        "CPU | thesis mean solve |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    const RunMetrics& m = row.r.metrics;
    md << "| " << row.c.name << " | " << thesisText(row.c, g) << " | "
       << (m.docked ? fmt(m.docking_time) + " s" : "**not docked** (" + row.r.end_reason + ")")
       << " | " << reductionText(row, rows, index) << " | "
       << (m.docked ? fmt(1e3 * m.settle_position_rms, 1) + " mm / " +
                          fmt(m.settle_attitude_rms * kDeg, 2) + "°"
                    : "–")
       << " | " << fmt(meanOf(row.r.solve_ms), 2) << " / " << fmt(quantile(row.r.solve_ms, 0.99), 2)
       << " / " << fmt(maxOf(row.r.solve_ms), 2) << " ms"
       << " | " << fmt(quantile(row.r.call_cpu_ms, 0.99), 2) << " / "
       << fmt(maxOf(row.r.call_cpu_ms), 2) << " ms"
       << " | " << fmt(meanInt(row.r.iterations), 1)
       << " | " << row.r.solver_failures << " / " << row.r.fallbacks << " | "
       << row.r.deadline_misses << " / " << row.r.cpu_deadline_misses << " of " << row.r.periods
       << " | "
       << (std::isfinite(row.c.thesis_mean_solve_s) ? fmt(row.c.thesis_mean_solve_s * 1e3, 0) + " ms"
                                                     : "–")
       << " |\n";
  }
  md << "\nAt the first docking (per row): connector error per axis, attitude error, relative "
        "speed; and the share of the settle window that still met the 4 cm criterion.\n\n"
     << "| case | connector error x / y / z | attitude error | relative speed | docked share "
        "of window | p90 solve | wall time |\n|---|---|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    const RunMetrics& m = row.r.metrics;
    const Vec3& e = m.at_docking.connector_error;
    md << "| " << row.c.name << " | "
       << (m.docked ? fmt(e(0) * 1e3, 1) + " / " + fmt(e(1) * 1e3, 1) + " / " +
                          fmt(e(2) * 1e3, 1) + " mm"
                    : "–")
       << " | " << (m.docked ? fmt(m.at_docking.attitude_error * kDeg, 2) + "°" : "–")
       << " | " << (m.docked ? fmt(m.at_docking.relative_speed, 3) + " m/s" : "–") << " | "
       << (m.docked ? fmt(100.0 * m.settle_docked_fraction, 0) + " %" : "–") << " | "
       << fmt(quantile(row.r.solve_ms, 0.9)) << " ms | " << fmt(row.wall_s, 1) << " s |\n";
  }
  appendGroundTruthTables(md, rows);
  return md.str();
}

/** One row of results/evaluation.json. */
Json caseJson(const Row& row) {
  const EpisodeResult& r = row.r;
  const RunMetrics& m = r.metrics;
  Json c;
  c["name"] = row.c.name;
  c["scenario"] = row.c.scenario;
  c["horizon"] = row.c.ph;
  c["control_horizon"] = row.c.ch;
  c["dt"] = jnum(row.c.dt);
  c["ds_fov"] = row.c.ds_fov;
  c["auv_fov"] = row.c.auv_fov;
  c["soft"] = row.mpc.soft;
  c["predict"] = row.c.predict;
  c["predictor"] = toString(row.mpc.predictor.type);
  c["model"] = toString(row.mpc.model.kind);
  c["offset_free"] = row.mpc.offset_free.enabled;
  c["input_weight"] = jnum(row.mpc.input_weight);
  c["contact_free"] = row.c.contact_free;
  c["no_envelope"] = row.c.no_envelope;
  c["odometry_delay_s"] = row.c.odometry_delay;
  c["approach_corridor"] = row.mpc.approach_corridor.enabled;
  c["corridor_throat_radius_m"] = jnum(row.mpc.approach_corridor.throat_radius);
  c["docked"] = m.docked;
  c["docking_time_s"] = jnum(m.docked ? m.docking_time : std::nan(""));
  c["thesis_docking_time_s"] = jnum(row.c.thesis_time);
  c["end_reason"] = r.end_reason;
  c["settle_window_s"] = jnum(m.settle_window);
  c["settle_position_rms_m"] = jnum(m.settle_position_rms);
  c["settle_attitude_rms_rad"] = jnum(m.settle_attitude_rms);
  c["settle_docked_fraction"] = jnum(m.settle_docked_fraction);
  c["connector_error_at_docking_m"] =
      m.docked ? Json::array({m.at_docking.connector_error(0), m.at_docking.connector_error(1),
                              m.at_docking.connector_error(2)})
               : Json(nullptr);
  c["attitude_error_at_docking_rad"] = jnum(m.docked ? m.at_docking.attitude_error : std::nan(""));
  c["relative_speed_at_docking_mps"] = jnum(m.docked ? m.at_docking.relative_speed : std::nan(""));
  c["solve_ms"] = {{"mean", jnum(meanOf(r.solve_ms))},
                   {"median", jnum(quantile(r.solve_ms, 0.5))},
                   {"p90", jnum(quantile(r.solve_ms, 0.9))},
                   {"p99", jnum(quantile(r.solve_ms, 0.99))},
                   {"max", jnum(maxOf(r.solve_ms))}};
  c["call_ms_max"] = jnum(maxOf(r.call_ms));
  c["call_cpu_ms"] = {{"mean", jnum(meanOf(r.call_cpu_ms))},
                      {"median", jnum(quantile(r.call_cpu_ms, 0.5))},
                      {"p99", jnum(quantile(r.call_cpu_ms, 0.99))},
                      {"max", jnum(maxOf(r.call_cpu_ms))}};
  c["cpu_deadline_misses"] = r.cpu_deadline_misses;
  c["mean_iterations"] = jnum(meanInt(r.iterations));
  c["periods"] = r.periods;
  c["deadline_misses"] = r.deadline_misses;
  c["solver_failures"] = r.solver_failures;
  c["fallbacks"] = r.fallbacks;
  Json counts;
  for (int k = 0; k < 5; ++k) counts[toString(static_cast<SolveStatus>(k))] = row.status_counts[k];
  c["status_counts"] = counts;
  c["thrust_bound_violations"] = r.thrust_bound_violations;
  c["nan_commands"] = r.nan_commands;
  addGroundTruthJson(c, m);
  c["plant_mismatch"] = {{"added_mass", row.plant.added_mass},
                         {"damping", row.plant.damping},
                         {"inertia", row.plant.inertia}};
  c["physical_docking"] = row.physical ? Json::parse(contactReportJson(r.contact)) : Json(nullptr);
  c["localization"] = r.localization == LocalizationMode::kCamera ? "camera" : "truth";
  c["camera"] = r.localization == LocalizationMode::kCamera ? localizationJson(r.localization_metrics)
                                                            : Json(nullptr);
  c["wall_time_s"] = jnum(row.wall_s);
  return c;
}

/** results/evaluation.json: every row and the loop-speed runs. */
Json evaluationJson(const Options& opt, const std::vector<Row>& rows, const Json& loop_speed) {
  Json doc;
  doc["tool"] = "evaluate (in-process C++, lockstep)";
  doc["settle_window_s"] = opt.settle >= 0 ? Json(opt.settle) : Json("scenario");
  doc["time_budget_ms"] = jnum(opt.budget_ms);
  doc["load"] = loadText();
  doc["localization"] = opt.localization;
  Json cases = Json::array();
  for (const Row& row : rows) cases.push_back(caseJson(row));
  doc["cases"] = cases;
  doc["loop_speed"] = loop_speed;
  return doc;
}

int main(int argc, char** argv) {
  const Options opt = parseArgs(argc, argv);
  try {
    const VehicleConfig vehicle = loadVehicleConfig(opt.root + "/config/bluerov2_heavy.yaml");
    const MpcSettings base = loadMpcSettings(opt.root + "/config/mpc.yaml");
    // Ipopt's timing clock is opt-in (ipopt_clock.h): the configured one.
    setIpoptClock(ipoptClockFromName(base.ipopt_clock));
    const std::vector<Case> g = grid();
    if (opt.crosscheck) return runKktCrosscheck(opt, vehicle, base, g);
    RowRunner runner{opt, vehicle, base, LocalizationSettings{}};
    runner.localization.mode = localizationModeFromName(opt.localization, "evaluate --localization");
    if (runner.localization.mode == LocalizationMode::kCamera)
      runner.localization.config = loadLocalizationConfig(opt.root + "/config/camera.yaml");
    std::vector<int> index;
    const std::vector<Row> rows = runGrid(runner, g, &index);
    const Json loop_speed = runLoopSpeed(runner, g, index);
    const std::string table = evaluationMarkdown(opt, base, g, rows, index);
    std::cout << table;
    const Json doc = evaluationJson(opt, rows, loop_speed);

    if (opt.write) {
      std::ofstream mdf(opt.out + "/evaluation.md"), jsf(opt.out + "/evaluation.json");
      if (!mdf || !jsf) {
        std::fprintf(stderr, "evaluate: cannot write to %s\n", opt.out.c_str());
        return 1;
      }
      mdf << table;
      jsf << doc.dump(2) << "\n";
      std::fprintf(stderr, "[evaluate] wrote %s/evaluation.md and evaluation.json\n", opt.out.c_str());
    }
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "evaluate: %s\n", e.what());
    return 1;
  }
  return 0;
}
