#pragma once
// The pinhole model of a vehicle camera (docs/camera.md): the image that spans the FOV pyramid of
// model/fov.h, and the two camera frames. The package's camera frame (vehicle_frames.h) has its
// axes parallel to the body (x along the optical axis, y left, z up); the optical frame is
// OpenCV's (x right, y down, z along the optical axis). Pixel centres are at integer
// coordinates, as in OpenCV and libapriltag.
#include "auv_docking/model/fov.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

struct PinholeCamera {
  /** Image width [px]. */
  int width = 640;
  /** Image height [px]. */
  int height = 480;
  /** Focal lengths [px]. */
  double fx = 381.4;
  double fy = 384.1;
  /** Principal point [px]. */
  double cx = 319.5;
  double cy = 239.5;
};

/** The camera whose image spans the pyramid of `fov`: fx = (w/2)/tan α, fy = (h/2)/tan β, the
 *  principal point at the image centre, so that the image edges are the pyramid's lateral
 *  planes (4.6)-(4.7). Throws std::invalid_argument for a size < 1. */
PinholeCamera pinholeFromFov(const CameraParams& fov, int width, int height);

/** Rotation taking optical-frame vectors to the package's camera frame. */
Mat3 opticalToCamera();

/** Pixel coordinates of a point given in the optical frame; false (pixel untouched) when its
 *  depth z is not positive. */
bool projectOptical(const PinholeCamera& camera, const Vec3& p_optical, Eigen::Vector2d* pixel);

/** True when the pixel lies inside the image (the pixels' outer edges: [−0.5, w − 0.5]). */
bool insideImage(const PinholeCamera& camera, const Eigen::Vector2d& pixel);

}  // namespace auv_docking
