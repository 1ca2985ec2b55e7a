#include "auv_docking/ros/mpc_ros.h"

#include <nav_msgs/Path.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "auv_docking/DockingStatus.h"
#include "auv_docking/FovPyramids.h"
#include "auv_docking/common/config_error.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/model/fov.h"
#include "auv_docking/mpc/ipopt_clock.h"
#include "auv_docking/ros/conversions.h"
#include "auv_docking/ros/node_params.h"
#include "auv_docking/ros/run_recorder.h"
#include "auv_docking/sim/camera_localization.h"

namespace auv_docking {

MpcNode::MpcNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh) {
  settings_ = loadMpcSettingsFromParams(pnh_);
  vehicle_ = loadVehicleConfigFromParams(pnh_);
  odom_timeout_ = doubleParam(pnh_, "odom_timeout", 0.25, 1e-3, 60.0);
  pair_tolerance_ = doubleParam(pnh_, "pair_tolerance", 0.25 * settings_.dt, 0.0, 10.0);
  fov_depth_ = doubleParam(pnh_, "fov_depth", 2.0, 0.01, 100.0);
  thrust_feedback_ = optionalBoolParam(pnh_, "thrust_feedback").value_or(true);
  thrust_feedback_wait_ = doubleParam(pnh_, "thrust_feedback_wait", 0.002, 0.0, 0.1);
  world_frame_ = stringParam(pnh_, "world_frame", "world");
  auv_body_frame_ = stringParam(pnh_, "auv_frame", "auv/base_link");
  {
    const std::string localization = stringParam(pnh_, "localization", "truth");
    camera_localization_ =
        localizationModeFromName(localization, pnh_.resolveName("localization")) ==
        LocalizationMode::kCamera;
    // On the camera's estimate the corridor's throat is approach_corridor.camera_throat_radius.
    if (camera_localization_) settings_ = withCameraEstimate(settings_);
  }
  // The DS is the same vehicle with no thrusters (docs/model.md).
  // Ipopt's timing clock is opt-in (ipopt_clock.h): this node runs the configured one.
  setIpoptClock(ipoptClockFromName(settings_.ipopt_clock));
  const std::int64_t clock_calls_before = ipoptClockCalls();
  controller_ = std::make_unique<MpcController>(settings_, vehicle_, vehicle_);
  {
    // Set the solver up before the first period (the default static start of
    // docs/scenarios.md#start-states as the sample states): the first real solve then has no
    // one-time analysis in it.
    Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
    x_ds(2) = -2.0;
    x_auv.head<3>() = Vec3(3.5, 0.4, -2.3);
    x_auv(5) = M_PI;
    const double ms = controller_->prepare(x_auv, x_ds);
    ROS_INFO("mpc: solver set up (one solve on sample states, %.1f ms)", ms);
  }
  // The set-up solve above ran Ipopt: if none of its timing calls reached the interposed clock,
  // Ipopt runs on its own (e.g. libipopt was linked first).
  if (settings_.ipopt_clock == "wall" && ipoptClockCalls() == clock_calls_before) {
    ROS_WARN("mpc: solver.ipopt_clock is wall, but libipopt made no call to the interposed "
             "clock during the set-up solve (is libipopt linked before libauv_docking_mpc?): "
             "Ipopt keeps its getrusage timing");
  }

  thrust_pub_ = nh_.advertise<ThrusterCommand>("auv/thrust_cmd", 10);
  diag_pub_ = nh_.advertise<SolverDiagnostics>("mpc/diagnostics", 10);
  wrench_pub_ = nh_.advertise<geometry_msgs::WrenchStamped>("mpc/wrench_estimate", 10);
  auv_path_pub_ = nh_.advertise<nav_msgs::Path>("mpc/predicted_auv_path", 2);
  dp_path_pub_ = nh_.advertise<nav_msgs::Path>("mpc/predicted_dp_path", 2);
  ds_path_pub_ = nh_.advertise<nav_msgs::Path>("mpc/predicted_ds_path", 2);
  fov_pub_ = nh_.advertise<FovPyramids>("mpc/fov_pyramids", 2);
  status_pub_ = nh_.advertise<DockingStatus>("mpc/docking_status", 10);
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  auv_sub_ = nh_.subscribe("auv/odom", 1, &MpcNode::auvCallback, this, hints);
  ds_sub_ = nh_.subscribe("ds/odom", 1, &MpcNode::dsCallback, this, hints);
  if (camera_localization_) {
    const std::string camera_config = requiredStringParam(pnh_, "camera_config");
    search_ = std::make_unique<AcquisitionSearch>(loadLocalizationConfig(camera_config).search,
                                                  vehicle_.docking.dockedPoseInDs());
    localization_sub_ =
        nh_.subscribe("ds/localization", 1, &MpcNode::localizationCallback, this, hints);
    acoustic_sub_ = nh_.subscribe("ds/acoustic_fix", 2, &MpcNode::acousticFixCallback, this, hints);
  }
  if (thrust_feedback_ && settings_.offset_free.enabled) {
    // On a queue of its own, served in step() (waitForFeedback): the feedback of a period is
    // read right before its solve, whatever order the topics' messages arrive in.
    ros::SubscribeOptions ops = ros::SubscribeOptions::create<ThrusterCommand>(
        "auv/thrust_feedback", 10, [this](const ThrusterCommand::ConstPtr& m) { feedbackCallback(m); },
        ros::VoidPtr(), &feedback_queue_);
    ops.transport_hints = hints;
    feedback_sub_ = nh_.subscribe(ops);
  }
  watchdog_timer_ = nh_.createTimer(ros::Duration(settings_.dt), &MpcNode::watchdog, this);
  ROS_INFO("mpc: ph %d, ch %d, dt %.3f s, %s goal, DS FOV %s, AUV FOV %s, %s constraints",
           settings_.horizon, settings_.control_horizon, settings_.dt,
           settings_.predict ? "dynamic (predicted)" : "fixed", settings_.ds_fov ? "on" : "off",
           settings_.auv_fov ? "on" : "off", settings_.soft ? "soft" : "hard");
}

