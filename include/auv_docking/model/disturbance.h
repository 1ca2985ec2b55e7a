#pragma once
// Disturbance profiles acting on the DS (docs/scenarios.md): the scenario wrenches of the thesis's
// chapter 6 and currents/waves beyond it. Shared by disturbance_node and the in-process campaigns.
// ROS-free.
#include <random>
#include <string>

#include "auv_docking/model/types.h"

namespace auv_docking {

enum class DisturbanceType {
  kNone,
  kVerticalOscillation,  ///< 5 N down until the DS descended 2 m, then 5 N up until it rose 2 m, repeated
  kLateralRotation,      ///< Fx = −1 N, Fy = 4 N, Mz = 1 N·m for the first 1.5 s
  kCurrent,              ///< constant + first-order Gauss–Markov current (no wrench)
  kWave,                 ///< sinusoidal wave-like heave and surge force
};

struct DisturbanceSettings {
  DisturbanceType type = DisturbanceType::kNone;
  /** Vertical oscillation: force magnitude [N] and travel before reversing [m]. */
  double vertical_force = 5.0;
  double vertical_travel = 2.0;
  /** Lateral-rotation: world wrench (Fx, Fy, Fz, Mx, My, Mz) and its duration [s]. */
  Vec6 lateral_wrench = (Vec6() << -1.0, 4.0, 0.0, 0.0, 0.0, 1.0).finished();
  double lateral_duration = 1.5;
  /** Current: mean world velocity [m/s], Gauss–Markov time constant [s] and std-dev [m/s]. */
  Vec3 current_mean = Vec3(0.2, 0.0, 0.0);
  double current_time_constant = 20.0;
  double current_sigma = 0.05;
  /** Wave: heave and surge force amplitudes [N], period [s]. */
  double wave_heave_amplitude = 3.0;
  double wave_surge_amplitude = 1.0;
  double wave_period = 6.0;
  /** Seed of the Gauss–Markov process. */
  unsigned seed = 1;
};

class DisturbanceProfile {
 public:
  explicit DisturbanceProfile(const DisturbanceSettings& settings);
  /** Advance to time t (monotone) given the current DS state; updates internal state (the
   *  vertical oscillation's direction, the Gauss–Markov current). */
  void update(double t, const Vec12& x_ds);
  /** World-frame wrench on the DS at the last update [N, N·m]. */
  Vec6 wrench() const { return wrench_; }
  /** World-frame current at the last update [m/s]. */
  Vec3 current() const { return current_; }

 private:
  DisturbanceSettings settings_;
  Vec6 wrench_ = Vec6::Zero();
  Vec3 current_ = Vec3::Zero();
  double last_t_ = 0.0;
  double t0_ = 0.0;       ///< time of the first update: profiles are timed from it [s]
  bool started_ = false;
  double z_start_ = 0.0;  ///< vertical oscillation: extreme DS z of the current leg [m]
  int direction_ = -1;    ///< vertical oscillation: −1 pushing down, +1 pushing up
  Vec3 gm_state_ = Vec3::Zero();  ///< Gauss–Markov part of the current (world) [m/s]
  std::mt19937 rng_;
};

DisturbanceType disturbanceFromString(const std::string& name);  // throws ConfigError naming the value
const char* toString(DisturbanceType type);

}  // namespace auv_docking
