#include "auv_docking/loaders/scenario_loader.h"
#include "auv_docking/ros/simulator_ros.h"

#include <geometry_msgs/PoseWithCovarianceStamped.h>

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/callback_queue.h>
#include <rosgraph_msgs/Clock.h>

#include <algorithm>
#include <cmath>

#include "auv_docking/DockingStatus.h"
#include "auv_docking/common/config_error.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/ros/camera_ros.h"
#include "auv_docking/ros/conversions.h"
#include "auv_docking/ros/node_params.h"
#include "auv_docking/sim/cpu_steal.h"
#include "auv_docking/sim/metrics_json.h"
#include "auv_docking/sim/vehicle_frames.h"
#include "auv_docking/sim/wall_pacer.h"

namespace auv_docking {

namespace {

geometry_msgs::TransformStamped transformMsg(const Pose& pose, const ros::Time& stamp,
                                             const std::string& parent, const std::string& child) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform = poseToTransform(pose);
  return t;
}

bool allFinite(const geometry_msgs::Vector3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/** Frame prefix of a base_link frame: "auv/base_link" -> "auv/". */
std::string prefixOf(const std::string& base_link) {
  const size_t slash = base_link.find_last_of('/');
  return slash == std::string::npos ? std::string() : base_link.substr(0, slash + 1);
}

}  // namespace

SimulatorNode::SimulatorNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh) {
  vehicle_ = loadVehicleConfigFromParams(pnh_);
  scenario_ = loadScenario(requiredStringParam(pnh_, "scenario_file"));
  mpc_ = loadMpcSettingsFromParams(pnh_);
  period_ = mpc_.dt;
  real_time_factor_ = doubleParam(pnh_, "real_time_factor", 1.0, 0.0, 1000.0);
  clock_step_ = doubleParam(pnh_, "clock_step", 0.002, 1e-4, 1.0);
  clock_slip_threshold_ = doubleParam(pnh_, "clock_slip_threshold", 0.005, 1e-4, 10.0);
  lockstep_timeout_ = doubleParam(pnh_, "lockstep_timeout", 2.0, 0.01, 600.0);
  // Simulated time; at least one control period (a command is a period old when the next one is
  // due). Default: 5 control periods.
  command_timeout_ = doubleParam(pnh_, "command_timeout", 5.0 * period_, period_, 3600.0);
  startup_timeout_ = doubleParam(pnh_, "startup_timeout", 60.0, 0.1, 3600.0);
  scenario_.run.timeout = doubleParam(pnh_, "timeout", scenario_.run.timeout, 0.1, 3600.0);
  scenario_.run.settle_time =
      doubleParam(pnh_, "settle_time", scenario_.run.settle_time, 0.0, 600.0);
  wait_for_disturbance_ = optionalBoolParam(pnh_, "wait_for_disturbance").value_or(true);
  result_file_ = stringParam(pnh_, "result_file", "");
  world_frame_ = stringParam(pnh_, "world_frame", "world");
  auv_frame_ = stringParam(pnh_, "auv_frame", "auv/base_link");
  ds_frame_ = stringParam(pnh_, "ds_frame", "ds/base_link");

  SimSettings sim_settings;
  sim_settings.step = doubleParam(pnh_, "sim_step", sim_settings.step, 1e-5, 0.1);
  sim_settings.physical_docking = scenario_.physical_docking;
  // The scenario's plant mismatch acts on the simulated vehicles only; the MPC node loads the
  // same vehicle config and keeps the nominal model.
  sim_settings.plant_mismatch = scenario_.plant;
  sim_ = std::make_unique<UnderwaterSimulator>(sim_settings, vehicle_, vehicle_, scenario_.x_auv0,
                                               scenario_.x_ds0);
  recorder_ = std::make_unique<RunRecorder>(vehicle_, vehicle_, scenario_.name, mpc_.predict,
                                            scenario_.run.settle_time);
  recorder_->setPlantMismatch(scenario_.plant);
  watchdog_ = std::make_unique<CommandWatchdog>(command_timeout_);
  recorder_->setTiming(period_, 1e3 * period_ / (real_time_factor_ > 0.0 ? real_time_factor_ : 1.0));

  clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  auv_odom_pub_ = nh_.advertise<nav_msgs::Odometry>("auv/odom", 10);
  ds_odom_pub_ = nh_.advertise<nav_msgs::Odometry>("ds/odom", 10);
  status_pub_ = nh_.advertise<DockingStatus>("sim/docking_status", 10);
  if (scenario_.physical_docking) physical_pub_ = nh_.advertise<PhysicalDocking>("sim/physical_docking", 10);
  applied_pub_ = nh_.advertise<ThrusterCommand>("auv/applied_thrust", 10);
  feedback_pub_ = nh_.advertise<ThrusterCommand>("auv/thrust_feedback", 10);
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  thrust_sub_ = nh_.subscribe("auv/thrust_cmd", 10, &SimulatorNode::thrustCallback, this, hints);
  disturbance_sub_ =
      nh_.subscribe("ds/disturbance", 10, &SimulatorNode::disturbanceCallback, this, hints);
  current_sub_ = nh_.subscribe("ocean_current", 10, &SimulatorNode::currentCallback, this, hints);
  diag_sub_ = nh_.subscribe("mpc/diagnostics", 50, &SimulatorNode::diagnosticsCallback, this, hints);

  // Camera and connector frames are fixed in the body frames (docs/model.md#docked-pose,
  // docs/model.md#co-visibility).
  const std::string auv_prefix = prefixOf(auv_frame_), ds_prefix = prefixOf(ds_frame_);
  const Pose camera_in_body(vehicle_.camera.position_in_body, Vec3::Zero());
  static_tf_.sendTransform(std::vector<geometry_msgs::TransformStamped>{
      transformMsg(camera_in_body, ros::Time(0), auv_frame_, auv_prefix + "camera_link"),
      transformMsg(vehicle_.docking.auv_connector_in_auv, ros::Time(0), auv_frame_,
                   auv_prefix + "connector"),
      transformMsg(camera_in_body, ros::Time(0), ds_frame_, ds_prefix + "camera_link"),
      transformMsg(vehicle_.docking.ds_connector_in_ds, ros::Time(0), ds_frame_,
                   ds_prefix + "connector")});
  if (optionalBoolParam(pnh_, "camera").value_or(false)) setUpCamera();
}

