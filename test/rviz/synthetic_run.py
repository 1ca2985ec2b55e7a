"""A synthetic run log in the run CSV's columns (include/auv_docking/sim/run_csv.h), for developing and
testing scripts/plot_run without running the MPC: the AUV converges to the docked pose of a DS
sinking at 0.1 m/s, with a first-order response of time constant `tau` (smaller = faster, as with
prediction), and thrusts that saturate at ±40 N at first."""
import csv
import math

STATES = ["x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r"]
NU = 8
# docs/model.md#docked-pose: the docked pose in the DS frame is (1, 0, 0, 0, 0, π); the AUV starts
# at (3.5, 0.4, −2.3), yaw π, the DS at (0, 0, −2) (docs/scenarios.md).
AUV0 = [3.5, 0.4, -2.3, 0.0, 0.0, -math.pi]  # yaw −π: the goal's +π must not make a 2π jump
DS0 = [0.0, 0.0, -2.0, 0.0, 0.0, 0.0]
DS_SINK = -0.1  # m/s


def header():
    cols = ["t"]
    for who in ("auv", "ds", "dp"):
        cols += ["%s_%s" % (who, s) for s in STATES]
    cols += ["cmd_%d" % i for i in range(1, NU + 1)]
    cols += ["thrust_%d" % i for i in range(1, NU + 1)]
    return cols + ["connector_dx", "connector_dy", "connector_dz", "docked",
                   "tau_hat_fx", "tau_hat_fy", "tau_hat_fz", "tau_hat_mx", "tau_hat_my", "tau_hat_mz"]


def rows(tau, duration=6.0, dt=0.02):
    out = []
    for k in range(int(round(duration / dt)) + 1):
        t = k * dt
        ds = list(DS0)
        ds[2] += DS_SINK * t
        dp = [ds[0] + 1.0, ds[1], ds[2], 0.0, 0.0, math.pi]
        e = math.exp(-t / tau)
        auv = [dp[i] + (AUV0[i] - dp[i]) * e for i in range(3)] + [0.0, 0.0, -math.pi]
        vel = [-(AUV0[i] - dp[i]) * e / tau for i in range(3)]
        # Body velocities of an AUV at yaw −π: u = −ẋ, v = −ẏ.
        body = [-vel[0], -vel[1], vel[2] + DS_SINK * (1 - e), 0.0, 0.0, 0.0]
        ds_state = ds + [0.0, 0.0, DS_SINK, 0.0, 0.0, 0.0]
        dp_state = dp + [0.0, 0.0, DS_SINK, 0.0, 0.0, 0.0]
        cmd = [max(-40.0, min(40.0, 60.0 * e * math.cos(0.7 * i + 2.0 * t))) for i in range(NU)]
        applied = list(cmd)
        # Connectors coincide exactly at the docked pose; their offset is the AUV's position error.
        err = [abs(auv[i] - dp[i]) for i in range(3)]
        docked = 1 if all(x < 0.04 for x in err) else 0
        # The offset-free estimate of a 4 N heavy AUV, settling over the estimation window.
        tau_hat = [0.0, 0.0, -4.0 * (1.0 - math.exp(-t / 0.25)), 0.0, 0.0, 0.0]
        out.append([t] + auv + body + ds_state + dp_state + cmd + applied + err + [docked] + tau_hat)
    return out


# Physical docking columns of write(physical=True): contact in [1.0, 1.1) s and from 2.5 s until
# the latch at 2.6 s, latched from 2.6 s on.
CONTACTS = [(1.0, 1.1), (2.5, 2.6)]
LATCH_TIME = 2.6


def physical_columns(t):
    contact = 1 if any(a - 1e-9 <= t < b - 1e-9 for a, b in CONTACTS) else 0
    return [contact, 1 if t >= LATCH_TIME - 1e-9 else 0]


def write(path, tau=0.8, duration=6.0, physical=False):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header() + (["contact", "latched"] if physical else []))
        for r in rows(tau, duration):
            extra = physical_columns(r[0]) if physical else []
            w.writerow(["%.9g" % v for v in r + extra])
    return path


def docking_time(tau):
    """When the first-order approach brings every axis within 4 cm: the largest initial error
    (x: 2.5 m) decays as 2.5 e^{−t/τ}, and the DS sinking moves the goal but not the error."""
    return tau * math.log(2.5 / 0.04)
