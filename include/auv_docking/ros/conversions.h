#pragma once
// Messages <-> core types for the SIL nodes. Odometry follows REP-105: pose of the child frame
// (the body) in header.frame_id (world), twist in the child frame (body velocities), which is
// exactly the core's 12-state x = [p, Θ, v (body), ω (body)].
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>

#include <string>

#include "auv_docking/ThrusterCommand.h"
#include "auv_docking/VehicleFovPyramid.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

/** Odometry of a vehicle at 12-state x. */
nav_msgs::Odometry stateToOdometry(const Vec12& x, const ros::Time& stamp,
                                   const std::string& world_frame, const std::string& body_frame);

/** 12-state from odometry. Returns false and sets `why` (naming the field) when a value is
 *  non-finite or the quaternion has (near) zero norm; x is untouched then. The quaternion is
 *  normalised before conversion. */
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
 *  violated flag of the observed point (SPEC §5, (4.6)–(4.9)). */
VehicleFovPyramid pyramidToMsg(const FovPyramid& pyramid, double depth,
                        const std::string& vehicle, const std::string& observed,
                        const Vec3& observed_point);

}  // namespace auv_docking
