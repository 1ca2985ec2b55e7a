#pragma once
// The approach corridor of physical docking (docs/physical_docking.md#approach-corridor): a
// round, trumpet-shaped region on the DS funnel's axis that the AUV connector (the probe's tip)
// must stay inside, so that the probe reaches the funnel's mouth within its rim and the funnel can
// guide it to the throat. The MPC constrains the connector with it at steps of its horizon
// step_spacing apart, counted back from the last.
//
// In the DS body frame, with d the AUV connector's offset from the DS connector (the throat),
// d_x along the funnel's axis (body x, toward the approaching AUV) and ρ = |(d_y, d_z)| its
// distance from the axis, the corridor is
//   ρ ≤ f(d_x) = r_t + b d_x²,   b = (r_m − r_t) / L²,
// with r_t the corridor's radius at the throat, r_m = mouth_radius − probe_radius − margin its
// radius at the mouth's plane (L = the funnel's length), so that the probe clears the rim there.
// It widens quadratically beyond the mouth, so a start off the axis a metre away is inside it.
// The row is g = √(ρ² + δ²) − δ − f(d_x) ≤ 0 (δ smooths the axis, where ρ is not differentiable),
// in metres like the FOV rows.
//
// A second row limits the connector's closing speed along the axis, so that the probe arrives
// slowly enough for the latch however far away the AUV started (the horizon is too short to see
// the whole braking distance):
//   −ḋ_x ≤ v_t + k d_x,   ḋ = Aᵀ (R(Θ)(v + ω × r) − v_o),
// with v_o the DS connector's world velocity, v_t the closing speed allowed at the throat and k
// how fast the allowance grows with the distance along the axis.
#include "auv_docking/model/collision_geometry.h"
#include "auv_docking/model/docking.h"

namespace auv_docking {

struct ApproachCorridorSettings {
  /** Constrain the AUV connector to the corridor in the MPC (the shipped mpc.yaml turns it on; off
   *  for settings built in code unless set). */
  bool enabled = false;
  /** Radius of the corridor at the throat (the DS connector), r_t [m], > 0. Wider than the
   *  funnel's throat: the funnel does the last centimetres, and the measured connector offset
   *  is only as good as the odometry. */
  double throat_radius = 0.04;
  /** The radius at the throat used instead of throat_radius when the MPC's DS state is the
   *  camera's estimate (withCameraEstimate, mpc_settings.h) [m], > 0. The filtered estimate is
   *  smooth like an exact DS state, and a smooth state leaves a connector a few centimetres off
   *  the axis inside a wide throat, where the cost does not pull it in: it meets the funnel's
   *  wall (docs/camera.md#corridor). */
  double camera_throat_radius = 0.025;
  /** Clearance inside the funnel's rim at the mouth [m], >= 0. */
  double margin = 0.01;
  /** L1 penalty of the corridor rows' slacks in soft mode, > 0. */
  double penalty = 1000.0;
  /** Closing speed allowed at the throat, v_t [m/s], > 0. */
  double throat_speed = 0.15;
  /** Growth of the allowed closing speed with the distance along the axis, k [1/s], >= 0. */
  double speed_gain = 1.0;
  /** Time between the horizon steps that the rows constrain [s], >= 0: steps ph, ph − k,
   *  ph − 2k, ... counted back from the last, k = round(step_spacing / dt) within [1, ph]; 0 (or
   *  anything up to 1.5 dt) = every step. */
  double step_spacing = 0.0;
  /** How far past the DS connector, along the funnel's axis toward the DS hull, the MPC aims
   *  the AUV connector [m], >= 0 (with the corridor enabled): the docked pose of the MPC's
   *  references moves this far in. The seat stops the probe at the connector, so the approach
   *  ends pushing through the latch sphere instead of hovering at its centre, where a tracking
   *  error of the DS estimate's size (a camera's centimetres along its line of sight) can hold
   *  the probe just outside it. */
  double insertion_depth = 0.03;
  /** Radial distance of the AUV connector from the funnel's axis at which the aim point is back
   *  at the connector [m], >= 0: the depth used is insertion_depth · max(0, 1 − ρ/ρ_f), with ρ
   *  measured on the MPC's own states (the AUV's and the DS estimate). A probe off the axis
   *  rests on the funnel's wall, and an aim point past the connector presses it harder into the
   *  wall instead of letting the cone centre it; on the axis the full depth pushes it through
   *  the latch sphere. 0 = no fade (the full depth everywhere). */
  double insertion_fade_radius = 0.05;
};

/** The corridor of one DS: everything the row needs besides the DS's pose. */
struct ApproachCorridor {
  /** The DS connector (the throat) in the DS body frame [m]. */
  Vec3 throat_in_ds = Vec3::Zero();
  /** r_t [m]. */
  double throat_radius = 0.04;
  /** b [1/m]. */
  double curvature = 1.0;
  /** δ, the smoothing of ρ at the axis [m]. */
  double smoothing = 1e-3;
  /** v_t [m/s] and k [1/s] of the closing-speed row. */
  double throat_speed = 0.15;
  double speed_gain = 1.0;

  /** f(d_x) [m]. */
  double radius(double axial) const { return throat_radius + curvature * axial * axial; }
};

/** The corridor from the settings and the geometry. Throws std::invalid_argument naming the
 *  setting and its value unless 0 < r_t < r_m. */
ApproachCorridor makeApproachCorridor(const ApproachCorridorSettings& settings,
                                      const DockingGeometry& docking,
                                      const ReceptacleGeometry& receptacle, double probe_radius);

/** The AUV connector's offset from the DS connector in the DS body frame, d above. */
Vec3 corridorOffset(const ApproachCorridor& corridor, const Pose& ds_in_world,
                    const Vec3& point_in_world);

/** The corridor row g (see above; ≤ 0 inside) of a point fixed in a vehicle's body, as a
 *  function of the vehicle's (p, Θ), for a DS with its connector at `throat_world` and body→world
 *  rotation `ds_rotation`. Fills g, the 1×6 gradient w.r.t. (p, Θ) and, if mu is given, the
 *  Hessian μ ∇²g (6×6, symmetric). Pointers may be null. */
void corridorConstraintOnBodyPoint(const ApproachCorridor& corridor, const Vec3& throat_world,
                                   const Mat3& ds_rotation, const Vec3& p, const Vec3& rpy,
                                   const Vec3& point_in_body, double* g,
                                   Eigen::Matrix<double, 1, 6>* dg, const double* mu, Mat6* H);

/** The closing-speed row g = −ḋ_x − v_t − k d_x (≤ 0 when slow enough) of a point fixed in a
 *  vehicle's body, as a function of the vehicle's whole 12-state x = (p, Θ, v, ω), for a DS with its
 *  connector at `throat_world` moving at `throat_velocity_world` and body→world rotation
 *  `ds_rotation`. Fills g, the 1×12 gradient and, if mu is given, the Hessian μ ∇²g (12×12,
 *  symmetric; nonzero in the Θ–Θ, Θ–v and Θ–ω blocks). Pointers may be null. */
void closingSpeedConstraintOnBodyPoint(const ApproachCorridor& corridor, const Vec3& throat_world,
                                       const Vec3& throat_velocity_world, const Mat3& ds_rotation,
                                       const Vec12& x, const Vec3& point_in_body, double* g,
                                       Eigen::Matrix<double, 1, 12>* dg, const double* mu,
                                       Mat12* H);

}  // namespace auv_docking
