// Disturbance profiles acting on the DS (docs/scenarios.md, thesis chapter 6).
#include "auv_docking/model/disturbance.h"

#include <algorithm>
#include <cmath>

#include "auv_docking/common/config_error.h"
#include "auv_docking/common/enum_names.h"

namespace auv_docking {

namespace {

constexpr double kPi = 3.14159265358979323846;

/** One standard normal draw from the Mersenne twister by Box–Muller. std::normal_distribution is
 *  implementation-defined; this keeps a seeded run identical across standard libraries. */
double standardNormal(std::mt19937& rng) {
  // Two uniforms in (0, 1] and [0, 1) from 32-bit words (mt19937's output is fully specified).
  const double u1 = (static_cast<double>(rng()) + 1.0) / 4294967296.0;
  const double u2 = static_cast<double>(rng()) / 4294967296.0;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

void validate(const DisturbanceSettings& s) {
  auto positive = [](const char* key, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(std::string("disturbance.") + key + ": must be a positive number, got " +
                        std::to_string(v));
  };
  auto non_negative = [](const char* key, double v) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw ConfigError(std::string("disturbance.") + key + ": must be a non-negative number, got " +
                        std::to_string(v));
  };
  switch (s.type) {
    case DisturbanceType::kNone:
      break;
    case DisturbanceType::kVerticalOscillation:
      non_negative("vertical_force", s.vertical_force);
      positive("vertical_travel", s.vertical_travel);
      break;
    case DisturbanceType::kLateralRotation:
      if (!s.lateral_wrench.allFinite())
        throw ConfigError("disturbance.lateral_wrench: must be 6 finite numbers");
      non_negative("lateral_duration", s.lateral_duration);
      break;
    case DisturbanceType::kCurrent:
      if (!s.current_mean.allFinite())
        throw ConfigError("disturbance.current_mean: must be 3 finite numbers");
      positive("current_time_constant", s.current_time_constant);
      non_negative("current_sigma", s.current_sigma);
      break;
    case DisturbanceType::kWave:
      non_negative("wave_heave_amplitude", s.wave_heave_amplitude);
      non_negative("wave_surge_amplitude", s.wave_surge_amplitude);
      positive("wave_period", s.wave_period);
      break;
  }
}

}  // namespace

DisturbanceProfile::DisturbanceProfile(const DisturbanceSettings& settings)
    : settings_(settings), rng_(settings.seed) {
  validate(settings_);
}

void DisturbanceProfile::update(double t, const Vec12& x_ds) {
  const double z_ds = x_ds(idx::kPos + 2);  // world z, up (docs/model.md#conventions)
  if (!started_) {
    started_ = true;
    t0_ = t;
    last_t_ = t;
    z_start_ = z_ds;
    direction_ = -1;  // the thesis starts by pushing the DS down
    if (settings_.type == DisturbanceType::kCurrent) {
      // Start the Gauss–Markov process in its stationary distribution N(0, σ²).
      for (int i = 0; i < 3; ++i) gm_state_(i) = settings_.current_sigma * standardNormal(rng_);
    }
  }
  const double dt = t - last_t_;
  last_t_ = t > last_t_ ? t : last_t_;  // time is monotone; a stale call does not move it back
  const double t_rel = last_t_ - t0_;

  wrench_.setZero();
  current_.setZero();
  switch (settings_.type) {
    case DisturbanceType::kNone:
      break;

    case DisturbanceType::kVerticalOscillation: {
      // Hysteresis on the DS depth (thesis §6.4). z_start_ is the extreme of the current leg: for a
      // down leg the highest z seen since it began, for an up leg the lowest. "Descended 2 m" and
      // "risen 2 m" are measured from there, so the DS's own overshoot after a reversal (its
      // momentum carries it on while the force has already flipped) does not shorten the next leg.
      if (direction_ < 0) {
        z_start_ = std::max(z_start_, z_ds);
        if (z_ds <= z_start_ - settings_.vertical_travel) {
          direction_ = +1;
          z_start_ = z_ds;
        }
      } else {
        z_start_ = std::min(z_start_, z_ds);
        if (z_ds >= z_start_ + settings_.vertical_travel) {
          direction_ = -1;
          z_start_ = z_ds;
        }
      }
      wrench_(2) = direction_ * settings_.vertical_force;
      break;
    }

    case DisturbanceType::kLateralRotation:
      // Thesis §6.5: Fx = −1 N, Fy = 4 N, Mz = 1 N·m for the first 1.5 s (world frame).
      if (t_rel < settings_.lateral_duration) wrench_ = settings_.lateral_wrench;
      break;

    case DisturbanceType::kCurrent: {
      // First-order Gauss–Markov b' = −b/T + w, discretised exactly over dt:
      //   b_{k+1} = e^{−dt/T} b_k + σ sqrt(1 − e^{−2dt/T}) n_k,  n_k ~ N(0, 1),
      // whose stationary std-dev is σ whatever the step (Fossen 2011 §8.2 for the current model).
      if (dt > 0.0) {
        const double phi = std::exp(-dt / settings_.current_time_constant);
        const double q = settings_.current_sigma * std::sqrt(std::max(0.0, 1.0 - phi * phi));
        for (int i = 0; i < 3; ++i) gm_state_(i) = phi * gm_state_(i) + q * standardNormal(rng_);
      }
      current_ = settings_.current_mean + gm_state_;
      break;
    }

    case DisturbanceType::kWave: {
      // Wave orbital motion: horizontal and vertical components in quadrature (world frame).
      const double w = 2.0 * kPi / settings_.wave_period;
      wrench_(0) = settings_.wave_surge_amplitude * std::cos(w * t_rel);
      wrench_(2) = settings_.wave_heave_amplitude * std::sin(w * t_rel);
      break;
    }
  }
}

namespace {

constexpr EnumName<DisturbanceType> kDisturbanceNames[] = {
    {DisturbanceType::kNone, "none"},
    {DisturbanceType::kVerticalOscillation, "vertical"},
    {DisturbanceType::kLateralRotation, "lateral"},
    {DisturbanceType::kCurrent, "current"},
    {DisturbanceType::kWave, "wave"},
};

}  // namespace

DisturbanceType disturbanceFromString(const std::string& name) {
  DisturbanceType type{};
  if (!enumFromName(kDisturbanceNames, name, &type))
    throw ConfigError("disturbance: unknown profile '" + name + "', expected one of " +
                      enumNames(kDisturbanceNames));
  return type;
}

const char* toString(DisturbanceType type) { return enumName(kDisturbanceNames, type); }

}  // namespace auv_docking
