// mpc_node: the docking NMPC in the loop (see auv_docking/ros/mpc_ros.h).
#include <ros/ros.h>

#include <exception>

#include "auv_docking/config/config_error.h"
#include "auv_docking/ros/mpc_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "mpc");
  try {
    auv_docking::MpcNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  } catch (const auv_docking::ConfigError& e) {
    ROS_FATAL("mpc: configuration error: %s", e.what());
    return 1;
  } catch (const std::exception& e) {
    ROS_FATAL("mpc: %s", e.what());
    return 1;
  }
  return 0;
}
