// mpc_node: the docking NMPC in the loop (see auv_docking/ros/mpc_ros.h).
#include <ros/ros.h>

#include <exception>

#include "auv_docking/common/config_error.h"
#include "auv_docking/ros/node_params.h"
#include "auv_docking/ros/mpc_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "mpc");
  // The handles outlive the node object: destroying the last one shuts roscpp down, and a
  // ROS_FATAL after that would print nothing.
  ros::NodeHandle nh, pnh("~");
  try {
    auv_docking::lockMemoryForRealTime(pnh, "mpc");
    // The solver's thread is the one that must not be preempted (it sleeps between periods).
    auv_docking::setRealTimePriority(pnh, "mpc", 20);
    auv_docking::MpcNode node(nh, pnh);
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
