#pragma once
// disturbance_node: the scenario's DS disturbance profile (docs/scenarios.md). On every DS odometry
// it updates the DisturbanceProfile and publishes the world wrench on ds/disturbance and the
// current on ocean_current, stamped with the odometry's stamp (the lockstep simulator waits for
// that stamp).
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <memory>
#include <string>

#include "auv_docking/model/disturbance.h"

namespace auv_docking {

class DisturbanceNode {
 public:
  /** Reads ~scenario_file (its `disturbance` map); throws ConfigError on a bad value. */
  DisturbanceNode(ros::NodeHandle nh, ros::NodeHandle pnh);

 private:
  void odomCallback(const nav_msgs::Odometry::ConstPtr& msg);

  std::unique_ptr<DisturbanceProfile> profile_;
  std::string world_frame_;
  ros::Publisher wrench_pub_, current_pub_;
  ros::Subscriber odom_sub_;
  double last_t_ = 0.0;
  bool started_ = false;
};

}  // namespace auv_docking