void SimulatorNode::setUpCamera() {
  const LocalizationConfig loc = loadLocalizationConfig(requiredStringParam(pnh_, "camera_config"));
  const auto seed = static_cast<unsigned>(doubleParam(pnh_, "camera_seed", 1.0, 0.0, 4294967295.0));
  const PinholeCamera pinhole = pinholeFromFov(vehicle_.camera, loc.camera.width, loc.camera.height);
  try {
    camera_ = std::make_unique<CameraRenderer>(pinhole, loc.camera.rendering, loc.tags, seed);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("camera_config: ") + e.what());
  }
  camera_rate_ = loc.camera.rate;
  // The acoustic fixes of the DS for the search (docs/camera.md#acoustic-fix), from the true
  // DS state, on a noise stream of their own.
  acoustic_settings_ = loc.acoustic_fix;
  if (loc.acoustic_fix.enabled) {
    acoustic_ = std::make_unique<AcousticFixSource>(loc.acoustic_fix, seed);
    acoustic_pub_ = nh_.advertise<geometry_msgs::PoseWithCovarianceStamped>("ds/acoustic_fix", 2);
  }
  // The image's frame is the camera's optical frame (x right, y down, z along the optical axis),
  // fixed to the package's camera frame (x along the optical axis).
  const std::string auv_prefix = prefixOf(auv_frame_);
  camera_optical_frame_ = auv_prefix + "camera_optical";
  static_tf_.sendTransform(transformMsg(Pose(Vec3::Zero(), eulerFromRotation(opticalToCamera())),
                                        ros::Time(0), auv_prefix + "camera_link",
                                        camera_optical_frame_));
  it_ = std::make_unique<image_transport::ImageTransport>(nh_);
  camera_pub_ = it_->advertiseCamera("auv/camera/image_raw", 2);
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  detections_sub_ = nh_.subscribe("ds/tag_detections", 50, &SimulatorNode::detectionsCallback, this, hints);
  estimate_sub_ = nh_.subscribe("ds/odom_estimate", 50, &SimulatorNode::estimateCallback, this, hints);
  localization_sub_ = nh_.subscribe("ds/localization", 50, &SimulatorNode::localizationCallback, this, hints);
  ROS_INFO("simulator: camera %d x %d at %.1f Hz on %s", pinhole.width, pinhole.height, camera_rate_,
           camera_pub_.getTopic().c_str());
}