bool MpcNode::store(const nav_msgs::Odometry& msg, const ros::Subscriber& sub, Odom* odom) {
  Vec12 x;
  std::string why;
  if (!odometryToState(msg, &x, &why)) {
    ROS_ERROR_STREAM_THROTTLE(1.0, sub.getTopic() << ": rejected odometry (" << why << ")");
    return false;
  }
  // Stamped ahead of the clock by more than a late clock message explains: kept, it would hold
  // back every later period behind it (one step per period), and the watchdog would take it for
  // fresh. (Before the first /clock message, with use_sim_time, the clock reads 0: no check.)
  const ros::Time now = ros::Time::now();
  const double ahead = now.isZero() ? 0.0 : (msg.header.stamp - now).toSec();
  if (ahead > odom_timeout_) {
    ROS_ERROR_STREAM_THROTTLE(1.0, sub.getTopic() << ": rejected odometry stamped " << ahead
                                                  << " s ahead of the clock (header.stamp "
                                                  << msg.header.stamp.toSec() << " s)");
    return false;
  }
  odom->x = x;
  odom->stamp = msg.header.stamp;
  odom->received = ros::WallTime::now();
  odom->valid = true;
  return true;
}

void MpcNode::auvCallback(const nav_msgs::Odometry::ConstPtr& msg) {
  if (store(*msg, auv_sub_, &auv_)) tryStep();
}

void MpcNode::dsCallback(const nav_msgs::Odometry::ConstPtr& msg) {
  if (store(*msg, ds_sub_, &ds_)) tryStep();
}

