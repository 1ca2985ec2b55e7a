#!/usr/bin/env python3
"""CasADi + Ipopt comparator: exactly the docking OCP of docs/ocp.md (co-visibility:
docs/model.md#co-visibility), with either MPC model of the instance's settings.model: fossen (the
full model (2.5) with the smoothed quadratic damping and the per-solve wrench offset tau_hat of the
instance) or thesis ((4.2)), and every kind of per-step row the settings enable (docs/ocp.md#
per-step-rows): the DS and AUV FOV pyramids (hard or soft), the approach corridor
(docs/physical_docking.md#approach-corridor) at its steps and the attitude envelope.

Decision variables w = [input blocks (8 each), x_1..x_ph (12 each), slacks per step]; x_0 is
fixed; the held inputs u_i = u_{ch-1} (i >= ch) (4.5) are ph - ch tied copies when the instance's
settings say held_input_copies (bench_nmpc's dumps: our loop's layout, docking_nlp.h), else
eliminated (ch blocks). The nlpsol is built ONCE per configuration (settings + vehicle) with the
per-solve data (x0, references, DS positions, DS FOV apex and normals, the corridor's DS connector
position, velocity and DS rotation per step, and tau_hat for fossen) as CasADi parameters, exact
Hessian, the instance file's Ipopt options.

Usage:
  python3 bench/casadi_nmpc.py INSTANCES.json [--out RESULTS.json] [--check] [--no-tight]
"""
import argparse
import json
import math
import os
import sys
import time

import casadi as ca
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ocp_numpy  # noqa: E402

TIGHT_TOL = 1e-8

# Ipopt return_status -> the names of MpcResult's SolveStatus (mpc_controller.h).
_STATUS = {
    "Solve_Succeeded": "solved",
    "Solved_To_Acceptable_Level": "acceptable",
    "Maximum_Iterations_Exceeded": "budget_hit",
    "Maximum_CpuTime_Exceeded": "budget_hit",
    "Maximum_WallTime_Exceeded": "budget_hit",
    "Infeasible_Problem_Detected": "infeasible",
}


def normalise_status(s):
    """'kSolved', 'Solved', 'solved', 'Solve_Succeeded' -> 'solved' (and so on)."""
    if s is None:
        return "missing"
    s = str(s)
    if s in _STATUS:
        return _STATUS[s]
    t = s.lower().replace("-", "_")
    if t.startswith("k") and len(t) > 1 and s[1].isupper():
        t = t[1:]
    t = t.replace("_", "")
    for name in ("solved", "acceptable", "infeasible", "failed"):
        if t == name:
            return name
    if t in ("budgethit", "maxiter", "maxiterations"):
        return "budget_hit"
    return t


def is_success(status):
    return normalise_status(status) in ("solved", "acceptable")


# ----------------------------------------------------------------------------- model (SX)

def _rotation(rpy):
    """Body->world R = Rz(psi) Ry(theta) Rx(phi) (docs/model.md#conventions)."""
    cf, sf = ca.cos(rpy[0]), ca.sin(rpy[0])
    ct, st = ca.cos(rpy[1]), ca.sin(rpy[1])
    cp, sp = ca.cos(rpy[2]), ca.sin(rpy[2])
    rz = ca.vertcat(ca.horzcat(cp, -sp, 0), ca.horzcat(sp, cp, 0), ca.horzcat(0, 0, 1))
    ry = ca.vertcat(ca.horzcat(ct, 0, st), ca.horzcat(0, 1, 0), ca.horzcat(-st, 0, ct))
    rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cf, -sf), ca.horzcat(0, sf, cf))
    return ca.mtimes([rz, ry, rx])


def _euler_rate(rpy):
    """J(Theta) of (2.11)."""
    cf, sf = ca.cos(rpy[0]), ca.sin(rpy[0])
    ct, tt = ca.cos(rpy[1]), ca.tan(rpy[1])
    return ca.vertcat(ca.horzcat(1, sf * tt, cf * tt), ca.horzcat(0, cf, -sf),
                      ca.horzcat(0, sf / ct, cf / ct))


