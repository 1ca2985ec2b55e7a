#include "auv_docking/ros/camera_ros.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/ros/conversions.h"
#include "auv_docking/ros/node_params.h"
#include "auv_docking/sim/camera_localization.h"
#include "auv_docking/sim/vehicle_frames.h"

namespace auv_docking {

sensor_msgs::Image greyToImageMsg(const cv::Mat& grey, const ros::Time& stamp,
                                  const std::string& frame) {
  sensor_msgs::Image m;
  m.header.stamp = stamp;
  m.header.frame_id = frame;
  m.height = static_cast<uint32_t>(grey.rows);
  m.width = static_cast<uint32_t>(grey.cols);
  m.encoding = "mono8";
  m.is_bigendian = 0;
  m.step = m.width;
  m.data.resize(static_cast<size_t>(m.step) * m.height);
  for (int r = 0; r < grey.rows; ++r) {
    const uint8_t* row = grey.ptr<uint8_t>(r);
    std::copy(row, row + grey.cols, m.data.begin() + static_cast<long>(r) * m.step);
  }
  return m;
}

bool imageMsgToGrey(const sensor_msgs::Image& msg, cv::Mat* grey, std::string* why) {
  if (msg.encoding != "mono8" && msg.encoding != "8UC1") {
    *why = "encoding '" + msg.encoding + "' (the detector takes mono8)";
    return false;
  }
  if (msg.width == 0 || msg.height == 0 || msg.step < msg.width ||
      msg.data.size() < static_cast<size_t>(msg.step) * msg.height) {
    *why = "size " + std::to_string(msg.width) + " x " + std::to_string(msg.height) + ", step " +
           std::to_string(msg.step) + " does not match its " + std::to_string(msg.data.size()) +
           " bytes";
    return false;
  }
  *grey = cv::Mat(static_cast<int>(msg.height), static_cast<int>(msg.width), CV_8UC1,
                  const_cast<uint8_t*>(msg.data.data()), msg.step);
  return true;
}

sensor_msgs::CameraInfo cameraInfoMsg(const PinholeCamera& camera, const ros::Time& stamp,
                                      const std::string& frame) {
  sensor_msgs::CameraInfo m;
  m.header.stamp = stamp;
  m.header.frame_id = frame;
  m.width = static_cast<uint32_t>(camera.width);
  m.height = static_cast<uint32_t>(camera.height);
  m.distortion_model = "plumb_bob";
  m.D.assign(5, 0.0);
  m.K = {camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0};
  m.R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  m.P = {camera.fx, 0.0, camera.cx, 0.0, 0.0, camera.fy, camera.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return m;
}

bool cameraFromInfo(const sensor_msgs::CameraInfo& info, PinholeCamera* camera, std::string* why) {
  const double fx = info.K[0], fy = info.K[4], cx = info.K[2], cy = info.K[5];
  if (info.width == 0 || info.height == 0) {
    *why = "size " + std::to_string(info.width) + " x " + std::to_string(info.height);
    return false;
  }
  if (!(std::isfinite(fx) && fx > 0.0 && std::isfinite(fy) && fy > 0.0 && std::isfinite(cx) &&
        std::isfinite(cy))) {
    *why = "K has fx " + std::to_string(fx) + ", fy " + std::to_string(fy) +
           " (must be finite and > 0) and cx " + std::to_string(cx) + ", cy " + std::to_string(cy);
    return false;
  }
  camera->width = static_cast<int>(info.width);
  camera->height = static_cast<int>(info.height);
  camera->fx = fx;
  camera->fy = fy;
  camera->cx = cx;
  camera->cy = cy;
  return true;
}

geometry_msgs::PoseWithCovarianceStamped measurementToMsg(const DsPoseMeasurement& m,
                                                          const ros::Time& stamp,
                                                          const std::string& frame) {
  geometry_msgs::PoseWithCovarianceStamped msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = frame;
  msg.pose.pose = poseToMsg(m.ds_in_camera);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) msg.pose.covariance[6 * r + c] = m.covariance(r, c);
  }
  return msg;
}

