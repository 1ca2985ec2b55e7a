#include "auv_docking/sim/simulator.h"

#include <ode/ode.h>
#include <ode/threading_impl.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "auv_docking/common/config_error.h"
#include "auv_docking/model/collision_geometry.h"
#include "auv_docking/model/fossen_model.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {

namespace {

// ODE's global state: initialised once per process, the per-thread data once per thread (the
// in-process campaigns may run one simulator per thread; each has its own dWorld).
void ensureOdeReady() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
  thread_local bool thread_ready = false;
  if (!thread_ready) {
    dAllocateODEDataForThread(dAllocateMaskAll);
    thread_ready = true;
  }
}

void validate(const SimSettings& s) {
  if (!(s.step > 0.0) || !std::isfinite(s.step))
    throw ConfigError("sim.step: must be a positive finite time step [s], got " + valueText(s.step));
  const std::pair<const char*, double> factors[] = {
      {"added_mass", s.plant_mismatch.added_mass},
      {"damping", s.plant_mismatch.damping},
      {"inertia", s.plant_mismatch.inertia}};
  for (const auto& f : factors) {
    if (!(std::isfinite(f.second) && f.second > 0.0))
      throw ConfigError(std::string("sim.plant_mismatch.") + f.first +
                        ": must be a finite factor > 0, got " + valueText(f.second));
  }
}

void validate(const std::string& who, const VehicleParams& p) {
  if (!std::isfinite(p.thrust_min) || !std::isfinite(p.thrust_max) || p.thrust_min > p.thrust_max)
    throw ConfigError(who + ".thrust_min/thrust_max: must be finite with thrust_min <= thrust_max, got " +
                      valueText(p.thrust_min) + " / " + valueText(p.thrust_max));
  if (!(p.thruster_time_constant >= 0.0) || !std::isfinite(p.thruster_time_constant))
    throw ConfigError(who + ".thruster_time_constant: must be >= 0 [s] (0 = no lag), got " +
                      valueText(p.thruster_time_constant));
  if (!p.tcm.allFinite()) throw ConfigError(who + ".tcm: must be finite");
  if (!std::isfinite(p.weight) || !std::isfinite(p.buoyancy) || !p.r_g.allFinite() || !p.r_b.allFinite())
    throw ConfigError(who + ".weight/buoyancy/r_g/r_b: must be finite");
  try {
    FossenModel check(p);  // mass, inertia, added mass, damping, M positive definite
  } catch (const std::invalid_argument& e) {
    throw ConfigError(who + ": " + e.what());
  }
}

void validateContact(const ContactSettings& c, const LatchSettings& l) {
  auto bad = [](const std::string& key, double v, const std::string& what) {
    throw ConfigError("ds.collision." + key + ": " + what + ", got " + valueText(v));
  };
  if (!(c.friction >= 0.0) || !std::isfinite(c.friction)) bad("contact.friction", c.friction, "must be finite and >= 0");
  if (!(c.restitution >= 0.0 && c.restitution <= 1.0)) bad("contact.restitution", c.restitution, "must be in [0, 1]");
  if (!(c.restitution_min_speed >= 0.0) || !std::isfinite(c.restitution_min_speed))
    bad("contact.restitution_min_speed", c.restitution_min_speed, "must be finite and >= 0 [m/s]");
  if (!(c.stiffness > 0.0) || !std::isfinite(c.stiffness)) bad("contact.stiffness", c.stiffness, "must be finite and > 0 [N/m]");
  if (!(c.damping >= 0.0) || !std::isfinite(c.damping)) bad("contact.damping", c.damping, "must be finite and >= 0 [N·s/m]");
  if (!(l.radius > 0.0) || !std::isfinite(l.radius)) bad("latch.radius", l.radius, "must be finite and > 0 [m]");
  if (!(l.speed > 0.0) || !std::isfinite(l.speed)) bad("latch.speed", l.speed, "must be finite and > 0 [m/s]");
  if (!(l.angle > 0.0 && l.angle <= M_PI)) bad("latch.angle", l.angle, "must be in (0, pi] [rad]");
}

void requireFinite(const char* what, const Eigen::Ref<const Eigen::VectorXd>& v) {
  if (!v.allFinite()) {
    std::ostringstream os;
    os << "UnderwaterSimulator: " << what << " must be finite, got [" << v.transpose() << "]";
    throw std::invalid_argument(os.str());
  }
}

