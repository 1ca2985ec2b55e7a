#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/ros/disturbance_ros.h"

#include <geometry_msgs/Vector3Stamped.h>
#include <geometry_msgs/WrenchStamped.h>

#include "auv_docking/ros/conversions.h"
#include "auv_docking/ros/node_params.h"
#include "auv_docking/mpc/scenario.h"

namespace auv_docking {

DisturbanceNode::DisturbanceNode(ros::NodeHandle nh, ros::NodeHandle pnh) {
  const ScenarioConfig scenario = loadScenario(requiredStringParam(pnh, "scenario_file"));
  profile_ = std::make_unique<DisturbanceProfile>(scenario.disturbance);
  world_frame_ = stringParam(pnh, "world_frame", "world");
  wrench_pub_ = nh.advertise<geometry_msgs::WrenchStamped>("ds/disturbance", 10);
  current_pub_ = nh.advertise<geometry_msgs::Vector3Stamped>("ocean_current", 10);
  odom_sub_ = nh.subscribe("ds/odom", 10, &DisturbanceNode::odomCallback, this,
                           ros::TransportHints().tcpNoDelay());
  ROS_INFO("disturbance: profile '%s' (scenario %s)", toString(scenario.disturbance.type),
           scenario.name.c_str());
}

void DisturbanceNode::odomCallback(const nav_msgs::Odometry::ConstPtr& msg) {
  Vec12 x_ds;
  std::string why;
  if (!odometryToState(*msg, &x_ds, &why)) {
    ROS_ERROR_STREAM_THROTTLE(1.0, odom_sub_.getTopic() << ": " << why
                                                        << "; disturbance not updated");
    return;
  }
  const double t = msg->header.stamp.toSec();
  // The profile is advanced monotonically; a repeated stamp re-sends the last values.
  if (!started_ || t > last_t_) {
    profile_->update(t, x_ds);
    last_t_ = t;
    started_ = true;
  }
  const Vec6 w = profile_->wrench();
  const Vec3 c = profile_->current();
  geometry_msgs::WrenchStamped wm;
  wm.header.stamp = msg->header.stamp;
  wm.header.frame_id = world_frame_;
  wm.wrench.force.x = w(0);
  wm.wrench.force.y = w(1);
  wm.wrench.force.z = w(2);
  wm.wrench.torque.x = w(3);
  wm.wrench.torque.y = w(4);
  wm.wrench.torque.z = w(5);
  geometry_msgs::Vector3Stamped cm;
  cm.header = wm.header;
  cm.vector.x = c(0);
  cm.vector.y = c(1);
  cm.vector.z = c(2);
  // The lockstep simulator advances once both of this stamp are in.
  current_pub_.publish(cm);
  wrench_pub_.publish(wm);
}

}  // namespace auv_docking