def model_function(veh, model="thesis", delta=None):
    """ca.Function of the MPC model, z-up world, restoring wrench (2.7):
    thesis (4.2): f(x, u), nu_dot = M^-1 (T u - D_L nu - g(Theta)), M diagonal;
    fossen (2.5): f(x, u, tau_hat), M nu_dot = T u + tau_hat - C_RB(nu) nu - C_A(nu) nu - D_L nu
    - D_Q psi(nu) - g(Theta), M = M_RB + M_A, psi(nu)_i = nu_i sqrt(nu_i^2 + delta^2).
    The Coriolis products are the cross-product forms of Fossen 2011 eq. 3.60 and 6.54:
    C_RB(nu) nu = [m w x v + m w x (w x r_g); m r_g x (w x v) + w x (I_b w)], I_b = I_g - m S(r_g)^2,
    C_A(nu) nu = [w x (A1 v); v x (A1 v) + w x (A2 w)], M_A = diag(A1, A2)."""
    x = ca.SX.sym("x", 12)
    u = ca.SX.sym("u", 8)
    rpy = x[3:6]
    R = _rotation(rpy)
    f_g = ca.mtimes(R.T, ca.DM([0.0, 0.0, -veh.weight]))
    f_b = ca.mtimes(R.T, ca.DM([0.0, 0.0, veh.buoyancy]))
    g = -ca.vertcat(f_g + f_b, ca.cross(ca.DM(veh.r_g), f_g) + ca.cross(ca.DM(veh.r_b), f_b))
    nu = x[6:12]
    tau = ca.mtimes(ca.DM(veh.tcm), u) - ca.DM(veh.linear_damping) * nu - g
    kin = ca.vertcat(ca.mtimes(R, x[6:9]), ca.mtimes(_euler_rate(rpy), x[9:12]))
    if model == "thesis":
        return ca.Function("f", [x, u], [ca.vertcat(kin, tau / ca.DM(veh.mass_diag))])
    if model != "fossen":
        raise ValueError("settings.model: expected 'fossen' or 'thesis', got %r" % (model,))
    veh.require_full_model()
    if delta is None:
        raise ValueError("settings.damping_smoothing: missing (needed by settings.model fossen)")
    tau_hat = ca.SX.sym("tau_hat", 6)
    m = veh.mass
    v, w = nu[0:3], nu[3:6]
    r_g = ca.DM(veh.r_g)
    S_rg = ocp_numpy.skew(veh.r_g)
    I_b_np = np.diag(veh.inertia) - m * S_rg @ S_rg
    I_b = ca.DM(I_b_np)
    a1v = ca.DM(veh.added_mass[0:3]) * v
    a2w = ca.DM(veh.added_mass[3:6]) * w
    w_x_v = ca.cross(w, v)
    c_rb = ca.vertcat(m * w_x_v + m * ca.cross(w, ca.cross(w, r_g)),
                      m * ca.cross(r_g, w_x_v) + ca.cross(w, ca.mtimes(I_b, w)))
    c_a = ca.vertcat(ca.cross(w, a1v), ca.cross(v, a1v) + ca.cross(w, a2w))
    psi = nu * ca.sqrt(nu * nu + float(delta) ** 2)
    rhs = tau + tau_hat - c_rb - c_a - ca.DM(veh.quadratic_damping) * psi
    # M = M_RB + M_A is constant: its inverse once, in double precision.
    M = np.block([[m * np.eye(3), -m * S_rg], [m * S_rg, I_b_np]]) + np.diag(veh.added_mass)
    M_inv = np.linalg.inv(M)
    M_inv = 0.5 * (M_inv + M_inv.T)
    return ca.Function("f", [x, u, tau_hat], [ca.vertcat(kin, ca.mtimes(ca.DM(M_inv), rhs))])


def step_function(veh, dt, integrator, model="thesis", delta=None):
    """Phi(x, u) (thesis) or Phi(x, u, tau_hat) (fossen, tau_hat held over the step): explicit
    Euler (4.4) or classic RK4."""
    f = model_function(veh, model, delta)
    x = ca.SX.sym("x", 12)
    u = ca.SX.sym("u", 8)
    extra = [ca.SX.sym("tau_hat", 6)] if model == "fossen" else []

    def fx(z):
        return f(z, u, *extra)
    if integrator == "euler":
        nxt = x + dt * fx(x)
    elif integrator == "rk4":
        k1 = fx(x)
        k2 = fx(x + 0.5 * dt * k1)
        k3 = fx(x + 0.5 * dt * k2)
        k4 = fx(x + dt * k3)
        nxt = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    else:
        raise ValueError("settings.integrator: expected 'euler' or 'rk4', got %r" % (integrator,))
    return ca.Function("Phi", [x, u] + extra, [nxt])