Mat3 rotationOf(dBodyID b) {
  const dReal* r = dBodyGetRotation(b);  // row-major 3×4 (ODE dMatrix3)
  Mat3 R;
  R << r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10];
  return R;
}

Vec3 vec3Of(const dReal* a) { return Vec3(a[0], a[1], a[2]); }

void toOde(const Mat3& R, dMatrix3 out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[4 * r + c] = R(r, c);
    out[4 * r + 3] = 0.0;
  }
}

/** Attach a geom to a body at a pose given in the vehicle's body frame (whose origin sits at −r_g
 *  from the ODE body origin, the COG). */
void placeGeom(dGeomID g, dBodyID body, const Vec3& r_g, const Vec3& center_in_body, const Mat3& R) {
  dGeomSetBody(g, body);
  const Vec3 offset = center_in_body - r_g;
  dGeomSetOffsetPosition(g, offset(0), offset(1), offset(2));
  dMatrix3 Rode;
  toOde(R, Rode);
  dGeomSetOffsetRotation(g, Rode);
}

dGeomID makeBox(dSpaceID space, dBodyID body, const Vec3& r_g, const BoxShape& b) {
  dGeomID g = dCreateBox(space, b.size(0), b.size(1), b.size(2));
  placeGeom(g, body, r_g, b.center, b.R);
  return g;
}

