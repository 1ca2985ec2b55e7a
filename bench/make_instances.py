#!/usr/bin/env python3
"""Generate valid OCP instance files (the bench_nmpc JSON format) without the C++ tool.

A closed loop on the MPC's own model (docs/scenarios.md#targets): the plant is the MPC model
(settings.model: the full model (2.5) with the smoothed damping, or the thesis's (4.2)) integrated
with RK4 over each control period dt; the controller is the CasADi NMPC of casadi_nmpc.py; every
solve instance (x0, DP references, DS data, the corridor's data per step, shifted warm-start guess)
is written. The first guess is u = 0 and x_i = x0 (docs/ocp.md#pipeline step 1), then the solution
shifted one step. The OCP is config/mpc.yaml's default: the FOV rows of the configuration, the
approach corridor (with config/bluerov2_heavy.yaml's connectors and funnel) and the attitude
envelope.

Scenarios (docs/scenarios.md): static (DS at rest at (0,0,-2), yaw 0; AUV at rest at (3.5,0.4,-2.3),
yaw pi), lateral (world wrench Fx=-1 N, Fy=4 N, Mz=1 N m on the DS for the first 1.5 s) and vertical
(5 N down until the DS has descended 2 m, then 5 N up until it has risen 2 m, repeated). With
prediction on, the DS is predicted with its own model and zero input (free drift, (3.3)).
--auv-wrench puts a constant body wrench on the AUV, which a fossen MPC gets as its tau_hat.

The records carry no "ours" block: they are for developing and testing the comparator.

Usage: python3 bench/make_instances.py --config i --steps 150 --out /tmp/inst_i.json
"""
import argparse
import copy
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ocp_numpy  # noqa: E402

# The four benchmark configurations (scripts/bench); "prediction on" everywhere.
CONFIGS = {
    "i": dict(ph=25, ch=15, dt=0.02, ds_fov=True, auv_fov=False),
    "ii": dict(ph=25, ch=15, dt=0.02, ds_fov=True, auv_fov=True),
    "iii": dict(ph=50, ch=25, dt=0.02, ds_fov=True, auv_fov=True),
    "iv": dict(ph=5, ch=5, dt=0.1, ds_fov=True, auv_fov=True),
}

DEFAULT_SETTINGS = dict(
    # The MPC model (config/mpc.yaml mpc.model, mpc.damping_smoothing): fossen (the default) or
    # thesis.
    model="fossen", damping_smoothing=0.01,
    integrator="euler", soft=True, soft_penalty=1000.0,
    q_diag=[1, 1, 1, 3, 8, 4, 0, 0, 0, 0, 0, 0],
    qt_diag=[0, 0, 0, 0, 0, 0, 1.4, 1.4, 1.4, 1.4, 1.4, 1.4],
    # config/mpc.yaml's S (the thesis's I8) and input weight.
    s_diag=[1.0] * 8, input_weight=1e-6, thrust_min=-40.0, thrust_max=40.0,
    tol=1e-6, acceptable_tol=1e-4, acceptable_iter=3, max_iter=50,
    mu_strategy="monotone", mu_init=1e-3,
    # Optional keys (mpc_settings.h defaults); the comparator passes them to Ipopt when present.
    bound_push=1e-4, mult_bound_push=1e-4, warm_start="primal",
)


def default_corridor(enabled=True):
    """config/mpc.yaml's approach corridor on config/bluerov2_heavy.yaml's geometry (the DS is the
    same vehicle), as bench_nmpc dumps it: r_m = mouth_radius - probe_radius - margin = 0.12 -
    0.015 - 0.01, b = (r_m - r_t) / L^2 with L = 0.15 (approach_corridor.cpp)."""
    r_t, r_m, length = 0.04, 0.12 - 0.015 - 0.01, 0.15
    return dict(enabled=enabled, penalty=1000.0, step_spacing=0.2, throat_radius=r_t,
                curvature=(r_m - r_t) / (length * length), smoothing=1e-3, throat_speed=0.15,
                speed_gain=1.0, throat_in_ds=[0.5, -0.2, 0.0], point_in_body=[0.5, 0.2, 0.0])


def default_attitude(enabled=True):
    """config/mpc.yaml's attitude envelope [rad, 1/rad^2]."""
    return dict(enabled=enabled, max_roll=math.radians(15.0), max_pitch=math.radians(15.0),
                penalty=1000.0, reference_margin=math.radians(5.0), follow_limit=math.radians(25.0))


DEFAULT_SETTINGS.update(approach_corridor=default_corridor(), attitude=default_attitude())