# ----------------------------------------------------------------------------- the OCP

REQUIRED_SETTINGS = ("ph", "ch", "dt", "integrator", "ds_fov", "auv_fov", "soft", "soft_penalty",
                     "q_diag", "qt_diag", "s_diag", "input_weight", "thrust_min", "thrust_max",
                     "tol", "acceptable_tol", "acceptable_iter", "max_iter", "mu_strategy",
                     "mu_init", "model")


def check_settings(s):
    for key in REQUIRED_SETTINGS:
        if key not in s:
            raise ValueError("settings.%s: missing" % key)
    ocp_numpy.model_options(s)  # settings.model and, for fossen, settings.damping_smoothing
    if int(s["ph"]) < 1 or not 1 <= int(s["ch"]) <= int(s["ph"]):
        raise ValueError("settings.ch: must be in 1..ph, got ch=%r ph=%r" % (s["ch"], s["ph"]))
    for key, n in (("q_diag", 12), ("qt_diag", 12), ("s_diag", 8)):
        if len(s[key]) != n:
            raise ValueError("settings.%s: expected %d values, got %d" % (key, n, len(s[key])))
    if not float(s["dt"]) > 0:
        raise ValueError("settings.dt: must be > 0, got %r" % (s["dt"],))


def corridor_rows(cor, x, throat, throat_velocity, A_t):
    """The approach corridor's two rows at the state x (SX) for the DS connector at `throat`
    moving at `throat_velocity` and A_t = A^T (the DS's world->body rotation), before slacks
    (approach_corridor.h): with the AUV connector c = p + R(Theta) r and d = A^T (c - o),
    sqrt(d_y^2 + d_z^2 + delta^2) - delta - (r_t + b d_x^2) and -e_x . A^T (R (v + w x r) - v_o)
    - (v_t + k d_x)."""
    r = ca.DM(cor["point_in_body"])
    R = _rotation(x[3:6])
    d = ca.mtimes(A_t, x[0:3] + ca.mtimes(R, r) - throat)
    delta = float(cor["smoothing"])
    radius = ca.sqrt(d[1] * d[1] + d[2] * d[2] + delta * delta) - delta \
        - (float(cor["throat_radius"]) + float(cor["curvature"]) * d[0] * d[0])
    d_dot = ca.mtimes(A_t, ca.mtimes(R, x[6:9] + ca.cross(x[9:12], r)) - throat_velocity)
    speed = -d_dot[0] - (float(cor["throat_speed"]) + float(cor["speed_gain"]) * d[0])
    return ca.vertcat(radius, speed)


def attitude_rows(att, x, ref):
    """The attitude envelope's two rows phi^2 - phi_bar^2, theta^2 - theta_bar^2 at the state x,
    phi_bar = min(max(max_roll, |phi_ref| + margin), max(max_roll, follow_limit)) and theta_bar
    alike (docs/ocp.md#attitude-envelope)."""
    m, cap = float(att["reference_margin"]), float(att["follow_limit"])
    roll, pitch = float(att["max_roll"]), float(att["max_pitch"])
    roll_bar = ca.fmin(ca.fmax(roll, ca.fabs(ref[3]) + m), max(roll, cap))
    pitch_bar = ca.fmin(ca.fmax(pitch, ca.fabs(ref[4]) + m), max(pitch, cap))
    return ca.vertcat(x[3] * x[3] - roll_bar * roll_bar, x[4] * x[4] - pitch_bar * pitch_bar)


