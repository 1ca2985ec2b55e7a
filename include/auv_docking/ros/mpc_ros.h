#pragma once
// mpc_node: a thin wrapper of MpcController (docs/ocp.md#pipeline). It pairs the AUV and DS
// odometries of one stamp, runs one MPC step per control period (dt of the settings), and publishes
// the thrust command (a ThrusterCommand stamped with the odometry it used), the predicted AUV and
// DP paths, the FOV pyramids, the docking status and the solver diagnostics. Non-finite odometry is
// rejected (throttled error naming the topic); odometry older than ~odom_timeout makes it command
// zero thrust (and warn). With offset_free on and ~thrust_feedback true (the default), τ̂ pairs each
// AUV odometry interval with the mean thrust applied over it (auv/thrust_feedback, stamped with
// the odometry that ends the interval). Once feedback has arrived, a step waits for the feedback
// of its stamp (it is published just before the odometry, but on another connection) for up to
// ~thrust_feedback_wait of wall time [s, default 0.002]; without it τ̂ falls back to the previous
// command for that interval (throttled warning; SolverDiagnostics.thrust_feedback_used).
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <deque>
#include <memory>
#include <string>
#include <utility>

#include "auv_docking/LocalizationStatus.h"
#include "auv_docking/SolverDiagnostics.h"
#include "auv_docking/ThrusterCommand.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/mpc/mpc_controller.h"
#include "auv_docking/mpc/mpc_settings.h"
#include "auv_docking/ros/node_params.h"
#include "auv_docking/sim/camera_localization.h"

namespace auv_docking {

class MpcNode {
 public:
  /** Reads ~mpc_config, ~vehicle_config, ~scenario_file, ~predict, ~ds_fov, ~auv_fov, ~soft,
   *  ~odom_timeout, ~fov_depth, ~thrust_feedback, ~thrust_feedback_wait; throws ConfigError on a
   *  bad one. */
  MpcNode(ros::NodeHandle nh, ros::NodeHandle pnh);

 private:
  struct Odom {
    Vec12 x = Vec12::Zero();
    ros::Time stamp;
    ros::WallTime received;  ///< when the callback stored it (the period's budget starts here)
    bool valid = false;
  };

  void auvCallback(const nav_msgs::Odometry::ConstPtr& msg);
  void dsCallback(const nav_msgs::Odometry::ConstPtr& msg);
  void feedbackCallback(const ThrusterCommand::ConstPtr& msg);
  /** ~localization camera: the DS estimator's status of each AUV odometry stamp. */
  void localizationCallback(const LocalizationStatus::ConstPtr& msg);
  /** ~localization camera: the acoustic fixes of the DS (ds/acoustic_fix) for the search. */
  void acousticFixCallback(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg);
  /** Serve the feedback queue; wait up to ~thrust_feedback_wait for the feedback of `stamp`. */
  void waitForFeedback(const ros::Time& stamp);
  /** Mean thrust fed back over (from, to]; false when the feedback of `to` is missing. */
  bool feedbackOver(const ros::Time& from, const ros::Time& to, Vec8* mean) const;
  /** Store a finite odometry; reject (throttled error naming the topic) a non-finite one. */
  bool store(const nav_msgs::Odometry& msg, const ros::Subscriber& sub, Odom* odom);
  /** Step when both odometries of one stamp are in and a control period has passed. */
  void tryStep();
  /** One control period; `hold`: the DS estimate is stale, the stabilising law holds station. */
  void step(const ros::Time& stamp, bool hold = false);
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

  ros::Subscriber auv_sub_, ds_sub_, feedback_sub_;
  bool thrust_feedback_ = true;
  double thrust_feedback_wait_ = 0.002;
  ros::CallbackQueue feedback_queue_;
  WallThrottle feedback_warning_{5.0}, feedback_error_{1.0};
  /** The last few thrust feedbacks, oldest first (stamp, mean thrust of its period). */
  std::deque<std::pair<ros::Time, Vec8>> feedback_;
  /** AUV odometry stamp of the last solve (the start of the next τ̂ interval). */
  ros::Time last_auv_stamp_;
  ros::Publisher wrench_pub_;
  ros::Publisher thrust_pub_, diag_pub_, auv_path_pub_, dp_path_pub_, ds_path_pub_, fov_pub_,
      status_pub_;
  ros::Timer watchdog_timer_;

  Odom auv_, ds_;
  // ~localization camera: ds/odom is the estimator's, and each period waits for its status.
  bool camera_localization_ = false;
  ros::Subscriber localization_sub_;
  bool have_status_ = false;
  bool status_stale_ = true;
  ros::Time status_stamp_;
  // The search for the tags while stale (~camera_config's search section).
  std::unique_ptr<AcquisitionSearch> search_;
  bool status_has_position_ = false;
  Vec3 status_position_ = Vec3::Zero();
  double status_age_ = 0.0;
  ros::Subscriber acoustic_sub_;
  bool have_acoustic_fix_ = false;
  DsFix acoustic_fix_;
  bool solved_once_ = false;
  /** The last command came from the controller's stabilising law (mpc/docking_status). */
  bool degraded_ = false;
  bool holding_ = false;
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
