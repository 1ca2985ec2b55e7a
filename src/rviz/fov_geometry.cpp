#include "auv_docking/rviz/fov_geometry.h"

#include <cmath>
#include <sstream>

namespace auv_docking {

namespace {

Vec3 toVec(const geometry_msgs::Point& p) { return Vec3(p.x, p.y, p.z); }
Vec3 toVec(const geometry_msgs::Vector3& v) { return Vec3(v.x, v.y, v.z); }

bool finite(const Vec3& v) { return v.allFinite(); }

std::string str(const Vec3& v) {
  std::ostringstream os;
  os << "(" << v(0) << ", " << v(1) << ", " << v(2) << ")";
  return os.str();
}

Vec3 baseCentre(const std::array<Vec3, 4>& vertices) {
  return 0.25 * (vertices[0] + vertices[1] + vertices[2] + vertices[3]);
}

// Orders a, b, c so that (b − a) × (c − a) has a non-negative component along `outward`.
Triangle orientedTriangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& outward) {
  if ((b - a).cross(c - a).dot(outward) >= 0.0) return Triangle{{a, b, c}};
  return Triangle{{a, c, b}};
}

}  // namespace

std::string pyramidError(const VehicleFovPyramid& msg, const PyramidCheckTolerances& tol) {
  std::ostringstream os;
  const Vec3 apex = toVec(msg.apex);
  if (!finite(apex)) {
    os << "apex is not finite: " << str(apex);
    return os.str();
  }
  if (!(std::isfinite(msg.depth) && msg.depth > 0.0)) {
    os << "depth must be a positive number, got " << msg.depth;
    return os.str();
  }
  std::array<Vec3, 4> v, n;
  for (int k = 0; k < 4; ++k) {
    v[k] = toVec(msg.vertices[k]);
    n[k] = toVec(msg.normals[k]);
    if (!finite(v[k])) {
      os << "vertices[" << k << "] is not finite: " << str(v[k]);
      return os.str();
    }
    if (!finite(n[k])) {
      os << "normals[" << k << "] is not finite: " << str(n[k]);
      return os.str();
    }
    if (std::abs(n[k].norm() - 1.0) > tol.normal_length) {
      os << "normals[" << k << "] has length " << n[k].norm() << ", expected 1";
      return os.str();
    }
  }
  // The optical axis passes through the centre of the rectangular base (4.6).
  const Vec3 to_base = baseCentre(v) - apex;
  if (to_base.norm() < 1e-9 * msg.depth || to_base.norm() < 1e-12) {
    os << "the base centre coincides with the apex " << str(apex);
    return os.str();
  }
  const Vec3 axis = to_base.normalized();
  const double eps = tol.plane_distance * msg.depth;
  for (int k = 0; k < 4; ++k) {
    const double along = (v[k] - apex).dot(axis);
    if (std::abs(along - msg.depth) > eps) {
      os << "vertices[" << k << "] is " << along << " m along the optical axis, but depth is "
         << msg.depth << " m";
      return os.str();
    }
  }
  for (int k = 0; k < 4; ++k) {
    const int k1 = (k + 1) % 4;
    // Plane k holds the apex and the edge v_k → v_{k+1} (4.7).
    for (int j : {k, k1}) {
      const double d = n[k].dot(v[j] - apex);
      if (std::abs(d) > eps) {
        os << "normals[" << k << "] is not normal to the edge apex→vertices[" << j << "] (distance "
           << d << " m)";
        return os.str();
      }
    }
    // Outward: the whole pyramid on the inner side, n_k · (p − v0) ≤ 0 (4.9).
    for (int j = 0; j < 4; ++j) {
      if (n[k].dot(v[j] - apex) > eps) {
        os << "normals[" << k << "] points inward: vertices[" << j << "] is "
           << n[k].dot(v[j] - apex) << " m on its outer side";
        return os.str();
      }
    }
    if (n[k].dot(to_base) > -eps) {
      os << "normals[" << k << "] does not point out of the pyramid (n·axis = "
         << n[k].dot(axis) << ")";
      return os.str();
    }
  }
  return "";
}

