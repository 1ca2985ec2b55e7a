#include "auv_docking/sim/closed_loop.h"

#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <random>

#include <time.h>

#include "auv_docking/common/config_error.h"
#include "auv_docking/config/yaml_reader.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {

namespace {

using Clock = std::chrono::steady_clock;

/** CPU time consumed by the calling thread [ms]. */
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

void requireFinitePositive(const std::string& key, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw ConfigError("episode." + key + ": must be a finite number > 0, got " + formatNumber(value));
  }
}

void requireFiniteNonNegative(const std::string& key, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw ConfigError("episode." + key + ": must be a finite number >= 0, got " +
                      formatNumber(value));
  }
}

/** n such that total = n · part (to 1e-9 relative), or throw naming `key`. */
int wholeMultiple(const std::string& key, double total, double part, const std::string& what) {
  const double ratio = total / part;
  const long n = std::lround(ratio);
  if (std::abs(ratio - static_cast<double>(n)) > 1e-6) {
    throw ConfigError("episode." + key + ": must be a whole number of " + what + ", got " +
                      formatNumber(total) + " (" + formatNumber(ratio) + " of " +
                      formatNumber(part) + " s)");
  }
  return static_cast<int>(n);
}

/** One noisy odometry sample of a vehicle: every component plus N(0, σ²), Euler angles wrapped. */
Vec12 noisy(const Vec12& x, const OdometryNoiseSettings& n, std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Vec12 y = x;
  for (int a = 0; a < 3; ++a) {
    y(idx::kPos + a) += n.position_sigma * gauss(rng);
    y(idx::kAtt + a) = wrapAngle(y(idx::kAtt + a) + n.attitude_sigma * gauss(rng));
    y(idx::kLin + a) += n.linear_velocity_sigma * gauss(rng);
    y(idx::kAng + a) += n.angular_velocity_sigma * gauss(rng);
  }
  return y;
}

struct Measurement {
  double t;
  Vec12 x_auv, x_ds;
  Vec8 impulse;  ///< the plant's ∫ applied thrust dt at t (exact, no noise)
  Vec12 x_ds_true;  ///< the DS's true state at t (the camera estimate's error)
};

/** Count one control period's output into the result; returns the command for the plant
 *  (zero thrust for a non-finite one). */
Vec8 tally(const ControlOutput& out, double call_ms, double call_cpu_ms, double control_period,
           double f_min, double f_max, int* fallback_chain, EpisodeResult* res) {
  ++res->periods;
  res->solve_ms.push_back(out.solve_ms);
  res->call_ms.push_back(call_ms);
  res->iterations.push_back(out.iterations);
  res->call_cpu_ms.push_back(call_cpu_ms);
  if (call_ms > 1e3 * control_period) ++res->deadline_misses;
  if (call_cpu_ms > 1e3 * control_period) ++res->cpu_deadline_misses;
  if (out.solver_failed) ++res->solver_failures;
  if (out.used_fallback) {
    ++res->fallbacks;
    ++*fallback_chain;
    res->longest_fallback_chain = std::max(res->longest_fallback_chain, *fallback_chain);
  } else {
    *fallback_chain = 0;
  }
  if (out.budget_hit) ++res->budget_hits;
  if (out.degraded) ++res->degraded_periods;
  if (out.recovery) ++res->recovery_periods;
  if (out.hold) ++res->hold_periods;
  if (!out.command.allFinite()) {
    ++res->nan_commands;
    return Vec8::Zero();  // never NaN thrust into the plant
  }
  res->max_abs_command = std::max(res->max_abs_command, out.command.cwiseAbs().maxCoeff());
  if ((out.command.array() < f_min - 1e-9).any() || (out.command.array() > f_max + 1e-9).any() ||
      out.plan_bound_violations > 0) {
    ++res->thrust_bound_violations;
  }
  return out.command;
}

/** Throws ConfigError for bad settings; the odometry periods per control period and of the
 *  delay. */
