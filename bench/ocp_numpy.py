"""Plain NumPy version of the docking OCP of docs/ocp.md and docs/model.md.

Used by the instance generator (plant, DS prediction, FOV pyramids, DP references, corridor
frames) and by the self-check of the CasADi comparator (an independent evaluation of the dynamics
residual, the per-step rows and the cost of a solution). Everything here is written from
docs/ocp.md, docs/model.md and docs/physical_docking.md#approach-corridor, not from the CasADi
code, so that the two implementations check each other. The settings' reading (which kinds of
per-step rows, where and with which slacks: step_layout) is shared with the comparator and checked
against the layout bench_nmpc dumps (check_step_layout).
"""
import math

import numpy as np

# docs/model.md: the BlueROV2 Heavy thruster configuration matrix, tau = T f (5.1).
DEFAULT_TCM = [
    [0.866, 0.866, -0.866, -0.866, 0.0, 0.0, 0.0, 0.0],
    [-0.500, 0.500, 0.499, -0.499, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
    [-0.0145, 0.0145, 0.0145, -0.0145, -0.213, 0.223, -0.213, 0.223],
    [-0.025, -0.025, 0.025, 0.025, -0.124, -0.124, 0.116, 0.116],
    [-0.162, 0.153, -0.157, 0.166, 0.0, 0.0, 0.0, 0.0],
]


def rotation(rpy):
    """Body->world R = Rz(psi) Ry(theta) Rx(phi) (docs/model.md#conventions)."""
    phi, theta, psi = rpy
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    return rz @ ry @ rx


def euler_from_rotation(R):
    """ZYX Euler angles (phi, theta, psi) of a rotation matrix."""
    phi = math.atan2(R[2, 1], R[2, 2])
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    psi = math.atan2(R[1, 0], R[0, 0])
    return np.array([phi, theta, psi])


def euler_rate_matrix(rpy):
    """J(Theta) of (2.11): Theta_dot = J omega."""
    phi, theta, _ = rpy
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def compose(a, b):
    """Pose composition (2.4): eta_a (x) eta_b, poses as (p[3], rpy[3])."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    Ra = rotation(a[3:])
    return np.concatenate([a[:3] + Ra @ b[:3], euler_from_rotation(Ra @ rotation(b[3:]))])


def unwrap_near(a, ref):
    """The angle a + 2 pi k nearest to ref (docs/model.md#docked-pose)."""
    return a + 2.0 * math.pi * round((ref - a) / (2.0 * math.pi))


def unwrap_refs(x0, refs):
    """docs/ocp.md: r_1's angles nearest x0's, each r_{i+1}'s nearest r_i's. Idempotent."""
    refs = np.array(refs, float, copy=True)
    prev = np.asarray(x0, float)[3:6]
    for i in range(refs.shape[0]):
        for k in range(3):
            refs[i, 3 + k] = unwrap_near(refs[i, 3 + k], prev[k])
        prev = refs[i, 3:6]
    return refs


MODELS = ("fossen", "thesis")


class Vehicle:
    """The vehicle block of an instance file (M = M_RB + M_A diagonal, D_L, T, W, B, r_g, r_b,
    camera position and unit outward body-frame FOV normals). The full model (`fossen`) also
    needs the parts of M and the quadratic damping: mass, inertia (principal, about the COG),
    added_mass and quadratic_damping; they are optional for the thesis model."""

    def __init__(self, d):
        self.mass_diag = np.asarray(d["mass_diag"], float)
        self.linear_damping = np.asarray(d["linear_damping"], float)
        self.tcm = np.asarray(d["tcm"], float)
        self.weight = float(d["weight"])
        self.buoyancy = float(d["buoyancy"])
        self.r_g = np.asarray(d["r_g"], float)
        self.r_b = np.asarray(d["r_b"], float)
        self.camera_position = np.asarray(d["camera_position"], float)
        self.camera_normals_body = np.asarray(d["camera_normals_body"], float)
        if self.tcm.shape != (6, 8):
            raise ValueError("vehicle.tcm: expected 6 rows of 8, got shape %s" % (self.tcm.shape,))
        if self.camera_normals_body.shape != (4, 3):
            raise ValueError("vehicle.camera_normals_body: expected 4 rows of 3, got shape %s"
                             % (self.camera_normals_body.shape,))
        self.mass = float(d["mass"]) if "mass" in d else None
        self.inertia = _vector(d, "inertia", 3)
        self.added_mass = _vector(d, "added_mass", 6)
        self.quadratic_damping = _vector(d, "quadratic_damping", 6)
        if self.has_full_model():
            want = np.concatenate([np.full(3, self.mass), self.inertia]) + self.added_mass
            if not np.allclose(want, self.mass_diag, rtol=1e-12, atol=1e-12):
                raise ValueError("vehicle.mass_diag: %s is not [m, m, m, inertia] + added_mass "
                                 "= %s" % (self.mass_diag.tolist(), want.tolist()))

    def has_full_model(self):
        return not any(v is None for v in (self.mass, self.inertia, self.added_mass,
                                           self.quadratic_damping))

    def require_full_model(self):
        for key in ("mass", "inertia", "added_mass", "quadratic_damping"):
            if getattr(self, key) is None:
                raise ValueError("vehicle.%s: missing (the fossen model needs it)" % key)


def _vector(d, key, n):
    if key not in d:
        return None
    v = np.asarray(d[key], float)
    if v.shape != (n,):
        raise ValueError("vehicle.%s: expected %d values, got shape %s" % (key, n, v.shape))
    return v


def model_options(settings):
    """(kind, delta) of the MPC model: settings.model ('fossen' or 'thesis') and, for fossen,
    settings.damping_smoothing (delta > 0 of psi(nu) = nu sqrt(nu^2 + delta^2))."""
    if "model" not in settings:
        raise ValueError("settings.model: missing (expected 'fossen' or 'thesis')")
    kind = settings["model"]
    if kind not in MODELS:
        raise ValueError("settings.model: expected 'fossen' or 'thesis', got %r" % (kind,))
    if kind == "thesis":
        return kind, None
    if "damping_smoothing" not in settings:
        raise ValueError("settings.damping_smoothing: missing (needed by settings.model fossen)")
    delta = float(settings["damping_smoothing"])
    if not (math.isfinite(delta) and delta > 0.0):
        raise ValueError("settings.damping_smoothing: must be finite and > 0, got %r"
                         % (settings["damping_smoothing"],))
    return kind, delta


def skew(a):
    """S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rigid_body_mass(veh):
    """M_RB about the body origin with the COG at r_g (Fossen 2011 eq. 3.44):
    [m I, -m S(r_g); m S(r_g), I_g - m S(r_g)^2]."""
    m = veh.mass
    S = skew(veh.r_g)
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * S
    M[3:, :3] = m * S
    M[3:, 3:] = np.diag(veh.inertia) - m * S @ S
    return M


def coriolis_rigid_body(veh, nu):
    """C_RB(nu) of Fossen 2011 eq. 3.60, the linear-velocity-independent form:
    [m S(w), -m S(w) S(r_g); m S(r_g) S(w), -S(I_b w)], I_b = I_g - m S(r_g)^2."""
    m = veh.mass
    Sw = skew(nu[3:])
    Sr = skew(veh.r_g)
    I_b = np.diag(veh.inertia) - m * Sr @ Sr
    C = np.zeros((6, 6))
    C[:3, :3] = m * Sw
    C[:3, 3:] = -m * Sw @ Sr
    C[3:, :3] = m * Sr @ Sw
    C[3:, 3:] = -skew(I_b @ nu[3:])
    return C


def coriolis_added_mass(veh, nu):
    """C_A(nu) of Fossen 2011 eq. 6.54 for diagonal M_A = diag(A1, A2), added masses positive:
    [0, -S(A1 v); -S(A1 v), -S(A2 w)]."""
    a1v = veh.added_mass[:3] * nu[:3]
    a2w = veh.added_mass[3:] * nu[3:]
    C = np.zeros((6, 6))
    C[:3, 3:] = -skew(a1v)
    C[3:, :3] = -skew(a1v)
    C[3:, 3:] = -skew(a2w)
    return C


def restoring_wrench(veh, rpy):
    """g(Theta) (2.7) in the z-up world: g = -[f_g + f_b; r_g x f_g + r_b x f_b],
    f_g = R^T (0,0,-W), f_b = R^T (0,0,B) (docs/model.md, mpc_model.h)."""
    Rt = rotation(rpy).T
    f_g = Rt @ np.array([0.0, 0.0, -veh.weight])
    f_b = Rt @ np.array([0.0, 0.0, veh.buoyancy])
    return -np.concatenate([f_g + f_b, np.cross(veh.r_g, f_g) + np.cross(veh.r_b, f_b)])


def mpc_f(veh, x, u, tau_extra=None, model="thesis", delta=None):
    """x_dot of the MPC model with the extra body wrench tau_extra (tau_hat of the fossen model,
    or the DS's disturbance in the instance generator's plant).
    thesis (4.2): p_dot = R v, Theta_dot = J omega, nu_dot = M^-1 (T u - D_L nu - g), M diagonal.
    fossen (2.5): M nu_dot = T u + tau_hat - C_RB(nu) nu - C_A(nu) nu - D_L nu - D_Q psi(nu) - g,
    M = M_RB + M_A (full 6x6 when r_g != 0), psi(nu)_i = nu_i sqrt(nu_i^2 + delta^2); delta = 0
    gives the plant's exact |nu| nu."""
    x = np.asarray(x, float)
    rpy = x[3:6]
    nu = x[6:12]
    tau = veh.tcm @ np.asarray(u, float) - veh.linear_damping * nu - restoring_wrench(veh, rpy)
    if tau_extra is not None:
        tau = tau + tau_extra
    if model == "thesis":
        nu_dot = tau / veh.mass_diag
    elif model == "fossen":
        veh.require_full_model()
        if delta is None:
            raise ValueError("mpc_f: the fossen model needs the damping smoothing delta")
        psi = nu * np.sqrt(nu * nu + delta * delta)
        tau = tau - (coriolis_rigid_body(veh, nu) + coriolis_added_mass(veh, nu)) @ nu \
            - veh.quadratic_damping * psi
        M = rigid_body_mass(veh) + np.diag(veh.added_mass)
        nu_dot = np.linalg.solve(M, tau)
    else:
        raise ValueError("settings.model: expected 'fossen' or 'thesis', got %r" % (model,))
    return np.concatenate([rotation(rpy) @ x[6:9], euler_rate_matrix(rpy) @ x[9:12], nu_dot])


def step(veh, x, u, dt, integrator, tau_extra=None, model="thesis", delta=None):
    """x+ = Phi(x, u): explicit Euler (4.4) or classic RK4, u (and tau_extra) held over the step."""
    def f(z):
        return mpc_f(veh, z, u, tau_extra, model, delta)
    if integrator == "euler":
        return x + dt * f(x)
    if integrator == "rk4":
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    raise ValueError("settings.integrator: expected 'euler' or 'rk4', got %r" % (integrator,))


def fov_normals_body(half_h, half_v):
    """(4.6)-(4.7): lateral-plane normals of the camera pyramid in the camera-centred body frame,
    normalised; with this vertex order they point outward (checked)."""
    ta, tb = math.tan(half_h), math.tan(half_v)
    d = [np.array([1.0, -ta, tb]), np.array([1.0, ta, tb]),
         np.array([1.0, ta, -tb]), np.array([1.0, -ta, -tb])]
    normals = []
    for k in range(4):
        n = np.cross(d[k], d[(k + 1) % 4])
        n /= np.linalg.norm(n)
        if n @ np.array([1.0, 0.0, 0.0]) >= 0.0:  # a point on the optical axis must be inside
            raise AssertionError("FOV normal %d does not point outward" % k)
        normals.append(n)
    return np.array(normals)


def fov_world(pose, camera_position, normals_body):
    """(4.8): apex and unit normals of a vehicle's pyramid in the world."""
    R = rotation(pose[3:6])
    apex = np.asarray(pose[:3], float) + R @ camera_position
    return apex, (R @ normals_body.T).T


DP_IN_DS = np.array([1.0, 0.0, 0.0, 0.0, 0.0, math.pi])  # docs/model.md#docked-pose, eta_dp^ds


def dp_state(x_ds):
    """DP state from the DS state (docs/model.md#docked-pose): pose = DS pose (x) eta_dp^ds,
    velocities v_dp = R^T (v_ds + w_ds x p), w_dp = R^T w_ds with R = R_dp^ds."""
    x_ds = np.asarray(x_ds, float)
    pose = compose(x_ds[:6], DP_IN_DS)
    Rt = rotation(DP_IN_DS[3:]).T
    v = Rt @ (x_ds[6:9] + np.cross(x_ds[9:12], DP_IN_DS[:3]))
    w = Rt @ x_ds[9:12]
    return np.concatenate([pose, v, w])


def instance_tau_hat(inst, model):
    """The instance's wrench offset tau_hat (body frame, held over the horizon; zeros when the
    instance has none). The thesis model has no tau_hat: a nonzero one is an error."""
    if "tau_hat" not in inst or inst["tau_hat"] is None:
        return np.zeros(6)
    t = np.asarray(inst["tau_hat"], float)
    if t.shape != (6,) or not np.all(np.isfinite(t)):
        raise ValueError("instance.tau_hat: expected 6 finite values, got %r" % (inst["tau_hat"],))
    if model == "thesis" and np.any(t != 0.0):
        raise ValueError("instance.tau_hat: %s, but settings.model thesis has no wrench offset"
                         % (t.tolist(),))
    return t


def instance_corridor(inst, ph):
    """The instance's corridor data per step 1..ph (settings.approach_corridor on): the DS
    connector's world position (ph x 3) and velocity (ph x 3) and the DS rotation (ph x 3 x 3)."""
    c = inst.get("corridor")
    if c is None:
        raise ValueError("instance.corridor: missing (settings.approach_corridor is enabled)")
    out = []
    for key, shape in (("throat", (ph, 3)), ("throat_velocity", (ph, 3)),
                       ("ds_rotation", (ph, 3, 3))):
        if key not in c:
            raise ValueError("instance.corridor.%s: missing" % key)
        a = np.asarray(c[key], float)
        if a.shape != shape or not np.all(np.isfinite(a)):
            raise ValueError("instance.corridor.%s: expected %s finite values, got shape %s"
                             % (key, shape, a.shape))
        out.append(a)
    return tuple(out)


# ----------------------------------------------------------------------------- per-step rows

# The kinds of per-step rows in the order their rows (and slacks) sit within a step
# (include/auv_docking/mpc/step_constraints.h StepConstraintKind).
STEP_KINDS = ("ds_fov", "auv_fov", "approach_corridor", "attitude")
CORRIDOR_KEYS = ("penalty", "step_spacing", "throat_radius", "curvature", "smoothing",
                 "throat_speed", "speed_gain", "point_in_body")
ATTITUDE_KEYS = ("max_roll", "max_pitch", "penalty", "reference_margin", "follow_limit")


def _enabled_block(settings, name, keys):
    """settings[name] when it is there and enabled (its keys checked), else None: instance files
    without the block (older dumps) have the kind off."""
    block = settings.get(name)
    if not block or not block.get("enabled", False):
        return None
    for key in keys:
        if key not in block:
            raise ValueError("settings.%s.%s: missing" % (name, key))
    return block


def corridor_options(settings):
    """settings.approach_corridor (docs/physical_docking.md#approach-corridor): r_t
    (throat_radius), b (curvature), delta (smoothing), v_t (throat_speed), k (speed_gain), the L1
    penalty, step_spacing [s] and the AUV connector in the AUV body frame (point_in_body); None when
    the corridor is off."""
    return _enabled_block(settings, "approach_corridor", CORRIDOR_KEYS)


def attitude_options(settings):
    """settings.attitude (docs/ocp.md#attitude-envelope): max_roll, max_pitch, reference_margin,
    follow_limit [rad] and the L1 penalty [1/rad^2]; None when the envelope is off."""
    return _enabled_block(settings, "attitude", ATTITUDE_KEYS)


def corridor_interval(settings):
    """k = round(step_spacing / dt) within [1, ph] (round half away from zero, as std::round)."""
    c = corridor_options(settings)
    ph = int(settings["ph"])
    spacing, dt = float(c["step_spacing"]), float(settings["dt"])
    if not (math.isfinite(spacing) and spacing >= 0.0 and dt > 0.0):
        raise ValueError("settings.approach_corridor.step_spacing: must be finite and >= 0 (and dt "
                         "> 0), got %r" % (c["step_spacing"],))
    k = math.floor(spacing / dt + 0.5)
    k = min(max(k, 1), ph)
    if "step_interval" in c and int(c["step_interval"]) != k:
        raise ValueError("settings.approach_corridor.step_interval: the dump says %r, but "
                         "round(step_spacing / dt) within [1, ph] is %d" % (c["step_interval"], k))
    return k


def active_steps(settings, kind):
    """The steps i = 1..ph whose rows of `kind` constrain: the corridor's at ph, ph - k, ph - 2k,
    ..., every other kind's at every step."""
    ph = int(settings["ph"])
    if kind == "approach_corridor":
        k = corridor_interval(settings)
        return [i for i in range(1, ph + 1) if (ph - i) % k == 0]
    return list(range(1, ph + 1))


def step_layout(settings):
    """The enabled kinds of per-step rows, in STEP_KINDS order, as dicts (kind, rows, slacked,
    penalty, steps): the FOV rows have slacks in soft mode (soft_penalty), the corridor's and the
    attitude rows always (their own penalties)."""
    soft = bool(settings["soft"])
    out = []
    for kind, on, rows, slacked, penalty in (
            ("ds_fov", settings["ds_fov"], 4, soft, lambda: settings["soft_penalty"]),
            ("auv_fov", settings["auv_fov"], 4, soft, lambda: settings["soft_penalty"]),
            ("approach_corridor", corridor_options(settings) is not None, 2, True,
             lambda: corridor_options(settings)["penalty"]),
            ("attitude", attitude_options(settings) is not None, 2, True,
             lambda: attitude_options(settings)["penalty"])):
        if on:
            out.append({"kind": kind, "rows": rows, "slacked": slacked,
                        "penalty": float(penalty()) if slacked else None,
                        "steps": active_steps(settings, kind)})
    return out


def check_step_layout(settings):
    """The layout of step_layout() against settings.step_layout (bench_nmpc dumps ours, from
    DockingNlp's StepLayout), if the file has one. Raises ValueError naming the difference."""
    dumped = settings.get("step_layout")
    if dumped is None:
        return
    mine = step_layout(settings)
    if [b["kind"] for b in dumped] != [b["kind"] for b in mine]:
        raise ValueError("settings.step_layout: kinds %s, but the settings give %s"
                         % ([b["kind"] for b in dumped], [b["kind"] for b in mine]))
    for d, m in zip(dumped, mine):
        for key in ("rows", "slacked", "steps"):
            if d[key] != m[key]:
                raise ValueError("settings.step_layout %s.%s: %r in the dump, %r from the settings"
                                 % (m["kind"], key, d[key], m[key]))
        if m["slacked"] and float(d["penalty"]) != m["penalty"]:
            raise ValueError("settings.step_layout %s.penalty: %r in the dump, %r from the "
                             "settings" % (m["kind"], d["penalty"], m["penalty"]))


def corridor_frame(x_ds, throat_in_ds):
    """The corridor's data at one DS state (docs/physical_docking.md#approach-corridor): the DS
    connector's world position o = p + A c and world velocity v_o = A (v + w x c), and A = R(Theta)
    the DS's body->world rotation, with c the DS connector in the DS body frame."""
    x_ds = np.asarray(x_ds, float)
    c = np.asarray(throat_in_ds, float)
    A = rotation(x_ds[3:6])
    return x_ds[:3] + A @ c, A @ (x_ds[6:9] + np.cross(x_ds[9:12], c)), A


def corridor_row_values(cor, throat, throat_velocity, A, x):
    """The corridor's two rows (docs/physical_docking.md#approach-corridor) at the AUV state x, for
    the DS connector at `throat` moving at `throat_velocity` and the DS rotation A: the AUV
    connector's offset d = A^T (p + R(Theta) r - o),
      radius        sqrt(d_y^2 + d_z^2 + delta^2) - delta - (r_t + b d_x^2),
      closing speed -d_x' - (v_t + k d_x),  d' = A^T (R(Theta) (v + w x r) - v_o)."""
    x = np.asarray(x, float)
    r = np.asarray(cor["point_in_body"], float)
    R = rotation(x[3:6])
    d = A.T @ (x[:3] + R @ r - throat)
    delta = float(cor["smoothing"])
    rho = math.sqrt(d[1] * d[1] + d[2] * d[2] + delta * delta)
    radius = rho - delta - (float(cor["throat_radius"]) + float(cor["curvature"]) * d[0] * d[0])
    d_dot = A.T @ (R @ (x[6:9] + np.cross(x[9:12], r)) - throat_velocity)
    speed = -d_dot[0] - (float(cor["throat_speed"]) + float(cor["speed_gain"]) * d[0])
    return np.array([radius, speed])


def attitude_limits(att, ref):
    """(phi_bar, theta_bar) at a step with reference ref (docs/ocp.md#attitude-envelope):
    max(limit, |reference angle| + margin) per angle, widened no further than
    max(limit, follow_limit)."""
    m, cap = float(att["reference_margin"]), float(att["follow_limit"])
    roll, pitch = float(att["max_roll"]), float(att["max_pitch"])
    return (min(max(roll, abs(float(ref[3])) + m), max(roll, cap)),
            min(max(pitch, abs(float(ref[4])) + m), max(pitch, cap)))


class Problem:
    """One instance's OCP, for evaluating a candidate solution (u: ch x 8, x: ph x 12)."""

    def __init__(self, settings, vehicle, inst):
        self.s = settings
        self.veh = vehicle
        self.ph = int(settings["ph"])
        self.ch = int(settings["ch"])
        self.x0 = np.asarray(inst["x0"], float)
        self.refs = unwrap_refs(self.x0, inst["refs"])
        self.q = np.asarray(inst["ds_poses"], float)[:, :3]
        self.apex = np.asarray(inst["ds_apex"], float)
        self.normals = np.asarray(inst["ds_normals"], float)
        self.model, self.delta = model_options(settings)
        self.tau_hat = instance_tau_hat(inst, self.model)
        self.layout = step_layout(settings)
        self.corridor = corridor_options(settings)
        self.attitude = attitude_options(settings)
        if self.corridor is not None:
            self.throat, self.throat_velocity, self.ds_rotation = instance_corridor(inst, self.ph)

    def inputs(self, u):
        """u_0..u_{ph-1} with the held inputs (4.5)."""
        return [u[min(i, self.ch - 1)] for i in range(self.ph)]

    def dynamics_residual(self, u, x):
        """max |x_{i+1} - Phi(x_i, u_i)| over the horizon."""
        prev = self.x0
        worst = 0.0
        for i, ui in enumerate(self.inputs(u)):
            nxt = step(self.veh, prev, ui, float(self.s["dt"]), self.s["integrator"],
                       self.tau_hat if self.model == "fossen" else None, self.model, self.delta)
            worst = max(worst, float(np.max(np.abs(x[i] - nxt))))
            prev = x[i]
        return worst

    def fov_rows(self, x):
        """Constraint values h (ph x 4 each) of the DS and AUV FOV rows, before slacks."""
        ds = np.zeros((self.ph, 4))
        auv = np.zeros((self.ph, 4))
        c = self.veh.camera_position
        for i in range(self.ph):
            p = x[i, :3]
            ds[i] = self.normals[i] @ (p - self.apex[i])
            auv[i] = self.veh.camera_normals_body @ (rotation(x[i, 3:6]).T @ (self.q[i] - p) - c)
        return ds, auv

    def corridor_rows(self, x):
        """The corridor's rows (ph x 2: radius, closing speed) at every step, before slacks."""
        return np.array([corridor_row_values(self.corridor, self.throat[i], self.throat_velocity[i],
                                             self.ds_rotation[i], x[i]) for i in range(self.ph)])

    def attitude_rows(self, x):
        """The envelope's rows (ph x 2): phi_i^2 - phi_bar_i^2, theta_i^2 - theta_bar_i^2."""
        out = np.zeros((self.ph, 2))
        for i in range(self.ph):
            roll_bar, pitch_bar = attitude_limits(self.attitude, self.refs[i])
            out[i] = [x[i, 3] ** 2 - roll_bar ** 2, x[i, 4] ** 2 - pitch_bar ** 2]
        return out

    def step_rows(self, x):
        """Every per-step inequality row before slacks, ph x (rows per step), in the layout of
        docking_nlp.h (step i: DS FOV, AUV FOV, corridor, attitude; the disabled kinds take no
        columns). A kind's rows at a step it does not constrain are free placeholders: 0."""
        ds, auv = self.fov_rows(x)
        values = {"ds_fov": ds, "auv_fov": auv}
        if self.corridor is not None:
            values["approach_corridor"] = self.corridor_rows(x)
        if self.attitude is not None:
            values["attitude"] = self.attitude_rows(x)
        parts = []
        for b in self.layout:
            v = values[b["kind"]].copy()
            for i in range(1, self.ph + 1):
                if i not in b["steps"]:
                    v[i - 1] = 0.0
            parts.append(v)
        return np.hstack(parts) if parts else np.zeros((self.ph, 0))

    def row_active(self):
        """ph x (rows per step): whether a row constrains (upper bound 0) or is a placeholder."""
        cols = [np.array([[i in b["steps"]] * b["rows"] for i in range(1, self.ph + 1)])
                for b in self.layout]
        return np.hstack(cols) if cols else np.zeros((self.ph, 0), bool)

    def row_slacked(self):
        """(rows per step): whether each row of a step has a slack."""
        return np.array([b["slacked"] for b in self.layout for _ in range(b["rows"])], bool)

    def slack_weights(self):
        """The L1 weights of one step's slacks, in their order (the slacked rows')."""
        return np.array([b["penalty"] for b in self.layout if b["slacked"] for _ in range(b["rows"])])

    def slacked_rows(self, x):
        """The rows that have slacks, in the order of the slacks: step 1's, step 2's, ..."""
        return self.step_rows(x)[:, self.row_slacked()].reshape(-1)

    def row_violation(self, x, slack=None):
        """max over the constraining rows of (row - its slack) (hard rows: the row); -1 when
        there is none."""
        g = self.step_rows(x)
        sl = self.row_slacked()
        if slack is not None and sl.any():
            g = g.copy()
            g[:, sl] -= np.asarray(slack, float).reshape(self.ph, -1)
        active = self.row_active()
        return float(np.max(g[active])) if active.any() else -1.0

    def cost(self, u, x, slack=None):
        """J of docs/ocp.md (blocks A, B, C, input weight, L1 slack penalties); slack: every
        slack, step by step in the order of slacked_rows."""
        Q = np.asarray(self.s["q_diag"], float)
        Qt = np.asarray(self.s["qt_diag"], float)
        S = np.asarray(self.s["s_diag"], float)
        e = x - self.refs
        J = float(np.sum(Q * e * e)) + float(Qt @ (e[-1] * e[-1]))
        for i in range(self.ch - 1):
            du = u[i + 1] - u[i]
            J += float(S @ (du * du))
        J += float(self.s["input_weight"]) * sum(float(ui @ ui) for ui in self.inputs(u))
        if slack is not None and len(slack):  # the exact L1 penalties, each row's own weight
            w = np.tile(self.slack_weights(), self.ph)
            J += float(w @ np.asarray(slack, float))
        return J