/** ODE's capsule lies along its local z between the centres of its end caps. */
dGeomID makeCapsule(dSpaceID space, dBodyID body, const Vec3& r_g, const CapsuleShape& c) {
  const Vec3 axis = c.b - c.a;
  const double length = axis.norm();
  const Vec3 z = axis / length;
  const Vec3 x = (std::abs(z(0)) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(z).normalized();
  Mat3 R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  dGeomID g = dCreateCapsule(space, c.radius, length);
  placeGeom(g, body, r_g, 0.5 * (c.a + c.b), R);
  return g;
}

// One vehicle: its model and its ODE body. The ODE body's origin is the COG (ODE requires the
// centre of mass at the body origin); the reported state is that of the model's body origin,
// which sits at −r_g from the COG (r_g = 0 by default).
struct Vehicle {
  Vehicle(const VehicleConfig& c, dWorldID world) : cfg(c), model(c.params) {
    body = dBodyCreate(world);
    dMass mass;
    const VehicleParams& p = cfg.params;
    // The ODE body carries M_RB; the added mass is in ν̇ (the wrench below). A contact impulse is
    // re-applied with the full inertia M_RB + M_A after the step (applyContactImpulse).
    ode_mass = p.mass;
    ode_inertia = p.inertia;
    dMassSetParameters(&mass, ode_mass, 0.0, 0.0, 0.0, ode_inertia(0), ode_inertia(1), ode_inertia(2),
                       0.0, 0.0, 0.0);
    dBodySetMass(body, &mass);
    // The gyroscopic term ω × I ω is supplied in our torque (see step()), not by ODE, so the
    // result does not depend on how ODE treats it. Exact finite rotations for the attitude.
    dBodySetGyroscopicMode(body, 0);
    dBodySetFiniteRotationMode(body, 1);
    dBodySetFiniteRotationAxis(body, 0.0, 0.0, 0.0);
    dBodySetAutoDisableFlag(body, 0);
  }

  void setState(const Vec12& x) {
    const Vec3& r_g = cfg.params.r_g;
    const Mat3 R = rotation(x.segment<3>(idx::kAtt));
    const Vec3 v_b = x.segment<3>(idx::kLin);
    const Vec3 w_b = x.segment<3>(idx::kAng);
    const Vec3 p_cog_world = x.segment<3>(idx::kPos) + R * r_g;
    const Vec3 v_cog_world = R * (v_b + w_b.cross(r_g));
    const Vec3 w_world = R * w_b;
    dMatrix3 Rode = {R(0, 0), R(0, 1), R(0, 2), 0.0, R(1, 0), R(1, 1),
                     R(1, 2), 0.0,     R(2, 0), R(2, 1), R(2, 2), 0.0};
    dBodySetPosition(body, p_cog_world(0), p_cog_world(1), p_cog_world(2));
    dBodySetRotation(body, Rode);
    dBodySetLinearVel(body, v_cog_world(0), v_cog_world(1), v_cog_world(2));
    dBodySetAngularVel(body, w_world(0), w_world(1), w_world(2));
    dBodySetForce(body, 0.0, 0.0, 0.0);
    dBodySetTorque(body, 0.0, 0.0, 0.0);
  }

  Vec12 state() const {
    const Vec3& r_g = cfg.params.r_g;
    const Mat3 R = rotationOf(body);
    const Vec3 w_b = R.transpose() * vec3Of(dBodyGetAngularVel(body));
    const Vec3 v_b = R.transpose() * vec3Of(dBodyGetLinearVel(body)) - w_b.cross(r_g);
    Vec12 x;
    x.segment<3>(idx::kPos) = vec3Of(dBodyGetPosition(body)) - R * r_g;
    x.segment<3>(idx::kAtt) = eulerFromRotation(R);
    x.segment<3>(idx::kLin) = v_b;
    x.segment<3>(idx::kAng) = w_b;
    return x;
  }

  // World-frame accelerations that ODE integrates: of the COG velocity and of ω_world.
  struct WorldAccel {
    Vec3 a_cog;
    Vec3 alpha;
  };

  // ν̇ of the full model (2.5) at the ODE state (R, p_cog, v_cog, ω, all world), mapped to the
  // world-frame rates ODE integrates: ω̇_world = R ω̇_body and
  //   a_cog = R (v̇ + ω × v + ω̇ × r_g + ω × (ω × r_g))   (body-frame ν at the body origin).
  // Thrust is a body-fixed wrench; the disturbance is a world wrench at the body origin.
  WorldAccel accelerationAt(const Mat3& R, const Vec3& p_cog, const Vec3& v_cog_world,
                            const Vec3& w_world, const Vec6& tau_body_fixed,
                            const Vec3& current_world) const {
    const VehicleParams& p = cfg.params;
    const Vec3 w = R.transpose() * w_world;
    const Vec3 v = R.transpose() * v_cog_world - w.cross(p.r_g);
    Vec12 x;
    x << p_cog - R * p.r_g, eulerFromRotation(R), v, w;
    Vec6 tau = tau_body_fixed;
    tau.head<3>() += R.transpose() * disturbance_world.head<3>();
    tau.tail<3>() += R.transpose() * disturbance_world.tail<3>();
    const Vec6 nu_dot = model.acceleration(x, tau, current_world);  // (2.5), M = M_RB + M_A
    const Vec3 v_dot = nu_dot.head<3>(), w_dot = nu_dot.tail<3>();
    WorldAccel acc;
    acc.a_cog = R * (v_dot + w.cross(v) + w_dot.cross(p.r_g) + w.cross(w.cross(p.r_g)));
    acc.alpha = R * w_dot;
    return acc;
  }

  // Before dWorldStep: read the state x_n, evaluate ν̇_n and add to the ODE body the wrench
  // F = m a_cog, T = I_world α (times `fraction`: 1 for semi-implicit Euler, ½ for the first
  // half kick of Heun). ODE integrates m v̇_cog = F and I_world ω̇ = T (gyroscopic mode off: the
  // ω × Iω term is inside a_cog/α through the model's C_RB), so the full-step wrench is exactly
  // F_ode = M_RB ν̇ + the rigid-body Coriolis terms in ODE's frame; the added mass, C_A, damping,
  // restoring forces and current are all inside ν̇ (no one-step-late added-mass force).
  void beginStep(const Vec6& tau_body_fixed, const Vec3& current_world, double fraction) {
    R_n = rotationOf(body);
    v_n = vec3Of(dBodyGetLinearVel(body));
    w_n = vec3Of(dBodyGetAngularVel(body));
    acc_n = accelerationAt(R_n, vec3Of(dBodyGetPosition(body)), v_n, w_n, tau_body_fixed, current_world);
    const Vec3 F_world = fraction * ode_mass * acc_n.a_cog;
    const Vec3 T_world = fraction * (R_n * ode_inertia.asDiagonal() * R_n.transpose() * acc_n.alpha);
    dBodyAddForce(body, F_world(0), F_world(1), F_world(2));
    dBodyAddTorque(body, T_world(0), T_world(1), T_world(2));
  }

  // Heun only, after dWorldStep (pose x_{n+1} from ODE's drift with the mid-step velocity): the
  // closing half kick ν_{n+1} = ν_n + h/2 (ν̇_n + ν̇(x_{n+1}, ν_n + h ν̇_n)), an impulse on the body.
  // When a contact or the latch acted in the step (`constrained`), ODE's velocity after the step
  // holds that impulse too: the kick then starts from it, ν_{n+1} = ν_ode + h/2 ν̇(x_{n+1},
  // ν_ode + h/2 ν̇_n) (the same as above when the constraint impulse is zero).
  void closeStep(const Vec6& tau_body_fixed, const Vec3& current_world, double h, bool constrained) {
    if (constrained) {
      const Vec3 v_ode = vec3Of(dBodyGetLinearVel(body)), w_ode = vec3Of(dBodyGetAngularVel(body));
      const WorldAccel acc_1 =
          accelerationAt(rotationOf(body), vec3Of(dBodyGetPosition(body)), v_ode + 0.5 * h * acc_n.a_cog,
                         w_ode + 0.5 * h * acc_n.alpha, tau_body_fixed, current_world);
      const Vec3 v_new = v_ode + 0.5 * h * acc_1.a_cog;
      const Vec3 w_new = w_ode + 0.5 * h * acc_1.alpha;
      dBodySetLinearVel(body, v_new(0), v_new(1), v_new(2));
      dBodySetAngularVel(body, w_new(0), w_new(1), w_new(2));
      return;
    }
    const Vec3 v_pred = v_n + h * acc_n.a_cog;
    const Vec3 w_pred = w_n + h * acc_n.alpha;
    const WorldAccel acc_1 = accelerationAt(rotationOf(body), vec3Of(dBodyGetPosition(body)), v_pred,
                                            w_pred, tau_body_fixed, current_world);
    const Vec3 v_new = v_n + 0.5 * h * (acc_n.a_cog + acc_1.a_cog);
    const Vec3 w_new = w_n + 0.5 * h * (acc_n.alpha + acc_1.alpha);
    dBodySetLinearVel(body, v_new(0), v_new(1), v_new(2));
    dBodySetAngularVel(body, w_new(0), w_new(1), w_new(2));
  }

  // After dWorldStep: ODE applied the step's contact impulse (force F, torque T about the COG,
  // world frame, over h) to the rigid body alone (M_RB). In water the same impulse meets the
  // added mass too: replace ODE's velocity change by M⁻¹ [Rᵀ F h; Rᵀ T h] with M = M_RB + M_A
  // (diagonal, body frame), so that a contact exchanges momentum with the full inertia.
  void applyContactImpulse(const Vec3& F, const Vec3& T, double h) {
    const Mat3 R = rotationOf(body);
    const Vec6 M = cfg.params.totalMassDiagonal();
    const Vec3 dv_ode = F * h / ode_mass;
    const Vec3 dw_ode = R * (R.transpose() * T * h).cwiseQuotient(ode_inertia);
    const Vec3 dv_true = R * (R.transpose() * F * h).cwiseQuotient(M.head<3>());
    const Vec3 dw_true = R * (R.transpose() * T * h).cwiseQuotient(M.tail<3>());
    const Vec3 v = vec3Of(dBodyGetLinearVel(body)) + dv_true - dv_ode;
    const Vec3 w = vec3Of(dBodyGetAngularVel(body)) + dw_true - dw_ode;
    dBodySetLinearVel(body, v(0), v(1), v(2));
    dBodySetAngularVel(body, w(0), w(1), w(2));
  }

  VehicleConfig cfg;
  FossenModel model;
  dBodyID body = nullptr;
  /** Mass and principal inertia of the ODE body (see the constructor). */
  double ode_mass = 0.0;
  Vec3 ode_inertia = Vec3::Zero();
  Vec6 disturbance_world = Vec6::Zero();
  // Start-of-step ODE state (world) and accelerations, kept for the closing half kick.
  Mat3 R_n = Mat3::Identity();
  Vec3 v_n = Vec3::Zero();
  Vec3 w_n = Vec3::Zero();
  WorldAccel acc_n{Vec3::Zero(), Vec3::Zero()};
};

}  // namespace

