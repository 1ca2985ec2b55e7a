#include "auv_docking/config/vehicle_config.h"

#include <cmath>
#include <string>

#include <Eigen/SVD>
#include <limits>
#include <stdexcept>

namespace auv_docking {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDegToRad = M_PI / 180.0;

/** A required list of finite numbers, each strictly greater than zero. */
Eigen::VectorXd positiveVector(YamlMap& map, const std::string& key, int size) {
  const Eigen::VectorXd v = map.getVector(key, size, -kInf, kInf);
  for (int i = 0; i < size; ++i) {
    if (!(v(i) > 0.0))
      map.fail(key + "[" + std::to_string(i) + "]", "must be > 0, got " + formatNumber(v(i)));
  }
  return v;
}

/** Damping coefficients: the decision in docs/decisions.md#vehicle-model is positive D, so a
 *  negative entry is most likely the UUV Simulator sign convention copied from Table 5.1. */
Vec6 dampingVector(YamlMap& map, const std::string& key) {
  const Eigen::VectorXd v = map.getVector(key, 6, -kInf, kInf);
  for (int i = 0; i < 6; ++i) {
    if (v(i) < 0.0)
      map.fail(key + "[" + std::to_string(i) + "]",
               "must be >= 0, got " + formatNumber(v(i)) +
                   " (damping is positive, docs/model.md; Table 5.1 prints the UUV Simulator's "
                        "negative convention)");
  }
  return v;
}

/** A pose (x, y, z [m], roll, pitch, yaw [rad]) given as a 6-list. */
Pose poseFrom(YamlMap& map, const std::string& key) {
  const Eigen::VectorXd v = map.getVector(key, 6, -kInf, kInf);
  for (int i = 3; i < 6; ++i) {
    if (std::abs(v(i)) > 2.0 * M_PI + 1e-9)
      map.fail(key + "[" + std::to_string(i) + "]",
               "angles are in radians and must be in [-2pi, 2pi], got " + formatNumber(v(i)));
  }
  return Pose::fromVec6(v);
}

CameraParams parseCamera(YamlMap map) {
  CameraParams camera;
  camera.position_in_body = map.getVector("position", 3, -10.0, 10.0);
  // Half apertures of the FOV pyramid (4.6): a pyramid needs 0 < angle < 90°.
  for (const char* key : {"half_angle_horizontal_deg", "half_angle_vertical_deg"}) {
    const double deg = map.getDouble(key);
    if (!(deg > 0.0 && deg < 90.0))
      map.fail(key, "must be in (0, 90) degrees, got " + formatNumber(deg));
    (std::string(key) == "half_angle_horizontal_deg" ? camera.half_angle_horizontal
                                                     : camera.half_angle_vertical) =
        deg * kDegToRad;
  }
  map.finish();
  return camera;
}

DockingGeometry parseDocking(YamlMap map) {
  DockingGeometry docking;
  docking.auv_connector_in_auv = poseFrom(map, "auv_connector_in_auv");
  docking.ds_connector_in_ds = poseFrom(map, "ds_connector_in_ds");
  docking.auv_connector_in_ds_connector = poseFrom(map, "auv_connector_in_ds_connector");
  docking.dock_tolerance = map.getPositive("dock_tolerance", 1.0);
  map.finish();
  return docking;
}

ReceptacleGeometry parseReceptacle(YamlMap map) {
  ReceptacleGeometry r;
  r.mouth_radius = map.getPositive("mouth_radius", 1.0);
  r.throat_radius = map.getPositive("throat_radius", 1.0);
  if (!(r.throat_radius < r.mouth_radius))
    map.fail("throat_radius", "must be smaller than mouth_radius (" + formatNumber(r.mouth_radius) +
                                  "), got " + formatNumber(r.throat_radius));
  r.length = map.getPositive("length", 2.0);
  r.wall_thickness = map.getPositive("wall_thickness", 0.2);
  r.segments = map.getInt("segments", 6, 64);
  r.seat_width = map.getPositive("seat_width", 1.0);
  if (!(r.seat_width > 2.0 * r.throat_radius))
    map.fail("seat_width", "must exceed the throat diameter (" + formatNumber(2.0 * r.throat_radius) +
                               ") so that the seat closes the throat, got " + formatNumber(r.seat_width));
  map.finish();
  return r;
}

ContactSettings parseContact(YamlMap map) {
  ContactSettings c;
  c.friction = map.getDouble("friction", 0.0, 10.0);
  c.restitution = map.getDouble("restitution", 0.0, 1.0);
  c.restitution_min_speed = map.getDouble("restitution_min_speed", 0.0, 10.0);
  c.stiffness = map.getPositive("stiffness", 1e9);
  c.damping = map.getDouble("damping", 0.0, 1e9);
  map.finish();
  return c;
}

LatchSettings parseLatch(YamlMap map) {
  LatchSettings l;
  l.radius = map.getPositive("radius", 1.0);
  l.speed = map.getPositive("speed", 10.0);
  const double deg = map.getDouble("angle_deg");
  if (!(deg > 0.0 && deg <= 180.0))
    map.fail("angle_deg", "must be in (0, 180] degrees, got " + formatNumber(deg));
  l.angle = deg * kDegToRad;
  map.finish();
  return l;
}

/** The collision map, checked against the connectors: the probe must stand out of the hull up to
 *  the AUV connector and fit into the throat, and the funnel must sit beyond a hull face. */
CollisionConfig parseCollision(YamlMap map, const DockingGeometry& docking) {
  CollisionConfig c;
  CollisionGeometry& g = c.geometry;
  g.hull_size = positiveVector(map, "hull_size", 3);
  g.hull_center = map.getVector("hull_center", 3, -10.0, 10.0);
  g.probe_radius = map.getPositive("probe_radius", 0.5);
  g.receptacle = parseReceptacle(map.getMap("receptacle"));
  if (!(g.probe_radius < g.receptacle.throat_radius))
    map.fail("probe_radius", "must be smaller than receptacle.throat_radius (" +
                                 formatNumber(g.receptacle.throat_radius) +
                                 ": the probe must fit into the throat), got " +
                                 formatNumber(g.probe_radius));
  try {
    probeCapsule(g, docking.auv_connector_in_auv.p);
  } catch (const std::invalid_argument& e) {
    map.fail("hull_size", std::string("the probe cannot be built to docking.auv_connector_in_auv: ") +
                                 e.what());
  }
  try {
    funnelAxis(g, docking.ds_connector_in_ds.p);
  } catch (const std::invalid_argument& e) {
    map.fail("hull_size", std::string("the funnel cannot be built at docking.ds_connector_in_ds: ") +
                               e.what());
  }
  c.contact = parseContact(map.getMap("contact"));
  {
    YamlMap latch_map = map.getMap("latch");
    c.latch = parseLatch(latch_map);
    const double play = probePlayAtSeat(g);
    if (!(c.latch.radius > play))
      latch_map.fail("radius", "must exceed the probe's play at the seat (" + formatNumber(play) +
                                   " m from receptacle and probe_radius), or a seated probe off the "
                                   "axis never latches, got " + formatNumber(c.latch.radius));
  }
  map.finish();
  return c;
}

}  // namespace

