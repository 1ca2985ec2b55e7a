#include "auv_docking/vision/camera_model.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace auv_docking {

PinholeCamera pinholeFromFov(const CameraParams& fov, int width, int height) {
  if (width < 1 || height < 1)
    throw std::invalid_argument("camera image size must be at least 1 x 1 px, got " +
                                std::to_string(width) + " x " + std::to_string(height));
  PinholeCamera camera;
  camera.width = width;
  camera.height = height;
  // The image's outer pixel edges (−0.5 and w − 0.5) lie on the pyramid's lateral planes.
  camera.fx = 0.5 * width / std::tan(fov.half_angle_horizontal);
  camera.fy = 0.5 * height / std::tan(fov.half_angle_vertical);
  camera.cx = 0.5 * (width - 1);
  camera.cy = 0.5 * (height - 1);
  return camera;
}

Mat3 opticalToCamera() {
  // Columns: the optical x (right), y (down), z (forward) in the camera frame (x fwd, y left, z up).
  Mat3 C;
  C << 0.0, 0.0, 1.0,
      -1.0, 0.0, 0.0,
       0.0, -1.0, 0.0;
  return C;
}

bool projectOptical(const PinholeCamera& camera, const Vec3& p, Eigen::Vector2d* pixel) {
  if (!(p.z() > 0.0)) return false;
  *pixel = Eigen::Vector2d(camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy);
  return true;
}

bool insideImage(const PinholeCamera& camera, const Eigen::Vector2d& pixel) {
  return pixel.x() >= -0.5 && pixel.x() <= camera.width - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() <= camera.height - 0.5;
}

}  // namespace auv_docking
