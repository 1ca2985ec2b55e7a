// The message -> geometry maths of the docking RViz display (fov_geometry.h): pyramids built by
// the core (fov.h, (4.6)-(4.8)) exactly as the MPC node publishes them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "auv_docking/model/fov.h"
#include "auv_docking/rviz/fov_geometry.h"

namespace auv_docking {
namespace {

constexpr double kTol = 1e-9;

// What mpc_node publishes: the core pyramid with its unit-depth base moved to `depth`.
VehicleFovPyramid pyramidMsg(const Pose& body_in_world, double depth, const std::string& vehicle) {
  const FovPyramid p = fovPyramid(body_in_world, CameraParams());
  VehicleFovPyramid m;
  m.vehicle = vehicle;
  m.depth = depth;
  m.apex.x = p.apex(0);
  m.apex.y = p.apex(1);
  m.apex.z = p.apex(2);
  for (int k = 0; k < 4; ++k) {
    const Vec3 v = p.apex + depth * (p.vertices[k] - p.apex);
    m.vertices[k].x = v(0);
    m.vertices[k].y = v(1);
    m.vertices[k].z = v(2);
    m.normals[k].x = p.normals[k](0);
    m.normals[k].y = p.normals[k](1);
    m.normals[k].z = p.normals[k](2);
  }
  return m;
}

// The scenario's AUV: at (3.5, 0.4, −2.3), yaw π, a little roll and pitch so nothing is axis-aligned.
const Pose kAuvPose(Vec3(3.5, 0.4, -2.3), Vec3(0.1, -0.2, M_PI));
const Pose kDsPose(Vec3(0.0, 0.0, -2.0), Vec3(0.0, 0.0, 0.0));

Vec3 triangleNormal(const Triangle& t) { return (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]); }

Vec3 pyramidCentroid(const PyramidGeometry& p) {
  Vec3 c = p.apex;
  for (const Vec3& v : p.vertices) c += v;
  return c / 5.0;
}

TEST(FovGeometry, CorePyramidMessagesAreValid) {
  EXPECT_EQ(pyramidError(pyramidMsg(kAuvPose, 2.0, "auv")), "");
  EXPECT_EQ(pyramidError(pyramidMsg(kDsPose, 0.5, "ds")), "");
  FovPyramids both;
  both.header.frame_id = "world";
  both.auv = pyramidMsg(kAuvPose, 2.0, "auv");
  both.ds = pyramidMsg(kDsPose, 2.0, "ds");
  EXPECT_EQ(fovPyramidsError(both), "");
}

TEST(FovGeometry, PyramidAtDrawDepthHasApexAndBaseAtThatDepth) {
  const VehicleFovPyramid m = pyramidMsg(kDsPose, 2.0, "ds");
  const PyramidGeometry p = pyramidFromMsg(m, 1.5);
  EXPECT_DOUBLE_EQ(p.depth, 1.5);
  // DS at (0, 0, −2), yaw 0: camera at (0.25, 0, −2), looking along world +x.
  EXPECT_NEAR((p.apex - Vec3(0.25, 0.0, -2.0)).norm(), 0.0, kTol);
  const double ta = std::tan(40.0 * M_PI / 180.0), tb = std::tan(32.0 * M_PI / 180.0);
  // (4.6) order: v1 top-right, v2 top-left, v3 bottom-left, v4 bottom-right seen from the camera
  // (right = −y, top = +z).
  const Vec3 expected[4] = {Vec3(1.5, -1.5 * ta, 1.5 * tb), Vec3(1.5, 1.5 * ta, 1.5 * tb),
                            Vec3(1.5, 1.5 * ta, -1.5 * tb), Vec3(1.5, -1.5 * ta, -1.5 * tb)};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR((p.vertices[k] - p.apex - expected[k]).norm(), 0.0, 1e-9) << "vertex " << k;
  }
  // The message's own depth when the draw depth is 0 or not a number.
  EXPECT_DOUBLE_EQ(pyramidFromMsg(m, 0.0).depth, 2.0);
  EXPECT_DOUBLE_EQ(pyramidFromMsg(m, std::numeric_limits<double>::quiet_NaN()).depth, 2.0);
  EXPECT_NEAR((pyramidFromMsg(m, 0.0).vertices[2].x() - 0.25), 2.0, kTol);
}