struct UnderwaterSimulator::Impl {
  /** Contacts dCollide may report per geom pair. */
  static constexpr int kMaxContactsPerPair = 4;

  Impl(const SimSettings& s, const VehicleConfig& auv_cfg, const VehicleConfig& ds_cfg)
      : settings(s),
        world((ensureOdeReady(), dWorldCreate())),
        auv(auv_cfg, world),
        ds(ds_cfg, world) {
    // No gravity in ODE: weight and buoyancy are both in the model's g(Θ) (2.7).
    dWorldSetGravity(world, 0.0, 0.0, 0.0);
    dWorldSetAutoDisableFlag(world, 0);
    // Each world gets its own (single-threaded) stepping implementation: without one, ODE steps
    // every world through one process-wide default whose job bookkeeping is not thread-safe, and
    // two simulators stepping in two threads abort inside ODE (seen: "ODE INTERNAL ERROR 1:
    // current_job->m_dependencies_count != 0").
    threading = dThreadingAllocateSelfThreadedImplementation();
    if (threading == nullptr) throw std::runtime_error("UnderwaterSimulator: cannot allocate ODE threading");
    dWorldSetStepThreadingImplementation(world, dThreadingImplementationGetFunctions(threading), threading);
    if (s.physical_docking) buildCollision();
  }
  ~Impl() {
    if (contact_group != nullptr) dJointGroupDestroy(contact_group);
    if (space != nullptr) dSpaceDestroy(space);  // destroys its geoms (cleanup mode on)
    dWorldSetStepThreadingImplementation(world, nullptr, nullptr);
    dWorldDestroy(world);
    dThreadingFreeImplementation(threading);
  }

