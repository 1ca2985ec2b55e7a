#pragma once
// What the stabilising law holds while the controller has no usable DS estimate
// (docs/camera.md#search): by default level, braked and at its heading; while searching for the
// DS's tags a yaw to turn to and a world velocity to fly at. ROS-free, Eigen only.
#include "auv_docking/model/types.h"

namespace auv_docking {

struct HoldReference {
  /** false: level and brake (no reference). */
  bool active = false;
  /** Heading to turn to [rad]. */
  double yaw = 0.0;
  /** Velocity to fly at, world frame [m/s]. */
  Vec3 velocity_world = Vec3::Zero();
  /** The search flies to a viewpoint on an acoustic fix's heading (for the figures only). */
  bool acoustic = false;
};

}  // namespace auv_docking
