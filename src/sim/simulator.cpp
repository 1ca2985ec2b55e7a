#include "auv_docking/sim/simulator.h"

#include <ode/ode.h>
#include <ode/threading_impl.h>

#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "auv_docking/config/config_error.h"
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

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void validate(const SimSettings& s) {
  if (!(s.step > 0.0) || !std::isfinite(s.step))
    throw ConfigError("sim.step: must be a positive finite time step [s], got " + num(s.step));
  const std::pair<const char*, double> factors[] = {
      {"added_mass", s.plant_mismatch.added_mass},
      {"damping", s.plant_mismatch.damping},
      {"inertia", s.plant_mismatch.inertia}};
  for (const auto& f : factors) {
    if (!(std::isfinite(f.second) && f.second > 0.0))
      throw ConfigError(std::string("sim.plant_mismatch.") + f.first +
                        ": must be a finite factor > 0, got " + num(f.second));
  }
}

void validate(const std::string& who, const VehicleParams& p) {
  if (!std::isfinite(p.thrust_min) || !std::isfinite(p.thrust_max) || p.thrust_min > p.thrust_max)
    throw ConfigError(who + ".thrust_min/thrust_max: must be finite with thrust_min <= thrust_max, got " +
                      num(p.thrust_min) + " / " + num(p.thrust_max));
  if (!(p.thruster_time_constant >= 0.0) || !std::isfinite(p.thruster_time_constant))
    throw ConfigError(who + ".thruster_time_constant: must be >= 0 [s] (0 = no lag), got " +
                      num(p.thruster_time_constant));
  if (!p.tcm.allFinite()) throw ConfigError(who + ".tcm: must be finite");
  if (!std::isfinite(p.weight) || !std::isfinite(p.buoyancy) || !p.r_g.allFinite() || !p.r_b.allFinite())
    throw ConfigError(who + ".weight/buoyancy/r_g/r_b: must be finite");
  try {
    FossenModel check(p);  // mass, inertia, added mass, damping, M positive definite
  } catch (const std::invalid_argument& e) {
    throw ConfigError(who + ": " + e.what());
  }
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

// One vehicle: its model and its ODE body. The ODE body's origin is the COG (ODE requires the
// centre of mass at the body origin); the reported state is that of the model's body origin,
// which sits at −r_g from the COG (r_g = 0 by default).
struct Vehicle {
  Vehicle(const VehicleConfig& c, dWorldID world) : cfg(c), model(c.params) {
    body = dBodyCreate(world);
    dMass mass;
    const VehicleParams& p = cfg.params;
    dMassSetParameters(&mass, p.mass, 0.0, 0.0, 0.0, p.inertia(0), p.inertia(1), p.inertia(2), 0.0,
                       0.0, 0.0);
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
    const VehicleParams& p = cfg.params;
    const Vec3 F_world = fraction * p.mass * acc_n.a_cog;
    const Vec3 T_world = fraction * (R_n * p.inertia.asDiagonal() * R_n.transpose() * acc_n.alpha);
    dBodyAddForce(body, F_world(0), F_world(1), F_world(2));
    dBodyAddTorque(body, T_world(0), T_world(1), T_world(2));
  }

  // Heun only, after dWorldStep (pose x_{n+1} from ODE's drift with the mid-step velocity): the
  // closing half kick ν_{n+1} = ν_n + h/2 (ν̇_n + ν̇(x_{n+1}, ν_n + h ν̇_n)), an impulse on the body.
  void closeStep(const Vec6& tau_body_fixed, const Vec3& current_world, double h) {
    const Vec3 v_pred = v_n + h * acc_n.a_cog;
    const Vec3 w_pred = w_n + h * acc_n.alpha;
    const WorldAccel acc_1 = accelerationAt(rotationOf(body), vec3Of(dBodyGetPosition(body)), v_pred,
                                            w_pred, tau_body_fixed, current_world);
    const Vec3 v_new = v_n + 0.5 * h * (acc_n.a_cog + acc_1.a_cog);
    const Vec3 w_new = w_n + 0.5 * h * (acc_n.alpha + acc_1.alpha);
    dBodySetLinearVel(body, v_new(0), v_new(1), v_new(2));
    dBodySetAngularVel(body, w_new(0), w_new(1), w_new(2));
  }

  VehicleConfig cfg;
  FossenModel model;
  dBodyID body = nullptr;
  Vec6 disturbance_world = Vec6::Zero();
  // Start-of-step ODE state (world) and accelerations, kept for the closing half kick.
  Mat3 R_n = Mat3::Identity();
  Vec3 v_n = Vec3::Zero();
  Vec3 w_n = Vec3::Zero();
  WorldAccel acc_n{Vec3::Zero(), Vec3::Zero()};
};

}  // namespace

struct UnderwaterSimulator::Impl {
  Impl(const SimSettings& s, const VehicleConfig& auv_cfg, const VehicleConfig& ds_cfg)
      : settings(s), world((ensureOdeReady(), dWorldCreate())), auv(auv_cfg, world), ds(ds_cfg, world) {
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
  }
  ~Impl() {
    dWorldSetStepThreadingImplementation(world, nullptr, nullptr);
    dWorldDestroy(world);
    dThreadingFreeImplementation(threading);
  }

  void step(double h) {
    const bool heun = settings.integrator == SimIntegrator::kHeun;
    const double fraction = heun ? 0.5 : 1.0;
    const Vec6 tau_auv = auv.cfg.params.tcm * meanThrust(h);  // τ = T f (5.1), body-fixed
    const Vec6 tau_ds = Vec6::Zero();                         // no thrusters on the DS
    auv.beginStep(tau_auv, current_world, fraction);
    ds.beginStep(tau_ds, current_world, fraction);
    if (!dWorldStep(world, h)) throw std::runtime_error("UnderwaterSimulator: dWorldStep failed (out of memory)");
    if (heun) {
      auv.closeStep(tau_auv, current_world, h);
      ds.closeStep(tau_ds, current_world, h);
    }
    updateLag(h);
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
  Vec3 current_world = Vec3::Zero();
  double time = 0.0;
};

UnderwaterSimulator::UnderwaterSimulator(const SimSettings& settings, const VehicleConfig& auv,
                                         const VehicleConfig& ds, const Vec12& x_auv0,
                                         const Vec12& x_ds0) {
  validate(settings);
  // The plant: both vehicles with the mismatch factors applied (validated like any config).
  VehicleConfig auv_plant = auv, ds_plant = ds;
  auv_plant.params = withMismatch(auv.params, settings.plant_mismatch);
  ds_plant.params = withMismatch(ds.params, settings.plant_mismatch);
  validate("auv", auv_plant.params);
  validate("ds", ds_plant.params);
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
  s.current_world.setZero();
  s.time = 0.0;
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
                                num(duration));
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

}  // namespace auv_docking