  // The geoms of both vehicles in one simple space (a deterministic pair order): the AUV's hull
  // and probe, the DS's hull, funnel staves and seat.
  void buildCollision() {
    const CollisionGeometry& ga = auv.cfg.collision.geometry;
    const CollisionGeometry& gd = ds.cfg.collision.geometry;
    CapsuleShape probe;
    std::vector<BoxShape> receptacle;
    try {
      probe = probeCapsule(ga, auv.cfg.docking.auv_connector_in_auv.p);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("auv.collision: ") + e.what());
    }
    try {
      receptacle = receptacleBoxes(gd, ds.cfg.docking.ds_connector_in_ds.p);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("ds.collision: ") + e.what());
    }
    space = dSimpleSpaceCreate(nullptr);
    dSpaceSetCleanup(space, 1);
    contact_group = dJointGroupCreate(0);
    auv_geoms = 2;
    makeBox(space, auv.body, auv.cfg.params.r_g, hullBox(ga));
    makeCapsule(space, auv.body, auv.cfg.params.r_g, probe);
    ds_geoms = 1 + static_cast<int>(receptacle.size());
    makeBox(space, ds.body, ds.cfg.params.r_g, hullBox(gd));
    for (const BoxShape& b : receptacle) makeBox(space, ds.body, ds.cfg.params.r_g, b);
    // Feedback slots for every contact joint one step can hold (they must outlive the step).
    feedback.resize(static_cast<std::size_t>(auv_geoms * ds_geoms * kMaxContactsPerPair));
    step_contacts.resize(feedback.size());
    const DockingGeometry& dg = auv.cfg.docking;
    r_ac_cog = dg.auv_connector_in_auv.p - auv.cfg.params.r_g;
    r_dc_cog = dg.ds_connector_in_ds.p - ds.cfg.params.r_g;
    R_dp_in_ds = dg.dockedPoseInDs().R();
  }

  static void nearCallback(void* data, dGeomID o1, dGeomID o2) {
    static_cast<Impl*>(data)->collidePair(o1, o2);
  }

  // One geom pair: only pairs of the two vehicles touch. The AUV's geom goes first, so that the
  // normal points from the DS into the AUV and joint body 1 is the AUV.
  void collidePair(dGeomID o1, dGeomID o2) {
    const dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
    if (b1 == b2) return;
    if (b1 != auv.body) std::swap(o1, o2);
    dContactGeom found[kMaxContactsPerPair];
    const int n = dCollide(o1, o2, kMaxContactsPerPair, found, sizeof(dContactGeom));
    if (n <= 0) return;
    // A pair that was not touching in the last step is an impact: its approach speed counts.
    const std::pair<dGeomID, dGeomID> pair(o1, o2);
    const bool impact = std::find(touching_before.begin(), touching_before.end(), pair) == touching_before.end();
    touching_now.push_back(pair);
    for (int i = 0; i < n && n_step_contacts < static_cast<int>(feedback.size()); ++i) {
      dContact c{};
      c.surface = surface;
      c.geom = found[i];
      const dJointID j = dJointCreateContact(world, contact_group, &c);
      dJointAttach(j, auv.body, ds.body);
      dJointSetFeedback(j, &feedback[n_step_contacts]);
      ContactPoint& p = step_contacts[n_step_contacts];
      p.position = vec3Of(found[i].pos);
      p.normal = vec3Of(found[i].normal);
      p.depth = found[i].depth;
      p.normal_force = 0.0;
      // Normal approach speed of the two bodies at the point (before the step).
      dVector3 va, vd;
      dBodyGetPointVel(auv.body, p.position(0), p.position(1), p.position(2), va);
      dBodyGetPointVel(ds.body, p.position(0), p.position(1), p.position(2), vd);
      if (impact) step_approach = std::max(step_approach, -(vec3Of(va) - vec3Of(vd)).dot(p.normal));
      ++n_step_contacts;
    }
  }

  // Contact joints of this step: a compliant contact whose spring k and damper c (per metre of
  // penetration) give ODE's ERP = h k / (h k + c) and CFM = 1 / (h k + c), with Coulomb friction
  // (friction pyramid scaled by the normal force) and restitution.
  void collide(double h) {
    n_step_contacts = 0;
    step_approach = 0.0;
    touching_before.swap(touching_now);
    touching_now.clear();
    if (latch_joint != nullptr) return;  // latched: the fixed joint holds the pose
    const ContactSettings& c = ds.cfg.collision.contact;
    surface = dSurfaceParameters{};
    surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    if (c.restitution > 0.0) surface.mode |= dContactBounce;
    surface.mu = c.friction;
    surface.bounce = c.restitution;
    surface.bounce_vel = c.restitution_min_speed;
    surface.soft_erp = h * c.stiffness / (h * c.stiffness + c.damping);
    surface.soft_cfm = 1.0 / (h * c.stiffness + c.damping);
    dSpaceCollide(space, this, &nearCallback);
  }

  // After dWorldStep: contact forces and episodes, then the latch.
  void afterContactStep(double t_start, double t_end) {
    points.assign(step_contacts.begin(), step_contacts.begin() + n_step_contacts);
    Vec3 total = Vec3::Zero();
    for (int i = 0; i < n_step_contacts; ++i) {
      const Vec3 f = vec3Of(feedback[i].f1);  // on the AUV
      points[i].normal_force = f.dot(points[i].normal);
      total += f;
    }
    dJointGroupEmpty(contact_group);
    const bool contact_now = n_step_contacts > 0;
    if (contact_now && !report.latched) {
      if (!report.in_contact) {
        ++report.contact_episodes;
        if (report.first_contact_time < 0.0) report.first_contact_time = t_start;
      }
      report.impact_speed = std::max(report.impact_speed, step_approach);
      report.peak_contact_force = std::max(report.peak_contact_force, total.norm());
    }
    report.in_contact = contact_now;
    if (latch_joint == nullptr) checkLatch(t_end);
  }

  // The latch (collision.latch of the DS): the probe tip (the AUV connector) inside the latch
  // sphere around the DS connector, slower than the latch speed relative to it and within the
  // latch angle of the docked attitude. An entry into the sphere faster than the latch speed
  // trips past the catch until the tip has left the sphere.
  void checkLatch(double t) {
    const LatchSettings& l = ds.cfg.collision.latch;
    const Mat3 Ra = rotationOf(auv.body), Rd = rotationOf(ds.body);
    const Vec3 p_ac = vec3Of(dBodyGetPosition(auv.body)) + Ra * r_ac_cog;
    const Vec3 p_dc = vec3Of(dBodyGetPosition(ds.body)) + Rd * r_dc_cog;
    const bool inside = (p_ac - p_dc).norm() <= l.radius;
    if (!inside) {
      latch_tripped = false;
      latch_inside = false;
      return;
    }
    dVector3 va, vd;
    dBodyGetPointVel(auv.body, p_ac(0), p_ac(1), p_ac(2), va);
    dBodyGetPointVel(ds.body, p_dc(0), p_dc(1), p_dc(2), vd);
    const double speed = (vec3Of(va) - vec3Of(vd)).norm();
    if (!latch_inside && speed > l.speed) {
      latch_tripped = true;
      ++report.latch_trips;
    }
    latch_inside = true;
    if (latch_tripped || speed > l.speed) return;
    if (rotationAngleBetween(Ra, Rd * R_dp_in_ds) > l.angle) return;
    latch_joint = dJointCreateFixed(world, nullptr);
    dJointAttach(latch_joint, auv.body, ds.body);
    dJointSetFixed(latch_joint);
    report.latched = true;
    report.latch_time = t;
    report.latch_speed = speed;
  }

  void resetContacts() {
    if (latch_joint != nullptr) {
      dJointDestroy(latch_joint);
      latch_joint = nullptr;
    }
    if (contact_group != nullptr) dJointGroupEmpty(contact_group);
    report = ContactReport{};
    points.clear();
    touching_before.clear();
    touching_now.clear();
    latch_inside = false;
    latch_tripped = false;
  }

  void step(double h) {
    const bool heun = settings.integrator == SimIntegrator::kHeun;
    const double fraction = heun ? 0.5 : 1.0;
    const Vec8 f_mean = meanThrust(h);
    const Vec6 tau_auv = auv.cfg.params.tcm * f_mean;  // τ = T f (5.1), body-fixed
    impulse += f_mean * h;
    const Vec6 tau_ds = Vec6::Zero();                         // no thrusters on the DS
    auv.beginStep(tau_auv, current_world, fraction);
    ds.beginStep(tau_ds, current_world, fraction);
    if (space != nullptr) collide(h);
    if (!dWorldStep(world, h)) throw std::runtime_error("UnderwaterSimulator: dWorldStep failed (out of memory)");
    if (n_step_contacts > 0) {
      Vec3 F = Vec3::Zero(), T_auv = Vec3::Zero(), T_ds = Vec3::Zero(), F_ds = Vec3::Zero();
      for (int i = 0; i < n_step_contacts; ++i) {
        F += vec3Of(feedback[i].f1);
        T_auv += vec3Of(feedback[i].t1);
        F_ds += vec3Of(feedback[i].f2);
        T_ds += vec3Of(feedback[i].t2);
      }
      auv.applyContactImpulse(F, T_auv, h);
      ds.applyContactImpulse(F_ds, T_ds, h);
    }
    const bool constrained = n_step_contacts > 0 || latch_joint != nullptr;
    if (heun) {
      auv.closeStep(tau_auv, current_world, h, constrained);
      ds.closeStep(tau_ds, current_world, h, constrained);
    }
    updateLag(h);
    if (space != nullptr) afterContactStep(time, time + h);
    time += h;
  }

  // Mean over [t, t+h] of the first-order lag f' = (f_cmd − f)/T under a held command: the exact
  // impulse of the thrust over the step.
  Vec8 meanThrust(double h) const {
    const double T = auv.cfg.params.thruster_time_constant;
    if (T <= 0.0) return applied;
    const double mean_factor = -T / h * std::expm1(-h / T);  // (1 − e^{−h/T}) T/h
    return command + (applied - command) * mean_factor;
  }
  // Exact discretisation f(t+h) = f_cmd + (f(t) − f_cmd) e^{−h/T}.
  void updateLag(double h) {
    const double T = auv.cfg.params.thruster_time_constant;
    if (T <= 0.0) {
      applied = command;
    } else {
      applied = command + (applied - command) * std::exp(-h / T);
    }
  }

  SimSettings settings;
  dWorldID world;
  dThreadingImplementationID threading = nullptr;
  Vehicle auv;
  Vehicle ds;
  Vec8 command = Vec8::Zero();  ///< saturated command [N]
  Vec8 applied = Vec8::Zero();  ///< lagged thrust [N]
  Vec8 impulse = Vec8::Zero();  ///< ∫ applied thrust dt since the start or reset [N·s]
  Vec3 current_world = Vec3::Zero();
  double time = 0.0;

  // Physical docking (null/empty without it).
  dSpaceID space = nullptr;
  dJointGroupID contact_group = nullptr;
  dJointID latch_joint = nullptr;
  int auv_geoms = 0, ds_geoms = 0;
  dSurfaceParameters surface{};
  std::vector<dJointFeedback> feedback;     ///< one slot per possible contact joint of a step
  std::vector<ContactPoint> step_contacts;  ///< the contacts being made this step
  int n_step_contacts = 0;
  double step_approach = 0.0;               ///< largest impact approach speed this step [m/s]
  /** Geom pairs (AUV geom, DS geom) in contact in the last / this step. */
  std::vector<std::pair<dGeomID, dGeomID>> touching_before, touching_now;
  std::vector<ContactPoint> points;         ///< contacts of the last step, with their forces
  ContactReport report;
  bool latch_inside = false, latch_tripped = false;
  Vec3 r_ac_cog = Vec3::Zero(), r_dc_cog = Vec3::Zero();  ///< connectors from each COG, body frame
  Mat3 R_dp_in_ds = Mat3::Identity();
};