bool msgToMeasurement(const geometry_msgs::PoseWithCovarianceStamped& msg, DsPoseMeasurement* m,
                      std::string* why) {
  const geometry_msgs::Pose& p = msg.pose.pose;
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  const Vec3 pos(p.position.x, p.position.y, p.position.z);
  if (!pos.allFinite()) {
    *why = "pose.position (" + std::to_string(pos.x()) + ", " + std::to_string(pos.y()) + ", " +
           std::to_string(pos.z()) + ") is not finite";
    return false;
  }
  if (!q.coeffs().allFinite() || !(std::abs(q.norm() - 1.0) <= kQuaternionNormTolerance)) {
    *why = "pose.orientation (w " + std::to_string(q.w()) + ", x " + std::to_string(q.x()) + ", y " +
           std::to_string(q.y()) + ", z " + std::to_string(q.z()) + ") has norm " +
           std::to_string(q.norm()) + ", not 1";
    return false;
  }
  Mat6 cov;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) cov(r, c) = msg.pose.covariance[6 * r + c];
  }
  if (!cov.allFinite() || (cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + cov.cwiseAbs().maxCoeff())) {
    *why = "a covariance that is not finite and symmetric";
    return false;
  }
  if (Eigen::LLT<Mat6>(cov).info() != Eigen::Success) {
    *why = "a covariance that is not positive definite";
    return false;
  }
  m->valid = true;
  m->ds_in_camera = Pose(pos, eulerFromRotation(q.normalized().toRotationMatrix()));
  m->covariance = cov;
  m->range = pos.norm();
  m->has_alternative = false;
  return true;
}

std::string alternativePoseRejection(const TagDetectionArray& msg, int layout_tags,
                                     DsPoseMeasurement* alternative) {
  geometry_msgs::PoseWithCovarianceStamped alt;
  alt.header = msg.header;
  alt.pose.pose = msg.alternative_pose;
  for (int k = 0; k < 36; ++k) alt.pose.covariance[k] = msg.alternative_covariance[k];
  std::string why;
  if (!msgToMeasurement(alt, alternative, &why)) return "alternative_pose: " + why;
  if (!std::isfinite(msg.reprojection_rms) || !std::isfinite(msg.alternative_reprojection_rms)) {
    return "reprojection_rms " + std::to_string(msg.reprojection_rms) +
           ", alternative_reprojection_rms " + std::to_string(msg.alternative_reprojection_rms) +
           " (both must be finite)";
  }
  if (msg.pose_tags < 1 || msg.pose_tags > layout_tags) {
    return "pose_tags " + std::to_string(msg.pose_tags) + " (must be 1 to the layout's " +
           std::to_string(layout_tags) + " tags)";
  }
  return "";
}

// ---------------------------------------------------------------------------------------------

TagDetectorNode::TagDetectorNode(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), it_(nh) {
  config_ = loadLocalizationConfig(requiredStringParam(pnh_, "camera_config"));
  camera_frame_ = stringParam(pnh_, "camera_frame", "auv/camera_link");
  try {
    detector_ = std::make_unique<TagDetector>(config_.detector, config_.tags.family);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("camera_config: ") + e.what());
  }
  pose_pub_ = nh_.advertise<geometry_msgs::PoseWithCovarianceStamped>("ds/camera_pose", 10);
  detections_pub_ = nh_.advertise<TagDetectionArray>("ds/tag_detections", 10);
  annotated_pub_ = it_.advertise("auv/camera/detections_image", 1);
  image_sub_ = it_.subscribeCamera("auv/camera/image_raw", 2, &TagDetectorNode::imageCallback, this);
  ROS_INFO("tag_detector: %s, %zu tags in the layout, on %s", config_.tags.family.c_str(),
           config_.tags.tags.size(), image_sub_.getTopic().c_str());
}

