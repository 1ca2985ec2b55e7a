#pragma once
// AprilTag detection (Debian libapriltag-dev) and the DS pose from the detected tags' corners
// (docs/camera.md#detector): OpenCV's solvePnP on the corners of every detected tag of the
// layout at once, then the covariance of that pose from the corners' pixel noise through the
// projection's Jacobian, Σ = σ_px² (JᵀJ)⁻¹. Far tags leave few pixels per metre, so the
// covariance grows with range (the depth σ about as r², SPEC's σ ≈ α r²) and with obliquity
// (the foreshortened face constrains the pose less).
#include <array>
#include <limits>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "auv_docking/estimation/ds_state_ekf.h"
#include "auv_docking/model/kinematics.h"
#include "auv_docking/vision/camera_model.h"
#include "auv_docking/vision/tag_layout.h"

struct apriltag_detector;

namespace auv_docking {

class TagFamily;

struct DetectorSettings {
  /** Decimation of the image for the quad search (libapriltag quad_decimate); >= 1. */
  double decimate = 1.0;
  /** Decimation of a frame whose DS is nearer than near_range (the range hint of the previous
   *  pose, setRangeHint): near tags have pixels to spare, and the quad search's cost falls with
   *  the square of the decimation. A decimated search that finds no tag is repeated at
   *  `decimate`. >= 1. */
  double near_decimate = 1.0;
  /** Range below which near_decimate applies [m]; 0 = never. >= 0. */
  double near_range = 0.0;
  /** Search window: after a frame with detections the next frame is searched first in the
   *  bounding box of their corners grown by max(window_margin px, its own size) on each side
   *  (clipped to the image), and in the whole image only if the window holds no tag. 0: every
   *  frame searches the whole image. >= 0. */
  double window_margin = 0.0;
  /** Gaussian blur σ applied before the quad search [px] (quad_sigma); >= 0. */
  double blur_sigma = 0.0;
  /** Snap the quad edges to strong gradients (refine_edges). */
  bool refine_edges = true;
  /** Worker threads of the detector; >= 1. */
  int threads = 1;
  /** Largest number of corrected bit errors accepted, in [0, 3]. */
  int max_hamming = 0;
  /** Smallest decision margin of an accepted detection (libapriltag's measure of how clearly
   *  the bits were read); >= 0. */
  double min_decision_margin = 20.0;
  /** σ of a detected corner's pixel coordinates [px], the noise the pose covariance derives
   *  from; > 0. */
  double corner_sigma = 0.5;
  /** σ of the DS's roll and pitch [rad] in the prior that chooses between the two poses of the
   *  planar ambiguity (choosePlanarBranch); in [0, π/2], 0 = the better-fitting pose always. */
  double level_sigma = 10.0 * M_PI / 180.0;
};

/** One decoded tag in an image. */
struct TagDetection {
  int id = 0;
  /** Corners of the black square [px], libapriltag's order (tag_layout.h: tagCornersInTag). */
  std::array<Eigen::Vector2d, 4> corners;
  double decision_margin = 0.0;
  int hamming = 0;
};

struct TagDetections {
  /** Accepted detections, by increasing id. */
  std::vector<TagDetection> tags;
  /** Wall time of the detection [s] (every search of the frame). */
  double detection_time = 0.0;
  /** The decimation of the search that gave `tags`. */
  double decimate = 1.0;
  /** The tags came from the search window (not the whole image). */
  bool windowed = false;
};

class TagDetector {
 public:
  /** Throws std::invalid_argument for a bad setting (naming it) or family. */
  TagDetector(const DetectorSettings& settings, const std::string& family);
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  /** Detect the tags in a grey image (CV_8UC1, continuous or not). Throws std::invalid_argument
   *  for another image type. */
  TagDetections detect(const cv::Mat& grey);
  /** The DS's range in the previous frame [m] (infinite: unknown, e.g. no pose): the next
   *  detect() searches at near_decimate when it is below near_range. */
  void setRangeHint(double range) { range_hint_ = range; }
  /** Forget the search window: the next detect() searches the whole image first. */
  void resetWindow() { has_window_ = false; }
  const DetectorSettings& settings() const { return settings_; }

