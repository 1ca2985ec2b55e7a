// camera_bench: the simulator's camera, the AprilTag detector and the DS pose on an approach
// along the docking axis, as a table: per range bin, the share of frames with a pose, the pose
// error against the truth and the detection time (median per bin, and median and p99 over all
// frames), each frame detected twice: with the search window of the frame before it (5 cm
// farther out, a tenth of a second earlier on an approach at 0.5 m/s) and on the whole image.
//
//   camera_bench [--vehicle FILE] [--camera FILE] [--frames N] [--seed N]
//
// The AUV is placed at random along the docking axis from the docked pose out to 5 m, with a
// lateral offset and a yaw error of a few degrees, and the camera renders the DS's tags from its
// camera pose. Exit code 1 on a ConfigError, 2 on bad command-line arguments.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "auv_docking/config/command_line.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/statistics.h"
#include "auv_docking/sim/camera_renderer.h"
#include "auv_docking/sim/vehicle_frames.h"
#include "auv_docking/vision/localization_config.h"
#include "auv_docking/vision/tag_detector.h"

using namespace auv_docking;

namespace {

std::string sourceFile(const std::string& relative) {
  if (std::ifstream(relative).good()) return relative;
  const std::string here = __FILE__;
  const std::size_t slash = here.rfind("/src/tools/");
  return slash == std::string::npos ? relative : here.substr(0, slash) + "/" + relative;
}

struct Sample {
  double range = 0.0;
  bool valid = false;
  double position_error = 0.0;
  double attitude_error = 0.0;
  double time_window = 0.0;  // [s], detector.window_margin of the camera file
  double time_whole = 0.0;   // [s], the whole image
};

void printTable(const std::vector<Sample>& samples) {
  const double edges[] = {0.0, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0};
  std::printf("%-12s %7s %9s %13s %13s %14s %15s %15s\n", "range [m]", "frames", "with pose",
              "pos err med", "pos err p95", "att err med", "window med", "whole med");
  std::vector<double> window, whole;
  for (const Sample& s : samples) {
    window.push_back(1e3 * s.time_window);
    whole.push_back(1e3 * s.time_whole);
  }
  for (int b = 0; b + 1 < static_cast<int>(std::size(edges)); ++b) {
    std::vector<double> pos, att, tw, ti;
    int n = 0;
    for (const Sample& s : samples) {
      if (s.range < edges[b] || s.range >= edges[b + 1]) continue;
      ++n;
      tw.push_back(1e3 * s.time_window);
      ti.push_back(1e3 * s.time_whole);
      if (!s.valid) continue;
      pos.push_back(s.position_error);
      att.push_back(s.attitude_error);
    }
    if (n == 0) continue;
    std::printf("%4.2f - %4.2f  %7d %8.1f%% %10.2f mm %10.2f mm %10.3f deg %12.2f ms %12.2f ms\n",
                edges[b], edges[b + 1], n, 100.0 * pos.size() / n, 1e3 * quantile(pos, 0.5),
                1e3 * quantile(pos, 0.95), quantile(att, 0.5), quantile(tw, 0.5), quantile(ti, 0.5));
  }
  std::printf("detection time per frame with the window: median %.2f ms, p99 %.2f ms, max %.2f ms\n",
              quantile(window, 0.5), quantile(window, 0.99), maxOf(window));
  std::printf("detection time per frame, whole image:    median %.2f ms, p99 %.2f ms, max %.2f ms "
              "(%zu frames)\n", quantile(whole, 0.5), quantile(whole, 0.99), maxOf(whole),
              samples.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::string vehicle_file = sourceFile("config/bluerov2_heavy.yaml");
  std::string camera_file = sourceFile("config/camera.yaml");
  int frames = 400;
  int seed = 1;
  CommandLine cl("camera_bench", "[options]",
                 "The camera, the AprilTag detector and the DS pose on an approach: detection rate, "
                 "pose error per range and detection time.");
  cl.text("--vehicle", &vehicle_file, "FILE", "vehicle file (default config/bluerov2_heavy.yaml)")
      .text("--camera", &camera_file, "FILE", "camera file (default config/camera.yaml)")
      .integer("--frames", &frames, "N", "frames to render (default 400)", 1)
      .integer("--seed", &seed, "N", "seed of the poses and the image noise (default 1)", 0);
  cl.parseOrExit(argc, argv);
  VehicleConfig vehicle;
  LocalizationConfig loc;
  try {
    vehicle = loadVehicleConfig(vehicle_file);
    loc = loadLocalizationConfig(camera_file);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  const PinholeCamera camera = pinholeFromFov(vehicle.camera, loc.camera.width, loc.camera.height);
  CameraRenderer renderer(camera, loc.camera.rendering, loc.tags, static_cast<unsigned>(seed));
  TagDetector detector(loc.detector, loc.tags.family);
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::uniform_real_distribution<double> along(0.0, 4.5), lateral(-0.15, 0.15), yaw(-0.1, 0.1);
  const Pose dp_in_ds = vehicle.docking.dockedPoseInDs();
  const Vec12 x_ds = Vec12::Zero();
  std::vector<Sample> samples;
  for (int i = 0; i < frames; ++i) {
    Vec12 x_auv = Vec12::Zero();
    x_auv.head<3>() = dp_in_ds.p + Vec3(along(rng), lateral(rng), lateral(rng));
    x_auv.segment<3>(3) = dp_in_ds.rpy + Vec3(0.0, 0.0, yaw(rng));
    Vec12 x_before = x_auv;
    x_before(0) += 0.05;  // the frame before, on an approach along the docking axis
    const Pose cam = auvFrames(x_auv, vehicle.docking, vehicle.camera).camera;
    const Pose cam_before = auvFrames(x_before, vehicle.docking, vehicle.camera).camera;
    const Pose ds = poseOf(x_ds);
    const RenderedImage image = renderer.render(cam, ds);
    const RenderedImage before = renderer.render(cam_before, ds);
    // The range hint of an approach, where the previous frame's pose is a tenth of a second
    // away: the frames here are independent poses, so the hint is this one's true range.
    detector.setRangeHint(compose(inverse(cam), ds).p.norm());
    detector.resetWindow();
    detector.detect(before.image);  // its tags set the window
    const TagDetections found = detector.detect(image.image);
    detector.resetWindow();
    const TagDetections whole = detector.detect(image.image);
    const DsPoseMeasurement m = estimateDsPose(found.tags, loc.tags, camera, loc.detector.corner_sigma);
    const Pose truth = compose(inverse(cam), ds);
    Sample s;
    s.range = truth.p.norm();
    s.valid = m.valid;
    s.time_window = found.detection_time;
    s.time_whole = whole.detection_time;
    if (m.valid) {
      s.position_error = (m.ds_in_camera.p - truth.p).norm();
      s.attitude_error = rotationAngleBetween(m.ds_in_camera.R(), truth.R()) * 180.0 / M_PI;
    }
    samples.push_back(s);
  }
  printTable(samples);
  return 0;
}