void SimulatorNode::publishAcousticFix(const DsFix& fix) {
  geometry_msgs::PoseWithCovarianceStamped msg;
  msg.header.stamp = ros::Time(fix.stamp);
  msg.header.frame_id = world_frame_;
  msg.pose.pose.position.x = fix.position.x();
  msg.pose.pose.position.y = fix.position.y();
  msg.pose.pose.position.z = fix.position.z();
  msg.pose.pose.orientation.z = std::sin(0.5 * fix.yaw);
  msg.pose.pose.orientation.w = std::cos(0.5 * fix.yaw);
  // Position and heading as configured; roll and pitch are not measured.
  const double sp2 = acoustic_settings_.position_sigma * acoustic_settings_.position_sigma;
  for (int i = 0; i < 3; ++i) msg.pose.covariance[i * 6 + i] = sp2;
  msg.pose.covariance[21] = msg.pose.covariance[28] = 1e6;
  msg.pose.covariance[35] = acoustic_settings_.yaw_sigma * acoustic_settings_.yaw_sigma;
  acoustic_pub_.publish(msg);
  ++loc_.acoustic_fixes;
}

void SimulatorNode::publishFrame(const ros::Time& stamp, const Vec12& x_auv, const Vec12& x_ds) {
  const double t = stamp.toSec();
  // Frames at k / rate, exposed at the first odometry instant at or after it (as in-process).
  const double period = 1.0 / camera_rate_;
  if (t < static_cast<double>(next_frame_) * period - 1e-9) return;
  next_frame_ = static_cast<long>(std::floor(t / period + 1e-9)) + 1;
  const Pose camera = auvFrames(x_auv, vehicle_.docking, vehicle_.camera).camera;
  const RenderedImage image = camera_->render(camera, poseOf(x_ds));
  ++loc_.frames;
  frame_msg_ = greyToImageMsg(image.image, stamp, camera_optical_frame_);
  frame_info_msg_ = cameraInfoMsg(camera_->camera(), stamp, camera_optical_frame_);
  frame_stamp_ = stamp;
  have_frame_ = true;
  frame_wall_.emplace_back(t, ros::WallTime::now());
  while (frame_wall_.size() > 100) frame_wall_.pop_front();
  camera_pub_.publish(frame_msg_, frame_info_msg_);
}

void SimulatorNode::detectionsCallback(const TagDetectionArray::ConstPtr& msg) {
  if (msg->header.stamp == last_detections_stamp_ && !loc_.detection_ms.empty()) return;
  last_detections_stamp_ = msg->header.stamp;
  loc_.detection_ms.push_back(msg->detection_ms);
  if (!msg->pose_valid) return;
  const double t = msg->header.stamp.toSec();
  detected_unfused_.push_back(t);
  while (detected_unfused_.size() > 100) detected_unfused_.pop_front();
  ++loc_.frames_detected;
  loc_.longest_dropout =
      std::max(loc_.longest_dropout, t - (loc_.frames_detected > 1 ? last_detection_t_ : 0.0));
  last_detection_t_ = std::max(last_detection_t_, t);
}

