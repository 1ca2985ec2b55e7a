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

}  // namespace auv_docking
