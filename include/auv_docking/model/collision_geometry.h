#pragma once
// Collision geometry and contact settings of physical docking (beyond the thesis; see
// docs/physical_docking.md): each vehicle's hull box, the AUV's probe (a capsule from its hull to
// the AUV connector) and the DS's receptacle (a funnel of flat staves opening away from its hull,
// with the DS connector at its throat, and a seat behind the throat). The shapes are computed here
// as plain boxes and capsules in the body frame, so that the simulator (ODE geoms), the RViz
// display and the tests share one construction. ROS-free, ODE-free.
#include <vector>

#include "auv_docking/model/kinematics.h"

namespace auv_docking {

/** The funnel at the DS connector (the throat). Its axis is the body x axis through the
 *  connector, and it opens away from the hull. */
struct ReceptacleGeometry {
  /** Inner radius at the wide end, facing the approaching AUV [m]. */
  double mouth_radius = 0.12;
  /** Inner radius at the throat (the DS connector) [m]; larger than the probe radius. */
  double throat_radius = 0.02;
  /** Axial length from the throat to the mouth [m]. */
  double length = 0.15;
  /** Thickness of the funnel wall [m]. */
  double wall_thickness = 0.01;
  /** Number of flat staves that make up the cone. */
  int segments = 16;
  /** Edge of the square seat: a box from the hull face to the throat, whose face at the DS
   *  connector stops the probe [m]; wider than the throat. */
  double seat_width = 0.06;
};

struct CollisionGeometry {
  /** Hull box edge lengths along body x, y, z [m]. */
  Vec3 hull_size = Vec3(0.46, 0.58, 0.25);
  /** Centre of the hull box in the body frame [m]. */
  Vec3 hull_center = Vec3::Zero();
  /** Radius of the AUV's probe [m]; it runs along body x from the hull face to the AUV
   *  connector, where its rounded tip ends. */
  double probe_radius = 0.015;
  /** The DS's funnel. */
  ReceptacleGeometry receptacle;
};

/** Contact model (ODE contact joints): Coulomb friction, restitution, and a compliant contact
 *  (spring and damper per unit of penetration, which set ODE's per-step ERP and CFM). */
struct ContactSettings {
  /** Coulomb friction coefficient μ (ODE's mu, friction pyramid scaled by the normal force). */
  double friction = 0.3;
  /** Coefficient of restitution (ODE's bounce), in [0, 1]. */
  double restitution = 0.3;
  /** Normal approach speed below which a contact does not bounce (ODE's bounce_vel) [m/s]. */
  double restitution_min_speed = 0.01;
  /** Contact stiffness [N/m]. */
  double stiffness = 1e5;
  /** Contact damping [N·s/m]. */
  double damping = 200.0;
};

/** The latch at the throat: a fixed joint locks the vehicles when the probe tip enters the
 *  latch sphere slowly enough and aligned. */
struct LatchSettings {
  /** Radius of the latch sphere around the DS connector that the AUV connector (the probe tip)
   *  must reach [m]. */
  double radius = 0.015;
  /** Largest speed of the AUV connector relative to the DS connector at which the latch catches
   *  [m/s]. An entry into the sphere faster than this trips past the catch: no latch until the
   *  tip has left the sphere again. */
  double speed = 0.3;
  /** Largest attitude error of the AUV with respect to its docked attitude on the DS (the angle
   *  of the relative rotation: yaw, pitch and roll together) [rad]. */
  double angle = 10.0 * M_PI / 180.0;
};

/** Everything a vehicle config says about physical docking. */
struct CollisionConfig {
  CollisionGeometry geometry;
  ContactSettings contact;
  LatchSettings latch;
};

/** A box: its centre and orientation in the body frame, and its edge lengths [m]. */
struct BoxShape {
  Vec3 center = Vec3::Zero();
  Mat3 R = Mat3::Identity();
  Vec3 size = Vec3::Zero();
};

/** A capsule: the segment between the centres of its two hemispherical ends, and its radius. */
struct CapsuleShape {
  Vec3 a = Vec3::Zero();
  Vec3 b = Vec3::Zero();
  double radius = 0.0;
};

/** The funnel axis in the body frame: the throat point (the DS connector) and the unit direction
 *  from the throat toward the mouth. */
struct FunnelAxis {
  Vec3 throat = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();
};

/** The hull box. */
BoxShape hullBox(const CollisionGeometry& g);

/** The probe from the hull face to the AUV connector: the capsule's tip (the outer end of its
 *  front hemisphere) is the connector. Throws std::invalid_argument if the connector does not
 *  lie beyond a hull face along body x (by more than the probe radius) within its extent in
 *  y and z. */
CapsuleShape probeCapsule(const CollisionGeometry& g, const Vec3& auv_connector_in_auv);

/** Funnel axis at the DS connector, opening away from the hull along body x. Throws
 *  std::invalid_argument if the connector is not beyond a hull face along body x. */
FunnelAxis funnelAxis(const CollisionGeometry& g, const Vec3& ds_connector_in_ds);

/** The receptacle as boxes in the DS body frame: `segments` staves whose inner faces are tangent
 *  to the cone from the throat radius (at the connector) to the mouth radius, then the seat from
 *  the hull face to the connector. Throws std::invalid_argument like funnelAxis. */
std::vector<BoxShape> receptacleBoxes(const CollisionGeometry& g, const Vec3& ds_connector_in_ds);

/** Inner radius of the funnel at axial distance s from the throat (0 ≤ s ≤ length) [m]. */
double funnelRadiusAt(const ReceptacleGeometry& r, double s);

/** The probe's play at the seat: the largest distance of the probe's tip (the AUV connector) from
 *  the funnel's axis when the tip rests on the seat, its rounded end against the funnel wall. The
 *  end's centre lies probe_radius ahead of the seat, where the wall's inner radius is
 *  funnelRadiusAt(probe_radius), and it keeps probe_radius / cos(half-angle) from the wall
 *  radially [m]. A latch radius below it leaves a seated probe unlatched. */
double probePlayAtSeat(const CollisionGeometry& g);

}  // namespace auv_docking