void SimulatorNode::estimateCallback(const nav_msgs::Odometry::ConstPtr& msg) {
  Vec12 x;
  std::string why;
  if (!odometryToState(*msg, &x, &why) || recorder_->docked()) return;
  const double t = msg->header.stamp.toSec();
  for (const auto& truth : ds_truth_) {
    if (std::abs(truth.first - t) > 1e-6) continue;
    const double e_pos = (x.head<3>() - truth.second.head<3>()).norm();
    const double e_att = rotationAngleBetween(poseOf(x).R(), poseOf(truth.second).R());
    error_sq_pos_ += e_pos * e_pos;
    error_sq_att_ += e_att * e_att;
    ++loc_.error_samples;
    loc_.position_error_at_docking = e_pos;
    loc_.attitude_error_at_docking = e_att;
    loc_.position_error_rms = std::sqrt(error_sq_pos_ / loc_.error_samples);
    loc_.attitude_error_rms = std::sqrt(error_sq_att_ / loc_.error_samples);
    return;
  }
}

void SimulatorNode::localizationCallback(const LocalizationStatus::ConstPtr& msg) {
  const double t = msg->header.stamp.toSec();
  if (t <= last_status_t_) return;  // re-sent with a re-sent odometry
  last_status_t_ = t;
  loc_.observations_accepted = msg->accepted;
  loc_.observations_rejected = msg->rejected;
  loc_.reinitialisations = msg->reinitialisations;
  loc_.poses_with_alternative = msg->poses_with_alternative;
  loc_.alternative_poses = msg->alternative_poses;
  // The poses the estimator took in since its last status are the oldest detected frames; a
  // fresh status means the command of its stamp flies on them (a stale one: a hold).
  for (int k = last_status_poses_; k < msg->accepted + msg->rejected && !detected_unfused_.empty(); ++k) {
    if (!msg->stale) fused_awaiting_command_.emplace_back(t, detected_unfused_.front());
    detected_unfused_.pop_front();
  }
  last_status_poses_ = msg->accepted + msg->rejected;
  if (!msg->stale) {
    if (!acquired_) loc_.acquisition_time = t;
    acquired_ = true;
    stale_run_ = false;
    stale_run_periods_ = 0;
    return;
  }
  ++loc_.hold_control_periods;
  if (!acquired_) return;  // still acquiring
  if (!stale_run_) ++loc_.stale_periods;
  stale_run_ = true;
  ++stale_run_periods_;
  loc_.longest_stale = std::max(loc_.longest_stale, stale_run_periods_ * period_);
}

ros::Time SimulatorNode::stampOf(long k) const { return ros::Time(static_cast<double>(k) * period_); }

void SimulatorNode::thrustCallback(const ThrusterCommand::ConstPtr& msg) {
  // Any command is the controller's answer for lockstep, even one that is then rejected.
  ++thrust_msgs_since_odom_;
  Vec8 f;
  std::string why;
  if (!msgToThrust(*msg, &f, &why)) {
    recorder_->addNanCommand();
    if (command_error_.due()) {
      ROS_ERROR_STREAM(thrust_sub_.getTopic() << ": " << why << "; command ignored");
    }
    return;
  }
  if (!watchdog_->accept(f, msg->header.stamp.toSec(), sim_->time(), &why)) {
    recorder_->addMalformedCommand();
    if (command_error_.due()) {
      ROS_ERROR_STREAM(thrust_sub_.getTopic() << ": command " << why << "; ignored");
    }
    return;
  }
  recorder_->addCommand(f);
  const double stamp = msg->header.stamp.toSec();
  while (!fused_awaiting_command_.empty() && fused_awaiting_command_.front().first <= stamp + 1e-9) {
    const auto fused = fused_awaiting_command_.front();
    fused_awaiting_command_.pop_front();
    if (std::abs(fused.first - stamp) > 1e-9) continue;  // that period's command never came
    for (const auto& frame : frame_wall_) {
      if (std::abs(frame.first - fused.second) > 1e-9) continue;
      loc_.image_to_command_ms.push_back(1e3 * (ros::WallTime::now() - frame.second).toSec());
      break;
    }
  }
}

