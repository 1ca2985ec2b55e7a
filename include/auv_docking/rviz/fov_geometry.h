#pragma once
// Message -> geometry maths of the docking RViz display (thesis Figs. 6.1, 6.2): the FOV pyramid
// triangles and outline, the plane-normal arrows, the predicted-path points, the checks of the
// incoming data and the colour rules. Plain C++ and Eigen on top of the message structs: no Ogre,
// no Qt, so every rule is unit-tested without a display (test/rviz/).
#include <nav_msgs/Path.h>

#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "auv_docking/FovPyramids.h"
#include "auv_docking/PhysicalDocking.h"
#include "auv_docking/VehicleFovPyramid.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

/** A colour, each channel in [0, 1]. */
struct Rgba {
  float r = 1.0f;
  float g = 1.0f;
  float b = 1.0f;
  float a = 1.0f;
};

/** One pyramid ready to draw, in the message's frame [m]. */
struct PyramidGeometry {
  /** Camera position, the apex v0. */
  Vec3 apex = Vec3::Zero();
  /** Base vertices v1..v4 at the drawing depth, in the order of (4.6). */
  std::array<Vec3, 4> vertices;
  /** Unit outward normals n1..n4 of the lateral planes (4.7); plane k holds v0, v_k, v_{k+1}. */
  std::array<Vec3, 4> normals;
  /** Depth of the base along the optical axis [m]. */
  double depth = 0.0;
};

/** A triangle whose vertices run counter-clockwise seen from outside the pyramid, so that
 *  (v[1] − v[0]) × (v[2] − v[0]) points outward (Ogre's front-face convention). */
struct Triangle {
  std::array<Vec3, 3> v;
};

/** An arrow from `start` along the unit vector `direction`, `length` metres long. */
struct ArrowGeometry {
  Vec3 start = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();
  double length = 0.0;
};

/** Tolerances of the pyramid check. */
struct PyramidCheckTolerances {
  /** Allowed | |n_k| − 1 | of a normal [-]. */
  double normal_length = 1e-3;
  /** Allowed distance of an edge vertex from its lateral plane, relative to the depth [-]. */
  double plane_distance = 1e-3;
};

/** Why a pyramid message cannot be drawn, or "" when it can. Checks: finite numbers everywhere,
 *  depth > 0, base vertices distinct from the apex and at the message's depth along the optical
 *  axis, unit normals, plane k containing the edges v0→v_k and v0→v_{k+1}, and every normal
 *  pointing outward (all base vertices on the inner side of every plane, (4.9)). */
std::string pyramidError(const VehicleFovPyramid& msg, const PyramidCheckTolerances& tol = {});

/** pyramidError of both pyramids, prefixed "auv: " / "ds: ", plus a check that header.frame_id is
 *  set; "" when the whole message can be drawn. */
std::string fovPyramidsError(const FovPyramids& msg, const PyramidCheckTolerances& tol = {});

/** The pyramid of a valid message (pyramidError(msg) == ""), its base moved along the edges to
 *  `draw_depth` metres; draw_depth ≤ 0 or non-finite keeps the message's depth. The normals are
 *  the message's, re-normalised. */
PyramidGeometry pyramidFromMsg(const VehicleFovPyramid& msg, double draw_depth);

/** The surface: four lateral triangles (v0, v_k, v_{k+1}), k = 1..4 cyclic, then, if `with_base`,
 *  the base as the two triangles (v1, v3, v2) and (v1, v4, v3). Every triangle is wound so that
 *  its geometric normal points out of the pyramid; for lateral face k it is parallel to n_k. */
std::vector<Triangle> pyramidTriangles(const PyramidGeometry& pyramid, bool with_base);

/** The wire outline as polylines: the closed base loop v1 v2 v3 v4 v1, then the four lateral
 *  edges v0→v_k. */
std::vector<std::vector<Vec3>> pyramidOutline(const PyramidGeometry& pyramid);