void checkSettings(const EpisodeSettings& s, int* substeps_out, int* delay_samples_out) {
  requireFinitePositive("control_period", s.control_period);
  requireFinitePositive("odometry_period", s.odometry_period);
  requireFinitePositive("timeout", s.timeout);
  requireFiniteNonNegative("settle_window", s.settle_window);
  requireFiniteNonNegative("noise.position_sigma", s.noise.position_sigma);
  requireFiniteNonNegative("noise.attitude_sigma", s.noise.attitude_sigma);
  requireFiniteNonNegative("noise.linear_velocity_sigma", s.noise.linear_velocity_sigma);
  requireFiniteNonNegative("noise.angular_velocity_sigma", s.noise.angular_velocity_sigma);
  requireFiniteNonNegative("noise.delay", s.noise.delay);
  const int substeps =
      wholeMultiple("control_period", s.control_period, s.odometry_period, "odometry periods");
  if (substeps < 1) {
    throw ConfigError("episode.odometry_period: must not exceed control_period (" +
                      formatNumber(s.control_period) + "), got " + formatNumber(s.odometry_period));
  }
  const int delay_samples =
      wholeMultiple("noise.delay", s.noise.delay, s.odometry_period, "odometry periods");
  *substeps_out = substeps;
  *delay_samples_out = delay_samples;
}

/** The camera localization of the DS when the settings ask for it (null for ground truth). */
std::unique_ptr<CameraLocalization> makeCamera(const EpisodeSettings& s, const VehicleConfig& auv) {
  if (s.localization.mode != LocalizationMode::kCamera) return nullptr;
  LocalizationSettings loc = s.localization;
  loc.odometry_position_sigma = s.noise.position_sigma;
  loc.odometry_attitude_sigma = s.noise.attitude_sigma;
  return std::make_unique<CameraLocalization>(loc, auv, s.control_period);
}

/** Thrust feedback: the mean thrust the plant applied between the previous control's measurement
 *  stamp and this one (the same delay as the odometry). */
class ThrustFeedback {
 public:
  Vec8 since(const Measurement& m) {
    Vec8 thrust_since_last = Vec8::Zero();
    if (have_previous_ && m.t > previous_t_)
      thrust_since_last = (m.impulse - previous_impulse_) / (m.t - previous_t_);
    have_previous_ = true;
    previous_t_ = m.t;
    previous_impulse_ = m.impulse;
    return thrust_since_last;
  }

 private:
  bool have_previous_ = false;
  double previous_t_ = 0.0;
  Vec8 previous_impulse_ = Vec8::Zero();
};

}  // namespace

std::string contactReportJson(const ContactReport& r) {
  auto time = [](double t) { return t >= 0.0 ? formatNumber(t) : std::string("null"); };
  auto number = [](double v) { return std::isfinite(v) ? formatNumber(v) : std::string("null"); };
  return std::string("{\"latched\": ") + (r.latched ? "true" : "false") +
         ", \"latch_time_s\": " + time(r.latch_time) +
         ", \"latch_speed_mps\": " + (r.latched ? number(r.latch_speed) : std::string("null")) +
         ", \"impact_speed_mps\": " + number(r.impact_speed) +
         ", \"peak_contact_force_n\": " + number(r.peak_contact_force) +
         ", \"contact_episodes\": " + std::to_string(r.contact_episodes) +
         ", \"latch_trips\": " + std::to_string(r.latch_trips) +
         ", \"first_contact_time_s\": " + time(r.first_contact_time) + "}";
}