void SimulatorNode::applyCommand() {
  const double now = sim_->time();
  const CommandWatchdog::Output out = watchdog_->update(now);
  if (out.state == CommandWatchdog::State::kNoCommand && stale_warning_.due()) {
    ROS_WARN("simulator: no valid thrust command on %s yet at t = %.3f s; zero thrust on every "
             "thruster", thrust_sub_.getTopic().c_str(), now);
  } else if (out.state == CommandWatchdog::State::kTooOld && stale_warning_.due()) {
    ROS_WARN("simulator: the newest thrust command on %s is %.3f s old (stamp %.3f s, t = %.3f s), "
             "over ~command_timeout %.3f s; zero thrust on every thruster",
             thrust_sub_.getTopic().c_str(), out.age, watchdog_->newestStamp(), now,
             command_timeout_);
  }  // kExpired: run() warns of the missed lockstep answer.
  command_ = out.thrust;
  sim_->setThrustCommand(out.thrust);  // saturated to the bounds by the simulator
}

void SimulatorNode::endPeriod() {
  if (watchdog_->endPeriod()) recorder_->addStaleCommandPeriod();
}

void SimulatorNode::disturbanceCallback(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
  if (!allFinite(msg->wrench.force) || !allFinite(msg->wrench.torque)) {
    if (disturbance_error_.due()) {
      ROS_ERROR_STREAM(disturbance_sub_.getTopic() << ": non-finite wrench; disturbance ignored");
    }
    return;
  }
  if (!msg->header.frame_id.empty() && msg->header.frame_id != world_frame_) {
    if (disturbance_error_.due()) {
      ROS_ERROR_STREAM(disturbance_sub_.getTopic() << ": wrench in frame '" << msg->header.frame_id
                                                   << "', expected '" << world_frame_
                                                   << "'; ignored");
    }
    return;
  }
  Vec6 w;
  w << msg->wrench.force.x, msg->wrench.force.y, msg->wrench.force.z, msg->wrench.torque.x,
      msg->wrench.torque.y, msg->wrench.torque.z;
  sim_->setDsDisturbance(w);
  last_disturbance_stamp_ = msg->header.stamp;
  have_disturbance_ = true;
}

void SimulatorNode::currentCallback(const geometry_msgs::Vector3Stamped::ConstPtr& msg) {
  if (!allFinite(msg->vector)) {
    if (current_error_.due()) {
      ROS_ERROR_STREAM(current_sub_.getTopic() << ": non-finite current; ignored");
    }
    return;
  }
  sim_->setCurrent(Vec3(msg->vector.x, msg->vector.y, msg->vector.z));
  last_current_stamp_ = msg->header.stamp;
  have_current_ = true;
}

void SimulatorNode::diagnosticsCallback(const SolverDiagnostics::ConstPtr& msg) {
  // One record per control period: a re-sent answer (after a re-published odometry) and the
  // watchdog's zero-thrust reports are not solves of a new period.
  if (have_diag_ && msg->header.stamp <= last_diag_stamp_) return;
  if (msg->header.stamp > last_odom_stamp_) return;  // not an answer to this simulator's odometry
  have_diag_ = true;
  last_diag_stamp_ = msg->header.stamp;
  if (msg->status == "stale_odometry" || msg->status == "invalid_odometry") return;
  Vec6 tau_hat;
  for (int i = 0; i < 6; ++i) tau_hat(i) = msg->wrench_estimate[i];
  if (tau_hat.allFinite()) recorder_->setWrenchEstimate(tau_hat);
  // Lockstep: the solve's wall time (odometry pairing to command) against the control period. In
  // real time, run() counts the periods whose answer came too late instead.
  const bool missed = real_time_factor_ <= 0.0 && msg->latency_ms > 1e3 * period_;
  recorder_->addSolve(msg->solve_ms, missed, msg->status, msg->used_fallback,
                      msg->command_source == "stabilising" || msg->command_source == "recovery",
                      msg->command_source == "recovery");
  if (msg->thrust_feedback_used) recorder_->addThrustFeedbackSolve();
  if (msg->plan_bound_violations > 0) recorder_->addPlanBoundViolation();
  const auto sent = std::find_if(odom_wall_.begin(), odom_wall_.end(),
                                 [&](const std::pair<ros::Time, double>& p) {
                                   return p.first == msg->header.stamp;
                                 });
  // Period 0 is the start-up handshake (odometry re-sent until the controller is up): not timed.
  if (sent != odom_wall_.end() && msg->wall_end > 0.0 && msg->header.stamp > stampOf(0)) {
    const double now = ros::WallTime::now().toSec();
    const double odom_wall = sent->second;
    RunRecorder::AnswerTiming a;
    a.t = msg->header.stamp.toSec();
    a.answer_ms = 1e3 * (now - odom_wall);
    a.to_node_ms = 1e3 * (msg->wall_start - odom_wall);
    a.node_ms = msg->latency_ms;
    a.solve_ms = msg->solve_ms;
    a.from_node_ms = 1e3 * (now - msg->wall_end);
    recorder_->addAnswer(a);
  }
}

