// simulator_node: the ODE underwater simulator in the loop (see auv_docking/ros/simulator_ros.h).
#include <ros/ros.h>

#include <exception>

#include "auv_docking/ros/node_params.h"
#include "auv_docking/ros/simulator_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "simulator");
  // The handles outlive the node object: destroying the last one shuts roscpp down, and a
  // ROS_FATAL after that would print nothing.
  ros::NodeHandle nh, pnh("~");
  try {
    auv_docking::lockMemoryForRealTime(pnh, "simulator");
    auv_docking::SimulatorNode node(nh, pnh);
    return node.run();
  } catch (const std::exception& e) {
    ROS_FATAL("simulator: %s", e.what());
    return 1;
  }
}