void MpcNode::localizationCallback(const LocalizationStatus::ConstPtr& msg) {
  have_status_ = true;
  status_stale_ = msg->stale;
  status_stamp_ = msg->header.stamp;
  status_has_position_ = msg->has_position;
  status_position_ = Vec3(msg->position.x, msg->position.y, msg->position.z);
  status_age_ = msg->age;
  tryStep();
}

void MpcNode::acousticFixCallback(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg) {
  const auto& p = msg->pose.pose.position;
  const auto& q = msg->pose.pose.orientation;
  DsFix fix;
  fix.stamp = msg->header.stamp.toSec();
  fix.position = Vec3(p.x, p.y, p.z);
  const double qn = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (!fix.position.allFinite() || !std::isfinite(fix.stamp) ||
      !(std::abs(qn - 1.0) <= kQuaternionNormTolerance)) {
    ROS_ERROR_STREAM_THROTTLE(1.0, acoustic_sub_.getTopic()
                                       << ": rejected a fix with position (" << p.x << ", " << p.y
                                       << ", " << p.z << ") and pose.orientation of norm " << qn
                                       << " (must be finite, and the norm 1)");
    return;
  }
  // The heading of the unit quaternion.
  const double w = q.w / qn, x = q.x / qn, y = q.y / qn, z = q.z / qn;
  fix.yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  const ros::Time now = ros::Time::now();
  const double ahead = now.isZero() ? 0.0 : fix.stamp - now.toSec();
  if (ahead > odom_timeout_) {
    // Kept, it would hide every later fix (only newer ones replace it).
    ROS_ERROR_STREAM_THROTTLE(1.0, acoustic_sub_.getTopic() << ": rejected a fix stamped " << ahead
                                                            << " s ahead of the clock");
    return;
  }
  if (have_acoustic_fix_ && fix.stamp <= acoustic_fix_.stamp) return;
  acoustic_fix_ = fix;
  have_acoustic_fix_ = true;
}

void MpcNode::feedbackCallback(const ThrusterCommand::ConstPtr& msg) {
  Vec8 f;
  for (int i = 0; i < 8; ++i) f(i) = msg->forces[i];
  if (!f.allFinite()) {
    if (feedback_error_.due()) {
      ROS_ERROR("%s: rejected a non-finite thrust feedback (t = %.3f s)",
                feedback_sub_.getTopic().c_str(), msg->header.stamp.toSec());
    }
    return;
  }
  if (!feedback_.empty() && msg->header.stamp == feedback_.back().first) {
    feedback_.back().second = f;  // re-sent with its odometry
    return;
  }
  // A stamp before the newest: the simulated clock was restarted.
  if (!feedback_.empty() && msg->header.stamp < feedback_.back().first) feedback_.clear();
  feedback_.emplace_back(msg->header.stamp, f);
  while (feedback_.size() > 16) feedback_.pop_front();
}

void MpcNode::waitForFeedback(const ros::Time& stamp) {
  feedback_queue_.callAvailable();  // whatever has arrived
  // Published just before the odometry it goes with: wait for it briefly, once the topic is known
  // to be live (a feedback has arrived before).
  if (feedback_.empty() || thrust_feedback_wait_ <= 0.0) return;
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(thrust_feedback_wait_);
  while (feedback_.back().first < stamp) {
    const double left = (deadline - ros::WallTime::now()).toSec();
    if (left <= 0.0) return;
    feedback_queue_.callAvailable(ros::WallDuration(std::min(left, 0.0005)));
  }
}

bool MpcNode::feedbackOver(const ros::Time& from, const ros::Time& to, Vec8* mean) const {
  // Each feedback is the mean over the control period that ends at its stamp: the interval's
  // mean is the mean of those in (from, to], which must include the one of `to`.
  Vec8 sum = Vec8::Zero();
  int n = 0;
  bool has_end = false;
  for (const auto& fb : feedback_) {
    if (fb.first <= from || fb.first > to) continue;
    sum += fb.second;
    ++n;
    has_end = has_end || fb.first == to;
  }
  if (!has_end) return false;
  *mean = sum / n;
  return true;
}

