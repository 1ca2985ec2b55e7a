#pragma once
// mpc_node: a thin wrapper of MpcController (SPEC §6 pipeline). It pairs the AUV and DS odometries
// of one stamp, runs one MPC step per control period (dt of the settings), and publishes the thrust
// command (a ThrusterCommand stamped with the odometry it used), the predicted AUV and DP paths,
// the FOV pyramids, the docking status and the solver diagnostics. Non-finite odometry is rejected
// (throttled error naming the topic); odometry older than ~odom_timeout makes it command zero
// thrust (and warn).
#include <geometry_msgs/WrenchStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <memory>
#include <string>

#include "auv_docking/SolverDiagnostics.h"
#include "auv_docking/ThrusterCommand.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/mpc/mpc_controller.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {

class MpcNode {
 public:
  /** Reads ~mpc_config, ~vehicle_config, ~scenario_file, ~predict, ~ds_fov, ~auv_fov, ~soft,
   *  ~odom_timeout, ~fov_depth; throws ConfigError on a bad one. */
  MpcNode(ros::NodeHandle nh, ros::NodeHandle pnh);

 private:
  struct Odom {
    Vec12 x = Vec12::Zero();
    ros::Time stamp;
    bool valid = false;
  };

  void auvCallback(const nav_msgs::Odometry::ConstPtr& msg);
  void dsCallback(const nav_msgs::Odometry::ConstPtr& msg);
  /** Store a finite odometry; reject (throttled error naming the topic) a non-finite one. */
  bool store(const nav_msgs::Odometry& msg, const ros::Subscriber& sub, Odom* odom);
  /** Step when both odometries of one stamp are in and a control period has passed. */
  void tryStep();
  void step(const ros::Time& stamp);
  /** Zero thrust when an odometry is older than the timeout. */
  void watchdog(const ros::TimerEvent&);
  void publishZero(const ros::Time& stamp, const std::string& status);
  void publishVisuals(const ros::Time& stamp, const MpcResult& result);

  ros::NodeHandle nh_, pnh_;
  MpcSettings settings_;
  VehicleConfig vehicle_;
  std::unique_ptr<MpcController> controller_;
  double odom_timeout_ = 0.25;
  double pair_tolerance_ = 0.01;
  double fov_depth_ = 2.0;
  std::string world_frame_ = "world";
  /** Frame of the published τ̂ (the AUV body frame of simulator_node's TF). */
  std::string auv_body_frame_ = "auv/base_link";

  ros::Subscriber auv_sub_, ds_sub_;
  ros::Publisher wrench_pub_;
  ros::Publisher thrust_pub_, diag_pub_, auv_path_pub_, dp_path_pub_, ds_path_pub_, fov_pub_,
      status_pub_;
  ros::Timer watchdog_timer_;

  Odom auv_, ds_;
  bool solved_once_ = false;
  ros::Time last_solve_stamp_;
  ThrusterCommand last_thrust_msg_;
  SolverDiagnostics last_diag_msg_;
  bool zero_commanded_ = false;
  bool have_start_ = false;
  ros::Time start_stamp_;
  bool docked_once_ = false;
  double docking_time_ = -1.0;
};

}  // namespace auv_docking