std::string fovPyramidsError(const FovPyramids& msg, const PyramidCheckTolerances& tol) {
  if (msg.header.frame_id.empty()) return "header.frame_id is empty";
  std::string e = pyramidError(msg.auv, tol);
  if (!e.empty()) return "auv: " + e;
  e = pyramidError(msg.ds, tol);
  if (!e.empty()) return "ds: " + e;
  return "";
}

PyramidGeometry pyramidFromMsg(const VehicleFovPyramid& msg, double draw_depth) {
  PyramidGeometry p;
  p.apex = toVec(msg.apex);
  const bool rescale = std::isfinite(draw_depth) && draw_depth > 0.0;
  p.depth = rescale ? draw_depth : msg.depth;
  const double s = p.depth / msg.depth;
  for (int k = 0; k < 4; ++k) {
    p.vertices[k] = p.apex + s * (toVec(msg.vertices[k]) - p.apex);
    p.normals[k] = toVec(msg.normals[k]).normalized();
  }
  return p;
}

std::vector<Triangle> pyramidTriangles(const PyramidGeometry& pyramid, bool with_base) {
  std::vector<Triangle> triangles;
  triangles.reserve(with_base ? 6 : 4);
  const auto& v = pyramid.vertices;
  for (int k = 0; k < 4; ++k) {
    triangles.push_back(orientedTriangle(pyramid.apex, v[k], v[(k + 1) % 4], pyramid.normals[k]));
  }
  if (with_base) {
    const Vec3 away_from_apex = baseCentre(v) - pyramid.apex;
    triangles.push_back(orientedTriangle(v[0], v[2], v[1], away_from_apex));
    triangles.push_back(orientedTriangle(v[0], v[3], v[2], away_from_apex));
  }
  return triangles;
}

std::vector<std::vector<Vec3>> pyramidOutline(const PyramidGeometry& pyramid) {
  const auto& v = pyramid.vertices;
  std::vector<std::vector<Vec3>> lines;
  lines.push_back({v[0], v[1], v[2], v[3], v[0]});
  for (int k = 0; k < 4; ++k) lines.push_back({pyramid.apex, v[k]});
  return lines;
}

Vec3 faceCentre(const PyramidGeometry& pyramid, int k) {
  return (pyramid.apex + pyramid.vertices[k] + pyramid.vertices[(k + 1) % 4]) / 3.0;
}

std::array<ArrowGeometry, 4> normalArrows(const PyramidGeometry& pyramid, double length) {
  std::array<ArrowGeometry, 4> arrows;
  for (int k = 0; k < 4; ++k) {
    arrows[k].start = faceCentre(pyramid, k);
    arrows[k].direction = pyramid.normals[k].normalized();
    arrows[k].length = length;
  }
  return arrows;
}

std::string pathError(const nav_msgs::Path& path) {
  if (path.poses.empty()) return "";
  if (path.header.frame_id.empty()) return "header.frame_id is empty";
  for (size_t i = 0; i < path.poses.size(); ++i) {
    const auto& ps = path.poses[i];
    const Vec3 p = toVec(ps.pose.position);
    if (!finite(p)) {
      std::ostringstream os;
      os << "poses[" << i << "] position is not finite: " << str(p);
      return os.str();
    }
    if (!ps.header.frame_id.empty() && ps.header.frame_id != path.header.frame_id) {
      std::ostringstream os;
      os << "poses[" << i << "] is in frame '" << ps.header.frame_id << "', the path in '"
         << path.header.frame_id << "'";
      return os.str();
    }
  }
  return "";
}

std::vector<Vec3> pathPoints(const nav_msgs::Path& path) {
  std::vector<Vec3> points;
  points.reserve(path.poses.size());
  for (const auto& ps : path.poses) points.push_back(toVec(ps.pose.position));
  return points;
}

FovColourState fovColourState(bool violated, bool docked) {
  if (violated) return FovColourState::kViolated;
  if (docked) return FovColourState::kDocked;
  return FovColourState::kNormal;
}

