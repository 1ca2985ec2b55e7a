// The camera model and the DS pose from tag corners (vision/camera_model.h, tag_detector.h), on
// corners projected exactly from known poses, with and without pixel noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "auv_docking/model/fov.h"
#include "auv_docking/vision/camera_model.h"
#include "auv_docking/vision/localization_config.h"
#include "auv_docking/vision/tag_detector.h"

namespace auv_docking {
namespace {

const std::string kFile = std::string(AUV_DOCKING_SOURCE_DIR) + "/config/camera.yaml";

PinholeCamera defaultCamera() { return pinholeFromFov(CameraParams(), 640, 480); }

/** Rotation vector of R (axis × angle). */
Vec3 logRotation(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

/** The detections a perfect detector returns for the DS at η_ds^cam, plus N(0, σ²) per pixel. */
std::vector<TagDetection> projectLayout(const TagLayout& layout, const PinholeCamera& camera,
                                        const Pose& ds_in_camera, double sigma, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Mat3 C = opticalToCamera();
  std::vector<TagDetection> out;
  for (const TagSpec& tag : layout.tags) {
    TagDetection d;
    d.id = tag.id;
    const std::array<Vec3, 4> corners = tagCornersInDs(tag);
    for (int k = 0; k < 4; ++k) {
      const Vec3 p = C.transpose() * (ds_in_camera.p + ds_in_camera.R() * corners[k]);
      EXPECT_TRUE(projectOptical(camera, p, &d.corners[k]));
      if (rng) d.corners[k] += sigma * Eigen::Vector2d(n(*rng), n(*rng));
    }
    out.push_back(d);
  }
  return out;
}

/** The DS seen from `range` along the camera axis, its face turned by `obliquity` in yaw. */
Pose dsFacingCamera(double range, double obliquity) {
  // The DS's +x (the tags' normal) points back at the camera (yaw π), then turned.
  return Pose(Vec3(range, 0.0, 0.0), Vec3(0.0, 0.0, M_PI + obliquity));
}

TEST(CameraModel, TheImageEdgesAreThePyramidsPlanes) {
  const CameraParams fov;
  const PinholeCamera cam = defaultCamera();
  Eigen::Vector2d px;
  // A point at azimuth α to the left (optical −x) lands on the left edge of the image.
  const Vec3 left_cam(1.0, std::tan(fov.half_angle_horizontal), 0.0);
  ASSERT_TRUE(projectOptical(cam, opticalToCamera().transpose() * left_cam, &px));
  EXPECT_NEAR(px.x(), -0.5, 1e-9);
  EXPECT_NEAR(px.y(), cam.cy, 1e-9);
  const Vec3 up_cam(1.0, 0.0, std::tan(fov.half_angle_vertical));
  ASSERT_TRUE(projectOptical(cam, opticalToCamera().transpose() * up_cam, &px));
  EXPECT_NEAR(px.y(), -0.5, 1e-9);
  EXPECT_FALSE(projectOptical(cam, Vec3(0.0, 0.0, -1.0), &px));
  EXPECT_THROW(pinholeFromFov(fov, 0, 480), std::invalid_argument);
}

TEST(TagPose, ExactCornersGiveTheExactPose) {
  const LocalizationConfig config = loadLocalizationConfig(kFile);
  const PinholeCamera cam = defaultCamera();
  for (double range : {0.8, 2.0, 4.0}) {
    for (double obliquity : {0.0, 0.5, 1.0}) {
      const Pose truth = dsFacingCamera(range, obliquity);
      const DsPoseMeasurement m =
          estimateDsPose(projectLayout(config.tags, cam, truth, 0.0, nullptr), config.tags, cam, 0.5);
      ASSERT_TRUE(m.valid);
      EXPECT_LT((m.ds_in_camera.p - truth.p).norm(), 1e-6) << range << " " << obliquity;
      EXPECT_LT(rotationAngleBetween(m.ds_in_camera.R(), truth.R()), 1e-6);
      EXPECT_LT(m.reprojection_rms, 1e-6);
      EXPECT_EQ(m.ids.size(), config.tags.tags.size());
    }
  }
  EXPECT_FALSE(estimateDsPose({}, config.tags, cam, 0.5).valid);
}

/** eᵀ Σ⁻¹ e of the 6-dof error (δp, δφ) of a pose against the truth. */
double poseNees(const Pose& truth, const Pose& estimate, const Mat6& covariance) {
  Vec6 e;
  e.head<3>() = truth.p - estimate.p;
  e.tail<3>() = logRotation(truth.R() * estimate.R().transpose());
  return e.dot(covariance.ldlt().solve(e));
}

TEST(TagPose, TheCovarianceMatchesTheErrorOfNoisyCorners) {
  // Corners with N(0, σ²) pixel noise: the 6-dof error (δp, δφ) against the covariance built
  // with the same σ has a mean NEES of 6 (χ²₆) when the covariance is right; 400 draws put the
  // mean within ±0.8 of it (about 5 standard errors of √(12/400)). A flat layout allows two poses
  // (the planar ambiguity), so the one nearer the truth of the two the detector returns is used;
  // seen obliquely it must be one of them every time, within the χ²₆ quantile of 0.9999 (27.9).
  // Head on, the tilt shows only through the perspective's second order, the error is not
  // Gaussian and the linearised covariance is optimistic: there the mean NEES is only bounded
  // by twice its nominal 6.
  const LocalizationConfig config = loadLocalizationConfig(kFile);
  const PinholeCamera cam = defaultCamera();
  const double sigma = 0.5;
  std::mt19937 rng(11);
  for (const Pose& truth : {dsFacingCamera(1.5, 0.0), dsFacingCamera(1.5, 0.6),
                            dsFacingCamera(3.0, 0.6)}) {
    double mean = 0.0;
    int alternatives = 0;
    constexpr int kDraws = 400;
    for (int i = 0; i < kDraws; ++i) {
      const DsPoseMeasurement m =
          estimateDsPose(projectLayout(config.tags, cam, truth, sigma, &rng), config.tags, cam, sigma);
      ASSERT_TRUE(m.valid);
      double d2 = poseNees(truth, m.ds_in_camera, m.covariance);
      if (m.has_alternative) {
        const double alt = poseNees(truth, m.alternative_in_camera, m.alternative_covariance);
        alternatives += alt < d2;
        d2 = std::min(d2, alt);
      }
      const bool head_on = std::abs(wrapAngle(truth.rpy.z() - M_PI)) < 1e-9;
      if (!head_on) EXPECT_LT(d2, 27.9);
      mean += d2 / kDraws;
    }
    const bool head_on = std::abs(wrapAngle(truth.rpy.z() - M_PI)) < 1e-9;
    if (head_on) {
      EXPECT_LT(mean, 12.0) << "range " << truth.p.x() << " head on";
    } else {
      EXPECT_NEAR(mean, 6.0, 0.8) << "range " << truth.p.x() << ", yaw " << truth.rpy.z();
    }
    std::printf("range %.1f yaw %.2f: mean NEES %.2f, alternative nearer in %d of %d\n",
                truth.p.x(), truth.rpy.z(), mean, alternatives, kDraws);
  }
}

TEST(TagPose, TheCovarianceGrowsWithRangeAndObliquity) {
  // One tag on the optical axis. Along the line of sight (camera x) the σ grows as r² (SPEC's
  // σ ≈ α r²): doubling the range quadruples it, to within a few percent (the tag's own depth
  // extent in an oblique view). Across it the σ grows as r.
  const LocalizationConfig config = loadLocalizationConfig(kFile);
  const PinholeCamera cam = defaultCamera();
  const TagSpec tag{0, 0.15, Pose()};
  std::vector<Vec3> corners;
  for (const Vec3& c : tagCornersInDs(tag)) corners.push_back(c);
  auto sigmas = [&](double range, double obliquity) {
    const Mat6 P = dsPoseCovariance(dsFacingCamera(range, obliquity), corners, cam, 0.5);
    return Vec6(P.diagonal().cwiseSqrt());
  };
  for (double obliquity : {0.0, 0.6}) {
    for (double r : {1.0, 2.0}) {
      EXPECT_NEAR(sigmas(2.0 * r, obliquity)(0) / sigmas(r, obliquity)(0), 4.0, 0.15) << r;
      EXPECT_NEAR(sigmas(2.0 * r, obliquity)(1) / sigmas(r, obliquity)(1), 2.0, 0.1) << r;
    }
  }
  // Obliquity: the foreshortened face fixes the range and the rotation about the line of sight
  // less well (its tilt, weakly seen head on, better).
  for (double r : {0.5, 2.0, 4.0}) {
    EXPECT_GT(sigmas(r, M_PI / 3.0)(0), 1.2 * sigmas(r, 0.0)(0)) << r;
    EXPECT_GT(sigmas(r, M_PI / 3.0)(3), 1.2 * sigmas(r, 0.0)(3)) << r;
  }
}

TEST(TagPose, TheWorldObservationComposesThePoseAndMapsTheCovariance) {
  // The camera of an AUV turned in yaw and pitch; the DS in its camera frame. The observation is
  // η_cam^world ⊗ η_ds^cam; small rotations drawn from the camera-frame covariance, mapped to
  // Euler angles by hand, have the covariance the observation states (within 10 %).
  const Pose camera_in_world(Vec3(1.0, 2.0, -3.0), Vec3(0.1, -0.2, 2.5));
  const Pose ds_in_camera(Vec3(2.0, 0.3, -0.1), Vec3(0.05, 0.1, M_PI - 0.2));
  DsPoseMeasurement m;
  m.valid = true;
  m.ds_in_camera = ds_in_camera;
  Vec6 sigma;
  sigma << 0.01, 0.02, 0.03, 0.02, 0.04, 0.01;
  m.covariance = sigma.cwiseAbs2().asDiagonal();
  const DsPoseObservation z = dsObservationInWorld(m, camera_in_world, 4.5);
  EXPECT_DOUBLE_EQ(z.stamp, 4.5);
  const Pose truth = compose(camera_in_world, ds_in_camera);
  EXPECT_LT((z.pose.p - truth.p).norm(), 1e-12);
  EXPECT_LT(rotationAngleBetween(z.pose.R(), truth.R()), 1e-12);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Mat3 sample = Mat3::Zero();
  constexpr int kDraws = 20000;
  for (int i = 0; i < kDraws; ++i) {
    const Vec3 dphi(sigma(3) * n(rng), sigma(4) * n(rng), sigma(5) * n(rng));
    const Mat3 R = Eigen::AngleAxisd(dphi.norm(), dphi.normalized()).toRotationMatrix() *
                   ds_in_camera.R();
    Vec3 d = eulerFromRotation(camera_in_world.R() * R) - truth.rpy;
    for (int k = 0; k < 3; ++k) d(k) = wrapAngle(d(k));
    sample += d * d.transpose() / kDraws;
  }
  const Mat3 stated = z.covariance.bottomRightCorner<3, 3>();
  EXPECT_LT((sample - stated).norm(), 0.1 * stated.norm()) << sample << "\n" << stated;
}

}  // namespace
}  // namespace auv_docking
