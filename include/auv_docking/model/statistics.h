#pragma once
// Sample statistics shared by the run recorder, the in-process closed loop and the command-line
// tools, so that every report computes a median or a p99 the same way. ROS-free.
#include <vector>

namespace auv_docking {

/** Quantile q ∈ [0, 1] of `values` with linear interpolation between order statistics (the
 *  "type 7" estimator, numpy's default): position q·(n − 1) in the sorted sample. q outside
 *  [0, 1] is clamped; NaN for an empty sample. Non-finite values sort like any other double, so
 *  callers drop them first if they can occur. */
double quantile(std::vector<double> values, double q);

/** Largest value; NaN for an empty sample. */
double maxOf(const std::vector<double>& values);

/** Arithmetic mean; NaN for an empty sample. */
double meanOf(const std::vector<double>& values);

}  // namespace auv_docking
