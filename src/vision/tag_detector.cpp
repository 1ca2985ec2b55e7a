#include "auv_docking/vision/tag_detector.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <apriltag/apriltag.h>
#include <opencv2/calib3d.hpp>

#include "auv_docking/common/config_error.h"
#include "auv_docking/vision/tag_family.h"

namespace auv_docking {

namespace {

void validate(const DetectorSettings& s) {
  if (!(s.decimate >= 1.0) || !std::isfinite(s.decimate))
    throw std::invalid_argument("decimate: must be >= 1, got " + valueText(s.decimate));
  if (!(s.near_decimate >= 1.0) || !std::isfinite(s.near_decimate))
    throw std::invalid_argument("near_decimate: must be >= 1, got " + valueText(s.near_decimate));
  if (!(s.near_range >= 0.0) || !std::isfinite(s.near_range))
    throw std::invalid_argument("near_range: must be >= 0, got " + valueText(s.near_range));
  if (!(s.window_margin >= 0.0) || !std::isfinite(s.window_margin))
    throw std::invalid_argument("window_margin: must be >= 0, got " + valueText(s.window_margin));
  if (!(s.blur_sigma >= 0.0) || !std::isfinite(s.blur_sigma))
    throw std::invalid_argument("blur_sigma: must be >= 0, got " + valueText(s.blur_sigma));
  if (s.threads < 1)
    throw std::invalid_argument("threads: must be >= 1, got " + std::to_string(s.threads));
  if (s.max_hamming < 0 || s.max_hamming > 3)
    throw std::invalid_argument("max_hamming: must be in [0, 3], got " + std::to_string(s.max_hamming));
  if (!(s.min_decision_margin >= 0.0) || !std::isfinite(s.min_decision_margin))
    throw std::invalid_argument("min_decision_margin: must be >= 0, got " +
                                valueText(s.min_decision_margin));
  if (!(s.corner_sigma > 0.0) || !std::isfinite(s.corner_sigma))
    throw std::invalid_argument("corner_sigma: must be > 0, got " + valueText(s.corner_sigma));
  if (!(s.level_sigma >= 0.0 && s.level_sigma <= 0.5 * M_PI))
    throw std::invalid_argument("level_sigma_deg: must be in [0, 90], got " +
                                valueText(s.level_sigma * 180.0 / M_PI));
}

/** True when the points lie on one plane (IPPE's case): the smallest spread of their scatter is
 *  below 1e-9 of the largest. */
bool coplanar(const std::vector<cv::Point3d>& points) {
  Vec3 mean = Vec3::Zero();
  for (const cv::Point3d& p : points) mean += Vec3(p.x, p.y, p.z) / points.size();
  Mat3 scatter = Mat3::Zero();
  for (const cv::Point3d& p : points) {
    const Vec3 d = Vec3(p.x, p.y, p.z) - mean;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(scatter);
  return eig.eigenvalues()(0) <= 1e-18 * std::max(eig.eigenvalues()(2), 1e-24);
}

/** Refine a PnP solution by Levenberg-Marquardt and return its corners' RMS reprojection error
 *  [px] with the DS pose in the package's camera frame; infinite when the pose is not finite or
 *  puts the DS behind the camera. */
double refinedPose(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
                   const cv::Matx33d& K, cv::Mat* rvec, cv::Mat* tvec, Pose* ds_in_camera) {
  cv::solvePnPRefineLM(object, image, K, cv::noArray(), *rvec, *tvec);
  cv::Mat R_cv;
  cv::Rodrigues(*rvec, R_cv);
  Mat3 R_opt_ds;
  Vec3 t_opt;
  for (int r = 0; r < 3; ++r) {
    t_opt(r) = tvec->at<double>(r);
    for (int c = 0; c < 3; ++c) R_opt_ds(r, c) = R_cv.at<double>(r, c);
  }
  if (!R_opt_ds.allFinite() || !t_opt.allFinite() || !(t_opt.z() > 0.0))
    return std::numeric_limits<double>::infinity();
  const Mat3 C = opticalToCamera();
  *ds_in_camera = Pose(C * t_opt, eulerFromRotation(C * R_opt_ds));
  std::vector<cv::Point2d> reprojected;
  cv::projectPoints(object, *rvec, *tvec, K, cv::noArray(), reprojected);
  double sq = 0.0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const cv::Point2d d = reprojected[i] - image[i];
    sq += d.dot(d);
  }
  return std::sqrt(sq / image.size());
}

}  // namespace

TagDetector::TagDetector(const DetectorSettings& settings, const std::string& family)
    : settings_(settings) {
  validate(settings_);
  family_ = std::make_unique<TagFamily>(family);
  detector_ = apriltag_detector_create();
  apriltag_detector_add_family_bits(detector_, family_->raw(), settings_.max_hamming);
  detector_->quad_decimate = static_cast<float>(settings_.decimate);
  detector_->quad_sigma = static_cast<float>(settings_.blur_sigma);
  detector_->refine_edges = settings_.refine_edges;
  detector_->nthreads = settings_.threads;
}

TagDetector::~TagDetector() {
  apriltag_detector_destroy(detector_);
}

TagDetections TagDetector::detect(const cv::Mat& grey) {
  if (grey.type() != CV_8UC1 || grey.empty())
    throw std::invalid_argument("TagDetector::detect: expected a non-empty 8-bit grey image");
  const auto start = std::chrono::steady_clock::now();
  TagDetections out;
  const cv::Rect image(0, 0, grey.cols, grey.rows);
  const bool use_window = has_window_ && settings_.window_margin > 0.0 &&
                          (window_ & image).area() > 0 && (window_ & image) != image;
  if (use_window) {
    const cv::Rect w = window_ & image;
    out = searchAtRange(grey, &w);
    out.windowed = !out.tags.empty();
  }
  if (out.tags.empty()) out = searchAtRange(grey, nullptr);
  // The next frame's window: the corners' bounding box, grown on each side by its own size
  // (the tags move between frames, and the layout's other tags lie around the ones found).
  has_window_ = !out.tags.empty();
  if (has_window_) {
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (const TagDetection& d : out.tags) {
      for (const Eigen::Vector2d& c : d.corners) {
        x0 = std::min(x0, c.x());
        y0 = std::min(y0, c.y());
        x1 = std::max(x1, c.x());
        y1 = std::max(y1, c.y());
      }
    }
    const double gx = std::max(settings_.window_margin, x1 - x0);
    const double gy = std::max(settings_.window_margin, y1 - y0);
    const int left = static_cast<int>(std::floor(std::max(0.0, x0 - gx)));
    const int top = static_cast<int>(std::floor(std::max(0.0, y0 - gy)));
    const int right = static_cast<int>(std::ceil(std::min<double>(grey.cols, x1 + gx)));
    const int bottom = static_cast<int>(std::ceil(std::min<double>(grey.rows, y1 + gy)));
    window_ = cv::Rect(left, top, std::max(0, right - left), std::max(0, bottom - top));
  }
  out.detection_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

TagDetections TagDetector::searchAtRange(const cv::Mat& grey, const cv::Rect* window) {
  const bool near = range_hint_ < settings_.near_range && settings_.near_decimate != settings_.decimate;
  TagDetections out = search(grey, near ? settings_.near_decimate : settings_.decimate, window);
  if (near && out.tags.empty()) out = search(grey, settings_.decimate, window);
  return out;
}

TagDetections TagDetector::search(const cv::Mat& grey, double decimate, const cv::Rect* window) {
  detector_->quad_decimate = static_cast<float>(decimate);
  const cv::Mat part = window != nullptr ? grey(*window) : grey;
  image_u8_t im = {part.cols, part.rows, static_cast<int32_t>(part.step[0]),
                   const_cast<uint8_t*>(part.ptr<uint8_t>(0))};
  const double ox = window != nullptr ? window->x : 0.0, oy = window != nullptr ? window->y : 0.0;
  zarray_t* found = apriltag_detector_detect(detector_, &im);
  TagDetections out;
  out.decimate = decimate;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(found, i, &det);
    if (det->hamming > settings_.max_hamming || det->decision_margin < settings_.min_decision_margin)
      continue;
    TagDetection d;
    d.id = det->id;
    d.hamming = det->hamming;
    d.decision_margin = det->decision_margin;
    for (int k = 0; k < 4; ++k) d.corners[k] = Eigen::Vector2d(det->p[k][0] + ox, det->p[k][1] + oy);
    out.tags.push_back(d);
  }
  apriltag_detections_destroy(found);
  std::sort(out.tags.begin(), out.tags.end(),
            [](const TagDetection& a, const TagDetection& b) { return a.id < b.id; });
  return out;
}

Mat6 dsPoseCovariance(const Pose& ds_in_camera, const std::vector<Vec3>& corners_in_ds,
                      const PinholeCamera& camera, double corner_sigma) {
  const Mat3 C = opticalToCamera();
  const Mat3 R_opt_ds = C.transpose() * ds_in_camera.R();
  const Vec3 t_opt = C.transpose() * ds_in_camera.p;
  // Information JᵀJ of the pixels w.r.t. (δp, δφ) in the optical frame: X = R X_ds + t,
  // dX = δp − [R X_ds]× δφ, and the pinhole's ∂(u, v)/∂X.
  Mat6 info = Mat6::Zero();
  for (const Vec3& corner : corners_in_ds) {
    const Vec3 rX = R_opt_ds * corner;
    const Vec3 X = rX + t_opt;
    const double z = std::max(X.z(), 1e-9);
    Eigen::Matrix<double, 2, 3> A;
    A << camera.fx / z, 0.0, -camera.fx * X.x() / (z * z),
         0.0, camera.fy / z, -camera.fy * X.y() / (z * z);
    Mat3 skew;
    skew << 0.0, -rX.z(), rX.y(), rX.z(), 0.0, -rX.x(), -rX.y(), rX.x(), 0.0;
    Eigen::Matrix<double, 2, 6> J;
    J.leftCols<3>() = A;
    J.rightCols<3>() = -A * skew;
    info += J.transpose() * J;
  }
  const Mat6 cov_opt = corner_sigma * corner_sigma * info.ldlt().solve(Mat6::Identity());
  Mat6 T = Mat6::Zero();
  T.topLeftCorner<3, 3>() = C;
  T.bottomRightCorner<3, 3>() = C;
  const Mat6 cov = T * cov_opt * T.transpose();
  return 0.5 * (cov + cov.transpose());
}

DsPoseMeasurement estimateDsPose(const std::vector<TagDetection>& detections,
                                 const TagLayout& layout, const PinholeCamera& camera,
                                 double corner_sigma) {
  DsPoseMeasurement out;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<Vec3> corners_in_ds;
  for (const TagDetection& det : detections) {
    const TagSpec* tag = layout.find(det.id);
    if (!tag) continue;
    const std::array<Vec3, 4> corners = tagCornersInDs(*tag);
    for (int k = 0; k < 4; ++k) {
      object.emplace_back(corners[k].x(), corners[k].y(), corners[k].z());
      image.emplace_back(det.corners[k].x(), det.corners[k].y());
      corners_in_ds.push_back(corners[k]);
    }
    out.ids.push_back(det.id);
  }
  if (object.empty()) return DsPoseMeasurement();
  const cv::Matx33d K(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
  // IPPE for coplanar corners (one tag, or a flat face), which returns both poses a plane allows;
  // SQPnP otherwise. Each is refined by Levenberg-Marquardt on all corners.
  std::vector<cv::Mat> rvecs, tvecs;
  const int method = coplanar(object) ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_SQPNP;
  if (cv::solvePnPGeneric(object, image, K, cv::noArray(), rvecs, tvecs, false,
                          static_cast<cv::SolvePnPMethod>(method)) < 1)
    return DsPoseMeasurement();
  std::vector<std::pair<double, Pose>> solutions;
  for (std::size_t i = 0; i < rvecs.size(); ++i) {
    Pose pose;
    const double rms = refinedPose(object, image, K, &rvecs[i], &tvecs[i], &pose);
    if (std::isfinite(rms)) solutions.push_back({rms, pose});
  }
  if (solutions.empty()) return DsPoseMeasurement();
  std::sort(solutions.begin(), solutions.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  out.ds_in_camera = solutions[0].second;
  out.reprojection_rms = solutions[0].first;
  if (solutions.size() > 1) {
    out.has_alternative = true;
    out.alternative_in_camera = solutions[1].second;
    out.alternative_reprojection_rms = solutions[1].first;
    out.alternative_covariance =
        dsPoseCovariance(out.alternative_in_camera, corners_in_ds, camera, corner_sigma);
  }
  out.covariance = dsPoseCovariance(out.ds_in_camera, corners_in_ds, camera, corner_sigma);
  out.range = out.ds_in_camera.p.norm();
  out.valid = out.covariance.allFinite();
  return out;
}

DsPoseObservation dsObservationInWorld(const DsPoseMeasurement& measurement,
                                       const Pose& camera_in_world, double stamp,
                                       bool alternative) {
  const bool alt = alternative && measurement.has_alternative;
  const Mat6& covariance = alt ? measurement.alternative_covariance : measurement.covariance;
  DsPoseObservation z;
  z.stamp = stamp;
  z.pose = compose(camera_in_world, alt ? measurement.alternative_in_camera : measurement.ds_in_camera);
  const Mat3 R_world_cam = camera_in_world.R();
  // δφ_world = R_cam^world δφ_cam; Θ̇ = J(Θ) ω_body = J(Θ) R(Θ)ᵀ ω_world, so the same map takes a
  // small world rotation to Euler-angle increments.
  Mat6 T = Mat6::Zero();
  T.topLeftCorner<3, 3>() = R_world_cam;
  T.bottomRightCorner<3, 3>() =
      eulerRateMatrix(z.pose.rpy) * z.pose.R().transpose() * R_world_cam;
  z.covariance = T * covariance * T.transpose();
  z.covariance = 0.5 * (z.covariance + z.covariance.transpose());
  return z;
}

bool choosePlanarBranch(const DsPoseMeasurement& measurement, const Pose& camera_in_world,
                        double corner_sigma, double level_sigma) {
  if (!measurement.valid || !measurement.has_alternative || !(level_sigma > 0.0) ||
      !(corner_sigma > 0.0))
    return false;
  const double corners = 4.0 * static_cast<double>(measurement.ids.size());
  auto score = [&](const Pose& ds_in_camera, double rms) {
    const Vec3 rpy = compose(camera_in_world, ds_in_camera).rpy;
    const double roll = wrapAngle(rpy(0)), pitch = wrapAngle(rpy(1));
    return corners * rms * rms / (corner_sigma * corner_sigma) +
           (roll * roll + pitch * pitch) / (level_sigma * level_sigma);
  };
  const double best = score(measurement.ds_in_camera, measurement.reprojection_rms);
  const double alternative =
      score(measurement.alternative_in_camera, measurement.alternative_reprojection_rms);
  return std::isfinite(alternative) && alternative < best;
}

}  // namespace auv_docking
