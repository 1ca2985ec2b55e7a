#include "auv_docking/sim/camera_renderer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "auv_docking/vision/tag_family.h"

namespace auv_docking {

namespace {

/** Largest enlargement of a bitmap cell [source px per cell]. */
constexpr int kMaxCellPixels = 64;

}  // namespace

CameraRenderer::CameraRenderer(const PinholeCamera& camera, const UnderwaterRendering& rendering,
                               const TagLayout& layout, unsigned seed)
    : camera_(camera), rendering_(rendering), layout_(layout),
      family_(std::make_unique<TagFamily>(layout.family)), rng_(seed) {
  if (camera_.width < 1 || camera_.height < 1)
    throw std::invalid_argument("CameraRenderer: the image must be at least 1 x 1 px");
  for (const TagSpec& tag : layout_.tags) bitmaps_.push_back(family_->bitmap(tag.id));
}

CameraRenderer::~CameraRenderer() = default;

bool CameraRenderer::drawTag(const TagSpec& tag, const cv::Mat& bitmap, const Pose& tag_in_camera,
                             cv::Mat* image, RenderedTag* drawn) const {
  const Mat3 C = opticalToCamera();
  const Mat3 R_cam_tag = tag_in_camera.R();
  // Seen from behind (the camera on the back side of the face): not drawn.
  const Vec3 to_camera = -tag_in_camera.p;
  const double facing = R_cam_tag.col(0).dot(to_camera);
  if (!(facing > 0.0)) return false;
  // The printed square in cell coordinates (u along the columns, v along the rows, 0..N) and in
  // the tag frame: columns along +y, rows along −z (tag_layout.h).
  const int N = family_->totalWidth();
  const double printed = tag.size * N / family_->widthAtBorder();
  auto cellToTag = [&](double u, double v) {
    return Vec3(0.0, -0.5 * printed + u * printed / N, 0.5 * printed - v * printed / N);
  };
  const double cells[4][2] = {{0.0, 0.0}, {double(N), 0.0}, {double(N), double(N)}, {0.0, double(N)}};
  std::vector<cv::Point2f> src(4), dst(4);
  double longest = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Vec3 p_opt = C.transpose() * (tag_in_camera.p + R_cam_tag * cellToTag(cells[k][0], cells[k][1]));
    if (!(p_opt.z() >= rendering_.near_clip)) return false;
    Eigen::Vector2d px;
    projectOptical(camera_, p_opt, &px);
    dst[k] = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
  }
  for (int k = 0; k < 4; ++k) longest = std::max(longest, cv::norm(dst[(k + 1) % 4] - dst[k]));
  // The pixels the quad covers, clipped to the image; nothing left means outside the FOV.
  const cv::Rect box = cv::boundingRect(dst) + cv::Size(2, 2) - cv::Point(1, 1);
  const cv::Rect roi = box & cv::Rect(0, 0, camera_.width, camera_.height);
  if (roi.area() <= 0) return false;
  // Source: the bitmap enlarged to about one pixel per image pixel, its levels attenuated.
  const int k = std::clamp(static_cast<int>(std::ceil(longest / N)), 1, kMaxCellPixels);
  const double range = tag_in_camera.p.norm();
  const double fade = std::exp(-rendering_.attenuation * range);
  cv::Mat big;
  cv::resize(bitmap, big, cv::Size(N * k, N * k), 0, 0, cv::INTER_NEAREST);
  cv::Mat levels;
  big.convertTo(levels, CV_32F, (rendering_.tag_white - rendering_.tag_black) / 255.0 * fade,
                rendering_.background + (rendering_.tag_black - rendering_.background) * fade);
  // Source pixel i has its centre at cell coordinate (i + 0.5)/k.
  for (int c = 0; c < 4; ++c)
    src[c] = cv::Point2f(static_cast<float>(cells[c][0] * k - 0.5), static_cast<float>(cells[c][1] * k - 0.5));
  cv::Mat M = cv::getPerspectiveTransform(src, dst);
  const cv::Mat shift = (cv::Mat_<double>(3, 3) << 1, 0, -roi.x, 0, 1, -roi.y, 0, 0, 1);
  M = shift * M;
  cv::Mat patch, alpha;
  cv::warpPerspective(levels, patch, M, roi.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0.0);
  cv::warpPerspective(cv::Mat(levels.size(), CV_32F, cv::Scalar(1.0)), alpha, M, roi.size(),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0.0);
  // patch is premultiplied by alpha (the border is 0): blend over the water.
  cv::Mat target = (*image)(roi);
  const cv::Mat blended = target.mul(1.0 - alpha) + patch;
  blended.copyTo(target);
  // The black square's corners, libapriltag's order, for the caller's ground truth.
  drawn->id = tag.id;
  drawn->range = range;
  drawn->obliquity = std::acos(std::clamp(facing / std::max(range, 1e-12), -1.0, 1.0));
  drawn->whole = true;
  const std::array<Vec3, 4> corners = tagCornersInTag(tag.size);
  for (int c = 0; c < 4; ++c) {
    const Vec3 p_opt = C.transpose() * (tag_in_camera.p + R_cam_tag * corners[c]);
    projectOptical(camera_, p_opt, &drawn->corners[c]);
    drawn->whole = drawn->whole && insideImage(camera_, drawn->corners[c]);
  }
  return true;
}

RenderedImage CameraRenderer::render(const Pose& camera_in_world, const Pose& ds_in_world) {
  cv::Mat image(camera_.height, camera_.width, CV_32F, cv::Scalar(rendering_.background));
  RenderedImage out;
  const Pose ds_in_camera = compose(inverse(camera_in_world), ds_in_world);
  for (std::size_t i = 0; i < layout_.tags.size(); ++i) {
    const TagSpec& tag = layout_.tags[i];
    RenderedTag drawn;
    if (drawTag(tag, bitmaps_[i], compose(ds_in_camera, tag.pose_in_ds), &image, &drawn))
      out.tags.push_back(drawn);
  }
  if (rendering_.blur_sigma > 0.0)
    cv::GaussianBlur(image, image, cv::Size(0, 0), rendering_.blur_sigma);
  if (rendering_.noise_sigma > 0.0) {
    cv::Mat noise(image.size(), CV_32F);
    rng_.fill(noise, cv::RNG::NORMAL, 0.0, rendering_.noise_sigma);
    image += noise;
  }
  image.convertTo(out.image, CV_8U);
  return out;
}

}  // namespace auv_docking
