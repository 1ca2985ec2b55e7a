#pragma once
// Vehicle parameters (docs/model.md, thesis Table 5.1). Read from the vehicle file
// (bluerov2_heavy.yaml of the package's configuration) by loadVehicleConfig, vehicle_config.h.
#include "auv_docking/model/types.h"

namespace auv_docking {

struct VehicleParams {
  /** Rigid-body mass [kg]. */
  double mass = 11.5;
  /** Principal moments of inertia about the COG (Ixx, Iyy, Izz) [kg·m²]. */
  Vec3 inertia = Vec3(0.16, 0.16, 0.16);
  /** Diagonal added mass (surge, sway, heave [kg], roll, pitch, yaw [kg·m²]). */
  Vec6 added_mass = (Vec6() << 5.5, 12.7, 14.6, 0.12, 0.12, 0.12).finished();
  /** Diagonal linear damping D_L, positive (docs/decisions.md#vehicle-model) [N·s/m, N·m·s/rad]. */
  Vec6 linear_damping = (Vec6() << 4.03, 6.22, 5.18, 0.07, 0.07, 0.07).finished();
  /** Diagonal quadratic damping D_Q, positive; simulator only [N·s²/m², N·m·s²/rad²]. */
  Vec6 quadratic_damping = (Vec6() << 18.18, 21.66, 36.99, 1.55, 1.55, 1.55).finished();
  /** Weight W = m g [N]. */
  double weight = 11.5 * 9.81;
  /** Buoyancy B [N]. Neutral by default (W = B). */
  double buoyancy = 11.5 * 9.81;
  /** Centre of gravity in the body frame [m] (the body origin is at the COG by default). */
  Vec3 r_g = Vec3::Zero();
  /** Centre of buoyancy in the body frame [m]. */
  Vec3 r_b = Vec3::Zero();
  /** Thruster configuration matrix, τ = T f (5.1). */
  Mat6x8 tcm = defaultTcm();
  /** Lower thrust bound per thruster [N]. */
  double thrust_min = -40.0;
  /** Upper thrust bound per thruster [N]. */
  double thrust_max = 40.0;
  /** First-order thruster lag time constant [s]; 0 = no lag (simulator only). */
  double thruster_time_constant = 0.0;

  /** M_RB as a diagonal 6-vector (m, m, m, Ixx, Iyy, Izz). */
  Vec6 rigidBodyDiagonal() const {
    Vec6 d;
    d << mass, mass, mass, inertia;
    return d;
  }
  /** Diagonal of M = M_RB + M_A. */
  Vec6 totalMassDiagonal() const { return rigidBodyDiagonal() + added_mass; }

  /** The BlueROV2 Heavy TCM of docs/model.md. */
  static Mat6x8 defaultTcm() {
    Mat6x8 t;
    t << 0.866, 0.866, -0.866, -0.866, 0.0, 0.0, 0.0, 0.0,        //
        -0.500, 0.500, 0.499, -0.499, 0.0, 0.0, 0.0, 0.0,         //
        0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0,                   //
        -0.0145, 0.0145, 0.0145, -0.0145, -0.213, 0.223, -0.213, 0.223,  //
        -0.025, -0.025, 0.025, 0.025, -0.124, -0.124, 0.116, 0.116,      //
        -0.162, 0.153, -0.157, 0.166, 0.0, 0.0, 0.0, 0.0;
    return t;
  }
};

/** Plant mismatch (beyond the thesis): factors on a plant's parameters, so that the simulator's
 *  vehicles differ from the model the MPC predicts with. 1 everywhere is the nominal plant. */
struct PlantMismatch {
  /** Factor on every added-mass entry (M_A, surge … yaw). */
  double added_mass = 1.0;
  /** Factor on every linear and quadratic damping coefficient (D_L and D_Q, surge … yaw). */
  double damping = 1.0;
  /** Factor on the rigid-body moments of inertia (Ixx, Iyy, Izz); the mass, and so weight and
   *  buoyancy, are unchanged. */
  double inertia = 1.0;

  bool isNominal() const { return added_mass == 1.0 && damping == 1.0 && inertia == 1.0; }
};

/** How far beyond a thrust bound an input may lie before it counts as violating it [N]. */
constexpr double kThrustBoundTolerance = 1e-6;

/** The entries of the thrust vector u outside [thrust_min, thrust_max] by more than `tol`
 *  (a non-finite entry counts). */
inline int thrustBoundViolations(const Vec8& u, const VehicleParams& p,
                                 double tol = kThrustBoundTolerance) {
  int n = 0;
  for (int k = 0; k < u.size(); ++k) {
    if (!(u(k) >= p.thrust_min - tol && u(k) <= p.thrust_max + tol)) ++n;
  }
  return n;
}

/** `p` with the factors of `m` applied (the factors are not validated here). */
inline VehicleParams withMismatch(VehicleParams p, const PlantMismatch& m) {
  p.added_mass *= m.added_mass;
  p.linear_damping *= m.damping;
  p.quadratic_damping *= m.damping;
  p.inertia *= m.inertia;
  return p;
}

}  // namespace auv_docking
