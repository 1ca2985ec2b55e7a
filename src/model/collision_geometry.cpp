#include "auv_docking/model/collision_geometry.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace auv_docking {

namespace {

std::string vecText(const Vec3& v) {
  std::ostringstream os;
  os << "(" << v(0) << ", " << v(1) << ", " << v(2) << ")";
  return os.str();
}

/** +1 if the point lies beyond the front hull face (body +x), −1 beyond the rear face; the
 *  distance beyond that face goes to *beyond. Throws if it is inside the hull's x extent or
 *  outside its y/z extent. */
double sideOfHull(const CollisionGeometry& g, const Vec3& p, const char* what, double* beyond) {
  const Vec3 d = p - g.hull_center;
  const Vec3 half = 0.5 * g.hull_size;
  if (std::abs(d(1)) > half(1) || std::abs(d(2)) > half(2))
    throw std::invalid_argument(std::string(what) + " " + vecText(p) +
                                " is outside the hull's y/z extent (hull centre " +
                                vecText(g.hull_center) + ", size " + vecText(g.hull_size) + ")");
  const double s = d(0) >= 0.0 ? 1.0 : -1.0;
  *beyond = std::abs(d(0)) - half(0);
  if (!(*beyond > 0.0))
    throw std::invalid_argument(std::string(what) + " " + vecText(p) +
                                " is not beyond a hull face along body x (hull centre " +
                                vecText(g.hull_center) + ", size " + vecText(g.hull_size) + ")");
  return s;
}

}  // namespace

BoxShape hullBox(const CollisionGeometry& g) {
  BoxShape b;
  b.center = g.hull_center;
  b.size = g.hull_size;
  return b;
}

CapsuleShape probeCapsule(const CollisionGeometry& g, const Vec3& p_ac_in_auv) {
  double beyond = 0.0;
  const double s = sideOfHull(g, p_ac_in_auv, "the AUV connector", &beyond);
  if (!(beyond > g.probe_radius))
    throw std::invalid_argument("the AUV connector " + vecText(p_ac_in_auv) +
                                " must lie more than the probe radius beyond the hull face");
  CapsuleShape c;
  c.radius = g.probe_radius;
  const Vec3 e = s * Vec3::UnitX();
  // Rear centre on the hull face (its hemisphere sits inside the hull), front centre one radius
  // short of the connector so that the tip is the connector.
  c.b = p_ac_in_auv - g.probe_radius * e;
  c.a = p_ac_in_auv - beyond * e;
  return c;
}

FunnelAxis funnelAxis(const CollisionGeometry& g, const Vec3& p_dc_in_ds) {
  double beyond = 0.0;
  const double s = sideOfHull(g, p_dc_in_ds, "the DS connector", &beyond);
  FunnelAxis a;
  a.throat = p_dc_in_ds;
  a.direction = s * Vec3::UnitX();
  return a;
}

double funnelRadiusAt(const ReceptacleGeometry& r, double s) {
  return r.throat_radius + (r.mouth_radius - r.throat_radius) * s / r.length;
}

double probePlayAtSeat(const CollisionGeometry& g) {
  const ReceptacleGeometry& r = g.receptacle;
  const double half_angle = std::atan2(r.mouth_radius - r.throat_radius, r.length);
  return funnelRadiusAt(r, g.probe_radius) - g.probe_radius / std::cos(half_angle);
}

std::vector<BoxShape> receptacleBoxes(const CollisionGeometry& g, const Vec3& p_dc_in_ds) {
  const ReceptacleGeometry& r = g.receptacle;
  const FunnelAxis axis = funnelAxis(g, p_dc_in_ds);
  const Vec3 n = axis.direction;
  // Two unit vectors across the axis (n is ±x): e_y and n × e_y, a right-handed triad.
  const Vec3 u = Vec3::UnitY();
  const Vec3 w = n.cross(u);
  const double dr = r.mouth_radius - r.throat_radius;
  const double slant = std::hypot(r.length, dr);
  const double cg = r.length / slant, sg = dr / slant;  // cos, sin of the cone half angle
  // Each stave's inner face is tangent to the cone along one generator; its width closes the
  // regular polygon at the mouth (with a margin), so that neighbouring staves overlap behind the
  // inner faces and leave no gap anywhere along the cone.
  const double width = 2.0 * r.mouth_radius * std::tan(M_PI / r.segments) * 1.1 + r.wall_thickness;
  std::vector<BoxShape> boxes;
  boxes.reserve(r.segments + 1);
  for (int k = 0; k < r.segments; ++k) {
    const double phi = 2.0 * M_PI * k / r.segments;
    const Vec3 e_r = std::cos(phi) * u + std::sin(phi) * w;  // radial, across the axis
    const Vec3 d = cg * n + sg * e_r;                        // along the generator
    const Vec3 m = -sg * n + cg * e_r;                       // outward normal of the cone wall
    const Vec3 mid = axis.throat + 0.5 * r.length * n + 0.5 * (r.throat_radius + r.mouth_radius) * e_r;
    // The stave's end faces are normal to the generator: at the mouth, its outer edge would stop
    // short of the mouth's plane by wall_thickness·tan(half angle), so it runs on by that much.
    const double run_on = r.wall_thickness * sg / cg;
    BoxShape b;
    b.center = mid + 0.5 * r.wall_thickness * m + 0.5 * run_on * d;
    b.R.col(0) = d;
    b.R.col(1) = m.cross(d);  // tangential, so that (d, ·, m) is right-handed
    b.R.col(2) = m;
    b.size = Vec3(slant + run_on, width, r.wall_thickness);
    boxes.push_back(b);
  }
  // The seat: from the hull face to the throat, its front face at the DS connector.
  const double face_x = g.hull_center(0) + n(0) * 0.5 * g.hull_size(0);
  const double seat_length = std::abs(p_dc_in_ds(0) - face_x);
  BoxShape seat;
  seat.center = p_dc_in_ds - 0.5 * seat_length * n;
  seat.size = Vec3(seat_length, r.seat_width, r.seat_width);
  boxes.push_back(seat);
  return boxes;
}

}  // namespace auv_docking
