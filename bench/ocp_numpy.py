"""Plain NumPy version of the docking OCP of docs/ocp.md (SPEC §2-6).

Used by the instance generator (plant, DS prediction, FOV pyramids, DP references) and by the
self-check of the CasADi comparator (an independent evaluation of the dynamics residual, the
constraints and the cost of a solution). Everything here is written from the SPEC, not from the
CasADi code, so that the two implementations check each other.
"""
import math

import numpy as np

# SPEC §3: the BlueROV2 Heavy thruster configuration matrix, tau = T f (5.1).
DEFAULT_TCM = [
    [0.866, 0.866, -0.866, -0.866, 0.0, 0.0, 0.0, 0.0],
    [-0.500, 0.500, 0.499, -0.499, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
    [-0.0145, 0.0145, 0.0145, -0.0145, -0.213, 0.223, -0.213, 0.223],
    [-0.025, -0.025, 0.025, 0.025, -0.124, -0.124, 0.116, 0.116],
    [-0.162, 0.153, -0.157, 0.166, 0.0, 0.0, 0.0, 0.0],
]


def rotation(rpy):
    """Body->world R = Rz(psi) Ry(theta) Rx(phi) (SPEC §2)."""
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
    """The angle a + 2 pi k nearest to ref (SPEC §4)."""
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
    f_g = R^T (0,0,-W), f_b = R^T (0,0,B) (SPEC §3, mpc_model.h)."""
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


DP_IN_DS = np.array([1.0, 0.0, 0.0, 0.0, 0.0, math.pi])  # SPEC §4, eta_dp^ds


def dp_state(x_ds):
    """DP state from the DS state (SPEC §4): pose = DS pose (x) eta_dp^ds, velocities
    v_dp = R^T (v_ds + w_ds x p), w_dp = R^T w_ds with R = R_dp^ds."""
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

    def active_rows(self, x):
        """The FOV rows switched on, in the order of the slacks: step 1 (DS rows, AUV rows),
        step 2, ... (the layout of docking_nlp.h)."""
        ds, auv = self.fov_rows(x)
        parts = []
        if self.s["ds_fov"]:
            parts.append(ds)
        if self.s["auv_fov"]:
            parts.append(auv)
        return np.hstack(parts).reshape(-1) if parts else np.zeros(0)

    def cost(self, u, x, slack=None):
        """J of docs/ocp.md (blocks A, B, C, input weight, L1 slack penalty)."""
        Q = np.asarray(self.s["q_diag"], float)
        Qt = np.asarray(self.s["qt_diag"], float)
        S = np.asarray(self.s["s_diag"], float)
        e = x - self.refs
        J = float(np.sum(Q * e * e)) + float(Qt @ (e[-1] * e[-1]))
        for i in range(self.ch - 1):
            du = u[i + 1] - u[i]
            J += float(S @ (du * du))
        J += float(self.s["input_weight"]) * sum(float(ui @ ui) for ui in self.inputs(u))
        if self.s["soft"] and slack is not None:
            J += float(self.s["soft_penalty"]) * float(np.sum(slack))
        return J