def default_vehicle():
    """docs/model.md / Table 5.1 BlueROV2 Heavy; camera of docs/model.md#co-visibility."""
    m_rb = np.array([11.5, 11.5, 11.5, 0.16, 0.16, 0.16])
    m_a = np.array([5.5, 12.7, 14.6, 0.12, 0.12, 0.12])
    normals = ocp_numpy.fov_normals_body(math.radians(40.0), math.radians(32.0))
    return {
        "mass_diag": (m_rb + m_a).tolist(),
        "mass": 11.5, "inertia": [0.16, 0.16, 0.16], "added_mass": m_a.tolist(),
        "linear_damping": [4.03, 6.22, 5.18, 0.07, 0.07, 0.07],
        "quadratic_damping": [18.18, 21.66, 36.99, 1.55, 1.55, 1.55],
        "tcm": ocp_numpy.DEFAULT_TCM,
        "weight": 11.5 * 9.81, "buoyancy": 11.5 * 9.81,
        "r_g": [0.0, 0.0, 0.0], "r_b": [0.0, 0.0, 0.0],
        "camera_position": [0.25, 0.0, 0.0],
        "camera_normals_body": normals.tolist(),
    }


class Disturbance:
    """World wrench on the DS (disturbance.h semantics)."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.direction = -1
        self.z_start = None

    def wrench(self, t, x_ds):
        w = np.zeros(6)
        if self.scenario == "lateral" and t < 1.5:
            w[:] = [-1.0, 4.0, 0.0, 0.0, 0.0, 1.0]
        elif self.scenario == "vertical":
            if self.z_start is None:
                self.z_start = x_ds[2]
            if self.direction < 0 and x_ds[2] <= self.z_start - 2.0:
                self.direction, self.z_start = 1, x_ds[2]
            elif self.direction > 0 and x_ds[2] >= self.z_start + 2.0:
                self.direction, self.z_start = -1, x_ds[2]
            w[2] = 5.0 * self.direction
        return w


def body_wrench(x, w_world):
    Rt = ocp_numpy.rotation(x[3:6]).T
    return np.concatenate([Rt @ w_world[:3], Rt @ w_world[3:]])


def ds_instance_data(veh, x_ds, ph, dt, integrator, prediction, model="thesis", delta=None,
                     throat_in_ds=None):
    """DS states at steps 1..ph (free drift with the MPC model, or repeated), DP references, FOV
    apex/normals, and (throat_in_ds given) the corridor's data per step: the instance's
    `corridor` block."""
    zero = np.zeros(8)
    states = []
    x = np.array(x_ds, float)
    for _ in range(ph):
        if prediction:
            x = ocp_numpy.step(veh, x, zero, dt, integrator, None, model, delta)
        states.append(x.copy())
    refs, poses, apex, normals = [], [], [], []
    for xs in states:
        refs.append(ocp_numpy.dp_state(xs))
        poses.append(xs[:6])
        a, n = ocp_numpy.fov_world(xs[:6], veh.camera_position, veh.camera_normals_body)
        apex.append(a)
        normals.append(n)
    corridor = None
    if throat_in_ds is not None:
        frames = [ocp_numpy.corridor_frame(xs, throat_in_ds) for xs in states]
        corridor = {"throat": [f[0].tolist() for f in frames],
                    "throat_velocity": [f[1].tolist() for f in frames],
                    "ds_rotation": [f[2].tolist() for f in frames]}
    return np.array(refs), np.array(poses), np.array(apex), np.array(normals), corridor


def generate(config, steps, scenario="static", prediction=True, overrides=None, name=None,
             auv_wrench=None):
    """auv_wrench: a constant body-frame wrench on the AUV plant, given to a fossen MPC as its
    tau_hat (a perfect offset-free estimate); every instance records its tau_hat."""
    import casadi_nmpc  # local import: the generator needs CasADi for the loop's controller

    settings = copy.deepcopy(DEFAULT_SETTINGS)
    settings.update(CONFIGS[config])
    if overrides:
        settings.update(copy.deepcopy(overrides))
    corridor = ocp_numpy.corridor_options(settings)
    throat_in_ds = corridor["throat_in_ds"] if corridor is not None else None
    model, delta = ocp_numpy.model_options(settings)
    tau_hat = np.zeros(6) if auv_wrench is None else np.asarray(auv_wrench, float)
    if tau_hat.shape != (6,):
        raise ValueError("auv_wrench: expected 6 values, got %r" % (auv_wrench,))
    if model == "thesis" and np.any(tau_hat != 0.0):
        raise ValueError("auv_wrench: the thesis model has no wrench offset (settings.model thesis)")
    vehicle = default_vehicle()
    veh = ocp_numpy.Vehicle(vehicle)
    # The DS is the same vehicle with no thrusters (docs/model.md); its model is used for
    # prediction.
    ph, ch, dt = settings["ph"], settings["ch"], settings["dt"]
    nmpc = casadi_nmpc.CasadiNmpc(settings, veh)

    x_auv = np.zeros(12)
    x_auv[:6] = [3.5, 0.4, -2.3, 0.0, 0.0, math.pi]
    x_ds = np.zeros(12)
    x_ds[:6] = [0.0, 0.0, -2.0, 0.0, 0.0, 0.0]
    dist = Disturbance(scenario)
    guess_u = np.zeros((ch, 8))
    guess_x = np.tile(x_auv, (ph, 1))
    instances = []
    n_sub = 4
    for k in range(steps):
        t = k * dt
        refs, poses, apex, normals, cor = ds_instance_data(
            veh, x_ds, ph, dt, settings["integrator"], prediction, model, delta, throat_in_ds)
        refs = ocp_numpy.unwrap_refs(x_auv, refs)
        inst = {"t": t, "x0": x_auv.tolist(), "refs": refs.tolist(), "ds_poses": poses.tolist(),
                "ds_apex": apex.tolist(), "ds_normals": normals.tolist(),
                "guess_u": guess_u.tolist(), "guess_x": guess_x.tolist(),
                "tau_hat": tau_hat.tolist()}
        if cor is not None:
            inst["corridor"] = cor
        instances.append(inst)
        res = nmpc.solve(inst)
        u, x, _ = nmpc.split(res["w"])
        if not casadi_nmpc.is_success(res["status"]):
            u = guess_u  # fallback: keep the shifted previous plan
            x = guess_x
        # Plant: the MPC model, RK4 with sub-steps over one control period; the DS likewise.
        h = dt / n_sub
        w_ds = dist.wrench(t, x_ds)
        aw = tau_hat if model == "fossen" else None
        for _ in range(n_sub):
            x_auv = ocp_numpy.step(veh, x_auv, u[0], h, "rk4", aw, model, delta)
            x_ds = ocp_numpy.step(veh, x_ds, np.zeros(8), h, "rk4", body_wrench(x_ds, w_ds),
                                  model, delta)
        # Warm start: the solution shifted one step (docs/ocp.md#pipeline step 6).
        guess_u = np.vstack([u[1:], u[-1:]])
        x_last = ocp_numpy.step(veh, x[-1], u[-1], dt, settings["integrator"], aw, model, delta)
        guess_x = np.vstack([x[1:], x_last[None, :]])
    return {"name": name or "gen_%s_%s" % (config, scenario), "settings": settings,
            "vehicle": vehicle, "instances": instances}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--config", choices=sorted(CONFIGS), required=True)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--scenario", choices=["static", "lateral", "vertical"], default="static")
    ap.add_argument("--no-prediction", action="store_true", help="fixed goal (3.2)")
    ap.add_argument("--integrator", choices=["euler", "rk4"])
    ap.add_argument("--hard", action="store_true", help="hard FOV constraints (no slacks)")
    ap.add_argument("--tol", type=float)
    ap.add_argument("--model", choices=list(ocp_numpy.MODELS), help="MPC model (default fossen)")
    ap.add_argument("--auv-wrench", type=float, nargs=6, metavar="W",
                    help="constant body wrench on the AUV, the fossen MPC's tau_hat")
    ap.add_argument("--no-corridor", action="store_true", help="approach corridor off")
    ap.add_argument("--no-attitude", action="store_true", help="attitude envelope off")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if args.steps < 1:
        ap.error("--steps: must be >= 1, got %d" % args.steps)
    over = {}
    if args.integrator:
        over["integrator"] = args.integrator
    if args.hard:
        over["soft"] = False
    if args.tol:
        over["tol"] = args.tol
    if args.model:
        over["model"] = args.model
    if args.no_corridor:
        over["approach_corridor"] = default_corridor(False)
    if args.no_attitude:
        over["attitude"] = default_attitude(False)
    data = generate(args.config, args.steps, args.scenario, not args.no_prediction, over,
                    auv_wrench=args.auv_wrench)
    with open(args.out, "w") as fh:
        json.dump(data, fh)
    print("wrote %d instances of config %s (%s) to %s"
          % (len(data["instances"]), args.config, args.scenario, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