UnderwaterSimulator::UnderwaterSimulator(const SimSettings& settings, const VehicleConfig& auv,
                                         const VehicleConfig& ds, const Vec12& x_auv0,
                                         const Vec12& x_ds0) {
  validate(settings);
  // The plant: both vehicles with the mismatch factors applied (validated like any config).
  VehicleConfig auv_plant = auv, ds_plant = ds;
  auv_plant.params = withMismatch(auv.params, settings.plant_mismatch);
  ds_plant.params = withMismatch(stationParams(ds), settings.plant_mismatch);
  validate("auv", auv_plant.params);
  validate("ds", ds_plant.params);
  validate("auv", auv.params);
  validate("ds", stationParams(ds));
  if (settings.physical_docking) validateContact(ds.collision.contact, ds.collision.latch);
  requireFinite("x_auv0", x_auv0);
  requireFinite("x_ds0", x_ds0);
  impl_ = std::make_unique<Impl>(settings, auv_plant, ds_plant);
  reset(x_auv0, x_ds0);
}

UnderwaterSimulator::~UnderwaterSimulator() = default;

void UnderwaterSimulator::reset(const Vec12& x_auv0, const Vec12& x_ds0) {
  requireFinite("x_auv0", x_auv0);
  requireFinite("x_ds0", x_ds0);
  Impl& s = *impl_;
  s.auv.setState(x_auv0);
  s.ds.setState(x_ds0);
  s.auv.disturbance_world.setZero();
  s.ds.disturbance_world.setZero();
  s.command.setZero();
  s.applied.setZero();
  s.impulse.setZero();
  s.current_world.setZero();
  s.time = 0.0;
  s.resetContacts();
}