class CasadiNmpc:
    """The docs/ocp.md NLP, built once, solved per instance."""

    def __init__(self, settings, vehicle, tol=None, dual_warm_start=False):
        check_settings(settings)
        self.s = settings
        self.veh = vehicle
        ph, ch = int(settings["ph"]), int(settings["ch"])
        self.ph, self.ch = ph, ch
        self.soft = bool(settings["soft"])
        self.ds_fov = bool(settings["ds_fov"])
        self.auv_fov = bool(settings["auv_fov"])
        # The per-step rows (docs/ocp.md#per-step-rows): the enabled kinds, their slacks and the
        # steps they constrain, checked against the layout bench_nmpc dumps from ours.
        self.layout = ocp_numpy.step_layout(settings)
        ocp_numpy.check_step_layout(settings)
        self.corridor = ocp_numpy.corridor_options(settings)
        self.attitude = ocp_numpy.attitude_options(settings)
        # Layout of docking_nlp.h, so that primal and dual vectors map one to one:
        # w = [input blocks, x_1..x_ph, slacks of step 1 (its slacked rows in kind order), step 2,
        # ...]; g = [step 1: 12 dynamics rows, 4 DS-FOV, 4 AUV-FOV, 2 corridor, 2 attitude rows
        # (the enabled kinds'); step 2: ...; the held-copy rows].
        self.rows_per_step = sum(b["rows"] for b in self.layout)
        self.slacks_per_step = sum(b["rows"] for b in self.layout if b["slacked"])
        self.n_rows = self.rows_per_step * ph
        self.n_slack = self.slacks_per_step * ph

        # Held inputs u_i = u_{ch-1}, i >= ch (4.5): tied copies (held_input_copies, our loop's
        # default: one input block per step plus the rows u_k - u_{k-1} = 0 after all step rows,
        # copies unbounded) or eliminated (steps >= ch use u_{ch-1}).
        self.held_copies = bool(settings.get("held_input_copies", False)) and ch < ph
        self.n_blocks = ph if self.held_copies else ch
        U = ca.SX.sym("U", 8, self.n_blocks)
        X = ca.SX.sym("X", 12, ph)
        S = ca.SX.sym("S", self.n_slack)
        # Parameters: x0, refs r_1..r_ph, DS positions q_i, DS FOV apex a_i and normals n_{k,i}.
        P_x0 = ca.SX.sym("x0", 12)
        P_ref = ca.SX.sym("ref", 12, ph)
        P_q = ca.SX.sym("q", 3, ph)
        P_a = ca.SX.sym("a", 3, ph)
        P_n = ca.SX.sym("n", 12, ph)  # column i: n_1..n_4 of step i stacked
        # Corridor (when on): the DS connector's world position o_i and velocity v_o,i and the
        # DS rotation A_i (column i: A_i's rows stacked) at step i.
        n_cor = ph if self.corridor is not None else 0
        P_o = ca.SX.sym("o", 3, n_cor)
        P_vo = ca.SX.sym("v_o", 3, n_cor)
        P_A = ca.SX.sym("A", 9, n_cor)
        # fossen: the wrench offset tau_hat (body frame), one per solve, held over the horizon.
        self.model, self.delta = ocp_numpy.model_options(settings)
        P_tau = ca.SX.sym("tau_hat", 6 if self.model == "fossen" else 0)
        p = ca.vertcat(P_x0, ca.vec(P_ref), ca.vec(P_q), ca.vec(P_a), ca.vec(P_n), ca.vec(P_o),
                       ca.vec(P_vo), ca.vec(P_A), P_tau)
        w = ca.vertcat(ca.vec(U), ca.vec(X), S)
        self.n_u, self.n_x = 8 * self.n_blocks, 12 * ph

        Phi = step_function(vehicle, float(settings["dt"]), settings["integrator"], self.model,
                            self.delta)
        extra = [P_tau] if self.model == "fossen" else []
        Q = ca.DM(settings["q_diag"])
        Qt = ca.DM(settings["qt_diag"])
        Sw = ca.DM(settings["s_diag"])
        eps = float(settings["input_weight"])
        nb = ca.DM(vehicle.camera_normals_body)  # 4 x 3
        c = ca.DM(vehicle.camera_position)
        ns = self.slacks_per_step

        J = 0
        g_parts = []
        ubg_parts = []
        row_parts = []  # every per-step row without slacks (placeholders 0), step by step
        slacked_parts = []  # the rows that have slacks, in the slacks' order (their initial guess)
        x_prev = P_x0
        for i in range(ph):
            u_i = U[:, i] if self.held_copies else U[:, min(i, ch - 1)]  # (4.5)
            x_i1 = X[:, i]
            g_parts.append(x_i1 - Phi(x_prev, u_i, *extra))  # (4.4)
            ubg_parts.append(np.zeros(12))
            e = x_i1 - P_ref[:, i]
            J += ca.sum1(Q * e * e)  # (4.3) B
            J += eps * ca.sumsqr(u_i)  # input weight, every step
            p_i = x_i1[0:3]
            s_i = S[ns * i:ns * (i + 1)]
            k_s = 0  # next slack of the step
            for b in self.layout:
                kind, n = b["kind"], b["rows"]
                if (i + 1) not in b["steps"]:
                    # A free placeholder (the corridor between its steps): value 0, bounds
                    # (-inf, inf), its slack's entry only.
                    h = ca.SX.zeros(n)
                    ubg_parts.append(np.full(n, np.inf))
                elif kind == "ds_fov":  # n_{k,i} . (p_i - a_i) <= 0  (4.9)
                    h = ca.mtimes(ca.reshape(P_n[:, i], 3, 4).T, p_i - P_a[:, i])
                elif kind == "auv_fov":  # n_k^b . (R^T (q_i - p_i) - c) <= 0
                    R_i = _rotation(x_i1[3:6])
                    h = ca.mtimes(nb, ca.mtimes(R_i.T, P_q[:, i] - p_i) - c)
                elif kind == "approach_corridor":
                    # ca.reshape fills column-major: the stacked rows of A_i give A_i^T.
                    h = corridor_rows(self.corridor, x_i1, P_o[:, i], P_vo[:, i],
                                      ca.reshape(P_A[:, i], 3, 3))
                else:
                    h = attitude_rows(self.attitude, x_i1, P_ref[:, i])
                if (i + 1) in b["steps"]:
                    ubg_parts.append(np.zeros(n))
                row_parts.append(h)
                if b["slacked"]:
                    slacked_parts.append(h)
                    h = h - s_i[k_s:k_s + n]
                    k_s += n
                g_parts.append(h)
            x_prev = x_i1
        e_t = X[:, ph - 1] - P_ref[:, ph - 1]
        J += ca.sum1(Qt * e_t * e_t)  # (4.3) A
        for i in range(ch - 1):  # (4.3) C, zero for i >= ch-1
            du = U[:, i + 1] - U[:, i]
            J += ca.sum1(Sw * du * du)
        if self.n_slack:  # the exact L1 penalties, each slack with its kind's weight
            self.slack_weights = np.tile([b["penalty"] for b in self.layout if b["slacked"]
                                          for _ in range(b["rows"])], ph)
            J += ca.dot(ca.DM(self.slack_weights), S)
        else:
            self.slack_weights = np.zeros(0)
        if self.held_copies:
            for k in range(ch, ph):
                g_parts.append(U[:, k] - U[:, k - 1])
                ubg_parts.append(np.zeros(8))
        g = ca.vertcat(*g_parts)
        rows = ca.vertcat(*slacked_parts) if slacked_parts else ca.SX(0, 1)
        all_rows = ca.vertcat(*row_parts) if row_parts else ca.SX(0, 1)

        self.n_w = w.shape[0]
        self.n_g = g.shape[0]
        n_copy = self.n_u - 8 * ch  # held copies: no bounds of their own (tied to u_{ch-1})
        self.lbx = np.concatenate([np.full(8 * ch, float(settings["thrust_min"])),
                                   np.full(n_copy, -np.inf),
                                   np.full(self.n_x, -np.inf), np.zeros(self.n_slack)])
        self.ubx = np.concatenate([np.full(8 * ch, float(settings["thrust_max"])),
                                   np.full(n_copy, np.inf),
                                   np.full(self.n_x, np.inf), np.full(self.n_slack, np.inf)])
        nr = self.rows_per_step
        self.lbg = np.concatenate([np.tile(np.concatenate([np.zeros(12), np.full(nr, -np.inf)]), ph),
                                   np.zeros(self.n_g - (12 + nr) * ph)])
        self.ubg = np.concatenate(ubg_parts)
        assert self.ubg.shape == (self.n_g,)

        ipopt = {
            "tol": float(settings["tol"] if tol is None else tol),
            "acceptable_tol": float(settings["acceptable_tol"]),
            "acceptable_iter": int(settings["acceptable_iter"]),
            "max_iter": int(settings["max_iter"]),
            "mu_strategy": str(settings["mu_strategy"]),
            "mu_init": float(settings["mu_init"]),
            "hessian_approximation": "exact",
            "print_level": 0,
            "sb": "yes",
        }
        # Optional keys that the C++ side may also set (mpc_settings.h): the push of the initial
        # point into the bounds, and any further Ipopt options given verbatim.
        if "bound_push" in settings:
            for name in ("bound_push", "bound_frac", "warm_start_bound_push",
                         "warm_start_bound_frac", "warm_start_slack_bound_push",
                         "warm_start_slack_bound_frac"):
                ipopt[name] = float(settings["bound_push"])
        if "mult_bound_push" in settings:
            ipopt["warm_start_mult_bound_push"] = float(settings["mult_bound_push"])
        ipopt.update(settings.get("ipopt_options", {}))
        self.dual_warm_start = bool(dual_warm_start)
        if self.dual_warm_start:
            ipopt["warm_start_init_point"] = "yes"
        if tol is not None:
            # The tight re-solve must converge to tol, not stop at the loop's acceptable level, and
            # gets the iterations it needs (bench_nmpc's tight solve: acceptable_tol = tol,
            # max_iter 500).
            ipopt["acceptable_tol"] = min(ipopt["acceptable_tol"], float(tol))
            ipopt["max_iter"] = max(500, ipopt["max_iter"])
        opts = {"ipopt": ipopt, "print_time": False, "record_time": True}
        self.solver = ca.nlpsol("docking", "ipopt", {"x": w, "p": p, "f": J, "g": g}, opts)
        self.rows_fn = ca.Function("rows", [w, p], [rows])
        # For tests: cost and constraints, and every per-step row before slacks (ph x rows/step).
        self.nlp_fn = ca.Function("nlp", [w, p], [J, g])
        self.step_rows_fn = ca.Function("step_rows", [w, p], [all_rows])

    # -------------------------------------------------------------------------- per instance
    def parameters(self, inst):
        x0 = np.asarray(inst["x0"], float)
        refs = ocp_numpy.unwrap_refs(x0, inst["refs"])
        q = np.asarray(inst["ds_poses"], float)[:, :3]
        a = np.asarray(inst["ds_apex"], float)
        n = np.asarray(inst["ds_normals"], float).reshape(self.ph, 12)
        for key, arr, shape in (("refs", refs, (self.ph, 12)), ("ds_poses", q, (self.ph, 3)),
                                ("ds_apex", a, (self.ph, 3))):
            if arr.shape != shape:
                raise ValueError("instance.%s: expected shape %s, got %s" % (key, shape, arr.shape))
        tau = ocp_numpy.instance_tau_hat(inst, self.model)
        tau = tau if self.model == "fossen" else np.zeros(0)
        if self.corridor is not None:
            cor = ocp_numpy.instance_corridor(inst, self.ph)
        else:
            cor = (np.zeros(0),) * 3
        # Column-major vec of (12 x ph) etc. equals the row-major flattening of (ph x 12); each
        # step's 3 x 3 rotation is flattened row by row.
        return np.concatenate([x0, refs.reshape(-1), q.reshape(-1), a.reshape(-1), n.reshape(-1)]
                              + [v.reshape(-1) for v in cor] + [tau])

    def initial_guess(self, inst, p):
        gu = np.asarray(inst["guess_u"], float)
        gx = np.asarray(inst["guess_x"], float)
        if gu.shape != (self.ch, 8) or gx.shape != (self.ph, 12):
            raise ValueError("instance.guess_u/guess_x: expected (%d,8)/(%d,12), got %s/%s"
                             % (self.ch, self.ph, gu.shape, gx.shape))
        if self.held_copies:  # the copies start at the guess of u_{ch-1}, as in docking_nlp.cpp
            gu = gu[[min(k, self.ch - 1) for k in range(self.ph)]]
        w0 = np.concatenate([gu.reshape(-1), gx.reshape(-1), np.zeros(self.n_slack)])
        if self.n_slack:
            h = np.asarray(self.rows_fn(w0, p)).reshape(-1)
            w0[self.n_u + self.n_x:] = np.maximum(0.0, h)  # slacks = max(0, h(guess))
        return w0

    def solve(self, inst):
        """One timed solve from the instance's guess: dict(ms, iters, cost, status, ...)."""
        p = self.parameters(inst)
        w0 = self.initial_guess(inst, p)
        args = dict(x0=w0, p=p, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        if self.dual_warm_start and has_dual_guess(inst):
            # Ipopt's lambda and bound multipliers in the same layout; CasADi's lam_x = z_U - z_L.
            args["lam_g0"] = np.asarray(inst["guess_lambda"], float)
            args["lam_x0"] = np.asarray(inst["guess_z_u"], float) - np.asarray(inst["guess_z_l"],
                                                                                  float)
        c0 = time.process_time()
        t0 = time.perf_counter()
        sol = self.solver(**args)
        ms = (time.perf_counter() - t0) * 1e3
        cpu_ms = (time.process_time() - c0) * 1e3
        st = self.solver.stats()
        w = np.asarray(sol["x"]).reshape(-1)
        return {
            "ms": ms,
            "cpu_ms": cpu_ms,
            "ipopt_ms": 1e3 * float(st.get("t_wall_total", float("nan"))),
            "iters": int(st.get("iter_count", -1)),
            "cost": float(sol["f"]),
            "status": normalise_status(st.get("return_status")),
            "return_status": st.get("return_status"),
            "w": w,
        }

    def split(self, w):
        u = w[:8 * self.ch].reshape(self.ch, 8)  # u_0..u_{ch-1} (held copies equal u_{ch-1})
        x = w[self.n_u:self.n_u + self.n_x].reshape(self.ph, 12)
        s = w[self.n_u + self.n_x:]
        return u, x, s

    def step_rows(self, inst, x):
        """Every per-step row before slacks at the states x (ph x 12), ph x rows_per_step, as the
        NLP builds them (placeholders 0)."""
        p = self.parameters(inst)
        w = np.concatenate([np.zeros(self.n_u), np.asarray(x, float).reshape(-1),
                            np.zeros(self.n_slack)])
        return np.asarray(self.step_rows_fn(w, p)).reshape(self.ph, self.rows_per_step)


def self_check(nmpc, inst, res, dyn_tol=1e-8, con_tol=1e-6):
    """Independent NumPy check of a solution: dynamics residual, thrust bounds, the per-step rows
    (FOV, corridor, attitude, with their slacks), and the cost recomputed. Returns a list of
    problems (empty = pass)."""
    problems = []
    u, x, s = nmpc.split(res["w"])
    prob = ocp_numpy.Problem(nmpc.s, nmpc.veh, inst)
    r = prob.dynamics_residual(u, x)
    res["dyn_residual"] = r
    if r > dyn_tol:
        problems.append("dynamics residual %.3g > %.1g" % (r, dyn_tol))
    lo, hi = float(nmpc.s["thrust_min"]), float(nmpc.s["thrust_max"])
    # Ipopt relaxes every bound by bound_relax_factor = 1e-8 (relative): allow that much.
    if u.min() < lo - 1e-8 * max(1.0, abs(lo)) - 1e-12 or u.max() > hi + 1e-8 * max(1.0, abs(hi)) + 1e-12:
        problems.append("thrust outside [%g, %g]: %g..%g" % (lo, hi, u.min(), u.max()))
    if s.size and s.min() < -1.01e-8:
        problems.append("negative slack %g" % s.min())
    viol = prob.row_violation(x, s if s.size else None)
    if viol > con_tol:
        problems.append("per-step row violated by %.3g" % viol)
    J = prob.cost(u, x, s)
    if abs(J - res["cost"]) > 1e-9 * max(1.0, abs(J)):
        problems.append("cost mismatch: NumPy %.12g vs CasADi %.12g" % (J, res["cost"]))
    return problems


# Largest accepted |f_ours - f_casadi| / max(1, |f_ours|) over bench_nmpc's model samples.
MODEL_SAMPLE_TOL = 1e-10


def check_model_samples(data):
    """Our MPC model against the comparator's: bench_nmpc dumps x_dot = f(x, u) (with tau_hat for
    fossen) at seeded random points (`model_samples`). Returns (samples, largest difference
    max_k |f_ours - f_casadi|_k / max(1, |f_ours|_k)); (0, None) when the file has none."""
    samples = data.get("model_samples") or []
    if not samples:
        return 0, None
    model, delta = ocp_numpy.model_options(data["settings"])
    f = model_function(ocp_numpy.Vehicle(data["vehicle"]), model, delta)
    worst = 0.0
    for k, smp in enumerate(samples):
        x = np.asarray(smp["x"], float)
        u = np.asarray(smp["u"], float)
        tau = ocp_numpy.instance_tau_hat(smp, model)
        ours = np.asarray(smp["xdot"], float)
        if x.shape != (12,) or u.shape != (8,) or ours.shape != (12,):
            raise ValueError("model_samples[%d]: expected x, u, xdot of 12, 8, 12 values" % k)
        theirs = np.asarray(f(x, u, tau) if model == "fossen" else f(x, u)).ravel()
        worst = max(worst, float(np.max(np.abs(theirs - ours) / np.maximum(1.0, np.abs(ours)))))
    return len(samples), worst


def has_dual_guess(inst):
    return all(k in inst for k in ("guess_lambda", "guess_z_l", "guess_z_u"))


def load_instances(path):
    with open(path) as fh:
        data = json.load(fh)
    for key in ("settings", "vehicle", "instances"):
        if key not in data:
            raise ValueError("%s: missing top-level key %r" % (path, key))
    return data


def run_file(data, tight=True, check=False, progress=None):
    """Solve every instance of one configuration; return a list of per-instance records."""
    veh = ocp_numpy.Vehicle(data["vehicle"])
    # Primal-dual warm start when the settings ask for it: every instance that carries our loop's
    # dual guess starts from it (the first solve of a run has none and starts primal only).
    ws = normalise_status(data["settings"].get("warm_start", "primal")) in ("primaldual",) and any(
        has_dual_guess(inst) for inst in data["instances"])
    loop = CasadiNmpc(data["settings"], veh, dual_warm_start=ws)
    # The tight re-solve starts as bench_nmpc's does (TightSolver): from the same primal guess,
    # with no dual warm start, so that the two sides' tight costs compare like for like.
    tight_solver = CasadiNmpc(data["settings"], veh, tol=TIGHT_TOL, dual_warm_start=False) \
        if tight else None
    out = []
    for k, inst in enumerate(data["instances"]):
        res = loop.solve(inst)
        rec = {key: res[key] for key in ("ms", "cpu_ms", "ipopt_ms", "iters", "cost", "status")}
        if check:
            # At the loop tolerance Ipopt only promises constraint violations of order tol, and a
            # solve stopped at the acceptable level of order acceptable_tol.
            loop_tol = float(data["settings"]["acceptable_tol" if res["status"] == "acceptable"
                                              else "tol"])
            rec["check"] = self_check(loop, inst, res, dyn_tol=max(1e-8, loop_tol),
                                      con_tol=max(1e-6, loop_tol))
            rec["dyn_residual"] = res["dyn_residual"]
        if tight_solver is not None:
            tr = tight_solver.solve(inst)
            rec["tight"] = {"cost": tr["cost"], "status": tr["status"], "iters": tr["iters"]}
            if check:
                rec["tight_check"] = self_check(tight_solver, inst, tr, dyn_tol=1e-8,
                                                con_tol=1e-7)
                rec["tight"]["dyn_residual"] = tr["dyn_residual"]
        out.append(rec)
        if progress:
            progress(k, len(data["instances"]))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("instances")
    ap.add_argument("--out", help="write per-instance results as JSON")
    ap.add_argument("--check", action="store_true", help="NumPy self-check of every solution")
    ap.add_argument("--no-tight", action="store_true", help="skip the tol=1e-8 re-solve")
    args = ap.parse_args(argv)
    data = load_instances(args.instances)
    n_smp, f_diff = check_model_samples(data)
    if n_smp:
        print("model %s: f(x, u) of ours and CasADi at %d points: largest difference %.1e%s"
              % (data["settings"]["model"], n_smp, f_diff,
                 "" if f_diff <= MODEL_SAMPLE_TOL else "  WARNING: not the same model"))
    recs = run_file(data, tight=not args.no_tight, check=args.check)
    ms = np.array([r["ms"] for r in recs])
    it = np.array([r["iters"] for r in recs])
    fails = sum(not is_success(r["status"]) for r in recs)
    cpu = np.array([r["cpu_ms"] for r in recs])
    print("%s: %d solves, wall median %.2f ms, p90 %.2f, p99 %.2f, max %.2f (CPU median %.2f ms), "
          "median iters %g, failures %d"
          % (data.get("name", args.instances), len(recs), np.median(ms), np.percentile(ms, 90),
             np.percentile(ms, 99), ms.max(), np.median(cpu), np.median(it), fails))
    if args.check:
        bad = [(k, r.get("check", []) + r.get("tight_check", [])) for k, r in enumerate(recs)]
        bad = [(k, p) for k, p in bad if p]
        print("self-check: %d of %d instances with problems" % (len(bad), len(recs)))
        for k, p in bad[:10]:
            print("  instance %d: %s" % (k, "; ".join(p)))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(recs, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