/** Centre (centroid) of lateral face k: (v0 + v_k + v_{k+1}) / 3. */
Vec3 faceCentre(const PyramidGeometry& pyramid, int k);

/** The four normal arrows of Fig. 6.1: arrow k starts at the centre of lateral face k and points
 *  along n_k (outward), `length` metres long. */
std::array<ArrowGeometry, 4> normalArrows(const PyramidGeometry& pyramid, double length);

/** Why a path cannot be drawn, or "": a non-finite position, or a pose stamped in a frame other
 *  than the path's header frame, or poses with no header.frame_id. An empty path is valid (nothing
 *  to draw). */
std::string pathError(const nav_msgs::Path& path);

/** The positions of the poses, in order: the points of the path's line strip [m]. */
std::vector<Vec3> pathPoints(const nav_msgs::Path& path);

/** What a pyramid's colour says. */
enum class FovColourState {
  /** The observed vehicle's centre is inside the pyramid; not docked. */
  kNormal,
  /** The observed vehicle's centre is outside the pyramid (VehicleFovPyramid.violated). */
  kViolated,
  /** Docked (DockingStatus), and the observed centre inside. */
  kDocked,
};

/** Priority rule: a violation is never hidden, so violated > docked > normal. */
FovColourState fovColourState(bool violated, bool docked);

/** The colour set of the display. */
struct DockingColours {
  /** AUV pyramid, connector and vehicle (thesis Fig. 6.1: pink). */
  Rgba auv{1.0f, 0.25f, 0.78f, 1.0f};
  /** DS pyramid, connector and vehicle (thesis Fig. 6.1: blue). */
  Rgba ds{0.2f, 0.43f, 1.0f, 1.0f};
  /** A pyramid whose observed vehicle is outside it. */
  Rgba violated{1.0f, 0.1f, 0.1f, 1.0f};
  /** Everything once docked. */
  Rgba docked{0.15f, 0.86f, 0.24f, 1.0f};
};

/** Colour of the pyramid of `vehicle` ("auv" or "ds"; anything else is drawn as "ds") in the given
 *  state, with alpha `alpha`. */
Rgba pyramidColour(const DockingColours& colours, const std::string& vehicle,
                   FovColourState state, float alpha);

/** Colour of the connector (and vehicle box) of `vehicle`: the vehicle colour, or the docked
 *  colour when docked, with alpha `alpha`. */
Rgba connectorColour(const DockingColours& colours, const std::string& vehicle, bool docked,
                     float alpha);

/** Whether the display should show the docked colour: the current `docked` flag, or, when
 *  `latch` is set, `docked_once` (docking was reached at least once in this run). */
bool showDocked(bool docked, bool docked_once, bool latch);

// --- physical docking (auv_docking/PhysicalDocking) -----------------------------------------

/** Why a physical-docking message cannot be drawn, or "": header.frame_id unset, arrays of
 *  different lengths (contact points / normals / forces, boxes / sizes), a non-finite number, a
 *  box size or the probe radius not > 0, a quaternion of (near) zero norm, or a probe of zero
 *  length. */
std::string physicalDockingError(const PhysicalDocking& msg);

/** Pose of a cylinder or box whose local `axis` (a unit vector of its own frame, e.g. y for
 *  rviz's cylinder) must lie along the segment a → b: the centre, the rotation and the length. */
struct SegmentPose {
  Vec3 center = Vec3::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  double length = 0.0;
};
SegmentPose segmentPose(const Vec3& a, const Vec3& b, const Vec3& axis);

/** Colour of the receptacle and probe: the latched colour once latched, else the contact colour
 *  while the vehicles touch, else the DS (receptacle) or AUV (probe) colour; alpha `alpha`. */
Rgba receptacleColour(const DockingColours& colours, const Rgba& contact, bool latched,
                      bool in_contact, bool probe, float alpha);

}  // namespace auv_docking