void MpcNode::tryStep() {
  bool hold = false;
  ros::Time stamp;
  if (camera_localization_) {
    // The estimator answers each AUV odometry with its status (after the estimate, if fresh):
    // wait for the status of this stamp; a stale one, or no estimate of this stamp, holds station.
    if (!auv_.valid || !have_status_ || status_stamp_ != auv_.stamp) return;
    hold = status_stale_ || !ds_.valid ||
           std::abs((auv_.stamp - ds_.stamp).toSec()) > pair_tolerance_;
    stamp = auv_.stamp;
  } else {
    if (!auv_.valid || !ds_.valid) return;
    if (std::abs((auv_.stamp - ds_.stamp).toSec()) > pair_tolerance_) return;  // wait for the pair
    stamp = std::max(auv_.stamp, ds_.stamp);
  }
  // Odometry older than the last solved period means the clock went back (a restarted
  // simulator or bag): the controller starts over from it instead of waiting for the old time to
  // come back. (Odometry stamped ahead of the clock never gets here: store().)
  if (solved_once_ && stamp < last_solve_stamp_) {
    ROS_WARN("mpc: odometry at t = %.3f s is older than the last solved period (t = %.3f s): the "
             "clock went back; the controller starts over",
             stamp.toSec(), last_solve_stamp_.toSec());
    controller_->reset();
    solved_once_ = false;
  }
  if (solved_once_ && stamp == last_solve_stamp_) {
    // The lockstep simulator re-sent this period's odometry (it missed the answer): re-send it.
    thrust_pub_.publish(last_thrust_msg_);
    diag_pub_.publish(last_diag_msg_);
    return;
  }
  // One step per control period.
  if (solved_once_ && (stamp - last_solve_stamp_).toSec() < 0.5 * settings_.dt) return;
  const double age = (ros::Time::now() - stamp).toSec();
  if (age > odom_timeout_) {
    ROS_WARN_THROTTLE(1.0, "mpc: odometry is %.3f s old (timeout %.3f s); commanding zero thrust",
                      age, odom_timeout_);
    publishZero(stamp, "stale_odometry");
    return;
  }
  step(stamp, hold);
}

