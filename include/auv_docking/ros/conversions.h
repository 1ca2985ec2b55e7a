#pragma once
// Messages <-> core types for the SIL nodes. Odometry follows REP-105: pose of the child frame
// (the body) in header.frame_id (world), twist in the child frame (body velocities), which is
// exactly the core's 12-state x = [p, Θ, v (body), ω (body)].
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>

#include <string>

#include "auv_docking/PhysicalDocking.h"
#include "auv_docking/ThrusterCommand.h"
#include "auv_docking/VehicleFovPyramid.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/model/types.h"
#include "auv_docking/sim/simulator.h"

namespace auv_docking {

/** Odometry of a vehicle at 12-state x. */
nav_msgs::Odometry stateToOdometry(const Vec12& x, const ros::Time& stamp,
                                   const std::string& world_frame, const std::string& body_frame);

/** How far from 1 a quaternion's norm in a message may be (tf2's tolerance for a normalised
 *  quaternion); further is an error, not a rotation to guess. */
constexpr double kQuaternionNormTolerance = 1e-2;

/** 12-state from odometry. Returns false and sets `why` (naming the field and the value) when a
 *  value is non-finite or the quaternion's norm is not within kQuaternionNormTolerance of 1; x
 *  is untouched then. The quaternion is normalised before conversion. */
bool odometryToState(const nav_msgs::Odometry& odom, Vec12* x, std::string* why);

geometry_msgs::Pose poseToMsg(const Pose& pose);
geometry_msgs::Transform poseToTransform(const Pose& pose);

/** Thrust message: the 8 forces, stamped (msg/ThrusterCommand.msg says which time). */
ThrusterCommand thrustToMsg(const Vec8& f, const ros::Time& stamp);
/** 8 forces from a thrust message. Returns false and sets `why` (naming the thruster) for a
 *  non-finite entry; f is untouched then. */
bool msgToThrust(const ThrusterCommand& msg, Vec8* f, std::string* why);

/** A path through the positions/attitudes of the columns of `states` (12 × N), stamped
 *  stamp + i·dt starting at `first_offset` steps. */
nav_msgs::Path statesToPath(const Eigen::MatrixXd& states, const ros::Time& stamp, double dt,
                            int first_offset, const std::string& frame);

/** A world FOV pyramid as a message: base vertices moved from unit depth to `depth`, margin and
 *  violated flag of the observed point (docs/model.md#co-visibility, (4.6)–(4.9)). */
VehicleFovPyramid pyramidToMsg(const FovPyramid& pyramid, double depth,
                        const std::string& vehicle, const std::string& observed,
                        const Vec3& observed_point);

/** The physical-docking message at the vehicles' states: the receptacle's boxes and the probe in
 *  the world frame (from each vehicle's collision geometry and connector), the contact points and
 *  the latch figures. */
PhysicalDocking physicalDockingToMsg(const VehicleConfig& auv, const VehicleConfig& ds,
                                     const Vec12& x_auv, const Vec12& x_ds,
                                     const ContactReport& report,
                                     const std::vector<ContactPoint>& contacts,
                                     const ros::Time& stamp, const std::string& frame);

}  // namespace auv_docking
