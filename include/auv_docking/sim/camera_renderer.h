#pragma once
// The simulator's camera (docs/camera.md#renderer): a pinhole image of the AprilTags on the DS,
// as the AUV camera would see them underwater. ROS-free.
//
// Each tag's printed square (white border included) is projected through the pinhole and its
// bitmap, libapriltag's own rendering of the code, drawn with an OpenCV perspective warp (bilinear,
// from a copy enlarged to about one source pixel per image pixel, blended at its edges). A tag
// is drawn only when its printed side faces the camera and every corner is in front of the near
// clip; what falls outside the image is clipped, so a tag outside the FOV leaves no pixel.
// Underwater effects, in order: contrast that falls with range (each tag's grey levels pulled
// toward the water's by exp(−c r), r the range of its centre), a Gaussian blur, and additive
// Gaussian sensor noise from a seeded generator (the same seed and poses give the same images).
// Only the tags are drawn: neither hull occludes them (docs/camera.md#renderer).
#include <array>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "auv_docking/model/kinematics.h"
#include "auv_docking/vision/camera_model.h"
#include "auv_docking/vision/camera_settings.h"
#include "auv_docking/vision/tag_layout.h"

namespace auv_docking {

class TagFamily;

/** A tag that was drawn, with its true image geometry. */
struct RenderedTag {
  int id = 0;
  /** Projected corners of the black square [px], libapriltag's order (tag_layout.h). */
  std::array<Eigen::Vector2d, 4> corners;
  /** All four corners inside the image. */
  bool whole = false;
  /** Distance from the camera to the tag's centre [m]. */
  double range = 0.0;
  /** Angle between the tag's normal and its line of sight to the camera [rad]. */
  double obliquity = 0.0;
};

struct RenderedImage {
  /** 8-bit grey image, camera.height × camera.width. */
  cv::Mat image;
  /** The tags drawn (at least partly inside the image), by layout order. */
  std::vector<RenderedTag> tags;
};

class CameraRenderer {
 public:
  /** Throws std::invalid_argument for an unknown family or an id outside it. */
  CameraRenderer(const PinholeCamera& camera, const UnderwaterRendering& rendering,
                 const TagLayout& layout, unsigned seed);
  ~CameraRenderer();
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;

  /** The image of the camera frame η_cam^world (vehicle_frames.h: x along the optical axis) with
   *  the DS body at η_ds^world. */
  RenderedImage render(const Pose& camera_in_world, const Pose& ds_in_world);
  const PinholeCamera& camera() const { return camera_; }

 private:
  /** Draw one tag onto the float image; false when it is not drawn. */
  bool drawTag(const TagSpec& tag, const cv::Mat& bitmap, const Pose& tag_in_camera,
               cv::Mat* image, RenderedTag* drawn) const;

  PinholeCamera camera_;
  UnderwaterRendering rendering_;
  TagLayout layout_;
  std::unique_ptr<TagFamily> family_;
  std::vector<cv::Mat> bitmaps_;
  cv::RNG rng_;
};

}  // namespace auv_docking
