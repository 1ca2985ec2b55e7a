<?xml version="1.0"?>
<package format="2">
  <name>auv_docking</name>
  <version>0.1.0</version>
  <description>
    Nonlinear MPC docking of a BlueROV2 Heavy (8 thrusters) into a moving docking station:
    a ROS-free Fossen model core, an Ipopt NMPC with analytic derivatives, an ODE underwater
    simulator, ROS nodes, an RViz plugin and docking scenarios.
  </description>
  <maintainer email="dev@auv-docking.invalid">auv_docking developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>image_transport</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>rviz</depend>
  <depend>pluginlib</depend>
  <depend>eigen</depend>
  <depend>ipopt</depend>
  <depend>libode-dev</depend>
  <depend>yaml-cpp</depend>
  <!-- tcmalloc, the allocator of the tools and nodes (CMakeLists.txt AUV_DOCKING_ALLOCATOR) -->
  <depend>google-perftools</depend>
  <build_depend>nlohmann-json-dev</build_depend>

  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>

  <export>
    <rviz plugin="${prefix}/plugin_description.xml"/>
  </export>

</package>