void UnderwaterSimulator::setThrustCommand(const Vec8& f) {
  requireFinite("thrust command", f);
  const VehicleParams& p = impl_->auv.cfg.params;
  impl_->command = f.cwiseMax(p.thrust_min).cwiseMin(p.thrust_max);
  if (p.thruster_time_constant <= 0.0) impl_->applied = impl_->command;
}

void UnderwaterSimulator::setDsDisturbance(const Vec6& wrench_world) {
  requireFinite("DS disturbance wrench", wrench_world);
  impl_->ds.disturbance_world = wrench_world;
}

void UnderwaterSimulator::setAuvDisturbance(const Vec6& wrench_world) {
  requireFinite("AUV disturbance wrench", wrench_world);
  impl_->auv.disturbance_world = wrench_world;
}

void UnderwaterSimulator::setCurrent(const Vec3& current_world) {
  requireFinite("current", current_world);
  impl_->current_world = current_world;
}

void UnderwaterSimulator::advance(double duration) {
  if (!(duration >= 0.0) || !std::isfinite(duration))
    throw std::invalid_argument("UnderwaterSimulator::advance: duration must be finite and >= 0, got " +
                                valueText(duration));
  const double h = impl_->settings.step;
  // Whole steps, then one remainder step; a remainder below 1e-9 h is rounding, not time.
  const double ratio = duration / h;
  long n = static_cast<long>(std::floor(ratio + 1e-9));
  const double rest = duration - n * h;
  for (long i = 0; i < n; ++i) impl_->step(h);
  if (rest > 1e-9 * h) impl_->step(rest);
}