void MpcNode::step(const ros::Time& stamp, bool hold) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  const double wall_start = ros::WallTime::now().toSec();
  if (!have_start_) {
    have_start_ = true;
    start_stamp_ = stamp;
  }
  Vec8 thrust_since_last;
  bool feedback_used = false;
  if (thrust_feedback_ && settings_.offset_free.enabled && solved_once_) {
    waitForFeedback(auv_.stamp);
    feedback_used = feedbackOver(last_auv_stamp_, auv_.stamp, &thrust_since_last);
    if (!feedback_used && feedback_warning_.due()) {
      ROS_WARN("mpc: no %s for t = %.3f s; the offset-free estimate assumes the previous command "
               "acted over the interval", feedback_sub_.getTopic().c_str(), auv_.stamp.toSec());
    }
  }
  // Delay compensation: the odometry is stamp-old now, and the command acts from now on
  // (plus delay_compensation.extra_latency, added by the controller).
  MpcInput in;
  in.stamp = stamp.toSec();
  in.apply_time = std::max(ros::Time::now().toSec(), in.stamp);
  in.x_auv = auv_.x;
  in.x_ds = ds_.x;
  in.has_thrust_feedback = feedback_used;
  in.thrust_since_last = thrust_since_last;
  if (search_) {
    // Stale: search for the tags (docs/camera.md#search); fresh: the next search starts over.
    if (hold) {
      // The newer of the camera's last pose and the acoustic fix decides.
      in.hold_reference = search_->reference(
          in.stamp, auv_.x, status_has_position_ ? &status_position_ : nullptr,
          std::isfinite(status_age_) ? status_stamp_.toSec() - status_age_
                                     : -std::numeric_limits<double>::infinity(),
          have_acoustic_fix_ ? &acoustic_fix_ : nullptr);
    } else {
      search_->stop();
    }
  }
  // The solve's budget counts from the AUV odometry's arrival: the wait for the estimator's
  // answer and for the thrust feedback comes out of it (MpcInput::budget_used_ms).
  in.budget_used_ms = std::max((ros::WallTime::now() - auv_.received).toSec() * 1e3, 0.0);
  const MpcResult result = hold ? controller_->hold(in) : controller_->step(in);
  degraded_ = result.degraded();
  holding_ = hold;
  last_auv_stamp_ = auv_.stamp;
  Vec8 f = result.command;
  bool sane = f.allFinite();
  if (!sane) {
    ROS_ERROR_THROTTLE(1.0, "mpc: controller returned a non-finite command; commanding zero");
    f.setZero();
  }
  f = f.cwiseMax(vehicle_.params.thrust_min).cwiseMin(vehicle_.params.thrust_max);
  last_thrust_msg_ = thrustToMsg(f, stamp);
  thrust_pub_.publish(last_thrust_msg_);
  const double latency_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const double wall_end = ros::WallTime::now().toSec();

  SolverDiagnostics d;
  d.header.stamp = stamp;
  d.header.frame_id = world_frame_;
  d.status = toString(result.status);
  d.solve_ms = result.solve_ms;
  d.latency_ms = latency_ms;
  d.wall_start = wall_start;
  d.wall_end = wall_end;
  d.iterations = result.iterations;
  d.cost = result.cost;
  d.period = settings_.dt;
  d.deadline_missed = latency_ms > 1e3 * settings_.dt;
  d.used_fallback = result.used_fallback || !sane;
  d.max_fov_violation = result.max_fov_violation;
  d.predictor = settings_.predict ? toString(settings_.predictor.type) : "fixed";
  for (int i = 0; i < 6; ++i) d.wrench_estimate[i] = result.wrench_estimate(i);
  d.thrust_feedback_used = feedback_used;
  d.command_source = toString(result.command_source);
  d.fallback_chain = result.fallback_chain;
  d.compensated_delay = result.compensated_delay;
  d.plan_bound_violations = result.plan_bound_violations;
  last_diag_msg_ = d;
  {
    geometry_msgs::WrenchStamped w;
    w.header.stamp = stamp;
    w.header.frame_id = auv_body_frame_;
    w.wrench.force.x = result.wrench_estimate(0);
    w.wrench.force.y = result.wrench_estimate(1);
    w.wrench.force.z = result.wrench_estimate(2);
    w.wrench.torque.x = result.wrench_estimate(3);
    w.wrench.torque.y = result.wrench_estimate(4);
    w.wrench.torque.z = result.wrench_estimate(5);
    wrench_pub_.publish(w);
  }
  diag_pub_.publish(d);
  solved_once_ = true;
  last_solve_stamp_ = stamp;
  zero_commanded_ = false;
  if (d.deadline_missed) {
    ROS_WARN_THROTTLE(5.0, "mpc: solve + publish took %.1f ms, over the %.0f ms control period",
                      latency_ms, 1e3 * settings_.dt);
  }
  publishVisuals(stamp, result);
}

void MpcNode::publishZero(const ros::Time& stamp, const std::string& status) {
  thrust_pub_.publish(thrustToMsg(Vec8::Zero(), stamp));
  SolverDiagnostics d;
  d.header.stamp = stamp;
  d.header.frame_id = world_frame_;
  d.status = status;
  d.cost = std::numeric_limits<double>::quiet_NaN();
  d.period = settings_.dt;
  d.used_fallback = true;
  d.command_source = "zero";
  d.predictor = settings_.predict ? toString(settings_.predictor.type) : "fixed";
  diag_pub_.publish(d);
  zero_commanded_ = true;
}

