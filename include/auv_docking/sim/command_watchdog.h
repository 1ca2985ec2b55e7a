#pragma once
// Thruster command watchdog of the simulator (the command timeout every real thruster driver has):
// the thrust applied to the plant is the newest received command while that command is fresh, and
// zero on every thruster once it is older than the timeout, or when the lockstep wait for an
// answer ran out. ROS-free; simulator_node feeds it the stamped commands and asks it what to apply
// before each simulation chunk.
//
// All times are simulated time [s]. A command's stamp is the time of the state it was computed
// from (msg/ThrusterCommand.msg), so its age includes the controller's answer time.
#include <limits>
#include <string>

#include "auv_docking/model/types.h"

namespace auv_docking {

class CommandWatchdog {
 public:
  /** Slack on time comparisons [s]: stamps are rounded to nanoseconds and the simulated clock is a
   *  sum of steps, so an age equal to the timeout (or a stamp equal to the present) must not flip
   *  on rounding. */
  static constexpr double kTimeTolerance = 1e-6;

  /** Why the watchdog zeroes the thrust (kFresh: it does not). */
  enum class State { kFresh, kNoCommand, kTooOld, kExpired };

  /** What to apply from a simulated time on. */
  struct Output {
    /** The newest command, or zero on every thruster [N]. Always finite. */
    Vec8 thrust = Vec8::Zero();
    State state = State::kNoCommand;
    /** Age of the newest command [s]; +inf if none was accepted. */
    double age = std::numeric_limits<double>::infinity();
    bool stale() const { return state != State::kFresh; }
  };

  /** `timeout` [s of simulated time]: a command older than this is not applied. Throws
   *  std::invalid_argument unless it is finite and > 0. */
  explicit CommandWatchdog(double timeout);

  /** A received command `f` for the state at simulated time `stamp`, arriving at simulated time
   *  `now`. It becomes the newest command (receipt order) unless an entry is non-finite or the
   *  stamp is ahead of `now` (a stamp of another clock, which would never age); then it returns
   *  false with `why` set and the newest command stays as it was. */
  bool accept(const Vec8& f, double stamp, double now, std::string* why);

  /** The thrust to apply from simulated time `now` on; marks the current period stale when it is
   *  zeroed. */
  Output update(double now);

  /** The lockstep wait for this period's answer ran out: zero thrust until the next accepted
   *  command, whatever the age of the newest one. */
  void expire() { expired_ = true; }

  /** Ends the current control period: whether any update() in it zeroed the thrust. */
  bool endPeriod();

  double timeout() const { return timeout_; }
  bool hasCommand() const { return have_command_; }
  /** Stamp of the newest accepted command [s] (NaN if none). */
  double newestStamp() const {
    return have_command_ ? stamp_ : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  double timeout_;
  bool have_command_ = false;
  Vec8 command_ = Vec8::Zero();
  double stamp_ = 0.0;
  bool expired_ = false;
  bool period_stale_ = false;
};

/** "fresh", "no_command", "too_old" or "expired". */
const char* toString(CommandWatchdog::State state);

}  // namespace auv_docking