namespace {
Rgba vehicleColour(const DockingColours& colours, const std::string& vehicle) {
  return vehicle == "auv" ? colours.auv : colours.ds;
}
Rgba withAlpha(Rgba c, float alpha) {
  c.a = alpha;
  return c;
}
}  // namespace

Rgba pyramidColour(const DockingColours& colours, const std::string& vehicle,
                   FovColourState state, float alpha) {
  switch (state) {
    case FovColourState::kViolated:
      return withAlpha(colours.violated, alpha);
    case FovColourState::kDocked:
      return withAlpha(colours.docked, alpha);
    case FovColourState::kNormal:
      break;
  }
  return withAlpha(vehicleColour(colours, vehicle), alpha);
}

Rgba connectorColour(const DockingColours& colours, const std::string& vehicle, bool docked,
                     float alpha) {
  return withAlpha(docked ? colours.docked : vehicleColour(colours, vehicle), alpha);
}

bool showDocked(bool docked, bool docked_once, bool latch) { return docked || (latch && docked_once); }

std::string physicalDockingError(const PhysicalDocking& m) {
  if (m.header.frame_id.empty()) return "header.frame_id is empty";
  if (m.contact_points.size() != m.contact_normals.size() ||
      m.contact_points.size() != m.contact_forces.size())
    return "contact_points, contact_normals and contact_forces differ in length (" +
           std::to_string(m.contact_points.size()) + ", " + std::to_string(m.contact_normals.size()) +
           ", " + std::to_string(m.contact_forces.size()) + ")";
  if (m.receptacle_boxes.size() != m.receptacle_box_sizes.size())
    return "receptacle_boxes and receptacle_box_sizes differ in length (" +
           std::to_string(m.receptacle_boxes.size()) + ", " +
           std::to_string(m.receptacle_box_sizes.size()) + ")";
  auto finite3 = [](double x, double y, double z) {
    return std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
  };
  for (std::size_t i = 0; i < m.contact_points.size(); ++i) {
    const auto& p = m.contact_points[i];
    const auto& n = m.contact_normals[i];
    if (!finite3(p.x, p.y, p.z) || !finite3(n.x, n.y, n.z) || !std::isfinite(m.contact_forces[i]))
      return "contact " + std::to_string(i) + " has a non-finite value";
  }
  for (std::size_t i = 0; i < m.receptacle_boxes.size(); ++i) {
    const auto& b = m.receptacle_boxes[i];
    const auto& q = b.orientation;
    const auto& s = m.receptacle_box_sizes[i];
    if (!finite3(b.position.x, b.position.y, b.position.z) || !finite3(q.x, q.y, q.z) ||
        !std::isfinite(q.w) || !finite3(s.x, s.y, s.z))
      return "receptacle box " + std::to_string(i) + " has a non-finite value";
    if (!(s.x > 0.0 && s.y > 0.0 && s.z > 0.0))
      return "receptacle box " + std::to_string(i) + " has a size not > 0";
    if (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w < 1e-6)
      return "receptacle box " + std::to_string(i) + " has a zero quaternion";
  }
  const auto& a = m.probe_start;
  const auto& b = m.probe_end;
  if (!finite3(a.x, a.y, a.z) || !finite3(b.x, b.y, b.z) || !std::isfinite(m.probe_radius))
    return "the probe has a non-finite value";
  if (!(m.probe_radius > 0.0)) return "probe_radius must be > 0";
  if (Vec3(b.x - a.x, b.y - a.y, b.z - a.z).norm() < 1e-9) return "the probe has zero length";
  return "";
}

SegmentPose segmentPose(const Vec3& a, const Vec3& b, const Vec3& axis) {
  SegmentPose s;
  s.center = 0.5 * (a + b);
  s.length = (b - a).norm();
  if (s.length > 0.0) s.orientation = Eigen::Quaterniond::FromTwoVectors(axis, (b - a) / s.length);
  return s;
}

Rgba receptacleColour(const DockingColours& colours, const Rgba& contact, bool latched,
                      bool in_contact, bool probe, float alpha) {
  Rgba c = latched ? colours.docked : in_contact ? contact : probe ? colours.auv : colours.ds;
  c.a = alpha;
  return c;
}

}  // namespace auv_docking
