// ds_estimator_node (docs/camera.md#ros): see auv_docking/ros/camera_ros.h.
#include <ros/ros.h>

#include "auv_docking/common/config_error.h"
#include "auv_docking/ros/camera_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "ds_estimator");
  ros::NodeHandle nh, pnh("~");
  try {
    auv_docking::DsEstimatorNode node(nh, pnh);
    ros::spin();
  } catch (const auv_docking::ConfigError& e) {
    ROS_FATAL("ds_estimator: configuration error: %s", e.what());
    return 1;
  } catch (const std::exception& e) {
    ROS_FATAL("ds_estimator: %s", e.what());
    return 1;
  }
  return 0;
}
