#include "auv_docking/sim/wall_pacer.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace auv_docking {

WallPacer::WallPacer(double origin, double slip_threshold)
    : origin_(origin), threshold_(slip_threshold), target_(origin) {
  if (!(slip_threshold > 0.0)) {
    throw std::invalid_argument("WallPacer: slip threshold must be > 0 s, got " +
                                std::to_string(slip_threshold));
  }
}

void WallPacer::slip(double wall, double lag) {
  origin_ += lag;
  target_ += lag;
  slipped_ += lag;
  slips_.push_back({wall, lag});
}

double WallPacer::beginChunk(double dt_wall, double now) {
  // How far behind the end of the previous chunk this one starts.
  const double lag = now - target_;
  paced_ += dt_wall;
  target_ = origin_ + paced_;
  if (lag > threshold_) slip(now, lag);
  return target_;
}

double WallPacer::wake(double asleep, double requested, double now) {
  const double oversleep = now - asleep - std::max(0.0, requested);
  if (oversleep > threshold_) slip(now, oversleep);
  return target_;
}

}  // namespace auv_docking
