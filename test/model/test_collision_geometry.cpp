// Collision shapes of physical docking: the probe ends at the AUV connector, the funnel's staves
// close the cone with no gap from throat to mouth and leave its inside free, and the seat's face
// is the DS connector.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "auv_docking/model/collision_geometry.h"
#include "auv_docking/model/docking.h"

namespace auv_docking {
namespace {

bool insideBox(const BoxShape& b, const Vec3& p, double margin = 0.0) {
  const Vec3 local = b.R.transpose() * (p - b.center);
  return (local.cwiseAbs().array() <= 0.5 * b.size.array() + margin).all();
}

bool insideAny(const std::vector<BoxShape>& boxes, const Vec3& p) {
  for (const BoxShape& b : boxes)
    if (insideBox(b, p)) return true;
  return false;
}

TEST(CollisionGeometry, ProbeTipIsTheAuvConnectorAndStartsAtTheHull) {
  const CollisionGeometry g;
  const DockingGeometry d;
  const CapsuleShape c = probeCapsule(g, d.auv_connector_in_auv.p);
  EXPECT_NEAR((c.b + g.probe_radius * Vec3::UnitX() - d.auv_connector_in_auv.p).norm(), 0.0, 1e-12);
  EXPECT_NEAR(c.a(0), g.hull_center(0) + 0.5 * g.hull_size(0), 1e-12);  // on the front face
  EXPECT_NEAR(c.a(1), d.auv_connector_in_auv.p(1), 1e-12);
  EXPECT_DOUBLE_EQ(c.radius, g.probe_radius);
}

TEST(CollisionGeometry, ConnectorInsideTheHullIsRejected) {
  const CollisionGeometry g;
  EXPECT_THROW(probeCapsule(g, Vec3(0.1, 0.2, 0.0)), std::invalid_argument);
  EXPECT_THROW(probeCapsule(g, Vec3(0.5, 0.4, 0.0)), std::invalid_argument);  // beside the hull
  EXPECT_THROW(funnelAxis(g, Vec3(0.2, -0.2, 0.0)), std::invalid_argument);
  // Behind the hull is fine: the probe then points backward.
  const CapsuleShape back = probeCapsule(g, Vec3(-0.5, 0.0, 0.0));
  EXPECT_LT(back.b(0), back.a(0));
}

// Every point just inside the wall (between the inner cone and the wall's outer side) belongs to
// some stave, at every azimuth and axial position: the ring of staves has no gap. Every point of
// the cone's inside that the probe can occupy (one probe radius inside the inner surface) is free.
TEST(CollisionGeometry, FunnelStavesCloseTheConeAndLeaveItsInsideFree) {
  const CollisionGeometry g;
  const DockingGeometry d;
  const ReceptacleGeometry& r = g.receptacle;
  const std::vector<BoxShape> boxes = receptacleBoxes(g, d.ds_connector_in_ds.p);
  ASSERT_EQ(static_cast<int>(boxes.size()), r.segments + 1);
  const FunnelAxis axis = funnelAxis(g, d.ds_connector_in_ds.p);
  EXPECT_EQ(axis.direction, Vec3::UnitX());  // opens away from the hull, toward +x
  const double half_angle = std::atan((r.mouth_radius - r.throat_radius) / r.length);
  // Radial extent of the wall measured across the axis, and the inscribed polygon's shortfall.
  const double wall_radial = r.wall_thickness / std::cos(half_angle);
  const double polygon = 1.0 / std::cos(M_PI / r.segments);
  for (int i = 1; i < 40; ++i) {
    const double s = r.length * i / 40.0;
    for (int k = 0; k < 180; ++k) {
      const double phi = 2.0 * M_PI * k / 180.0;
      const Vec3 e_r(0.0, std::cos(phi), std::sin(phi));
      const double rin = funnelRadiusAt(r, s);
      const Vec3 in_wall = axis.throat + s * axis.direction + (rin * polygon + 0.5 * wall_radial) * e_r;
      EXPECT_TRUE(insideAny(boxes, in_wall)) << "gap at s " << s << " phi " << phi;
      const Vec3 free = axis.throat + s * axis.direction + (rin - g.probe_radius) * e_r;
      EXPECT_FALSE(insideAny(boxes, free)) << "wall inside the cone at s " << s << " phi " << phi;
    }
  }
}

TEST(CollisionGeometry, SeatFaceIsTheDsConnector) {
  const CollisionGeometry g;
  const DockingGeometry d;
  const std::vector<BoxShape> boxes = receptacleBoxes(g, d.ds_connector_in_ds.p);
  const BoxShape& seat = boxes.back();
  const Vec3 p_dc = d.ds_connector_in_ds.p;
  EXPECT_NEAR(seat.center(0) + 0.5 * seat.size(0), p_dc(0), 1e-12);
  EXPECT_NEAR(seat.center(0) - 0.5 * seat.size(0), g.hull_center(0) + 0.5 * g.hull_size(0), 1e-12);
  EXPECT_TRUE(insideBox(seat, p_dc - Vec3(1e-4, 0, 0)));
  EXPECT_FALSE(insideBox(seat, p_dc + Vec3(1e-4, 0, 0)));
  // Docked, the probe's tip touches the seat face: the connectors coincide.
  const Pose dp = d.dockedPoseInDs();
  const CapsuleShape probe = probeCapsule(g, d.auv_connector_in_auv.p);
  const Vec3 tip_center_in_ds = dp.p + dp.R() * probe.b;
  EXPECT_NEAR(tip_center_in_ds(0) - g.probe_radius, p_dc(0), 1e-12);
}

}  // namespace
}  // namespace auv_docking