void SimulatorNode::publishClock() {
  rosgraph_msgs::Clock c;
  c.clock = ros::Time(sim_->time());
  clock_pub_.publish(c);
}

void SimulatorNode::publishState(bool record) {
  const ros::Time stamp = stampOf(period_index_);
  rosgraph_msgs::Clock c;
  c.clock = stamp;
  clock_pub_.publish(c);
  const Vec12 x_auv = sim_->auvState(), x_ds = sim_->dsState();
  if (odom_wall_.empty() || odom_wall_.back().first != stamp) {
    odom_wall_.emplace_back(stamp, ros::WallTime::now().toSec());
    if (odom_wall_.size() > 16) odom_wall_.pop_front();
  }
  last_odom_stamp_ = stamp;
  thrust_msgs_since_odom_ = 0;
  applied_pub_.publish(thrustToMsg(sim_->appliedThrust(), stamp));
  // Thrust feedback, before the odometry it goes with: the mean applied thrust since the last
  // stamp (a re-sent odometry re-sends the same feedback).
  if (!have_feedback_ || feedback_msg_.header.stamp != stamp) {
    const Vec8 impulse = sim_->thrustImpulse();
    const double gap = have_feedback_ ? (stamp - feedback_msg_.header.stamp).toSec() : 0.0;
    const Vec8 mean = gap > 0.0 ? Vec8((impulse - feedback_impulse_) / gap) : sim_->appliedThrust();
    feedback_msg_ = thrustToMsg(mean, stamp);
    feedback_impulse_ = impulse;
    have_feedback_ = true;
  }
  feedback_pub_.publish(feedback_msg_);
  ds_odom_pub_.publish(stateToOdometry(x_ds, stamp, world_frame_, ds_frame_));
  auv_odom_pub_.publish(stateToOdometry(x_auv, stamp, world_frame_, auv_frame_));
  tf_.sendTransform(std::vector<geometry_msgs::TransformStamped>{
      transformMsg(poseOf(x_auv), stamp, world_frame_, auv_frame_),
      transformMsg(poseOf(x_ds), stamp, world_frame_, ds_frame_)});
  // The camera's frame after the odometry: rendering is the simulation's own work (a real
  // camera is a device of its own), and rendered first it would delay every subscriber's
  // odometry of the period by the rendering time.
  if (record && camera_) {
    publishFrame(stamp, x_auv, x_ds);
    if (acoustic_ && acoustic_->sample(stamp.toSec(), x_ds)) publishAcousticFix(*acoustic_->newest());
    ds_truth_.emplace_back(stamp.toSec(), x_ds);
    while (ds_truth_.size() > 200) ds_truth_.pop_front();
  }
  if (!record) return;
  recorder_->addSteal(stamp.toSec(), cpuStealSeconds());
  if (scenario_.physical_docking) {
    recorder_->setContactReport(sim_->contactReport());
    physical_pub_.publish(physicalDockingToMsg(vehicle_, vehicle_, x_auv, x_ds, sim_->contactReport(),
                                               sim_->contactPoints(), stamp, world_frame_));
  }
  const RunSample& s = recorder_->addSample(stamp.toSec(), x_auv, x_ds, command_, sim_->appliedThrust());
  DockingStatus st;
  st.header.stamp = stamp;
  st.header.frame_id = world_frame_;
  st.docked = s.docking.docked;
  st.docked_once = recorder_->docked();
  st.docking_time = recorder_->dockingTime();
  st.connector_error.x = s.docking.connector_error(0);
  st.connector_error.y = s.docking.connector_error(1);
  st.connector_error.z = s.docking.connector_error(2);
  st.connector_distance = s.docking.connector_distance;
  st.attitude_error = s.docking.attitude_error;
  st.relative_speed = s.docking.relative_speed;
  st.time = stamp.toSec();
  status_pub_.publish(st);
}

