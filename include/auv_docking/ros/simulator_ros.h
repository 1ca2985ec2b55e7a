#pragma once
// simulator_node: owns the UnderwaterSimulator, publishes /clock, odometry and TF of both vehicles,
// applies /auv/thrust_cmd, /ds/disturbance and /ocean_current, and monitors the run (ground-truth
// docking, solve times, safety counters) into the result JSON + CSV (docs/scenarios.md#metrics).
//
// Pacing (~real_time_factor):
//   > 0  the simulated clock runs at that multiple of wall time, in chunks of ~clock_step; odometry
//        is published every control period and a command is applied from the next chunk on. A
//        period whose command (SolverDiagnostics stamped with that period's odometry) has not
//        arrived by the next period counts as a missed deadline.
//   = 0  lockstep: after publishing the odometry of period k the simulator waits (up to
//        ~lockstep_timeout of wall time) for the MPC's answer for that stamp — its thrust command
//        and its SolverDiagnostics — and for the disturbance wrench and current of that stamp
//        (unless ~wait_for_disturbance is false), then advances one
//        period. The solve's wall time is recorded against the period.
//
// Command watchdog (auv_docking/sim/command_watchdog.h): before every chunk (every period in
// lockstep) the thrust applied is the newest valid command while its age — simulated time minus
// its stamp, the stamp of the odometry it answers (msg/ThrusterCommand.msg) — is at most
// ~command_timeout [s of simulated time, default 5 control periods]; otherwise, and in lockstep
// for a period whose wait ran out without a thrust command, zero on every thruster (throttled
// warning naming the age). Such periods are counted in the result's stale_command_periods. A
// command with a non-finite force (nan_commands) or stamped ahead of the simulated time
// (malformed_commands) is rejected and does not refresh the watchdog. The thrust applied is
// published on auv/applied_thrust every control period, and its mean over the period that ends
// at the odometry stamp on auv/thrust_feedback (the offset-free MPC's thrust feedback).
//
// Camera (~camera true, docs/camera.md#ros): the AUV camera's image of the DS's tags, rendered
// from the true states (sim/camera_renderer.h, ~camera_config, seeded by ~camera_seed) at the
// camera's rate, on auv/camera/image_raw + camera_info (image_transport), before the odometry of
// the same stamp. In lockstep each period with a frame also waits for its ds/tag_detections (the
// frame is re-sent while waiting), so the chain sees every frame whatever the detector's speed.
// With the camera and acoustic_fix.enabled of ~camera_config it also publishes the acoustic fixes
// of the DS on ds/acoustic_fix (geometry_msgs/PoseWithCovarianceStamped, world frame, stamped at
// the measurement, sent latency later), which mpc_node's search uses (docs/camera.md#acoustic-fix).
// The result JSON then gains a `camera` block: frames, the detections and
// detection times of ds/tag_detections, the estimate on ds/odom_estimate against the truth at
// its stamp, and the stale periods of ds/localization (sim/metrics_json.h localizationJson).
#include <geometry_msgs/Vector3Stamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <ros/ros.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <image_transport/image_transport.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <deque>
#include <memory>
#include <utility>
#include <string>

#include "auv_docking/LocalizationStatus.h"
#include "auv_docking/SolverDiagnostics.h"
#include "auv_docking/TagDetectionArray.h"
#include "auv_docking/ThrusterCommand.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/ros/node_params.h"
#include "auv_docking/ros/run_recorder.h"
#include "auv_docking/mpc/scenario.h"
#include "auv_docking/sim/command_watchdog.h"
#include "auv_docking/sim/camera_localization.h"
#include "auv_docking/sim/camera_renderer.h"
#include "auv_docking/sim/simulator.h"

namespace auv_docking {

class SimulatorNode {
 public:
  /** Reads the parameters and configs; throws ConfigError on a bad one. */
  SimulatorNode(ros::NodeHandle nh, ros::NodeHandle pnh);
  /** Runs until the run ends (docked + settle time, timeout) or ROS shuts down; writes the result.
   *  Returns the process exit code. */
  int run();

 private:
  void thrustCallback(const ThrusterCommand::ConstPtr& msg);
  void disturbanceCallback(const geometry_msgs::WrenchStamped::ConstPtr& msg);
  void currentCallback(const geometry_msgs::Vector3Stamped::ConstPtr& msg);
  void diagnosticsCallback(const SolverDiagnostics::ConstPtr& msg);

  /** Publish /clock, both odometries, TF and the ground-truth docking status at the current time,
   *  and record the period (recorder sample). */
  void publishState(bool record);
  /** The camera (~camera): renderer, publisher, and the localization chain's topics. */
  void setUpCamera();
  /** Render and publish the frame of `stamp` if one is due. */
  /** Publish a delivered acoustic fix on ds/acoustic_fix, stamped at its measurement. */
  void publishAcousticFix(const DsFix& fix);
  void publishFrame(const ros::Time& stamp, const Vec12& x_auv, const Vec12& x_ds);
  void detectionsCallback(const TagDetectionArray::ConstPtr& msg);
  void estimateCallback(const nav_msgs::Odometry::ConstPtr& msg);
  void localizationCallback(const LocalizationStatus::ConstPtr& msg);
  void publishClock();
  /** Set the plant's thrust to the command watchdog's output for the present simulated time (the
   *  newest command, or zero when stale); warns (throttled) when it zeroes. */
  void applyCommand();
  /** End of a simulated control period: count it if the watchdog zeroed the thrust in it. */
  void endPeriod();
  /** Lockstep / start-up wait for the answers to the odometry of `stamp`. Re-publishes the
   *  odometry every ~republish_period (late subscribers). Returns false on timeout. */
  bool waitForAnswer(const ros::Time& stamp, double timeout_s);
  bool answered(const ros::Time& stamp) const;
  /** Ends the run when docked + settle time or timeout; sets end_reason_. */
  bool finished();
  void writeResult();
  ros::Time stampOf(long period_index) const;