double UnderwaterSimulator::time() const { return impl_->time; }
Vec12 UnderwaterSimulator::auvState() const { return impl_->auv.state(); }
Vec12 UnderwaterSimulator::dsState() const { return impl_->ds.state(); }
Vec8 UnderwaterSimulator::appliedThrust() const { return impl_->applied; }
Vec8 UnderwaterSimulator::saturatedThrustCommand() const { return impl_->command; }
Vec8 UnderwaterSimulator::thrustImpulse() const { return impl_->impulse; }
Vec6 UnderwaterSimulator::appliedThrustWrench() const { return impl_->auv.cfg.params.tcm * impl_->applied; }

VehicleFrames UnderwaterSimulator::auvFrames() const {
  return auv_docking::auvFrames(auvState(), impl_->auv.cfg.docking, impl_->auv.cfg.camera);
}
VehicleFrames UnderwaterSimulator::dsFrames() const {
  return auv_docking::dsFrames(dsState(), impl_->ds.cfg.docking, impl_->ds.cfg.camera);
}
const VehicleConfig& UnderwaterSimulator::auvConfig() const { return impl_->auv.cfg; }
const VehicleConfig& UnderwaterSimulator::dsConfig() const { return impl_->ds.cfg; }
const SimSettings& UnderwaterSimulator::settings() const { return impl_->settings; }
const ContactReport& UnderwaterSimulator::contactReport() const { return impl_->report; }
const std::vector<ContactPoint>& UnderwaterSimulator::contactPoints() const { return impl_->points; }

}  // namespace auv_docking