TEST(FovGeometry, RescaledBaseStaysOnTheSameEdgeRays) {
  const VehicleFovPyramid m = pyramidMsg(kAuvPose, 2.0, "auv");
  const PyramidGeometry a = pyramidFromMsg(m, 2.0), b = pyramidFromMsg(m, 0.7);
  for (int k = 0; k < 4; ++k) {
    const Vec3 ea = a.vertices[k] - a.apex, eb = b.vertices[k] - b.apex;
    EXPECT_NEAR(ea.normalized().cross(eb.normalized()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(eb.norm() / ea.norm(), 0.35, 1e-12);
    EXPECT_NEAR((a.normals[k] - b.normals[k]).norm(), 0.0, kTol);
  }
}

TEST(FovGeometry, TrianglesCoverFourFacesAndCloseTheBaseWoundOutward) {
  const PyramidGeometry p = pyramidFromMsg(pyramidMsg(kAuvPose, 2.0, "auv"), 0.0);
  const std::vector<Triangle> open = pyramidTriangles(p, false);
  ASSERT_EQ(open.size(), 4u);
  const std::vector<Triangle> closed = pyramidTriangles(p, true);
  ASSERT_EQ(closed.size(), 6u);
  const Vec3 c = pyramidCentroid(p);
  double area = 0.0;
  for (size_t i = 0; i < closed.size(); ++i) {
    const Triangle& t = closed[i];
    const Vec3 g = triangleNormal(t);
    const Vec3 tc = (t.v[0] + t.v[1] + t.v[2]) / 3.0;
    // Counter-clockwise seen from outside: the geometric normal points away from the centroid.
    EXPECT_GT(g.dot(tc - c), 0.0) << "triangle " << i;
    if (i < 4) {
      // Lateral face k: apex, v_k, v_{k+1}, its normal parallel to the published n_k.
      EXPECT_NEAR((t.v[0] - p.apex).norm(), 0.0, kTol);
      EXPECT_NEAR(g.normalized().dot(p.normals[i]), 1.0, 1e-9) << "face " << i;
      for (const Vec3& v : t.v) EXPECT_NEAR(p.normals[i].dot(v - p.apex), 0.0, 1e-9);
    } else {
      // Base triangles: normal along the optical axis, away from the apex.
      EXPECT_GT(g.normalized().dot((p.vertices[0] + p.vertices[2]) / 2.0 - p.apex), 0.0);
      area += 0.5 * g.norm();
    }
  }
  // The two base triangles tile the 2 d tan α × 2 d tan β rectangle exactly.
  const double ta = std::tan(40.0 * M_PI / 180.0), tb = std::tan(32.0 * M_PI / 180.0);
  EXPECT_NEAR(area, 4.0 * 4.0 * ta * tb, 1e-9);
  // Every base vertex is used; a closed surface of a convex solid uses each directed edge once.
  int uses[4] = {0, 0, 0, 0};
  for (size_t i = 4; i < 6; ++i)
    for (const Vec3& v : closed[i].v)
      for (int k = 0; k < 4; ++k)
        if ((v - p.vertices[k]).norm() < kTol) ++uses[k];
  EXPECT_EQ(uses[0] + uses[1] + uses[2] + uses[3], 6);
  for (int k = 0; k < 4; ++k) EXPECT_GE(uses[k], 1);
}

TEST(FovGeometry, WindingIsOutwardAlsoForMirroredVertexOrder) {
  // A message listing the base clockwise instead (v1, v4, v3, v2) with matching outward normals is
  // equally valid; the triangles must still face outward.
  VehicleFovPyramid m = pyramidMsg(kDsPose, 1.0, "ds");
  VehicleFovPyramid r = m;
  const int order[4] = {0, 3, 2, 1};
  for (int k = 0; k < 4; ++k) r.vertices[k] = m.vertices[order[k]];
  // Plane k of r holds r_k = m_{order[k]} and r_{k+1} = m_{order[k+1]}: it is m's plane order[k+1].
  for (int k = 0; k < 4; ++k) r.normals[k] = m.normals[order[(k + 1) % 4]];
  ASSERT_EQ(pyramidError(r), "");
  const PyramidGeometry p = pyramidFromMsg(r, 0.0);
  const Vec3 c = pyramidCentroid(p);
  for (const Triangle& t : pyramidTriangles(p, true)) {
    EXPECT_GT(triangleNormal(t).dot((t.v[0] + t.v[1] + t.v[2]) / 3.0 - c), 0.0);
  }
}

TEST(FovGeometry, OutlineClosesTheBaseAndJoinsTheApexToEachVertex) {
  const PyramidGeometry p = pyramidFromMsg(pyramidMsg(kAuvPose, 2.0, "auv"), 1.0);
  const auto lines = pyramidOutline(p);
  ASSERT_EQ(lines.size(), 5u);
  ASSERT_EQ(lines[0].size(), 5u);
  EXPECT_NEAR((lines[0].front() - lines[0].back()).norm(), 0.0, kTol);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR((lines[0][k] - p.vertices[k]).norm(), 0.0, kTol);
  for (int k = 0; k < 4; ++k) {
    ASSERT_EQ(lines[1 + k].size(), 2u);
    EXPECT_NEAR((lines[1 + k][0] - p.apex).norm(), 0.0, kTol);
    EXPECT_NEAR((lines[1 + k][1] - p.vertices[k]).norm(), 0.0, kTol);
  }
}

TEST(FovGeometry, NormalArrowsStartAtFaceCentresAndPointOutward) {
  const PyramidGeometry p = pyramidFromMsg(pyramidMsg(kAuvPose, 2.0, "auv"), 2.0);
  const auto arrows = normalArrows(p, 0.3);
  const FovPyramid core = fovPyramid(kAuvPose, CameraParams());
  for (int k = 0; k < 4; ++k) {
    const ArrowGeometry& a = arrows[k];
    EXPECT_NEAR((a.start - (p.apex + p.vertices[k] + p.vertices[(k + 1) % 4]) / 3.0).norm(), 0.0,
                kTol);
    EXPECT_NEAR(a.direction.norm(), 1.0, kTol);
    EXPECT_DOUBLE_EQ(a.length, 0.3);
    // The start lies on lateral plane k, at 90° to it (Fig. 6.1 C, D).
    EXPECT_NEAR(p.normals[k].dot(a.start - p.apex), 0.0, 1e-9);
    EXPECT_NEAR(a.direction.dot(p.vertices[k] - p.apex), 0.0, 1e-9);
    // The tip is outside the pyramid by exactly the arrow length (4.9); a point the same distance
    // against the arrow is inside.
    const Vec3 tip = a.start + a.length * a.direction;
    EXPECT_FALSE(insideFov(core, tip));
    EXPECT_NEAR(fovPlaneValues(core, tip)(k), 0.3, 1e-9);
    EXPECT_TRUE(insideFov(core, a.start - 0.05 * a.direction));
  }
}

TEST(FovGeometry, InvalidPyramidsAreReportedWithTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const VehicleFovPyramid good = pyramidMsg(kAuvPose, 2.0, "auv");
  VehicleFovPyramid m = good;
  m.apex.y = nan;
  EXPECT_NE(pyramidError(m).find("apex"), std::string::npos) << pyramidError(m);
  m = good;
  m.vertices[2].z = std::numeric_limits<double>::infinity();
  EXPECT_NE(pyramidError(m).find("vertices[2]"), std::string::npos) << pyramidError(m);
  m = good;
  m.normals[1].x = nan;
  EXPECT_NE(pyramidError(m).find("normals[1]"), std::string::npos) << pyramidError(m);
  m = good;
  m.depth = 0.0;
  EXPECT_NE(pyramidError(m).find("depth"), std::string::npos) << pyramidError(m);
  m = good;
  m.depth = -1.0;
  EXPECT_NE(pyramidError(m).find("depth"), std::string::npos);
  m = good;
  m.depth = 3.0;  // vertices are at 2 m
  EXPECT_NE(pyramidError(m).find("along the optical axis"), std::string::npos) << pyramidError(m);
  m = good;
  m.normals[3].x *= 2.0;
  m.normals[3].y *= 2.0;
  m.normals[3].z *= 2.0;
  EXPECT_NE(pyramidError(m).find("normals[3] has length 2"), std::string::npos) << pyramidError(m);
  m = good;
  for (auto& n : m.normals) {  // inward normals
    n.x = -n.x;
    n.y = -n.y;
    n.z = -n.z;
  }
  EXPECT_NE(pyramidError(m).find("inward"), std::string::npos) << pyramidError(m);
  m = good;
  std::swap(m.normals[0], m.normals[2]);  // normal of another plane
  EXPECT_NE(pyramidError(m).find("not normal to the edge"), std::string::npos) << pyramidError(m);
  m = good;
  for (auto& v : m.vertices) v = m.apex;  // degenerate
  EXPECT_NE(pyramidError(m), "");
  FovPyramids both;
  both.auv = good;
  both.ds = pyramidMsg(kDsPose, 2.0, "ds");
  EXPECT_EQ(fovPyramidsError(both), "header.frame_id is empty");
  both.header.frame_id = "world";
  both.ds.apex.x = nan;
  EXPECT_EQ(fovPyramidsError(both).rfind("ds: apex", 0), 0u) << fovPyramidsError(both);
}

nav_msgs::Path makePath(int n) {
  nav_msgs::Path path;
  path.header.frame_id = "world";
  for (int i = 0; i < n; ++i) {
    geometry_msgs::PoseStamped ps;
    ps.header.frame_id = "world";
    ps.pose.position.x = 3.5 - 0.1 * i;
    ps.pose.position.y = 0.4 - 0.02 * i;
    ps.pose.position.z = -2.3 + 0.01 * i;
    ps.pose.orientation.w = 1.0;
    path.poses.push_back(ps);
  }
  return path;
}

TEST(FovGeometry, PathPointsArePosePositionsInOrder) {
  const nav_msgs::Path path = makePath(26);
  ASSERT_EQ(pathError(path), "");
  const std::vector<Vec3> pts = pathPoints(path);
  ASSERT_EQ(pts.size(), 26u);
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_NEAR((pts[i] - Vec3(3.5 - 0.1 * i, 0.4 - 0.02 * i, -2.3 + 0.01 * i)).norm(), 0.0, kTol);
  }
  EXPECT_EQ(pathError(nav_msgs::Path()), "");
  EXPECT_TRUE(pathPoints(nav_msgs::Path()).empty());
}

TEST(FovGeometry, InvalidPathsAreReported) {
  nav_msgs::Path path = makePath(5);
  path.poses[3].pose.position.z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(pathError(path).find("poses[3]"), std::string::npos) << pathError(path);
  path = makePath(5);
  path.poses[1].header.frame_id = "auv/base_link";
  EXPECT_NE(pathError(path).find("poses[1] is in frame 'auv/base_link'"), std::string::npos)
      << pathError(path);
  path = makePath(5);
  path.poses[1].header.frame_id = "";  // unset pose frames inherit the path's
  EXPECT_EQ(pathError(path), "");
  path.header.frame_id = "";
  EXPECT_EQ(pathError(path), "header.frame_id is empty");
}

bool same(const Rgba& a, const Rgba& b) {
  return a.r == b.r && a.g == b.g && a.b == b.b && a.a == b.a;
}

TEST(FovGeometry, ColourSelection) {
  EXPECT_EQ(fovColourState(false, false), FovColourState::kNormal);
  EXPECT_EQ(fovColourState(true, false), FovColourState::kViolated);
  EXPECT_EQ(fovColourState(false, true), FovColourState::kDocked);
  EXPECT_EQ(fovColourState(true, true), FovColourState::kViolated);  // never hidden

  DockingColours c;
  const Rgba auv = pyramidColour(c, "auv", FovColourState::kNormal, 0.4f);
  const Rgba ds = pyramidColour(c, "ds", FovColourState::kNormal, 0.4f);
  EXPECT_TRUE(same(auv, Rgba{c.auv.r, c.auv.g, c.auv.b, 0.4f}));
  EXPECT_TRUE(same(ds, Rgba{c.ds.r, c.ds.g, c.ds.b, 0.4f}));
  EXPECT_FALSE(same(auv, ds));  // one colour per vehicle
  for (const char* v : {"auv", "ds"}) {
    EXPECT_TRUE(same(pyramidColour(c, v, FovColourState::kViolated, 0.5f),
                     Rgba{c.violated.r, c.violated.g, c.violated.b, 0.5f}));
    EXPECT_TRUE(same(pyramidColour(c, v, FovColourState::kDocked, 0.5f),
                     Rgba{c.docked.r, c.docked.g, c.docked.b, 0.5f}));
  }
  EXPECT_TRUE(same(connectorColour(c, "auv", false, 1.0f), Rgba{c.auv.r, c.auv.g, c.auv.b, 1.0f}));
  EXPECT_TRUE(same(connectorColour(c, "ds", true, 1.0f),
                   Rgba{c.docked.r, c.docked.g, c.docked.b, 1.0f}));

  EXPECT_FALSE(showDocked(false, false, true));
  EXPECT_TRUE(showDocked(true, true, false));
  EXPECT_FALSE(showDocked(false, true, false));  // drifted away, no latch
  EXPECT_TRUE(showDocked(false, true, true));    // latched
}

TEST(FovGeometry, ViolationFlagMatchesTheObservedCentre) {
  // The display colours by `violated`; check the rule it visualises on the scenario start: the DS
  // centre is inside the AUV pyramid and the AUV centre inside the DS pyramid (docs/scenarios.md).
  const FovPyramid auv = fovPyramid(kAuvPose, CameraParams());
  const FovPyramid ds = fovPyramid(kDsPose, CameraParams());
  EXPECT_GT(fovMargin(auv, kDsPose.p), 0.0);
  EXPECT_GT(fovMargin(ds, kAuvPose.p), 0.0);
  // Behind the DS camera the AUV is outside: violated.
  EXPECT_LT(fovMargin(ds, Vec3(-1.0, 0.0, -2.0)), 0.0);
}

// --- physical docking ---------------------------------------------------------------------

PhysicalDocking validPhysical() {
  PhysicalDocking m;
  m.header.frame_id = "world";
  geometry_msgs::Point p;
  p.x = 0.5;
  p.y = -0.2;
  geometry_msgs::Vector3 n;
  n.x = 1.0;
  m.contact_points.push_back(p);
  m.contact_normals.push_back(n);
  m.contact_forces.push_back(12.0);
  geometry_msgs::Pose b;
  b.orientation.w = 1.0;
  geometry_msgs::Vector3 size;
  size.x = 0.1;
  size.y = 0.05;
  size.z = 0.01;
  m.receptacle_boxes.push_back(b);
  m.receptacle_box_sizes.push_back(size);
  m.probe_start.x = 0.77;
  m.probe_end.x = 0.515;
  m.probe_radius = 0.015;
  return m;
}

TEST(PhysicalDockingGeometry, BadMessagesAreNamed) {
  EXPECT_EQ(physicalDockingError(validPhysical()), "");
  PhysicalDocking m = validPhysical();
  m.header.frame_id = "";
  EXPECT_NE(physicalDockingError(m).find("frame_id"), std::string::npos);
  m = validPhysical();
  m.contact_forces.push_back(1.0);
  EXPECT_NE(physicalDockingError(m).find("differ in length"), std::string::npos);
  m = validPhysical();
  m.contact_points[0].z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(physicalDockingError(m).find("contact 0"), std::string::npos);
  m = validPhysical();
  m.receptacle_box_sizes[0].y = 0.0;
  EXPECT_NE(physicalDockingError(m).find("size not > 0"), std::string::npos);
  m = validPhysical();
  m.receptacle_boxes[0].orientation.w = 0.0;
  EXPECT_NE(physicalDockingError(m).find("zero quaternion"), std::string::npos);
  m = validPhysical();
  m.probe_radius = -1.0;
  EXPECT_NE(physicalDockingError(m).find("probe_radius"), std::string::npos);
  m = validPhysical();
  m.probe_end = m.probe_start;
  EXPECT_NE(physicalDockingError(m).find("zero length"), std::string::npos);
}

TEST(PhysicalDockingGeometry, SegmentPoseTurnsTheShapeAxisOntoTheSegment) {
  const Vec3 a(0.77, -0.2, 0.1), b(0.515, -0.18, 0.0);
  const SegmentPose s = segmentPose(a, b, Vec3::UnitY());
  EXPECT_NEAR((s.center - 0.5 * (a + b)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(s.length, (b - a).norm(), 1e-12);
  // The shape's y axis, rotated, points from a to b; its ends land on a and b.
  EXPECT_NEAR((s.orientation * Vec3::UnitY() - (b - a).normalized()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.center + s.orientation * Vec3(0, 0.5 * s.length, 0) - b).norm(), 0.0, 1e-12);
  EXPECT_NEAR(s.orientation.norm(), 1.0, 1e-12);
  // Along −y (antiparallel) is handled too.
  const SegmentPose down = segmentPose(Vec3::Zero(), Vec3(0, -1, 0), Vec3::UnitY());
  EXPECT_NEAR((down.orientation * Vec3::UnitY() - Vec3(0, -1, 0)).norm(), 0.0, 1e-9);
}

TEST(PhysicalDockingGeometry, LatchedColourWinsOverContact) {
  const DockingColours c;
  const Rgba amber{1.0f, 0.67f, 0.0f, 1.0f};
  auto same = [](const Rgba& x, const Rgba& y) {
    return x.r == y.r && x.g == y.g && x.b == y.b && x.a == y.a;
  };
  EXPECT_TRUE(same(receptacleColour(c, amber, false, false, false, 0.5f), Rgba{c.ds.r, c.ds.g, c.ds.b, 0.5f}));
  EXPECT_TRUE(same(receptacleColour(c, amber, false, false, true, 0.5f), Rgba{c.auv.r, c.auv.g, c.auv.b, 0.5f}));
  EXPECT_TRUE(same(receptacleColour(c, amber, false, true, true, 0.5f), Rgba{amber.r, amber.g, amber.b, 0.5f}));
  EXPECT_TRUE(same(receptacleColour(c, amber, true, true, false, 0.5f),
                   Rgba{c.docked.r, c.docked.g, c.docked.b, 0.5f}));
}

}  // namespace
}  // namespace auv_docking