 private:
  /** One quad search and decode at this decimation, of the whole image or of `window`
   *  (corners in the whole image's pixels). */
  TagDetections search(const cv::Mat& grey, double decimate, const cv::Rect* window = nullptr);
  /** The near decimation first if the range hint asks for it, then `decimate`. */
  TagDetections searchAtRange(const cv::Mat& grey, const cv::Rect* window);

  DetectorSettings settings_;
  std::unique_ptr<TagFamily> family_;
  apriltag_detector* detector_ = nullptr;
  double range_hint_ = std::numeric_limits<double>::infinity();
  bool has_window_ = false;
  cv::Rect window_;
};

/** The DS pose seen by the camera. */
struct DsPoseMeasurement {
  /** False when no detected tag is in the layout (or PnP failed); nothing else is set then. */
  bool valid = false;
  /** DS body frame in the package's camera frame, η_ds^cam. */
  Pose ds_in_camera;
  /** Covariance of (δp, δφ) in the camera frame: δp the DS origin's position error [m], δφ the
   *  small rotation with R_ds^cam = exp([δφ]×) R̂_ds^cam [rad]. */
  Mat6 covariance = Mat6::Identity();
  /** Ids of the layout's tags that entered the solution. */
  std::vector<int> ids;
  /** RMS of the corners' reprojection error [px]. */
  double reprojection_rms = 0.0;
  /** Coplanar corners allow a second pose, mirrored about the line of sight, which fits them
   *  almost as well far away or head on (the planar ambiguity): it is kept here, with its RMS
   *  reprojection error, for a caller with a prior to choose (the estimator's gate). */
  bool has_alternative = false;
  Pose alternative_in_camera;
  double alternative_reprojection_rms = 0.0;
  Mat6 alternative_covariance = Mat6::Identity();
  /** Distance from the camera to the DS origin [m]. */
  double range = 0.0;
};

/** The DS pose from the detections of the layout's tags (others are ignored), with its
 *  covariance (see the file comment; σ_px = settings.corner_sigma). */
DsPoseMeasurement estimateDsPose(const std::vector<TagDetection>& detections,
                                 const TagLayout& layout, const PinholeCamera& camera,
                                 double corner_sigma);

/** Σ = σ_px² (JᵀJ)⁻¹ for the DS at η_ds^cam seen through `camera` with these layout corners
 *  (DS frame), J the Jacobian of their pixels w.r.t. (δp, δφ) in the camera frame. */
Mat6 dsPoseCovariance(const Pose& ds_in_camera, const std::vector<Vec3>& corners_in_ds,
                      const PinholeCamera& camera, double corner_sigma);

/** The measurement as the estimator's observation in the world frame, stamped at the exposure:
 *  η_ds^world = η_cam^world ⊗ η_ds^cam (2.4), the position covariance rotated by R_cam^world and
 *  the small rotation's turned into Euler angles, δΘ = J(Θ) R(Θ)ᵀ δφ_world (2.11), Θ the DS's
 *  attitude. The camera pose (from the AUV's odometry) is taken as exact. With `alternative`,
 *  of the measurement's alternative pose (if it has one). */
DsPoseObservation dsObservationInWorld(const DsPoseMeasurement& measurement,
                                       const Pose& camera_in_world, double stamp,
                                       bool alternative = false);

/** Which pose of the planar ambiguity to fuse (docs/camera.md#detector): true for the
 *  measurement's alternative. Each pose scores its corners' χ², n·rms²/σ_px² (n the corners in
 *  the solution, rms its reprojection RMS), plus the prior of a level DS, (φ² + θ²)/σ_level² with
 *  φ, θ its roll and pitch in the world frame (through `camera_in_world`); the lower score wins.
 *  The DS is ballasted and floats level, and the two poses of a tilted view differ most in the
 *  face's tilt, so far away, where their corners fit about equally well, the prior decides;
 *  near, where the wrong pose misfits by pixels, the corners do. False without an alternative
 *  or with `level_sigma` 0. The prior is independent of the filter, so a filter that started on
 *  the wrong pose cannot keep itself there. */
bool choosePlanarBranch(const DsPoseMeasurement& measurement, const Pose& camera_in_world,
                        double corner_sigma, double level_sigma);

}  // namespace auv_docking