bool SimulatorNode::answered(const ros::Time& stamp) const {
  const bool mpc = have_diag_ && last_diag_stamp_ == stamp && thrust_msgs_since_odom_ > 0;
  const bool dist = !wait_for_disturbance_ ||
                    (have_disturbance_ && last_disturbance_stamp_ == stamp && have_current_ &&
                     last_current_stamp_ == stamp);
  // With the camera, lockstep also waits for the detector's answer to the newest frame, so the
  // images are processed at the camera's rate of simulated time however slow the detector is.
  const bool frame = !have_frame_ || last_detections_stamp_ == frame_stamp_;
  return mpc && dist && frame;
}

bool SimulatorNode::waitForAnswer(const ros::Time& stamp, double timeout_s) {
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  const ros::WallTime start = ros::WallTime::now();
  ros::WallTime last_publish = start;
  while (ros::ok()) {
    queue->callAvailable(ros::WallDuration(0.0005));
    if (answered(stamp)) return true;
    const ros::WallTime now = ros::WallTime::now();
    if ((now - start).toSec() > timeout_s) return false;
    if ((now - last_publish).toSec() > republish_period_) {
      // A subscriber that connected late missed it; the MPC answers a repeated stamp again.
      const int received = thrust_msgs_since_odom_;
      publishState(false);
      if (have_frame_ && last_detections_stamp_ != frame_stamp_) {
        camera_pub_.publish(frame_msg_, frame_info_msg_);
      }
      thrust_msgs_since_odom_ = received;
      last_publish = now;
    }
  }
  return false;
}

bool SimulatorNode::finished() {
  const double t = stampOf(period_index_).toSec();
  // With physical docking a run is complete once latched and settled: a probe that bounced off
  // may come back and latch before the timeout.
  if (recorder_->settled() && (!scenario_.physical_docking || sim_->contactReport().latched)) {
    end_reason_ = "settled";
    return true;
  }
  if (t >= scenario_.run.timeout - 1e-9) {
    end_reason_ = "timeout";
    return true;
  }
  return false;
}

void SimulatorNode::writeResult() {
  const double wall = (ros::WallTime::now() - wall_start_).toSec();
  if (recorder_->docked()) {
    ROS_INFO("simulator: %s run ended (%s): docked at %.2f s, %zu solves, median %.2f ms, "
             "deadline misses %d",
             scenario_.name.c_str(), end_reason_.c_str(), recorder_->dockingTime(),
             recorder_->solveTimes().size(), quantile(recorder_->solveTimes(), 0.5),
             recorder_->deadlineMisses());
  } else {
    ROS_WARN("simulator: %s run ended (%s) without docking", scenario_.name.c_str(),
             end_reason_.c_str());
  }
  if (recorder_->staleCommandPeriods() > 0) {
    ROS_WARN("simulator: zero thrust for a stale or missing command in %d control periods "
             "(~command_timeout %.3f s)", recorder_->staleCommandPeriods(), command_timeout_);
  }
  if (camera_) {
    LocalizationMetrics m = loc_;
    const double end = stampOf(period_index_).toSec();
    m.longest_dropout =
        std::max(m.longest_dropout, end - (m.frames_detected > 0 ? last_detection_t_ : 0.0));
    if (!recorder_->docked()) {
      m.position_error_at_docking = m.attitude_error_at_docking = std::numeric_limits<double>::quiet_NaN();
    }
    m.acoustic_search_periods = -1;  // the search runs in mpc_node: not counted here
    recorder_->setBlock("localization", "camera");
    recorder_->setBlock("camera", localizationJson(m));
  }
  if (result_file_.empty()) return;
  std::string error;
  if (!recorder_->write(result_file_, end_reason_, real_time_factor_, wall, &error)) {
    ROS_ERROR("simulator: %s", error.c_str());
  } else {
    ROS_INFO("simulator: result written to %s (+ %s)", result_file_.c_str(),
             RunRecorder::csvPathFor(result_file_).c_str());
  }
}

