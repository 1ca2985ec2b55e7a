// The simulator's camera (sim/camera_renderer.h) and the detector on its images
// (vision/tag_detector.h): real rendering, real libapriltag detection, real solvePnP.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "auv_docking/sim/camera_renderer.h"
#include "auv_docking/vision/localization_config.h"
#include "auv_docking/vision/tag_detector.h"

namespace auv_docking {
namespace {

const std::string kFile = std::string(AUV_DOCKING_SOURCE_DIR) + "/config/camera.yaml";

LocalizationConfig shippedConfig() { return loadLocalizationConfig(kFile); }

PinholeCamera cameraOf(const LocalizationConfig& c) {
  return pinholeFromFov(CameraParams(), c.camera.width, c.camera.height);
}

/** A layout of one tag at the DS origin. */
TagLayout oneTag(int id, double size) {
  TagLayout layout;
  layout.tags.push_back({id, size, Pose()});
  return layout;
}

/** The DS pose in the camera frame that puts `tag`'s centre at `range` on the optical axis,
 *  facing the camera, turned by `obliquity` about its vertical axis. */
Pose dsForTag(const TagSpec& tag, double range, double obliquity) {
  const Pose tag_in_camera(Vec3(range, 0.0, 0.0), Vec3(0.0, 0.0, M_PI + obliquity));
  return compose(tag_in_camera, inverse(tag.pose_in_ds));
}

/** Rotation vector of R. */
Vec3 logRotation(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

struct PoseCase {
  double range;
  double obliquity_deg;
  double size;
};

TEST(CameraDetector, ATagAtKnownPosesIsDetectedAndItsPoseRecovered) {
  // Tolerance, derived: the detector states the pose covariance Σ = σ_px² (JᵀJ)⁻¹ for corners
  // located to σ_px (detector.corner_sigma, 0.5 px: a corner fitted on edges blurred by 0.6 px,
  // with 2 grey levels of noise against a contrast of about 150). If the corners are that good,
  // the 6-dof pose error e = (δp, δφ) has eᵀ Σ⁻¹ e ~ χ²₆; the test requires it below 27.9, the
  // χ²₆ quantile of 0.9999, at every pose. The detected corners must lie within 4 σ_px of the
  // rendered ones, in libapriltag's order. Tags are sized so that the range is at most 20 times
  // their side (the usable range is about 30 times).
  const LocalizationConfig config = shippedConfig();
  const PinholeCamera camera = cameraOf(config);
  TagDetector detector(config.detector, "tag36h11");
  const double sigma = config.detector.corner_sigma;
  std::vector<PoseCase> cases;
  for (double deg : {0.0, 30.0, 45.0, 60.0}) {
    for (double r : {0.5, 1.0}) cases.push_back({r, deg, 0.05});
    for (double r : {2.0, 3.5, 5.0}) cases.push_back({r, deg, 0.25});
  }
  unsigned seed = 1;
  for (const PoseCase& c : cases) {
    const TagLayout layout = oneTag(7, c.size);
    CameraRenderer renderer(camera, config.camera.rendering, layout, seed++);
    const Pose ds_in_camera = dsForTag(layout.tags[0], c.range, c.obliquity_deg * M_PI / 180.0);
    const RenderedImage frame = renderer.render(Pose(), ds_in_camera);
    const std::string what = "range " + std::to_string(c.range) + " m, obliquity " +
                             std::to_string(c.obliquity_deg) + " deg, size " + std::to_string(c.size);
    ASSERT_EQ(frame.tags.size(), 1u) << what;
    ASSERT_TRUE(frame.tags[0].whole) << what;
    const TagDetections found = detector.detect(frame.image);
    ASSERT_EQ(found.tags.size(), 1u) << what;
    EXPECT_EQ(found.tags[0].id, 7) << what;
    double worst_corner = 0.0;
    for (int k = 0; k < 4; ++k)
      worst_corner = std::max(worst_corner, (found.tags[0].corners[k] - frame.tags[0].corners[k]).norm());
    EXPECT_LT(worst_corner, 4.0 * sigma) << what;
    const DsPoseMeasurement m = estimateDsPose(found.tags, layout, camera, sigma);
    ASSERT_TRUE(m.valid) << what;
    Vec6 e;
    e.head<3>() = ds_in_camera.p - m.ds_in_camera.p;
    e.tail<3>() = logRotation(ds_in_camera.R() * m.ds_in_camera.R().transpose());
    const double d2 = e.dot(m.covariance.ldlt().solve(e));
    EXPECT_LT(d2, 27.9) << what << ": position error " << e.head<3>().norm() << " m, attitude "
                        << e.tail<3>().norm() * 180.0 / M_PI << " deg, corner " << worst_corner;
    std::printf("%s: corner %.2f px, position %.4f m, attitude %.2f deg, NEES %.1f\n",
                what.c_str(), worst_corner, e.head<3>().norm(), e.tail<3>().norm() * 180.0 / M_PI,
                d2);
  }
}

TEST(CameraDetector, ANearRangeHintDecimatesAndAFailedDecimatedSearchIsRepeatedInFull) {
  // detector.near_decimate / near_range: a frame after a near pose is searched decimated; one
  // whose decimated search finds nothing (here a far tag behind a wrong hint) is searched again
  // at full resolution, so the hint never costs a detection.
  LocalizationConfig config = shippedConfig();
  config.detector.decimate = 1.0;
  config.detector.near_decimate = 4.0;
  config.detector.near_range = 3.0;
  const PinholeCamera camera = cameraOf(config);
  TagDetector detector(config.detector, "tag36h11");
  const TagLayout near_layout = oneTag(3, 0.05), far_layout = oneTag(3, 0.15);
  CameraRenderer near_renderer(camera, config.camera.rendering, near_layout, 5);
  CameraRenderer far_renderer(camera, config.camera.rendering, far_layout, 6);
  const RenderedImage near = near_renderer.render(Pose(), dsForTag(near_layout.tags[0], 0.6, 0.0));
  const RenderedImage far = far_renderer.render(Pose(), dsForTag(far_layout.tags[0], 4.5, 0.0));

  detector.setRangeHint(std::numeric_limits<double>::infinity());
  const TagDetections unknown = detector.detect(near.image);
  ASSERT_EQ(unknown.tags.size(), 1u);
  EXPECT_EQ(unknown.decimate, 1.0);
  detector.setRangeHint(0.6);
  const TagDetections decimated = detector.detect(near.image);
  ASSERT_EQ(decimated.tags.size(), 1u);
  EXPECT_EQ(decimated.decimate, 4.0);
  for (int k = 0; k < 4; ++k) {
    // Edges are refined on the full image: the corners agree within the corner σ.
    EXPECT_LT((decimated.tags[0].corners[k] - unknown.tags[0].corners[k]).norm(),
              config.detector.corner_sigma);
  }
  detector.setRangeHint(0.6);  // wrong: the tag is far
  const TagDetections repeated = detector.detect(far.image);
  ASSERT_EQ(repeated.tags.size(), 1u) << "the full-resolution search was not repeated";
  EXPECT_EQ(repeated.decimate, 1.0);
}

TEST(CameraDetector, TheSearchWindowFollowsTheTagsAndFallsBackToTheWholeImage) {
  // detector.window_margin: after a frame with tags the next is searched in a window around
  // them first. It finds the same tags at the same corners as the whole image does; tags that
  // left the window are found by the whole-image search of the same frame; margin 0 never
  // windows.
  LocalizationConfig config = shippedConfig();
  ASSERT_GT(config.detector.window_margin, 0.0) << "the shipped detector has a window";
  const PinholeCamera camera = cameraOf(config);
  TagDetector detector(config.detector, "tag36h11");
  DetectorSettings whole_settings = config.detector;
  whole_settings.window_margin = 0.0;
  TagDetector whole(whole_settings, "tag36h11");
  const TagLayout layout = oneTag(5, 0.15);
  CameraRenderer renderer(camera, config.camera.rendering, layout, 9);
  auto frameAt = [&](const Vec3& tag_position) {
    const Pose tag_in_camera(tag_position, Vec3(0.0, 0.0, M_PI));
    return renderer.render(Pose(), compose(tag_in_camera, inverse(layout.tags[0].pose_in_ds)));
  };
  const RenderedImage first = frameAt(Vec3(4.0, 0.0, 0.0));
  const TagDetections a = detector.detect(first.image);
  ASSERT_EQ(a.tags.size(), 1u);
  EXPECT_FALSE(a.windowed) << "no window before the first tags";
  // The next frame, 5 cm nearer and 2 cm aside: searched in the window, the same corners.
  const RenderedImage next = frameAt(Vec3(3.95, 0.02, 0.0));
  const TagDetections b = detector.detect(next.image);
  const TagDetections b_whole = whole.detect(next.image);
  ASSERT_EQ(b.tags.size(), 1u);
  ASSERT_EQ(b_whole.tags.size(), 1u);
  EXPECT_TRUE(b.windowed);
  EXPECT_FALSE(b_whole.windowed);
  EXPECT_EQ(b.tags[0].id, 5);
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT((b.tags[0].corners[k] - b_whole.tags[0].corners[k]).norm(), config.detector.corner_sigma)
        << "corner " << k << " in the window's pixels, not the image's";
    EXPECT_LT((b.tags[0].corners[k] - next.tags[0].corners[k]).norm(), 4.0 * config.detector.corner_sigma);
  }
  // The tag jumps to the image's side, out of the window: the whole image finds it.
  const RenderedImage jumped = frameAt(Vec3(4.0, 2.0, 0.0));
  ASSERT_EQ(jumped.tags.size(), 1u);
  ASSERT_TRUE(jumped.tags[0].whole);
  const TagDetections c = detector.detect(jumped.image);
  ASSERT_EQ(c.tags.size(), 1u) << "the whole-image search after an empty window";
  EXPECT_FALSE(c.windowed);
  EXPECT_LT((c.tags[0].corners[0] - jumped.tags[0].corners[0]).norm(), 4.0 * config.detector.corner_sigma);
  // And the window follows it there.
  EXPECT_TRUE(detector.detect(jumped.image).windowed);
  detector.resetWindow();
  EXPECT_FALSE(detector.detect(jumped.image).windowed);
  EXPECT_FALSE(whole.detect(jumped.image).windowed);
  EXPECT_FALSE(whole.detect(jumped.image).windowed);
}

/** Rendering without blur and noise, so that an empty image is exactly the water's level. */
UnderwaterRendering clean(const LocalizationConfig& c) {
  UnderwaterRendering r = c.camera.rendering;
  r.blur_sigma = 0.0;
  r.noise_sigma = 0.0;
  return r;
}

/** Pixels that differ from the water's grey level. */
int tagPixels(const cv::Mat& image, double background) {
  cv::Mat diff;
  cv::absdiff(image, cv::Scalar(background), diff);
  return cv::countNonZero(diff > 1);
}

TEST(CameraRenderer, ATagOutsideTheFovOrBehindTheCameraIsNotRendered) {
  const LocalizationConfig config = shippedConfig();
  const PinholeCamera camera = cameraOf(config);
  const UnderwaterRendering r = clean(config);
  const TagLayout layout = oneTag(3, 0.2);
  CameraRenderer renderer(camera, r, layout, 1);
  const CameraParams fov;
  // In view: drawn whole.
  const RenderedImage seen = renderer.render(Pose(), dsForTag(layout.tags[0], 2.0, 0.0));
  ASSERT_EQ(seen.tags.size(), 1u);
  EXPECT_TRUE(seen.tags[0].whole);
  EXPECT_GT(tagPixels(seen.image, r.background), 1000);
  // Beside the FOV: the tag's centre at an azimuth 10° beyond α, its near edge still outside.
  const double az = fov.half_angle_horizontal + 10.0 * M_PI / 180.0;
  const Pose beside(Vec3(2.0 * std::cos(az), 2.0 * std::sin(az), 0.0), Vec3(0.0, 0.0, M_PI + az));
  const RenderedImage side = renderer.render(Pose(), beside);
  EXPECT_TRUE(side.tags.empty());
  EXPECT_EQ(tagPixels(side.image, r.background), 0);
  // Above the FOV: elevation 10° beyond β.
  const double el = fov.half_angle_vertical + 10.0 * M_PI / 180.0;
  const Pose above(Vec3(2.0 * std::cos(el), 0.0, 2.0 * std::sin(el)), Vec3(0.0, -el, M_PI));
  EXPECT_EQ(tagPixels(renderer.render(Pose(), above).image, r.background), 0);
  // Behind the camera, facing it: nothing, not even a mirrored image.
  const Pose behind(Vec3(-2.0, 0.0, 0.0), Vec3::Zero());
  const RenderedImage back = renderer.render(Pose(), behind);
  EXPECT_TRUE(back.tags.empty());
  EXPECT_EQ(tagPixels(back.image, r.background), 0);
  // In front but turned away (the camera sees the tag's back): nothing.
  const Pose away(Vec3(2.0, 0.0, 0.0), Vec3::Zero());
  EXPECT_EQ(tagPixels(renderer.render(Pose(), away).image, r.background), 0);
  // Half out at the left edge: drawn, not whole, and clipped to the image.
  const double half = fov.half_angle_horizontal;
  const Pose edge(Vec3(2.0 * std::cos(half), 2.0 * std::sin(half), 0.0), Vec3(0.0, 0.0, M_PI));
  const RenderedImage cut = renderer.render(Pose(), edge);
  ASSERT_EQ(cut.tags.size(), 1u);
  EXPECT_FALSE(cut.tags[0].whole);
  EXPECT_GT(tagPixels(cut.image, r.background), 100);
}

TEST(CameraRenderer, TheCameraPoseInTheWorldIsHonoured) {
  // The same relative geometry seen from an AUV turned and displaced in the world gives the same
  // image (noise off) as from the origin.
  const LocalizationConfig config = shippedConfig();
  const PinholeCamera camera = cameraOf(config);
  CameraRenderer a(camera, clean(config), config.tags, 1), b(camera, clean(config), config.tags, 1);
  const Pose ds_in_camera = dsForTag(config.tags.tags[0], 1.5, 0.3);
  const Pose camera_in_world(Vec3(3.0, -1.0, -4.0), Vec3(0.1, 0.2, 2.0));
  const cv::Mat here = a.render(Pose(), ds_in_camera).image;
  const cv::Mat there = b.render(camera_in_world, compose(camera_in_world, ds_in_camera)).image;
  EXPECT_LE(cv::norm(here, there, cv::NORM_INF), 1.0);
}

TEST(CameraRenderer, NoiseIsSeededAndContrastFallsWithRange) {
  const LocalizationConfig config = shippedConfig();
  const PinholeCamera camera = cameraOf(config);
  const TagLayout layout = oneTag(5, 0.2);
  const Pose ds = dsForTag(layout.tags[0], 2.0, 0.0);
  CameraRenderer a(camera, config.camera.rendering, layout, 42), b(camera, config.camera.rendering, layout, 42),
      c(camera, config.camera.rendering, layout, 43);
  const cv::Mat ia = a.render(Pose(), ds).image;
  EXPECT_EQ(cv::norm(ia, b.render(Pose(), ds).image, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(ia, c.render(Pose(), ds).image, cv::NORM_INF), 0.0);
  // Without noise, a tag's white cells come out at w(r) = b + (w₀ − b) exp(−c r): the brightest
  // pixel of a frontal tag at 1 m and at 4 m (cells large enough to keep their level).
  UnderwaterRendering r = clean(config);
  CameraRenderer d(camera, r, layout, 1);
  for (double range : {1.0, 4.0}) {
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(d.render(Pose(), dsForTag(layout.tags[0], range, 0.0)).image, &lo, &hi);
    const double expected = r.background + (r.tag_white - r.background) * std::exp(-r.attenuation * range);
    EXPECT_NEAR(hi, expected, 1.0) << range;
  }
}

TEST(CameraRenderer, EveryIdOfTheFamilyIsDrawnSoThatTheDetectorReadsIt) {
  // The bitmaps come from libapriltag's code table: a sample of ids across the family, each
  // drawn and decoded as itself.
  const LocalizationConfig config = shippedConfig();
  const PinholeCamera camera = cameraOf(config);
  TagDetector detector(config.detector, "tag36h11");
  for (int id = 0; id < 587; id += 37) {
    const TagLayout layout = oneTag(id, 0.1);
    CameraRenderer renderer(camera, config.camera.rendering, layout, id);
    const TagDetections found = detector.detect(renderer.render(Pose(), dsForTag(layout.tags[0], 1.0, 0.2)).image);
    ASSERT_EQ(found.tags.size(), 1u) << "id " << id;
    EXPECT_EQ(found.tags[0].id, id);
  }
  EXPECT_THROW(CameraRenderer(camera, config.camera.rendering, oneTag(587, 0.1), 1), std::out_of_range);
  TagLayout other = oneTag(0, 0.1);
  other.family = "tag16h5";
  EXPECT_THROW(CameraRenderer(camera, config.camera.rendering, other, 1), std::invalid_argument);
}

TEST(CameraDetector, TheShippedLayoutGivesTheDsPoseOnTheApproach) {
  // The default tags, seen from the AUV camera on the docking axis from 4 m down to the docked
  // pose's range (the camera 0.52 m from the face): the DS pose within the χ²₆ quantile of 0.9999 of its covariance, the nearer of
  // the planar pair.
  const LocalizationConfig config = shippedConfig();
  const PinholeCamera camera = cameraOf(config);
  CameraRenderer renderer(camera, config.camera.rendering, config.tags, 9);
  TagDetector detector(config.detector, "tag36h11");
  for (double x : {4.0, 2.5, 1.5, 1.0, 0.52}) {
    // The camera on the DS's x axis looking back at its face (yaw π), a little off in yaw.
    const Pose camera_in_ds(Vec3(0.23 + x, 0.0, 0.0), Vec3(0.0, 0.0, M_PI + 0.05));
    const Pose ds_in_camera = inverse(camera_in_ds);
    const RenderedImage frame = renderer.render(Pose(), ds_in_camera);
    const TagDetections found = detector.detect(frame.image);
    const DsPoseMeasurement m = estimateDsPose(found.tags, config.tags, camera, config.detector.corner_sigma);
    ASSERT_TRUE(m.valid) << x;
    auto nees = [&](const Pose& est, const Mat6& P) {
      Vec6 e;
      e.head<3>() = ds_in_camera.p - est.p;
      e.tail<3>() = logRotation(ds_in_camera.R() * est.R().transpose());
      return e.dot(P.ldlt().solve(e));
    };
    double d2 = nees(m.ds_in_camera, m.covariance);
    if (m.has_alternative) d2 = std::min(d2, nees(m.alternative_in_camera, m.alternative_covariance));
    EXPECT_LT(d2, 27.9) << "range " << x << " m to the face";
    // The far tag at every range; within 25 times their side the small ones too.
    EXPECT_EQ(m.ids.front(), 0) << x;
    if (x <= 1.0) EXPECT_EQ(m.ids.size(), 3u) << x;
  }
}

}  // namespace
}  // namespace auv_docking