void TagDetectorNode::imageCallback(const sensor_msgs::ImageConstPtr& image,
                                    const sensor_msgs::CameraInfoConstPtr& info) {
  cv::Mat grey;
  PinholeCamera camera;
  std::string why;
  if (!imageMsgToGrey(*image, &grey, &why)) {
    ROS_ERROR_THROTTLE(1.0, "tag_detector: %s: rejected an image (%s)",
                       image_sub_.getTopic().c_str(), why.c_str());
    return;
  }
  if (!cameraFromInfo(*info, &camera, &why)) {
    ROS_ERROR_THROTTLE(1.0, "tag_detector: %s: rejected the camera info (%s)",
                       image_sub_.getInfoTopic().c_str(), why.c_str());
    return;
  }
  const TagDetections found = detector_->detect(grey);
  detection_ms_.push_back(1e3 * found.detection_time);
  const DsPoseMeasurement pose =
      estimateDsPose(found.tags, config_.tags, camera, config_.detector.corner_sigma);
  detector_->setRangeHint(pose.valid ? pose.range : std::numeric_limits<double>::infinity());

  TagDetectionArray d;
  d.header = image->header;
  for (const TagDetection& t : found.tags) {
    d.ids.push_back(t.id);
    for (const auto& c : t.corners) {
      d.corners.push_back(c.x());
      d.corners.push_back(c.y());
    }
    d.decision_margins.push_back(t.decision_margin);
    d.hamming.push_back(t.hamming);
  }
  d.detection_ms = 1e3 * found.detection_time;
  d.pose_valid = pose.valid;
  d.reprojection_rms = pose.valid ? pose.reprojection_rms : std::numeric_limits<double>::quiet_NaN();
  d.range = pose.valid ? pose.range : std::numeric_limits<double>::quiet_NaN();
  d.pose_tags = pose.valid ? static_cast<int>(pose.ids.size()) : 0;
  d.has_alternative = pose.valid && pose.has_alternative;
  if (d.has_alternative) {
    d.alternative_pose = poseToMsg(pose.alternative_in_camera);
    for (int r = 0; r < 6; ++r) {
      for (int col = 0; col < 6; ++col) d.alternative_covariance[6 * r + col] = pose.alternative_covariance(r, col);
    }
    d.alternative_reprojection_rms = pose.alternative_reprojection_rms;
  }
  // The pose first: the detections of a stamp tell a lockstep simulator the frame is done.
  if (pose.valid) pose_pub_.publish(measurementToMsg(pose, image->header.stamp, camera_frame_));
  detections_pub_.publish(d);

  if (annotated_pub_.getNumSubscribers() > 0) {
    // The image with each tag's outline and id (RViz's Image display on this topic).
    cv::Mat colour;
    cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
    for (const TagDetection& t : found.tags) {
      for (int i = 0; i < 4; ++i) {
        const auto& a = t.corners[i];
        const auto& b = t.corners[(i + 1) % 4];
        cv::line(colour, cv::Point2d(a.x(), a.y()), cv::Point2d(b.x(), b.y()),
                 i == 0 ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 255, 0), 2);
      }
      cv::putText(colour, std::to_string(t.id), cv::Point2d(t.corners[0].x(), t.corners[0].y()),
                  cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 0), 2);
    }
    sensor_msgs::Image out;
    out.header = image->header;
    out.height = static_cast<uint32_t>(colour.rows);
    out.width = static_cast<uint32_t>(colour.cols);
    out.encoding = "bgr8";
    out.step = 3 * out.width;
    out.data.assign(colour.datastart, colour.dataend);
    annotated_pub_.publish(out);
  }
}

// ---------------------------------------------------------------------------------------------

DsEstimatorNode::DsEstimatorNode(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh),
      pnh_(pnh),
      auv_(loadVehicleConfigFromParams(pnh)),
      config_(loadLocalizationConfig(requiredStringParam(pnh, "camera_config"))),
      ekf_(config_.estimator),
      odometry_(config_.estimator.odometry_window, 5.0) {
  pose_delay_ = doubleParam(pnh_, "pose_delay", config_.camera.latency, 0.0, 10.0);
  odometry_position_sigma_ = doubleParam(pnh_, "odometry_position_sigma", 0.0, 0.0, 10.0);
  odometry_attitude_sigma_ = doubleParam(pnh_, "odometry_attitude_sigma", 0.0, 0.0, 1.0);
  world_frame_ = stringParam(pnh_, "world_frame", "world");
  ds_frame_ = stringParam(pnh_, "ds_frame", "ds/base_link");
  odom_pub_ = nh_.advertise<nav_msgs::Odometry>("ds/odom_estimate", 10);
  status_pub_ = nh_.advertise<LocalizationStatus>("ds/localization", 10);
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  pose_sub_ = nh_.subscribe("ds/camera_pose", 20, &DsEstimatorNode::poseCallback, this, hints);
  detections_sub_ =
      nh_.subscribe("ds/tag_detections", 20, &DsEstimatorNode::detectionsCallback, this, hints);
  auv_sub_ = nh_.subscribe("auv/odom", 10, &DsEstimatorNode::auvCallback, this, hints);
  ROS_INFO("ds_estimator: poses fused %.3f s after their stamp, stale after %.2f s or %.3f m",
           pose_delay_, config_.estimator.stale_age, config_.estimator.stale_position_sigma);
}