void MpcNode::watchdog(const ros::TimerEvent&) {
  if (!auv_.valid && !ds_.valid && !have_status_) return;  // nothing received yet: nothing to command
  const ros::Time now = ros::Time::now();
  const double auv_age = auv_.valid ? (now - auv_.stamp).toSec() : HUGE_VAL;
  // With the camera the estimator's status stands for the DS: a stale estimate holds station
  // (step), a silent estimator stops the thrusters here.
  const double ds_age = camera_localization_ ? (have_status_ ? (now - status_stamp_).toSec() : HUGE_VAL)
                                             : (ds_.valid ? (now - ds_.stamp).toSec() : HUGE_VAL);
  if (auv_age <= odom_timeout_ && ds_age <= odom_timeout_) return;
  const bool auv_stale = auv_age > odom_timeout_;
  ROS_WARN_THROTTLE(1.0, "mpc: no valid odometry on %s for over %.3f s; commanding zero thrust",
                    (auv_stale ? auv_sub_ : camera_localization_ ? localization_sub_ : ds_sub_)
                        .getTopic().c_str(),
                    odom_timeout_);
  // Stamped with the last odometry (not now), so a lockstep simulator never takes it for an answer.
  publishZero(auv_stale ? (auv_.valid ? auv_.stamp : ros::Time(0))
                        : (camera_localization_ ? status_stamp_ : ds_.stamp),
              "stale_odometry");
}

void MpcNode::publishVisuals(const ros::Time& stamp, const MpcResult& result) {
  const double dt = settings_.dt;
  if (auv_path_pub_.getNumSubscribers() > 0 && result.predicted_auv.cols() > 0) {
    auv_path_pub_.publish(statesToPath(result.predicted_auv, stamp, dt, 0, world_frame_));
  }
  if (dp_path_pub_.getNumSubscribers() > 0 && result.reference.cols() > 0) {
    dp_path_pub_.publish(statesToPath(result.reference, stamp, dt, 1, world_frame_));
  }
  if (ds_path_pub_.getNumSubscribers() > 0 && result.predicted_ds.cols() > 0) {
    ds_path_pub_.publish(statesToPath(result.predicted_ds, stamp, dt, 1, world_frame_));
  }
  if (fov_pub_.getNumSubscribers() > 0) {
    FovPyramids m;
    m.header.stamp = stamp;
    m.header.frame_id = world_frame_;
    m.auv = pyramidToMsg(fovPyramid(poseOf(auv_.x), vehicle_.camera), fov_depth_, "auv", "ds",
                         ds_.x.head<3>());
    m.ds = pyramidToMsg(fovPyramid(poseOf(ds_.x), vehicle_.camera), fov_depth_, "ds", "auv",
                        auv_.x.head<3>());
    m.auv_fov_enabled = settings_.auv_fov;
    m.ds_fov_enabled = settings_.ds_fov;
    fov_pub_.publish(m);
  }
  const DockingMetrics dm = dockingMetrics(auv_.x, ds_.x, vehicle_.docking);
  const double t = (stamp - start_stamp_).toSec();
  if (dm.docked && !docked_once_) {
    docked_once_ = true;
    docking_time_ = t;
  }
  DockingStatus s;
  s.header.stamp = stamp;
  s.header.frame_id = world_frame_;
  s.docked = dm.docked;
  s.docked_once = docked_once_;
  s.docking_time = docking_time_;
  s.connector_error.x = dm.connector_error(0);
  s.connector_error.y = dm.connector_error(1);
  s.connector_error.z = dm.connector_error(2);
  s.connector_distance = dm.connector_distance;
  s.attitude_error = dm.attitude_error;
  s.relative_speed = dm.relative_speed;
  s.time = t;
  s.controller_mode = holding_ ? "hold" : degraded_ ? "degraded" : "mpc";
  status_pub_.publish(s);
}

}  // namespace auv_docking