VehicleConfig parseVehicleConfig(YamlMap map) {
  VehicleConfig config;
  VehicleParams& p = config.params;
  // Table 5.1 (docs/model.md).
  p.mass = map.getPositive("mass");
  p.inertia = positiveVector(map, "inertia", 3);
  p.added_mass = map.getVector("added_mass", 6, 0.0, kInf);
  p.linear_damping = dampingVector(map, "linear_damping");
  p.quadratic_damping = dampingVector(map, "quadratic_damping");
  // Restoring forces (2.7).
  p.weight = map.getDouble("weight", 0.0, kInf);
  p.buoyancy = map.getDouble("buoyancy", 0.0, kInf);
  p.r_g = map.getVector("r_g", 3, -10.0, 10.0);
  p.r_b = map.getVector("r_b", 3, -10.0, 10.0);
  // Thrusters (5.1), (4.10).
  p.tcm = map.getMatrix("tcm", 6, 8, -100.0, 100.0);
  {
    // Every body-frame wrench must be reachable: the stabilising law and the thrust allocation
    // invert T Tᵀ, which a rank-deficient T (a zero row, two thrusters written as zero columns
    // of a 6-thruster vehicle) makes singular.
    const Eigen::JacobiSVD<Mat6x8> svd(p.tcm);
    const Vec6 sv = svd.singularValues();
    const int rank = static_cast<int>((sv.array() > 1e-6 * sv(0)).count());
    if (!(sv(0) > 0.0) || rank < 6)
      map.fail("tcm", "must have rank 6 (every body-frame force and moment reachable), got rank " +
                          std::to_string(sv(0) > 0.0 ? rank : 0) + " (singular values " +
                          formatNumber(sv(0)) + " ... " + formatNumber(sv(5)) + ")");
  }
  p.thrust_min = map.getDouble("thrust_min");
  p.thrust_max = map.getDouble("thrust_max");
  if (!(p.thrust_min < p.thrust_max))
    map.fail("thrust_max", "must be greater than thrust_min (" + formatNumber(p.thrust_min) +
                               "), got " + formatNumber(p.thrust_max));
  // The MPC's first guess is zero thrust (docs/ocp.md#pipeline), so zero must be within the bounds.
  if (p.thrust_min > 0.0)
    map.fail("thrust_min", "must be <= 0 (zero thrust must be feasible), got " +
                               formatNumber(p.thrust_min));
  if (p.thrust_max < 0.0)
    map.fail("thrust_max", "must be >= 0 (zero thrust must be feasible), got " +
                               formatNumber(p.thrust_max));
  p.thruster_time_constant = map.getDouble("thruster_time_constant", 0.0, 10.0);

  config.camera = parseCamera(map.getMap("camera"));
  config.docking = parseDocking(map.getMap("docking"));
  config.collision = parseCollision(map.getMap("collision"), config.docking);
  YamlMap station = map.getMap("station");
  config.station_r_b = station.getVector("r_b", 3, -10.0, 10.0);
  station.finish();
  map.finish();
  return config;
}

VehicleConfig loadVehicleConfig(const std::string& file) {
  return loadYamlSection(file, "vehicle", parseVehicleConfig);
}

}  // namespace auv_docking
