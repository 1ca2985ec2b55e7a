#pragma once
// The AUV camera's image settings (config/camera.yaml, `camera:`): resolution, rate and latency,
// and the underwater look of the simulator's rendered image.
namespace auv_docking {

/** How the simulator's camera renders water (sim/camera_renderer.h); a real camera ignores it. */
struct UnderwaterRendering {
  /** Grey level of the water behind the tags, in [0, 255]. */
  double background = 40.0;
  /** Grey levels of a tag's white and black cells seen from zero range, in [0, 255]. */
  double tag_white = 210.0;
  double tag_black = 20.0;
  /** Contrast loss with range c [1/m]: a tag at range r shows its levels pulled toward the
   *  background by the factor exp(−c r). >= 0. */
  double attenuation = 0.15;
  /** σ of the Gaussian blur [px] (optics, scattering); 0 = none. */
  double blur_sigma = 0.6;
  /** σ of the additive Gaussian sensor noise [grey levels]; >= 0. */
  double noise_sigma = 2.0;
  /** Tags with a corner nearer than this depth along the optical axis are not drawn [m]; > 0. */
  double near_clip = 0.02;
};

struct CameraSettings {
  /** Image width and height [px]; the FOV is the vehicle file's camera. */
  int width = 640;
  int height = 480;
  /** Frame rate [Hz]. */
  double rate = 10.0;
  /** Time from exposure to the DS pose reaching the estimator [s]; the pose carries the
   *  exposure stamp. */
  double latency = 0.07;
  UnderwaterRendering rendering;
};

}  // namespace auv_docking
