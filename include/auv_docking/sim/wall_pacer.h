#pragma once
// Wall-clock pacing of a simulation run at a real-time factor (simulator_node), ROS-free
// so that its stall handling is unit-tested with a scripted clock.
//
// The simulated clock advances in chunks; chunk k ends at wall time origin + Σ dt_wall. When the
// process was not scheduled for longer than the slip threshold (a stalled process or VM), the run
// does not catch up by running the lost chunks back to back (no controller could answer those
// periods in time): the origin moves by the stall instead — the clock *slips* — and the slip is
// recorded. A slip extends the period it falls in. That is fair to a controller stalled with the
// simulator (a VM-wide stall), and generous to one that was not: the SIL result therefore also
// counts *late answers* against the wall clock alone (RunRecorder::setTiming). A stall is seen
// either as the lag at the start of a chunk (the stall happened while simulating or publishing)
// or as a wake-up that came later than asked while waiting for a chunk's end (the stall happened
// during the wait).
#include <vector>

namespace auv_docking {

class WallPacer {
 public:
  /** A clock slip: at wall time `wall` [s], the origin moved by `lag` [s]. */
  struct Slip {
    double wall = 0.0;
    double lag = 0.0;
  };

  /** `origin`: wall time [s] at which simulated time 0 (of the paced part) starts;
   *  `slip_threshold` [s] > 0: a lag or oversleep up to this is caught up, above it slips. */
  WallPacer(double origin, double slip_threshold);

  /** Start the next chunk, `dt_wall` [s] of wall time long, at wall time `now`; returns the wall
   *  time at which the chunk ends (the caller waits until then). Slips if `now` is already more
   *  than the threshold past the previous chunk's end. */
  double beginChunk(double dt_wall, double now);

  /** While waiting for the current chunk's end: the caller asked to sleep for up to `requested`
   *  [s] at wall time `asleep` and woke at `now`. An oversleep of more than the threshold slips
   *  by the oversleep. Returns the (possibly moved) end of the current chunk. */
  double wake(double asleep, double requested, double now);

  /** End of the current chunk [s of wall time]. */
  double target() const { return target_; }
  const std::vector<Slip>& slips() const { return slips_; }
  /** Σ of the slips [s]. */
  double slipped() const { return slipped_; }

 private:
  void slip(double wall, double lag);

  double origin_;
  double threshold_;
  double paced_ = 0.0;  // wall seconds of simulated time paced so far (Σ dt_wall)
  double target_;
  double slipped_ = 0.0;
  std::vector<Slip> slips_;
};

}  // namespace auv_docking
