// thrustBoundViolations (vehicle_params.h): what the MPC counts of its solver's plan before it
// clamps the command (MpcResult::plan_bound_violations).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "auv_docking/model/vehicle_params.h"

namespace auv_docking {
namespace {

TEST(ThrustBounds, CountsTheEntriesBeyondTheBoundsByMoreThanTheTolerance) {
  VehicleParams p;
  p.thrust_min = -40.0;
  p.thrust_max = 40.0;
  Vec8 u = Vec8::Constant(10.0);
  EXPECT_EQ(thrustBoundViolations(u, p), 0);
  // On the bounds and within the tolerance beyond them: no violation.
  u(0) = 40.0;
  u(1) = -40.0;
  u(2) = 40.0 + 0.5 * kThrustBoundTolerance;
  u(3) = -40.0 - 0.5 * kThrustBoundTolerance;
  EXPECT_EQ(thrustBoundViolations(u, p), 0);
  // Beyond it, on either side; a non-finite entry counts too.
  u(2) = 40.0 + 2.0 * kThrustBoundTolerance;
  EXPECT_EQ(thrustBoundViolations(u, p), 1);
  u(3) = -55.0;
  EXPECT_EQ(thrustBoundViolations(u, p), 2);
  u(4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(thrustBoundViolations(u, p), 3);
  // Other bounds, other tolerance.
  p.thrust_max = 20.0;
  EXPECT_EQ(thrustBoundViolations(Vec8::Constant(30.0), p), 8);
  EXPECT_EQ(thrustBoundViolations(Vec8::Constant(30.0), p, 15.0), 0);
}

}  // namespace
}  // namespace auv_docking
