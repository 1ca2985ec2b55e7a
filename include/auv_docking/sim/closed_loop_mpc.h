#pragma once
// MpcController as an EpisodeController (closed_loop.h). Header-only, so that auv_docking_sim
// does not depend on auv_docking_mpc: include it only where the MPC library is linked (the
// evaluate / montecarlo tools, test/sim/*_mpc.cpp).
#include "auv_docking/mpc/mpc_controller.h"
#include "auv_docking/sim/closed_loop.h"

namespace auv_docking {

class MpcEpisodeController : public EpisodeController {
 public:
  MpcEpisodeController(const MpcSettings& settings, const VehicleConfig& auv, const VehicleConfig& ds)
      : mpc_(settings, auv, ds) {}

  ControlOutput control(double t, const Vec12& x_auv, const Vec12& x_ds) override {
    return output(mpc_.step(t, x_auv, x_ds));
  }
  /** With the plant's thrust feedback, which the offset-free estimate pairs with each odometry
   *  interval (MpcController::step). */
  ControlOutput controlWithFeedback(double t, const Vec12& x_auv, const Vec12& x_ds,
                                    const Vec8& thrust_since_last) override {
    return output(mpc_.step(t, x_auv, x_ds, thrust_since_last));
  }

  /** With the control instant: MpcController predicts the measured states from their stamp to
   *  it (delay compensation). */
  ControlOutput controlAt(double t_control, double t, const Vec12& x_auv, const Vec12& x_ds,
                          const Vec8& thrust_since_last) override {
    const MpcInput in = MpcInput::withFeedback(t, t_control, x_auv, x_ds, thrust_since_last);
    return output(mpc_.step(in));
  }

  /** No DS state (stale estimate): the MPC's stabilising law, no solve (MpcController::hold);
   *  not counted in statusCounts(). */
  ControlOutput holdAt(double t_control, double t, const Vec12& x_auv,
                       const Vec8& thrust_since_last, const HoldReference& reference) override {
    MpcInput in = MpcInput::withFeedback(t, t_control, x_auv, Vec12::Zero(), thrust_since_last);
    in.hold_reference = reference;
    const MpcResult r = mpc_.hold(in);
    ControlOutput out;
    out.command = r.command;
    out.hold = true;
    return out;
  }

  /** Solves per SolveStatus (indexed by the enum's value) since construction. */
  const int* statusCounts() const { return status_counts_; }
  MpcController& mpc() { return mpc_; }

 private:
  ControlOutput output(const MpcResult& r) {
    ControlOutput out;
    out.command = r.command;
    out.solve_ms = r.solve_ms;
    out.iterations = r.iterations;
    out.solver_failed = !(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable);
    out.used_fallback = r.used_fallback;
    out.budget_hit = r.status == SolveStatus::kBudgetHit;
    out.degraded = r.degraded();
    out.recovery = r.recovery();
    out.plan_bound_violations = r.plan_bound_violations;
    ++status_counts_[static_cast<int>(r.status)];
    return out;
  }

  MpcController mpc_;
  int status_counts_[5] = {0, 0, 0, 0, 0};
};

}  // namespace auv_docking