bool DsEstimatorNode::auvAt(double t, Vec12* x) const {
  double best = HUGE_VAL;
  for (const auto& s : auv_history_) {
    const double gap = std::abs(s.first - t);
    if (gap < best) {
      best = gap;
      *x = s.second;
    }
  }
  // Frames are exposed at odometry instants in the simulator; a real camera's are matched to the
  // nearest odometry sample within 50 ms.
  return best <= 0.05;
}

void DsEstimatorNode::poseCallback(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg) {
  DsPoseMeasurement m;
  std::string why;
  if (!msgToMeasurement(*msg, &m, &why)) {
    ROS_ERROR_THROTTLE(1.0, "ds_estimator: %s: rejected a pose (%s)", pose_sub_.getTopic().c_str(),
                       why.c_str());
    return;
  }
  ++poses_;
  pending_.emplace_back(msg->header.stamp.toSec(), m);
  std::sort(pending_.begin(), pending_.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  if (!auv_history_.empty()) fuseDue(auv_history_.back().first);
}

void DsEstimatorNode::detectionsCallback(const TagDetectionArray::ConstPtr& msg) {
  if (!msg->pose_valid) return;
  // The alternative travels with the detections; the pose of the same stamp waits for them
  // (fuseDue) and takes it up when it is fused.
  Alternative x;
  x.stamp = msg->header.stamp.toSec();
  if (!msg->has_alternative) {
    alternatives_.push_back(x);
    while (alternatives_.size() > 50) alternatives_.pop_front();
    if (!auv_history_.empty()) fuseDue(auv_history_.back().first);
    return;
  }
  DsPoseMeasurement a;
  const std::string why =
      alternativePoseRejection(*msg, static_cast<int>(config_.tags.tags.size()), &a);
  if (!why.empty()) {
    ROS_ERROR_THROTTLE(1.0, "ds_estimator: %s: rejected an alternative pose: %s",
                       detections_sub_.getTopic().c_str(), why.c_str());
    return;
  }
  x.has_alternative = true;
  x.tags = msg->pose_tags;
  x.reprojection_rms = msg->reprojection_rms;
  x.pose = a.ds_in_camera;
  x.covariance = a.covariance;
  x.alternative_reprojection_rms = msg->alternative_reprojection_rms;
  alternatives_.push_back(x);
  while (alternatives_.size() > 50) alternatives_.pop_front();
  if (!auv_history_.empty()) fuseDue(auv_history_.back().first);
}

bool DsEstimatorNode::detectionsArrived(double stamp) const {
  for (const Alternative& a : alternatives_) {
    if (std::abs(a.stamp - stamp) <= 1e-6) return true;
  }
  return false;
}

void DsEstimatorNode::attachAlternative(double stamp, DsPoseMeasurement* m) {
  for (auto it = alternatives_.begin(); it != alternatives_.end(); ++it) {
    if (std::abs(it->stamp - stamp) > 1e-6) continue;
    if (!it->has_alternative) {
      alternatives_.erase(alternatives_.begin(), it + 1);
      return;
    }
    m->has_alternative = true;
    m->alternative_in_camera = it->pose;
    m->alternative_covariance = it->covariance;
    m->alternative_reprojection_rms = it->alternative_reprojection_rms;
    m->reprojection_rms = it->reprojection_rms;
    m->ids.assign(static_cast<std::size_t>(it->tags), -1);
    alternatives_.erase(alternatives_.begin(), it + 1);
    return;
  }
}

void DsEstimatorNode::fuseDue(double t) {
  while (!pending_.empty() && pending_.front().first + pose_delay_ <= t + 1e-9) {
    const double stamp = pending_.front().first;
    // A pose waits for the detections of its frame (the planar ambiguity's other pose), at most
    // kDetectionsWait of odometry time.
    if (!detectionsArrived(stamp) && t < stamp + pose_delay_ + kDetectionsWait) break;
    DsPoseMeasurement m = pending_.front().second;
    pending_.pop_front();
    attachAlternative(stamp, &m);
    // The camera's pose: the odometry of the window before the stamp, averaged, or else the
    // sample nearest the stamp.
    Vec12 x_auv;
    int odometry_samples = 1;
    if (!odometry_.stateAt(stamp, 0.05, &x_auv, &odometry_samples) && !auvAt(stamp, &x_auv)) {
      ROS_WARN_THROTTLE(1.0, "ds_estimator: no auv/odom near the pose stamped %.3f s; pose dropped",
                        stamp);
      continue;
    }
    // The camera's pose as the AUV's odometry gives it, and its error in every observation.
    const Pose camera = auvFrames(x_auv, auv_.docking, auv_.camera).camera;
    // Of the planar ambiguity's two poses, the one the corners and a level DS make likelier.
    const bool alternative = choosePlanarBranch(m, camera, config_.detector.corner_sigma,
                                                config_.detector.level_sigma);
    if (m.has_alternative) ++poses_with_alternative_;
    if (alternative) ++alternative_poses_;
    DsPoseObservation z = dsObservationInWorld(m, camera, stamp, alternative);
    addCameraPoseError(&z.covariance, m.range, odometry_position_sigma_, odometry_attitude_sigma_,
                       odometry_samples);
    bool reinitialised = false;
    fuseCameraObservation(&ekf_, z, &reinitialised);
    if (reinitialised) {
      ++reinitialisations_;
      ROS_WARN("ds_estimator: re-initialised on the pose stamped %.3f s (the stale estimate "
               "rejected it)", stamp);
    }
  }
}

void DsEstimatorNode::auvCallback(const nav_msgs::Odometry::ConstPtr& msg) {
  Vec12 x;
  std::string why;
  if (!odometryToState(*msg, &x, &why)) {
    ROS_ERROR_THROTTLE(1.0, "ds_estimator: %s: rejected odometry (%s)", auv_sub_.getTopic().c_str(),
                       why.c_str());
    return;
  }
  const double t = msg->header.stamp.toSec();
  if (!auv_history_.empty() && t < auv_history_.back().first) {
    // The clock went back (a restarted simulator or bag): start over.
    ROS_WARN("ds_estimator: %s: odometry at t = %.3f s is older than the last (t = %.3f s): the "
             "clock went back; the estimate starts over",
             auv_sub_.getTopic().c_str(), t, auv_history_.back().first);
    auv_history_.clear();
    odometry_.clear();
    pending_.clear();
    ekf_.reset();
  }
  const bool repeat = !auv_history_.empty() && t == auv_history_.back().first;
  if (!repeat) auv_history_.emplace_back(t, x);
  odometry_.add(t, x);
  while (auv_history_.size() > 500) auv_history_.pop_front();
  fuseDue(t);

  const bool stale = ekf_.stale(t);
  if (!stale) {
    nav_msgs::Odometry o = stateToOdometry(ekf_.dsState(t), msg->header.stamp, world_frame_, ds_frame_);
    // The pose block of the filter's covariance (p, Θ): the twist's stays unset (zero), the
    // filter's rates being world-frame.
    const Mat12 P = ekf_.covariance(t);
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 6; ++c) o.pose.covariance[6 * r + c] = P(r, c);
    }
    odom_pub_.publish(o);
  }
  LocalizationStatus s;
  s.header.stamp = msg->header.stamp;
  s.header.frame_id = world_frame_;
  s.stale = stale;
  s.initialised = ekf_.initialised();
  s.age = ekf_.age(t);
  s.position_sigma = ekf_.positionSigma(t);
  s.has_position = ekf_.initialised() && std::isfinite(s.age);
  if (s.has_position) {
    const Vec3 p = ekf_.filterState(t - s.age).head<3>();
    s.position.x = p.x();
    s.position.y = p.y();
    s.position.z = p.z();
  }
  s.poses = poses_;
  s.accepted = ekf_.acceptedCount();
  s.rejected = ekf_.rejectedCount();
  s.reinitialisations = reinitialisations_;
  s.poses_with_alternative = poses_with_alternative_;
  s.alternative_poses = alternative_poses_;
  status_pub_.publish(s);
}

}  // namespace auv_docking
