// disturbance_node: the scenario's DS disturbance profile (see auv_docking/ros/disturbance_ros.h).
#include <ros/ros.h>

#include <exception>

#include "auv_docking/ros/node_params.h"
#include "auv_docking/ros/disturbance_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "disturbance");
  // The handles outlive the node object: destroying the last one shuts roscpp down, and a
  // ROS_FATAL after that would print nothing.
  ros::NodeHandle nh, pnh("~");
  try {
    auv_docking::lockMemoryForRealTime(pnh, "disturbance");
    auv_docking::DisturbanceNode node(nh, pnh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("disturbance: %s", e.what());
    return 1;
  }
  return 0;
}