  ros::NodeHandle nh_, pnh_;
  VehicleConfig vehicle_;
  ScenarioConfig scenario_;
  MpcSettings mpc_;
  std::unique_ptr<UnderwaterSimulator> sim_;
  std::unique_ptr<RunRecorder> recorder_;
  std::unique_ptr<CommandWatchdog> watchdog_;

  double period_ = 0.02;
  double real_time_factor_ = 1.0;
  double clock_step_ = 0.002;
  double lockstep_timeout_ = 2.0;
  /** ~command_timeout [s of simulated time]. */
  double command_timeout_ = 0.1;
  double startup_timeout_ = 60.0;
  double republish_period_ = 0.25;
  bool wait_for_disturbance_ = true;
  std::string result_file_;
  std::string world_frame_ = "world";
  std::string auv_frame_ = "auv/base_link";
  std::string ds_frame_ = "ds/base_link";

  ros::Publisher clock_pub_, auv_odom_pub_, ds_odom_pub_, status_pub_, applied_pub_,
      feedback_pub_, physical_pub_;
  ros::Subscriber thrust_sub_, disturbance_sub_, current_sub_, diag_sub_;
  // Camera (~camera).
  std::unique_ptr<CameraRenderer> camera_;
  // The acoustic fixes of the DS (ds/acoustic_fix), with the camera.
  std::unique_ptr<AcousticFixSource> acoustic_;
  AcousticFixSettings acoustic_settings_;
  ros::Publisher acoustic_pub_;
  double camera_rate_ = 0.0;
  long next_frame_ = 0;
  std::string camera_optical_frame_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraPublisher camera_pub_;
  ros::Subscriber detections_sub_, estimate_sub_, localization_sub_;
  LocalizationMetrics loc_;
  // The newest frame (re-sent while lockstep waits for its detections) and its detections' stamp.
  sensor_msgs::Image frame_msg_;
  sensor_msgs::CameraInfo frame_info_msg_;
  ros::Time frame_stamp_, last_detections_stamp_;
  bool have_frame_ = false;
  double last_detection_t_ = 0.0;
  double error_sq_pos_ = 0.0, error_sq_att_ = 0.0;
  bool acquired_ = false, stale_run_ = false;
  int stale_run_periods_ = 0;
  double last_status_t_ = -1.0;
  std::deque<std::pair<double, Vec12>> ds_truth_;
  // Image to command (LocalizationMetrics::image_to_command_ms): the wall time each frame was
  // first published (by stamp), the stamps of frames with a pose waiting for the estimator, and
  // (command stamp, frame stamp) pairs of fused poses waiting for the command of that stamp.
  std::deque<std::pair<double, ros::WallTime>> frame_wall_;
  std::deque<double> detected_unfused_;
  std::deque<std::pair<double, double>> fused_awaiting_command_;
  int last_status_poses_ = 0;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;

  long period_index_ = 0;
  ros::Time last_odom_stamp_;
  /** Wall time of the first publication of the odometry of the last few periods [s since the
   *  epoch], by stamp (answer timing; a late answer is matched to its own period). */
  std::deque<std::pair<ros::Time, double>> odom_wall_;
  /** Thrust feedback of the last published stamp: the mean thrust applied over the control
   *  period that ended there, and the simulator's thrust impulse at that stamp. */
  ThrusterCommand feedback_msg_;
  Vec8 feedback_impulse_ = Vec8::Zero();
  bool have_feedback_ = false;
  /** Thrust command in effect (the watchdog's output at the last chunk) [N]. */
  Vec8 command_ = Vec8::Zero();
  /** Receipt counters of the current wait. */
  int thrust_msgs_since_odom_ = 0;
  ros::Time last_diag_stamp_{0, 0};
  bool have_diag_ = false;
  ros::Time last_disturbance_stamp_{0, 0};
  bool have_disturbance_ = false;
  ros::Time last_current_stamp_{0, 0};
  bool have_current_ = false;
  std::string end_reason_;
  ros::WallTime wall_start_;
  WallThrottle command_error_{1.0}, stale_warning_{1.0}, lockstep_warning_{5.0},
      disturbance_error_{1.0}, current_error_{1.0};
  /** Real time: a lag of the simulator behind wall-clock pacing above this [s] slips the clock
   *  (~clock_slip_threshold, default 5 ms) rather than being caught up. */
  double clock_slip_threshold_ = 0.005;
};

}  // namespace auv_docking