EpisodeResult runEpisode(const EpisodeSettings& s, const VehicleConfig& auv, const VehicleConfig& ds,
                         const Vec12& x_auv0, const Vec12& x_ds0,
                         const DisturbanceSettings& disturbance, EpisodeController& controller) {
  int substeps = 0, delay_samples = 0;
  checkSettings(s, &substeps, &delay_samples);

  UnderwaterSimulator sim(s.sim, auv, ds, x_auv0, x_ds0);
  DisturbanceProfile profile(disturbance);
  std::mt19937 rng(s.noise.seed);
  DockingMetricsTracker metrics(auv.docking, auv.camera, ds.camera, s.settle_window);
  const double f_min = auv.params.thrust_min, f_max = auv.params.thrust_max;
  const long odometry_steps_total =
      static_cast<long>(std::ceil(s.timeout / s.odometry_period - 1e-9));

  EpisodeResult res;
  std::deque<Measurement> fifo;  // odometry samples, oldest first; the newest delay_samples+1 kept
  Vec8 command = Vec8::Zero();
  Vec12 last_measured_auv = x_auv0;
  Vec12 last_measured_ds = x_ds0;
  std::unique_ptr<CameraLocalization> camera = makeCamera(s, auv);
  res.localization = s.localization.mode;
  ThrustFeedback feedback;
  long odometry_index = 0;
  int fallback_chain = 0;
  ControlOutput last_output;  ///< of the last control call (for the trajectory)

  // Ground truth of one odometry instant: docking, settle and co-visibility figures; then the
  // noisy sample. Returns false when the state is no longer finite.
  auto sampleNow = [&]() -> bool {
    const double t = static_cast<double>(odometry_index) * s.odometry_period;
    const Vec12 xa = sim.auvState(), xd = sim.dsState();
    if (!xa.allFinite() || !xd.allFinite()) return false;
    metrics.add(t, xa, xd);
    const Vec12 ya = noisy(xa, s.noise, rng);
    const Vec12 yd = noisy(xd, s.noise, rng);
    fifo.push_back({t, ya, s.noise.ds_noise ? yd : xd, sim.thrustImpulse(), xd});
    if (camera) camera->sample(t, xa, xd, fifo.back().x_auv);
    while (static_cast<int>(fifo.size()) > delay_samples + 1) fifo.pop_front();
    if (s.record_trajectory) {
      res.trajectory.push_back({t, xa, xd, last_measured_auv, command, sim.contactReport().in_contact,
                                sim.contactReport().latched, last_output.used_fallback,
                                last_output.degraded, last_output.budget_hit, last_output.iterations,
                                last_output.recovery, last_output.hold, last_measured_ds,
                                sim.appliedThrust()});
    }
    res.end_time = t;
    return true;
  };

  // Complete once docked and settled; with physical docking also latched (a probe that bounced
  // off may come back and latch before the timeout).
  const bool physical = s.sim.physical_docking;
  auto settled = [&]() { return metrics.settled() && (!physical || sim.contactReport().latched); };
  auto complete = [&]() {
    return metrics.metrics().docked && (!physical || sim.contactReport().latched);
  };

  if (!sampleNow()) {
    res.end_reason = "non_finite_state";
    res.metrics = metrics.metrics();
    return res;
  }
  while (true) {
    if (settled()) {
      res.end_reason = "settled";
      break;
    }
    if (!complete() && odometry_index >= odometry_steps_total) {
      res.end_reason = "timeout";
      break;
    }
    // Control: the oldest sample in the FIFO is the one stamped t − delay (or the first sample
    // while fewer than delay_samples have been taken).
    const Measurement& m = fifo.front();
    last_measured_auv = m.x_auv;
    const Vec8 thrust_since_last = feedback.since(m);
    // The DS state: the DS's odometry sample, or the camera's estimate at the same stamp (none
    // while it is stale: the controller holds station).
    const bool estimated =
        !camera || camera->estimate(m.t, m.x_ds_true, !metrics.metrics().docked, &last_measured_ds);
    if (!camera) last_measured_ds = m.x_ds;
    const double t_control = static_cast<double>(odometry_index) * s.odometry_period;
    ControlOutput out;
    const Clock::time_point c0 = Clock::now();
    const double cpu0 = threadCpuMs();
    try {
      out = estimated ? controller.controlAt(t_control, m.t, m.x_auv, last_measured_ds, thrust_since_last)
                      : controller.holdAt(t_control, m.t, m.x_auv, thrust_since_last,
                                          camera->holdReference(m.t, m.x_auv));
    } catch (const std::exception& e) {
      res.end_reason = "controller_exception";
      res.error = e.what();
      break;
    }
    last_output = out;
    const double call_ms = std::chrono::duration<double, std::milli>(Clock::now() - c0).count();
    const double call_cpu_ms = threadCpuMs() - cpu0;
    command = tally(out, call_ms, call_cpu_ms, s.control_period, f_min, f_max, &fallback_chain, &res);
    sim.setThrustCommand(command);  // the simulator saturates to the bounds

    bool finite = true;
    for (int j = 0; j < substeps && finite; ++j) {
      profile.update(sim.time(), sim.dsState());
      sim.setDsDisturbance(profile.wrench());
      sim.setCurrent(profile.current());
      sim.advance(s.odometry_period);
      ++odometry_index;
      finite = sampleNow();
      if (finite && settled()) break;
    }
    if (!finite) {
      res.end_reason = "non_finite_state";
      break;
    }
  }
  res.contact = sim.contactReport();
  res.metrics = metrics.metrics();
  if (camera) res.localization_metrics = camera->metrics(res.end_time, res.metrics.docked);
  return res;
}

}  // namespace auv_docking
