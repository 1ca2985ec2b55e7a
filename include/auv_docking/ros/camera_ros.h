#pragma once
// Camera localization over ROS (docs/camera.md#ros): the image and camera messages, the tag
// detector node and the DS state estimator node. The nodes are thin: the detection, the pose
// solve and the filter are the core's (vision/tag_detector.h, estimation/ds_state_ekf.h,
// sim/camera_localization.h), the same code the in-process loop runs.
//
//   simulator_node  --auv/camera/image_raw + camera_info-->  tag_detector_node
//   tag_detector_node  --ds/camera_pose, ds/tag_detections, auv/camera/detections_image-->
//   ds_estimator_node (+ auv/odom)  --ds/odom_estimate, ds/localization-->  mpc_node
//
// With a real camera, its driver replaces the simulator's image; everything downstream stays.
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <image_transport/image_transport.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "auv_docking/LocalizationStatus.h"
#include "auv_docking/TagDetectionArray.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/estimation/ds_state_ekf.h"
#include "auv_docking/estimation/odometry_history.h"
#include "auv_docking/vision/camera_model.h"
#include "auv_docking/vision/localization_config.h"
#include "auv_docking/vision/tag_detector.h"

namespace auv_docking {

/** An 8-bit grey image as sensor_msgs/Image (encoding mono8). */
sensor_msgs::Image greyToImageMsg(const cv::Mat& grey, const ros::Time& stamp,
                                  const std::string& frame);
/** A mono8 image as a cv::Mat over the message's data (no copy: valid while msg lives). False,
 *  with *why, for another encoding or a size that does not match the data. */
bool imageMsgToGrey(const sensor_msgs::Image& msg, cv::Mat* grey, std::string* why);

/** The pinhole as CameraInfo (plumb_bob, no distortion; K and P from fx, fy, cx, cy). */
sensor_msgs::CameraInfo cameraInfoMsg(const PinholeCamera& camera, const ros::Time& stamp,
                                      const std::string& frame);
/** The pinhole of a CameraInfo's K. False, with *why, for a zero size or a non-positive or
 *  non-finite focal length. Distortion is not modelled: a real camera's images must be
 *  rectified first (image_proc). */
bool cameraFromInfo(const sensor_msgs::CameraInfo& info, PinholeCamera* camera, std::string* why);

/** A DS pose measurement as a message in the package's camera frame (x along the optical axis);
 *  the covariance is that of (δp, δφ), δφ the small rotation R = exp([δφ]×) R̂, row-major. */
geometry_msgs::PoseWithCovarianceStamped measurementToMsg(const DsPoseMeasurement& m,
                                                          const ros::Time& stamp,
                                                          const std::string& frame);
/** The reverse (valid, ds_in_camera, covariance, range); false with *why for a non-finite pose
 *  or a covariance that is not symmetric positive definite. */
bool msgToMeasurement(const geometry_msgs::PoseWithCovarianceStamped& msg, DsPoseMeasurement* m,
                      std::string* why);
/** Why the alternative (mirrored) pose carried by a detection message is rejected, naming the
 *  field and its value; empty when it is usable (then *alternative holds it). pose_tags, the tags
 *  the pose was solved from, must be 1 to layout_tags. */
std::string alternativePoseRejection(const TagDetectionArray& msg, int layout_tags,
                                     DsPoseMeasurement* alternative);

/** tag_detector_node: libapriltag on each image, the DS pose from the layout's tags. */
class TagDetectorNode {
 public:
  /** Private parameters: camera_config (config/camera.yaml: tags and detector), camera_frame
   *  (the frame of ds/camera_pose, default auv/camera_link). Throws ConfigError. */
  TagDetectorNode(ros::NodeHandle nh, ros::NodeHandle pnh);
  /** Detection time per frame so far [ms]. */
  const std::vector<double>& detectionMs() const { return detection_ms_; }

 private:
  void imageCallback(const sensor_msgs::ImageConstPtr& image,
                     const sensor_msgs::CameraInfoConstPtr& info);

  ros::NodeHandle nh_, pnh_;
  LocalizationConfig config_;
  std::string camera_frame_;
  std::unique_ptr<TagDetector> detector_;
  image_transport::ImageTransport it_;
  image_transport::CameraSubscriber image_sub_;
  image_transport::Publisher annotated_pub_;
  ros::Publisher pose_pub_, detections_pub_;
  std::vector<double> detection_ms_;
};

/** ds_estimator_node: the DS state from the camera poses and the AUV's odometry. */
class DsEstimatorNode {
 public:
  /** Private parameters: camera_config (its estimator section and camera.latency),
   *  vehicle_config (the AUV camera's pose in the body), pose_delay (a pose stamped t is
   *  fused once the odometry reaches t + pose_delay [s]; default camera.latency: the
   *  simulator's chain takes no simulated time; 0 for a real camera, whose poses arrive when
   *  they arrive), and once the frame's ds/tag_detections, which carry the planar ambiguity's
   *  other pose (choosePlanarBranch), arrived, or kDetectionsWait later;
   *  odometry_position_sigma / odometry_attitude_sigma (the AUV odometry's σ,
   *  which each pose inherits through the camera's pose; default 0), world_frame, ds_frame.
   *  Throws ConfigError. */
  DsEstimatorNode(ros::NodeHandle nh, ros::NodeHandle pnh);

 private:
  void auvCallback(const nav_msgs::Odometry::ConstPtr& msg);
  void poseCallback(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg);
  /** The planar ambiguity's alternative pose of a frame (ds/tag_detections), kept until the
   *  pose of its stamp is fused. */
  void detectionsCallback(const TagDetectionArray::ConstPtr& msg);
  /** Give *m the alternative of its stamp, if one arrived (and drop the older ones). */
  void attachAlternative(double stamp, DsPoseMeasurement* m);
  bool detectionsArrived(double stamp) const;
  /** How long a pose waits for its frame's ds/tag_detections [s of odometry time]. */
  static constexpr double kDetectionsWait = 0.05;
  /** Fuse the queued poses due by odometry stamp t. */
  void fuseDue(double t);
  /** The AUV odometry at stamp t (nearest within half a period); false if none. */
  bool auvAt(double t, Vec12* x) const;

  ros::NodeHandle nh_, pnh_;
  VehicleConfig auv_;
  LocalizationConfig config_;
  double pose_delay_ = 0.0;
  double odometry_position_sigma_ = 0.0, odometry_attitude_sigma_ = 0.0;
  std::string world_frame_, ds_frame_;
  DsStateEkf ekf_;
  std::deque<std::pair<double, Vec12>> auv_history_;
  /** The same odometry, for the camera's pose at a pose's stamp (averaged over the window). */
  OdometryHistory odometry_;
  std::deque<std::pair<double, DsPoseMeasurement>> pending_;
  struct Alternative {
    double stamp = 0.0;
    bool has_alternative = false;
    int tags = 0;
    double reprojection_rms = 0.0, alternative_reprojection_rms = 0.0;
    Pose pose;
    Mat6 covariance = Mat6::Identity();
  };
  std::deque<Alternative> alternatives_;
  int poses_ = 0, reinitialisations_ = 0, alternative_poses_ = 0,
      poses_with_alternative_ = 0;
  ros::Subscriber auv_sub_, pose_sub_, detections_sub_;
  ros::Publisher odom_pub_, status_pub_;
};

}  // namespace auv_docking