int SimulatorNode::run() {
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  const bool lockstep = real_time_factor_ <= 0.0;
  ROS_INFO("simulator: scenario %s, control period %.3f s, %s, timeout %.1f s, settle %.1f s",
           scenario_.name.c_str(), period_,
           lockstep ? "lockstep" : ("real-time factor " + std::to_string(real_time_factor_)).c_str(),
           scenario_.run.timeout, scenario_.run.settle_time);
  wall_start_ = ros::WallTime::now();

  // Period 0: wait for the controller (and the disturbance node) to come up and answer.
  period_index_ = 0;
  publishState(true);
  if (!waitForAnswer(stampOf(0), startup_timeout_)) {
    if (!ros::ok()) return 0;
    ROS_ERROR("simulator: no answer (thrust command + %s/mpc/diagnostics%s) for the first "
              "odometry within %.0f s; is mpc_node running?",
              nh_.getNamespace() == "/" ? "" : nh_.getNamespace().c_str(),
              wait_for_disturbance_ ? " + ds/disturbance" : "", startup_timeout_);
    end_reason_ = "no_controller";
    writeResult();
    return 1;
  }
  wall_start_ = ros::WallTime::now();
  // The steal of the run, not of the start-up wait.
  recorder_->restartSteal();
  recorder_->addSteal(0.0, cpuStealSeconds());

  const int chunks = std::max(1, static_cast<int>(std::lround(period_ / clock_step_)));
  const double chunk = period_ / chunks;
  // Wall-clock pacing with clock slips instead of catching up after a stall of this process or
  // the VM (auv_docking/sim/wall_pacer.h); slips go to the result (clock_slips, clock_slip_s).
  WallPacer pacer(wall_start_.toSec(), clock_slip_threshold_);
  std::size_t slips_recorded = 0;
  auto recordSlips = [&]() {
    for (; slips_recorded < pacer.slips().size(); ++slips_recorded) {
      recorder_->addClockSlip(sim_->time(), pacer.slips()[slips_recorded].lag);
    }
  };
  const double max_sleep = 0.001;
  while (ros::ok()) {
    const ros::Time stamp = stampOf(period_index_);
    if (lockstep) {
      if (period_index_ > 0 && !waitForAnswer(stamp, lockstep_timeout_)) {
        if (!ros::ok()) break;
        const bool no_command = thrust_msgs_since_odom_ == 0;
        if (lockstep_warning_.due()) {
          ROS_WARN("simulator: no MPC answer for t = %.3f s within %.1f s (lockstep); advancing "
                   "with %s", stamp.toSec(), lockstep_timeout_,
                   no_command ? "zero thrust on every thruster" : "its thrust command");
        }
        recorder_->addMissedPeriod(stamp.toSec());
        if (no_command) watchdog_->expire();
      }
      applyCommand();
      sim_->advance(period_);
    } else {
      for (int c = 0; c < chunks && ros::ok(); ++c) {
        double target = pacer.beginChunk(chunk / real_time_factor_, ros::WallTime::now().toSec());
        recordSlips();
        while (ros::ok()) {
          const double asleep = ros::WallTime::now().toSec();
          const double left = target - asleep;
          if (left <= 0.0) break;
          const double request = std::min(left, max_sleep);
          queue->callAvailable(ros::WallDuration(request));
          target = pacer.wake(asleep, request, ros::WallTime::now().toSec());
          recordSlips();
        }
        queue->callAvailable();
        applyCommand();
        sim_->advance(chunk);
        if (c + 1 < chunks) publishClock();
      }
      // Real time: the answer for this period must have arrived before the next one starts.
      if (!(have_diag_ && last_diag_stamp_ >= stamp)) recorder_->addMissedPeriod(stamp.toSec());
    }
    endPeriod();
    ++period_index_;
    publishState(true);
    if (finished()) break;
  }
  if (end_reason_.empty()) end_reason_ = "interrupted";
  writeResult();
  return 0;
}

}  // namespace auv_docking
