#pragma once
// Basic Eigen types and the state layout shared by the whole core (docs/model.md#conventions).
#include <Eigen/Dense>

namespace auv_docking {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec8 = Eigen::Matrix<double, 8, 1>;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat6x8 = Eigen::Matrix<double, 6, 8>;
using Mat12 = Eigen::Matrix<double, 12, 12>;
using Mat12x8 = Eigen::Matrix<double, 12, 8>;

constexpr int kNx = 12;  ///< state size: p(3), Θ(3), v(3), ω(3)
constexpr int kNu = 8;   ///< input size: thruster forces [N]

/// Offsets into the 12-state x = [p (world), Θ = (φ, θ, ψ), v (body), ω (body)].
namespace idx {
constexpr int kPos = 0;
constexpr int kAtt = 3;
constexpr int kLin = 6;
constexpr int kAng = 9;
}  // namespace idx

}  // namespace auv_docking
