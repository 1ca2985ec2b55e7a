// model_demo: load the vehicle config and run an open-loop surge step on the MPC model (4.2),
// integrated with RK4, then compare the simulated surge speed with the analytic first-order
// response u(t) = (τ_x / D_L,x)(1 − exp(−t D_L,x / M_x)), M_x = m + X_u̇.
//
//   model_demo [--config FILE] [--duration S] [--surge-force N] [--dt S] [--print-every S]
//
// The surge wrench τ = (F, 0, 0, 0, 0, 0) is allocated with the minimum-norm thrusts f = T⁺ τ (5.1):
// the four horizontal thrusters push, and the vertical ones cancel the pitch moment that the
// horizontal ones make below the centre of gravity. Exit code 1 on a ConfigError or infeasible
// thrust, 2 on bad command-line arguments.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "auv_docking/config/command_line.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/mpc_model.h"

using namespace auv_docking;

namespace {

std::string defaultConfig() {
  const std::string relative = "config/bluerov2_heavy.yaml";
  if (std::ifstream(relative).good()) return relative;
  // Fall back to the source tree this tool was built from (src/tools/ → ../../config/).
  std::string here = __FILE__;
  const std::size_t slash = here.rfind("/src/tools/");
  if (slash != std::string::npos) return here.substr(0, slash) + "/" + relative;
  return relative;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_file = defaultConfig();
  double duration = 10.0, surge_force = 20.0, dt = 1e-3, print_every = 0.5;
  CommandLine cl("model_demo", "[options]",
                 "An open-loop surge step on the MPC model (4.2) against the analytic first-order "
                 "response.");
  cl.text("--config", &config_file, "FILE", "vehicle config (default config/bluerov2_heavy.yaml)")
      .number("--duration", &duration, "S", "simulated time (default 10)", 0.0, true)
      .number("--surge-force", &surge_force, "N", "surge force (default 20)")
      .number("--dt", &dt, "S", "RK4 step (default 0.001)", 0.0, true)
      .number("--print-every", &print_every, "S", "print interval (default 0.5)", 0.0, true);
  cl.parseOrExit(argc, argv);

  VehicleConfig config;
  try {
    config = loadVehicleConfig(config_file);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  const VehicleParams& params = config.params;

  // Minimum-norm allocation of the pure surge wrench, f = T⁺ τ (5.1).
  Vec6 tau_wanted = Vec6::Zero();
  tau_wanted(0) = surge_force;
  const Vec8 f = params.tcm.completeOrthogonalDecomposition().solve(tau_wanted);
  const Vec6 tau = params.tcm * f;
  for (int i = 0; i < kNu; ++i) {
    if (f(i) < params.thrust_min || f(i) > params.thrust_max) {
      std::fprintf(stderr,
                   "model_demo: surge force %g N needs thruster %d at %.3f N, outside [%g, %g] N\n",
                   surge_force, i + 1, f(i), params.thrust_min, params.thrust_max);
      return 1;
    }
  }

  std::printf("config: %s\n", config_file.c_str());
  std::printf("thrusts f [N]:");
  for (int i = 0; i < kNu; ++i) std::printf(" %.3f", f(i));
  std::printf("\nwrench T f   : [%.4f, %.2e, %.2e, %.2e, %.2e, %.2e] (N, N·m)\n", tau(0), tau(1),
              tau(2), tau(3), tau(4), tau(5));
  std::printf("RK4 on the MPC model (fossen, (2.5)), dt = %g s, %g s\n\n", dt, duration);

  const MpcModel model(params, MpcModelOptions{});  // the default (fossen) MPC model
  const DiscreteModel discrete(model, dt, Integrator::kRk4);
  const long steps = std::lround(duration / dt);
  const long print_stride = std::max(1L, std::lround(print_every / dt));

  std::printf("%8s %10s %10s %10s %10s %10s\n", "t [s]", "x [m]", "y [m]", "z [m]", "yaw [rad]",
              "u [m/s]");
  Vec12 x = Vec12::Zero();
  const auto row = [&](long k) {
    std::printf("%8.3f %10.5f %10.2e %10.2e %10.2e %10.6f\n", k * dt, x(idx::kPos + 0),
                x(idx::kPos + 1), x(idx::kPos + 2), x(idx::kAtt + 2), x(idx::kLin + 0));
  };
  row(0);
  for (long k = 1; k <= steps; ++k) {
    x = discrete.step(x, f);
    if (!x.allFinite()) {
      std::fprintf(stderr, "model_demo: the state became non-finite at t = %g s\n", k * dt);
      return 1;
    }
    if (k % print_stride == 0 || k == steps) row(k);
  }

  // First-order surge response: M_x u̇ = τ_x − D_L,x u.
  const double T_end = steps * dt;
  const double m_x = params.totalMassDiagonal()(0);
  const double d_x = params.linear_damping(0);
  std::printf("\n");
  if (d_x > 0.0) {
    const double u_terminal = tau(0) / d_x, time_constant = m_x / d_x;
    const double decay = std::exp(-T_end / time_constant);
    const double u_analytic = u_terminal * (1.0 - decay);
    const double x_analytic = u_terminal * (T_end - time_constant * (1.0 - decay));
    std::printf("surge time constant M_x / D_L,x = %.4f / %.4f = %.4f s\n", m_x, d_x,
                time_constant);
    std::printf("terminal surge speed tau_x / D_L,x  = %.6f m/s\n", u_terminal);
    std::printf("analytic  u(%g s) = %.9f m/s (%.1f %% of terminal)\n", T_end, u_analytic,
                100.0 * (1.0 - decay));
    std::printf("simulated u(%g s) = %.9f m/s (error %.2e m/s)\n", T_end, x(idx::kLin),
                x(idx::kLin) - u_analytic);
    std::printf("analytic  x(%g s) = %.9f m, simulated %.9f m (error %.2e m)\n", T_end,
                x_analytic, x(idx::kPos), x(idx::kPos) - x_analytic);
  } else {
    std::printf("no linear surge damping: no terminal speed (u grows as tau_x t / M_x)\n");
  }
  if (params.weight != params.buoyancy || params.r_g != params.r_b)
    std::printf("note: g(Θ) != 0 in this config; the analytic values assume no restoring wrench\n");
  return 0;
}
