#include "auv_docking/sim/command_watchdog.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace auv_docking {

CommandWatchdog::CommandWatchdog(double timeout) : timeout_(timeout) {
  if (!std::isfinite(timeout) || !(timeout > 0.0)) {
    std::ostringstream os;
    os << "command watchdog: the timeout must be a finite number of seconds > 0, got " << timeout;
    throw std::invalid_argument(os.str());
  }
}

bool CommandWatchdog::accept(const Vec8& f, double stamp, double now, std::string* why) {
  for (int i = 0; i < kNu; ++i) {
    if (!std::isfinite(f(i))) {
      if (why) {
        std::ostringstream os;
        os << "thruster " << (i + 1) << " force is " << f(i);
        *why = os.str();
      }
      return false;
    }
  }
  if (!std::isfinite(stamp) || stamp > now + kTimeTolerance) {
    if (why) {
      std::ostringstream os;
      os << "stamped " << stamp << " s, ahead of the simulated time " << now
         << " s (a stamp of another clock?)";
      *why = os.str();
    }
    return false;
  }
  command_ = f;
  stamp_ = stamp;
  have_command_ = true;
  expired_ = false;
  return true;
}

CommandWatchdog::Output CommandWatchdog::update(double now) {
  Output out;
  if (have_command_) out.age = std::max(0.0, now - stamp_);
  if (!have_command_) {
    out.state = State::kNoCommand;
  } else if (expired_) {
    out.state = State::kExpired;
  } else if (out.age > timeout_ + kTimeTolerance) {
    out.state = State::kTooOld;
  } else {
    out.state = State::kFresh;
    out.thrust = command_;
  }
  if (out.stale()) period_stale_ = true;
  return out;
}

bool CommandWatchdog::endPeriod() {
  const bool stale = period_stale_;
  period_stale_ = false;
  return stale;
}

const char* toString(CommandWatchdog::State state) {
  switch (state) {
    case CommandWatchdog::State::kFresh:
      return "fresh";
    case CommandWatchdog::State::kNoCommand:
      return "no_command";
    case CommandWatchdog::State::kTooOld:
      return "too_old";
    case CommandWatchdog::State::kExpired:
      return "expired";
  }
  return "unknown";
}

}  // namespace auv_docking
