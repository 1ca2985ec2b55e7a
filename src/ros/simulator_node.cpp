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
    // At real_time_factor 1 the simulator paces the clock: a stalled simulator falls behind and
    // then runs periods back to back to catch up, which the controller cannot meet. Below the
    // controller's priority (mpc_node: 20).
    auv_docking::setRealTimePriority(pnh, "simulator", 10);
    auv_docking::SimulatorNode node(nh, pnh);
    return node.run();
  } catch (const std::exception& e) {
    ROS_FATAL("simulator: %s", e.what());
    return 1;
  }
}
