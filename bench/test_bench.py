#!/usr/bin/env python3
"""Tests of the benchmark comparator: the CasADi OCP against the independent NumPy model, the
physics of the model, the FOV and corridor geometry, the per-step rows (FOV, approach corridor,
attitude envelope) against ours (bench_nmpc's dump), and the comparison logic.
Run: python3 -m unittest discover -s bench -p 'test_*.py'   (needs casadi; scripts/bench installs it)
"""
import copy
import math
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import casadi_nmpc  # noqa: E402
import make_instances  # noqa: E402
import ocp_numpy  # noqa: E402
import run_bench  # noqa: E402


def vehicle(**over):
    d = make_instances.default_vehicle()
    d.update(over)
    return ocp_numpy.Vehicle(d)


def settings(config="iv", **over):
    s = copy.deepcopy(make_instances.DEFAULT_SETTINGS)
    s.update(make_instances.CONFIGS[config])
    s.update(over)
    return s


def binding(**over):
    """Overrides under which the corridor's and the envelope's rows bind in config iv's lateral
    scenario: a 1 deg envelope without reference margin, a corridor that narrows fast away from
    the mouth (b = 0.1 / m) and allows little closing speed."""
    cor = make_instances.default_corridor()
    cor.update(curvature=0.1, throat_speed=0.05, speed_gain=0.3)
    att = make_instances.default_attitude()
    att.update(max_roll=math.radians(1.0), max_pitch=math.radians(1.0), reference_margin=0.0)
    out = dict(approach_corridor=cor, attitude=att)
    out.update(over)
    return out


def heavy_offset_vehicle(**over):
    """A vehicle with every term nonzero: W != B, r_g and r_b off the origin."""
    return vehicle(weight=120.0, buoyancy=113.0, r_g=[0.01, -0.02, -0.03], r_b=[0.0, 0.01, 0.04],
                   **over)


class ModelTest(unittest.TestCase):
    def test_casadi_and_numpy_models_agree_with_restoring_terms(self):
        veh = heavy_offset_vehicle()
        rng = np.random.default_rng(3)
        for model in ("thesis", "fossen"):
            delta = 0.01 if model == "fossen" else None
            f = casadi_nmpc.model_function(veh, model, delta)
            for integrator in ("euler", "rk4"):
                phi = casadi_nmpc.step_function(veh, 0.05, integrator, model, delta)
                for _ in range(20):
                    x = rng.normal(size=12) * 0.5
                    u = rng.uniform(-40, 40, size=8)
                    tau = rng.normal(size=6) * 3.0 if model == "fossen" else None
                    extra = [tau] if model == "fossen" else []
                    want = ocp_numpy.mpc_f(veh, x, u, tau, model, delta)
                    np.testing.assert_allclose(np.asarray(f(x, u, *extra)).ravel(), want,
                                               rtol=1e-12, atol=1e-12)
                    np.testing.assert_allclose(
                        np.asarray(phi(x, u, *extra)).ravel(),
                        ocp_numpy.step(veh, x, u, 0.05, integrator, tau, model, delta),
                        rtol=1e-12, atol=1e-12)

    def test_fossen_mass_matrix_couples_through_the_centre_of_gravity(self):
        # r_g != 0: M_RB is the full 6x6 of Fossen (3.44), symmetric positive definite, and a pure
        # surge force on a vehicle at rest also accelerates pitch (r_g below the origin).
        veh = vehicle(r_g=[0.0, 0.0, -0.05])
        M = ocp_numpy.rigid_body_mass(veh)
        np.testing.assert_allclose(M, M.T, atol=1e-15)
        self.assertGreater(np.linalg.eigvalsh(M).min(), 0.0)
        self.assertAlmostEqual(M[4, 0], -11.5 * 0.05, places=12)  # (m S(r_g))_{pitch, surge}
        f = casadi_nmpc.model_function(veh, "fossen", 0.01)
        tau = np.array([10.0, 0, 0, 0, 0, 0])
        acc = np.asarray(f(np.zeros(12), np.zeros(8), tau)).ravel()[6:]
        Mt = M + np.diag(veh.added_mass)
        np.testing.assert_allclose(Mt @ acc, tau, atol=1e-12)
        self.assertGreater(abs(acc[4]), 1e-3)
        # The thesis model (diagonal M) sees no pitch.
        thesis = casadi_nmpc.model_function(veh, "thesis")
        u = np.linalg.lstsq(veh.tcm, tau, rcond=None)[0]
        self.assertAlmostEqual(float(thesis(np.zeros(12), u)[10]), 0.0, places=12)

    def test_fossen_coriolis_terms_do_no_work(self):
        # C_RB and C_A are skew-symmetric (Fossen Property 6.1/6.2): with no thrust, damping,
        # restoring wrench or tau_hat the kinetic energy 1/2 nu^T M nu is conserved,
        # nu^T M nu_dot = 0, whatever nu and r_g.
        veh = vehicle(r_g=[0.02, -0.01, -0.04], r_b=[0.02, -0.01, -0.04],  # g = 0: W = B, r_b = r_g
                      linear_damping=[0.0] * 6, quadratic_damping=[0.0] * 6)
        np.testing.assert_allclose(ocp_numpy.restoring_wrench(veh, [0.3, -0.4, 1.0]), 0, atol=1e-12)
        M = ocp_numpy.rigid_body_mass(veh) + np.diag(veh.added_mass)
        f = casadi_nmpc.model_function(veh, "fossen", 0.01)
        rng = np.random.default_rng(7)
        for _ in range(20):
            x = np.concatenate([rng.normal(size=3), rng.uniform(-0.5, 0.5, 3), rng.normal(size=6)])
            nu = x[6:]
            nu_dot = np.asarray(f(x, np.zeros(8), np.zeros(6))).ravel()[6:]
            self.assertLess(abs(nu @ M @ nu_dot), 1e-11 * (nu @ M @ nu))
            self.assertGreater(np.abs(nu_dot).max(), 1e-2)  # the terms are there

    def test_fossen_sees_the_munk_moment(self):
        # Surge u and heave w at zero rates: the pitch moment of C_A is (A11 - A33) u w (6.54),
        # the destabilising moment the thesis model cannot see.
        veh = vehicle()
        u_, w_ = 0.4, -0.2
        x = np.zeros(12)
        x[6], x[8] = u_, w_
        f = casadi_nmpc.model_function(veh, "fossen", 0.01)
        q_dot = float(f(x, np.zeros(8), np.zeros(6))[10])
        a11, a33 = veh.added_mass[0], veh.added_mass[2]
        self.assertAlmostEqual(q_dot * veh.mass_diag[4], -(a11 - a33) * u_ * w_, places=12)
        self.assertAlmostEqual(float(casadi_nmpc.model_function(veh, "thesis")(x, np.zeros(8))[10]),
                               0.0, places=14)

    def test_fossen_damping_is_the_smoothed_quadratic(self):
        # One velocity at a time, nothing else: M nu_dot_i = -D_L,i nu_i - D_Q,i nu_i
        # sqrt(nu_i^2 + delta^2); as delta -> 0 the plant's exact |nu| nu; smooth at nu = 0
        # (slope D_L + D_Q delta), where |nu| nu is not twice differentiable.
        veh = vehicle()
        for delta in (0.01, 0.1):
            f = casadi_nmpc.model_function(veh, "fossen", delta)
            for i in range(6):
                for nu in (-0.7, 0.0, 0.3):
                    x = np.zeros(12)
                    x[6 + i] = nu
                    acc = float(f(x, np.zeros(8), np.zeros(6))[6 + i])
                    want = -(veh.linear_damping[i] * nu
                             + veh.quadratic_damping[i] * nu * math.sqrt(nu * nu + delta * delta))
                    self.assertAlmostEqual(acc * veh.mass_diag[i], want, places=11)
        x = np.zeros(12)
        x[6] = -0.7
        exact = ocp_numpy.mpc_f(veh, x, np.zeros(8), None, "fossen", 0.0)
        self.assertAlmostEqual(exact[6] * veh.mass_diag[0],
                               -(4.03 * -0.7 + 18.18 * -0.7 * 0.7), places=11)
        near = np.asarray(casadi_nmpc.model_function(veh, "fossen", 1e-4)(x, np.zeros(8),
                                                                           np.zeros(6))).ravel()
        np.testing.assert_allclose(near, exact, atol=1e-7)
        import casadi as ca
        z = ca.SX.sym("z", 12)
        f = casadi_nmpc.model_function(veh, "fossen", 0.01)
        H = ca.Function("H", [z], [ca.hessian(f(z, ca.DM.zeros(8), ca.DM.zeros(6))[6], z)[0]])
        h00 = float(H(np.zeros(12))[6, 6])
        self.assertTrue(math.isfinite(h00))  # psi'' exists at 0 (it is 0 there by symmetry)
        x = np.zeros(12)
        x[6] = 0.005
        # psi''(v) = v (2 v^2 + 3 delta^2) / (v^2 + delta^2)^1.5, times -D_Q / M.
        v, d = 0.005, 0.01
        want = -18.18 * v * (2 * v * v + 3 * d * d) / (v * v + d * d) ** 1.5 / veh.mass_diag[0]
        self.assertAlmostEqual(float(H(x)[6, 6]), want, places=9)

    def test_tau_hat_is_a_body_wrench_held_in_the_dynamics(self):
        veh = heavy_offset_vehicle()
        f = casadi_nmpc.model_function(veh, "fossen", 0.01)
        M = ocp_numpy.rigid_body_mass(veh) + np.diag(veh.added_mass)
        rng = np.random.default_rng(5)
        x = rng.normal(size=12) * 0.3
        u = rng.uniform(-40, 40, 8)
        tau = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3])
        d = np.asarray(f(x, u, tau) - f(x, u, np.zeros(6))).ravel()
        np.testing.assert_allclose(d[:6], 0.0, atol=1e-14)
        np.testing.assert_allclose(M @ d[6:], tau, atol=1e-12)

    def test_bad_model_settings_are_errors_naming_the_key(self):
        veh = vehicle()
        for over, key in ((dict(model="fossn"), "settings.model"),
                          (dict(damping_smoothing=0.0), "settings.damping_smoothing"),
                          (dict(damping_smoothing=float("nan")), "settings.damping_smoothing")):
            with self.assertRaisesRegex(ValueError, key):
                casadi_nmpc.CasadiNmpc(settings("iv", **over), veh)
        s = settings("iv")
        del s["model"]
        with self.assertRaisesRegex(ValueError, "settings.model"):
            casadi_nmpc.CasadiNmpc(s, veh)
        d = make_instances.default_vehicle()
        del d["quadratic_damping"]
        with self.assertRaisesRegex(ValueError, "vehicle.quadratic_damping"):
            casadi_nmpc.CasadiNmpc(settings("iv"), ocp_numpy.Vehicle(d))
        casadi_nmpc.CasadiNmpc(settings("iv", model="thesis"), ocp_numpy.Vehicle(d))  # not needed
        d = make_instances.default_vehicle()
        d["mass"] = 12.0
        with self.assertRaisesRegex(ValueError, "vehicle.mass_diag"):
            ocp_numpy.Vehicle(d)
        inst = make_instances.generate("iv", 1, "static", overrides=dict(model="thesis"))[
            "instances"][0]
        thesis = casadi_nmpc.CasadiNmpc(settings("iv", model="thesis"), veh)
        thesis.parameters(inst)  # zeros are fine
        inst["tau_hat"] = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        with self.assertRaisesRegex(ValueError, "instance.tau_hat"):
            thesis.parameters(inst)
        inst["tau_hat"] = [0.0, 1.0]
        with self.assertRaisesRegex(ValueError, "instance.tau_hat"):
            casadi_nmpc.CasadiNmpc(settings("iv"), veh).parameters(inst)

    def test_neutral_vehicle_has_no_restoring_wrench(self):
        veh = vehicle()
        for rpy in ([0.3, -0.2, 1.0], [-1.0, 0.5, -2.5]):
            np.testing.assert_allclose(ocp_numpy.restoring_wrench(veh, np.array(rpy)), 0, atol=1e-12)

    def test_buoyancy_above_gravity_rights_the_vehicle(self):
        # B above G: a positive roll or pitch gives an angular acceleration back toward level.
        veh = vehicle(r_b=[0.0, 0.0, 0.05])
        for axis in (3, 4):
            x = np.zeros(12)
            x[axis] = 0.2
            acc = ocp_numpy.mpc_f(veh, x, np.zeros(8))[axis + 6]  # roll/pitch rate derivative
            self.assertLess(acc, -1e-3)

    def test_heavy_vehicle_sinks(self):
        veh = vehicle(weight=120.0, buoyancy=110.0)
        acc = ocp_numpy.mpc_f(veh, np.zeros(12), np.zeros(8))
        self.assertAlmostEqual(acc[8], -10.0 / veh.mass_diag[2], places=12)  # body z up = world z

    def test_rotation_is_body_to_world(self):
        R = ocp_numpy.rotation([0.0, 0.0, math.pi / 2])
        np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)  # yaw 90: x_b -> +y_w


class GeometryTest(unittest.TestCase):
    def setUp(self):
        self.n = ocp_numpy.fov_normals_body(math.radians(40), math.radians(32))

    def inside(self, p):
        return bool(np.all(self.n @ np.asarray(p, float) <= 0))

    def test_normals_unit_and_outward(self):
        np.testing.assert_allclose(np.linalg.norm(self.n, axis=1), 1.0, atol=1e-12)
        self.assertTrue(self.inside([2.0, 0, 0]))
        self.assertFalse(self.inside([-0.5, 0, 0]))
        self.assertTrue(self.inside([1.0, math.tan(math.radians(39)), 0]))
        self.assertFalse(self.inside([1.0, math.tan(math.radians(41)), 0]))
        self.assertTrue(self.inside([1.0, 0, -math.tan(math.radians(31))]))
        self.assertFalse(self.inside([1.0, 0, -math.tan(math.radians(33))]))

    def test_docked_pose_and_scenario_start_covisible(self):
        dp = ocp_numpy.dp_state(np.concatenate([[0, 0, -2, 0, 0, 0], np.zeros(6)]))
        np.testing.assert_allclose(dp[:3], [1, 0, -2], atol=1e-12)
        self.assertAlmostEqual(abs(dp[5]), math.pi, places=12)
        veh = vehicle()
        auv = np.array([3.5, 0.4, -2.3, 0, 0, math.pi])
        ds = np.array([0.0, 0, -2, 0, 0, 0])
        a, n = ocp_numpy.fov_world(ds, veh.camera_position, veh.camera_normals_body)
        self.assertTrue(np.all(n @ (auv[:3] - a) < 0))
        a, n = ocp_numpy.fov_world(auv, veh.camera_position, veh.camera_normals_body)
        self.assertTrue(np.all(n @ (ds[:3] - a) < 0))

    def test_dp_velocity_matches_finite_differences(self):
        x_ds = np.array([0.5, -1.0, -2.0, 0.1, -0.2, 0.7, 0.3, -0.1, 0.05, 0.2, -0.1, 0.4])
        veh = vehicle()
        h = 1e-6
        # Pose kinematics only (velocities held): p_dot = R v, Theta_dot = J w.
        xdot = ocp_numpy.mpc_f(veh, x_ds, np.zeros(8))
        nxt = x_ds.copy()
        nxt[:6] += h * xdot[:6]
        prv = x_ds.copy()
        prv[:6] -= h * xdot[:6]
        dp0, dp1, dpm = ocp_numpy.dp_state(x_ds), ocp_numpy.dp_state(nxt), ocp_numpy.dp_state(prv)
        R = ocp_numpy.rotation(dp0[3:6])
        v_fd = R.T @ (dp1[:3] - dpm[:3]) / (2 * h)
        np.testing.assert_allclose(v_fd, dp0[6:9], atol=1e-7)
        dR = (ocp_numpy.rotation(dp1[3:6]) - ocp_numpy.rotation(dpm[3:6])) / (2 * h)
        W = R.T @ dR  # skew(omega_body)
        np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], dp0[9:12], atol=1e-7)

    def test_unwrap_refs_is_idempotent_and_nearest(self):
        x0 = np.zeros(12)
        x0[5] = -3.1
        refs = np.zeros((3, 12))
        refs[:, 5] = [3.1, 3.1 - 2 * math.pi + 0.01, 3.15]
        r1 = ocp_numpy.unwrap_refs(x0, refs)
        self.assertAlmostEqual(r1[0, 5], 3.1 - 2 * math.pi)
        self.assertTrue(np.all(np.abs(np.diff(np.r_[x0[5], r1[:, 5]])) < 0.1))
        np.testing.assert_allclose(ocp_numpy.unwrap_refs(x0, r1), r1)


# A constant wrench on the AUV (body frame): the fossen MPC's tau_hat in the generated instances.
AUV_WRENCH = [0.8, -0.5, 1.5, 0.05, -0.1, 0.08]


class OcpTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # The lateral push turns the DS away within 0.4 s: its first 4 instances are feasible with
        # hard constraints, later ones need the slacks (the thesis's hard-constraint failures).
        cls.data = {"fossen": make_instances.generate("iv", 8, "lateral", auv_wrench=AUV_WRENCH),
                    "thesis": make_instances.generate("iv", 8, "lateral",
                                                      overrides=dict(model="thesis"))}

    def test_generated_instances_carry_the_model_and_tau_hat(self):
        self.assertEqual(self.data["fossen"]["settings"]["model"], "fossen")
        for inst in self.data["fossen"]["instances"]:
            self.assertEqual(inst["tau_hat"], AUV_WRENCH)
        for inst in self.data["thesis"]["instances"]:
            self.assertEqual(inst["tau_hat"], [0.0] * 6)

    def test_cost_and_constraints_match_numpy(self):
        for model in ("fossen", "thesis"):
            for soft in (True, False):
                # ch < ph: held inputs and their weight; r_g, r_b, W != B: every model term.
                s = settings("iv", ph=8, ch=3, soft=soft, model=model)
                veh = heavy_offset_vehicle()
                nmpc = casadi_nmpc.CasadiNmpc(s, veh)
                inst = make_instances.generate("iv", 1, "lateral", overrides=dict(
                    ph=8, ch=3, model=model))["instances"][0]
                if model == "fossen":
                    inst["tau_hat"] = AUV_WRENCH
                p = nmpc.parameters(inst)
                # x0, per step r, q, a, n and the corridor's o, v_o, A; tau_hat
                self.assertEqual(p.size, 12 + 8 * (12 + 3 + 3 + 12) + 8 * (3 + 3 + 9)
                                 + (6 if model == "fossen" else 0))
                rng = np.random.default_rng(1)
                prob = ocp_numpy.Problem(s, veh, inst)
                tau = np.asarray(AUV_WRENCH) if model == "fossen" else None
                delta = s["damping_smoothing"] if model == "fossen" else None
                for _ in range(5):
                    w = np.concatenate([rng.uniform(-40, 40, nmpc.n_u),
                                        np.asarray(inst["guess_x"]).ravel()
                                        + rng.normal(size=nmpc.n_x),
                                        rng.uniform(0, 1, nmpc.n_slack)])
                    J, g = (np.asarray(v).ravel() for v in nmpc.nlp_fn(w, p))
                    u, x, sl = nmpc.split(w)
                    self.assertAlmostEqual(J[0], prob.cost(u, x, sl), delta=1e-9 * abs(J[0]))
                    # 12 dynamics rows, then 4 DS-FOV, 4 AUV-FOV, 2 corridor, 2 attitude rows
                    per_step = g.reshape(s["ph"], -1)
                    self.assertEqual(per_step.shape[1], 12 + 4 + 4 + 2 + 2)
                    rows = prob.step_rows(x)
                    rows[:, prob.row_slacked()] -= sl.reshape(s["ph"], -1)
                    np.testing.assert_allclose(per_step[:, 12:], rows, atol=1e-10)
                    np.testing.assert_allclose(nmpc.step_rows(inst, x), prob.step_rows(x),
                                               atol=1e-10)
                    # Not vacuous: the corridor's rows at its steps (8, 6, 4, 2) and the attitude
                    # rows have values; the corridor's placeholders are 0.
                    cor = prob.step_rows(x)[:, 8:10]
                    self.assertGreater(np.abs(cor[1::2]).min(), 1e-3)
                    np.testing.assert_array_equal(cor[0::2], 0.0)
                    self.assertGreater(np.abs(prob.step_rows(x)[:, 10:12]).min(), 1e-6)
                    prev = np.asarray(inst["x0"], float)
                    for i, ui in enumerate(prob.inputs(u)):
                        want = x[i] - ocp_numpy.step(veh, prev, ui, s["dt"], s["integrator"], tau,
                                                     model, delta)
                        np.testing.assert_allclose(per_step[i, :12], want, atol=1e-10)
                        prev = x[i]

    def test_per_step_rows_bounds_and_slacks(self):
        # ph = 8 at dt = 0.1 s: the corridor (step_spacing 0.2 s, k = 2) constrains steps 8, 6, 4,
        # 2 and is a free placeholder at the others; the corridor's and the attitude rows have
        # slacks also when the FOV rows are hard, each kind with its own L1 weight.
        veh = vehicle()
        for soft in (True, False):
            s = settings("iv", ph=8, ch=3, soft=soft, soft_penalty=700.0)
            s["approach_corridor"]["penalty"] = 250.0
            s["attitude"]["penalty"] = 40.0
            self.assertEqual(ocp_numpy.active_steps(s, "approach_corridor"), [2, 4, 6, 8])
            nmpc = casadi_nmpc.CasadiNmpc(s, veh)
            self.assertEqual(nmpc.rows_per_step, 12)
            self.assertEqual(nmpc.slacks_per_step, 12 if soft else 4)
            lb, ub = nmpc.lbg.reshape(8, 24), nmpc.ubg.reshape(8, 24)
            np.testing.assert_array_equal(lb[:, :12], 0.0)
            np.testing.assert_array_equal(ub[:, :12], 0.0)
            np.testing.assert_array_equal(lb[:, 12:], -np.inf)
            for i in range(1, 9):
                np.testing.assert_array_equal(ub[i - 1, 12:20], 0.0)  # FOV rows
                np.testing.assert_array_equal(ub[i - 1, 20:22], 0.0 if i % 2 == 0 else np.inf)
                np.testing.assert_array_equal(ub[i - 1, 22:24], 0.0)  # attitude rows
            step_weights = ([700.0] * 8 if soft else []) + [250.0] * 2 + [40.0] * 2
            np.testing.assert_array_equal(nmpc.slack_weights, np.tile(step_weights, 8))
            # The cost's slope in each slack is its weight (the exact L1 penalty).
            inst = make_instances.generate("iv", 1, "static", overrides=dict(ph=8, ch=3))[
                "instances"][0]
            p = nmpc.parameters(inst)
            w = nmpc.initial_guess(inst, p)
            J0 = float(nmpc.nlp_fn(w, p)[0])
            for j in (0, 3, nmpc.slacks_per_step + 1, nmpc.n_slack - 1):
                w1 = w.copy()
                w1[nmpc.n_u + nmpc.n_x + j] += 1.0
                self.assertAlmostEqual(float(nmpc.nlp_fn(w1, p)[0]) - J0, nmpc.slack_weights[j],
                                       places=8)

    def test_attitude_envelope_widens_to_the_reference(self):
        # phi_bar_i = max(phi_max, |phi_ref,i| + margin), theta_bar_i alike: level flight pays
        # -phi_bar^2 per row, wider where the reference rolls or pitches beyond the limit.
        s = settings("iv")
        att = s["attitude"]
        veh = vehicle()
        inst = make_instances.generate("iv", 1, "static")["instances"][0]
        inst["refs"][2][3] = 0.5    # roll of step 3 beyond 15 deg
        inst["refs"][4][4] = -0.3   # pitch of step 5, below the follow limit with the margin
        inst["refs"][1][3] = -0.1   # |-0.1 rad| + 5 deg is below 15 deg: the plain limit
        x = np.zeros((5, 12))
        x[:, 3] = 0.1
        want = np.empty((5, 2))
        for i in range(5):
            roll_bar = min(max(att["max_roll"], abs(inst["refs"][i][3]) + att["reference_margin"]),
                           max(att["max_roll"], att["follow_limit"]))
            pitch_bar = min(max(att["max_pitch"], abs(inst["refs"][i][4]) + att["reference_margin"]),
                            max(att["max_pitch"], att["follow_limit"]))
            want[i] = [0.01 - roll_bar ** 2, -pitch_bar ** 2]
        # 0.5 rad + 5 deg is beyond the 25 deg follow limit: the envelope stops there.
        self.assertAlmostEqual(want[2, 0], 0.01 - math.radians(25) ** 2)
        self.assertAlmostEqual(want[4, 1], -(0.3 + math.radians(5)) ** 2)
        self.assertAlmostEqual(want[1, 0], 0.01 - math.radians(15) ** 2)
        prob = ocp_numpy.Problem(s, veh, inst)
        np.testing.assert_allclose(prob.attitude_rows(x), want, atol=1e-14)
        np.testing.assert_allclose(casadi_nmpc.CasadiNmpc(s, veh).step_rows(inst, x)[:, 10:12],
                                   want, atol=1e-14)

    def test_corridor_rows_geometry(self):
        # A DS at rest, yaw 0 (funnel axis world +x), the AUV at yaw pi facing it: its connector
        # (0.5, 0.2, 0) in the body is at p + (-0.5, -0.2, 0) in the world.
        cor = make_instances.default_corridor()
        throat, A = np.array([0.5, -0.2, -2.0]), np.eye(3)
        x = np.zeros(12)
        x[5] = math.pi
        d_x = 0.8
        x[:3] = throat + [d_x + 0.5, 0.2, 0.0]  # connector on the axis, d_x out
        radius, speed = ocp_numpy.corridor_row_values(cor, throat, np.zeros(3), A, x)
        self.assertAlmostEqual(radius, -(cor["throat_radius"] + cor["curvature"] * d_x ** 2))
        self.assertAlmostEqual(speed, -(cor["throat_speed"] + cor["speed_gain"] * d_x))
        x[2] += 0.3  # 0.3 m above the axis
        x[6] = 0.4   # surging toward the DS at 0.4 m/s (body x is world -x)
        radius, speed = ocp_numpy.corridor_row_values(cor, throat, np.zeros(3), A, x)
        delta = cor["smoothing"]
        self.assertAlmostEqual(radius, math.sqrt(0.09 + delta ** 2) - delta
                               - (cor["throat_radius"] + cor["curvature"] * d_x ** 2))
        self.assertAlmostEqual(speed, 0.4 - (cor["throat_speed"] + cor["speed_gain"] * d_x))
        # A DS moving toward the AUV closes the distance too; yawing the AUV moves its connector.
        _, speed_ds = ocp_numpy.corridor_row_values(cor, throat, np.array([0.1, 0, 0]), A, x)
        self.assertAlmostEqual(speed_ds, speed + 0.1)
        x[11] = 0.5  # yaw rate: the connector (0.2 m off the centre line) moves along the axis
        _, speed_w = ocp_numpy.corridor_row_values(cor, throat, np.zeros(3), A, x)
        self.assertAlmostEqual(speed_w, speed - 0.5 * 0.2)
        # The frame of a moving, yawed DS: o = p + A c, v_o = A (v + w x c).
        x_ds = np.zeros(12)
        x_ds[:6] = [1.0, 2.0, -2.0, 0.0, 0.0, math.pi / 2]
        x_ds[6], x_ds[11] = 0.3, 0.2
        o, v_o, A = ocp_numpy.corridor_frame(x_ds, cor["throat_in_ds"])
        np.testing.assert_allclose(o, [1.2, 2.5, -2.0], atol=1e-12)
        np.testing.assert_allclose(v_o, A @ ([0.3, 0, 0] + np.cross([0, 0, 0.2], [0.5, -0.2, 0])),
                                   atol=1e-12)
        np.testing.assert_allclose(v_o, [-0.1, 0.34, 0.0], atol=1e-12)

    def test_binding_corridor_and_envelope_solutions_pass_the_self_check(self):
        # The rows bind at the optimum (binding()): the solutions meet them with their slacks, the
        # cost counts each slack with its weight, and the loop and tight solves agree.
        data = make_instances.generate("iv", 6, "lateral", overrides=binding())
        recs = casadi_nmpc.run_file(data, tight=True, check=True)
        for r in recs:
            self.assertTrue(casadi_nmpc.is_success(r["status"]), r["status"])
            self.assertEqual(r["check"], [])
            self.assertEqual(r["tight_check"], [])
        veh = ocp_numpy.Vehicle(data["vehicle"])
        nmpc = casadi_nmpc.CasadiNmpc(data["settings"], veh, tol=1e-9)
        worst = np.full(4, -np.inf)  # corridor radius, speed, roll, pitch over the solutions
        for inst in data["instances"]:
            res = nmpc.solve(inst)
            u, x, sl = nmpc.split(res["w"])
            prob = ocp_numpy.Problem(data["settings"], veh, inst)
            g = prob.step_rows(x)
            steps = [i - 1 for i in ocp_numpy.active_steps(data["settings"], "approach_corridor")]
            worst = np.maximum(worst, np.concatenate([g[steps, 8:10].max(axis=0),
                                                      g[:, 10:12].max(axis=0)]))
        self.assertTrue(np.all(worst > -1e-6), worst)  # every row active somewhere

    def test_solutions_pass_the_self_check(self):
        for model in ("fossen", "thesis"):
            for integrator in ("euler", "rk4"):
                for soft in (True, False):
                    base = self.data[model]
                    s = dict(base["settings"], integrator=integrator, soft=soft)
                    data = dict(base, settings=s, instances=base["instances"][:(8 if soft else 4)])
                    recs = casadi_nmpc.run_file(data, tight=True, check=True)
                    for r in recs:
                        self.assertTrue(casadi_nmpc.is_success(r["status"]), r["status"])
                        self.assertEqual(r["check"], [])
                        self.assertEqual(r["tight_check"], [])
                        self.assertLess(abs(r["cost"] - r["tight"]["cost"]),
                                        1e-3 * max(1.0, abs(r["cost"])))

    def test_self_check_sees_a_wrong_tau_hat(self):
        # The NumPy check uses the instance's tau_hat: a solution of the problem with another
        # tau_hat fails its dynamics residual (so the parameter really reaches the dynamics).
        base = self.data["fossen"]
        inst = copy.deepcopy(base["instances"][2])
        nmpc = casadi_nmpc.CasadiNmpc(base["settings"], ocp_numpy.Vehicle(base["vehicle"]),
                                      tol=1e-9)
        res = nmpc.solve(inst)
        self.assertEqual(casadi_nmpc.self_check(nmpc, inst, res), [])
        inst["tau_hat"] = [0.0] * 6
        problems = casadi_nmpc.self_check(nmpc, inst, res)
        self.assertTrue(any("dynamics residual" in p for p in problems), problems)

    def test_held_input_copies_solve_the_same_problem(self):
        # The layout of our loop (held_input_copies: ph input blocks, tied rows after the step
        # rows, copies unbounded) and the eliminated one give the same optimum and first input.
        s = settings("iv", ph=8, ch=3, soft=True, held_input_copies=False)
        veh = vehicle()
        inst = make_instances.generate("iv", 1, "lateral", overrides=dict(ph=8, ch=3),
                                       auv_wrench=AUV_WRENCH)["instances"][0]
        elim = casadi_nmpc.CasadiNmpc(s, veh, tol=1e-10)
        held = casadi_nmpc.CasadiNmpc(dict(s, held_input_copies=True), veh, tol=1e-10)
        self.assertEqual(held.n_u, 8 * 8)
        self.assertEqual(held.n_g, elim.n_g + 8 * (8 - 3))
        self.assertTrue(np.all(np.isinf(held.lbx[8 * 3:8 * 8])))  # copies: no bounds of their own
        a, b = elim.solve(inst), held.solve(inst)
        self.assertTrue(casadi_nmpc.is_success(a["status"]) and casadi_nmpc.is_success(b["status"]))
        self.assertLess(abs(a["cost"] - b["cost"]), 1e-7 * max(1.0, abs(a["cost"])))
        np.testing.assert_allclose(held.split(b["w"])[0], elim.split(a["w"])[0], atol=1e-5)
        copies = b["w"][8 * 3:8 * 8].reshape(5, 8)
        np.testing.assert_allclose(copies, np.tile(b["w"][8 * 2:8 * 3], (5, 1)), atol=1e-9)

    def test_hard_fov_with_auv_behind_the_ds_camera_is_a_failure(self):
        s = settings("iv", soft=False)
        veh = vehicle()
        inst = copy.deepcopy(self.data["fossen"]["instances"][0])
        inst["x0"] = [-1.0, 0, -2, 0, 0, 0] + [0.0] * 6  # behind the DS camera, at rest
        inst["guess_x"] = [inst["x0"]] * s["ph"]
        inst["guess_u"] = [[0.0] * 8] * s["ch"]
        res = casadi_nmpc.CasadiNmpc(s, veh).solve(inst)
        self.assertFalse(casadi_nmpc.is_success(res["status"]), res["status"])
        # Soft mode still returns a solution with a positive slack.
        soft = casadi_nmpc.CasadiNmpc(settings("iv", soft=True), veh)
        res = soft.solve(inst)
        self.assertTrue(casadi_nmpc.is_success(res["status"]))
        self.assertGreater(soft.split(res["w"])[2].max(), 0.5)


class CompareTest(unittest.TestCase):
    def test_status_names(self):
        for s, want in (("kSolved", "solved"), ("Solve_Succeeded", "solved"),
                        ("acceptable", "acceptable"), ("kBudgetHit", "budget_hit"),
                        ("Infeasible_Problem_Detected", "infeasible"), ("kFailed", "failed")):
            self.assertEqual(casadi_nmpc.normalise_status(s), want)
        self.assertFalse(casadi_nmpc.is_success("kInfeasible"))

    def test_comparison_summary(self):
        data = make_instances.generate("iv", 3, "static")
        recs = casadi_nmpc.run_file(data, tight=True)
        for inst, r in zip(data["instances"], recs):
            inst["ours"] = {"ms": r["ms"] / 4.0, "iters": r["iters"], "cost": r["cost"] * (1 + 1e-4),
                            "status": "solved"}
            inst["ours_tight"] = {"cost": r["tight"]["cost"], "status": "kSolved"}
        data["instances"][1]["ours"]["status"] = "kInfeasible"
        row = run_bench.compare(data, recs)
        self.assertAlmostEqual(row["speedup_median"], 4.0, places=6)
        self.assertEqual(row["ours"]["failures"], 1)
        self.assertEqual(row["cost_compared"], 2)
        self.assertLess(row["cost_rel_diff_max"], 1.01e-4)
        self.assertGreater(row["cost_rel_diff_max"], 0.99e-4 / (1 + 1e-4) * min(
            1.0, min(abs(r["cost"]) for r in recs)))
        self.assertEqual(row["cost_rel_diff_max_tight"], 0.0)


class ModelSamplesTest(unittest.TestCase):
    def samples(self, model, veh, n=6):
        # Written by the NumPy model (bench_nmpc writes them with our C++ model).
        rng = np.random.default_rng(11)
        out = []
        for _ in range(n):
            x, u = rng.normal(size=12), rng.uniform(-40, 40, 8)
            tau = rng.normal(size=6) if model == "fossen" else np.zeros(6)
            xdot = ocp_numpy.mpc_f(veh, x, u, tau if model == "fossen" else None, model,
                                   0.01 if model == "fossen" else None)
            out.append({"x": x.tolist(), "u": u.tolist(), "tau_hat": tau.tolist(),
                        "xdot": xdot.tolist()})
        return out

    def test_model_samples_agree_and_a_wrong_model_is_seen(self):
        d = make_instances.default_vehicle()
        d.update(r_g=[0.01, -0.02, -0.03], r_b=[0.0, 0.01, 0.04], weight=120.0)
        veh = ocp_numpy.Vehicle(d)
        for model in ("fossen", "thesis"):
            data = {"settings": settings("iv", model=model), "vehicle": d,
                    "model_samples": self.samples(model, veh)}
            n, diff = casadi_nmpc.check_model_samples(data)
            self.assertEqual(n, 6)
            self.assertLess(diff, casadi_nmpc.MODEL_SAMPLE_TOL)
        # Samples of the thesis model checked as fossen (the Coriolis and quadratic terms
        # missing), or with another damping smoothing: seen.
        data = {"settings": settings("iv", model="fossen"), "vehicle": d,
                "model_samples": self.samples("thesis", veh)}
        self.assertGreater(casadi_nmpc.check_model_samples(data)[1], 1e-3)
        data = {"settings": settings("iv", model="fossen", damping_smoothing=0.2), "vehicle": d,
                "model_samples": self.samples("fossen", veh)}
        self.assertGreater(casadi_nmpc.check_model_samples(data)[1], 1e-6)
        self.assertEqual(casadi_nmpc.check_model_samples({"settings": {}, "vehicle": d}), (0, None))

    def test_side_by_side_table(self):
        import contextlib
        import io
        rows = []
        for model, ours_ms in (("fossen", 2.0), ("thesis", 1.0)):
            st = dict(median_ms=ours_ms, p90_ms=2 * ours_ms, p99_ms=3 * ours_ms, max_ms=4 * ours_ms,
                      iters_median=3.0, failures=0, solves=10, cpu_median_ms=ours_ms)
            cas = {k: (v * 5 if k.endswith("_ms") else v) for k, v in st.items()}
            rows.append({"config": "ii", "model": model, "ours": st, "casadi": cas})
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            run_bench.print_side_by_side(rows, ["fossen", "thesis"])
        lines = buf.getvalue().splitlines()
        self.assertIn("fossen med", lines[0])
        self.assertIn("thesis med", lines[0])
        ours = lines[1].split()
        self.assertEqual(ours[:2], ["ii", "ours"])
        self.assertEqual(ours[2:9], ["2.00", "4.00", "6.00", "8.00", "3", "0", "2.00"])
        self.assertEqual(ours[9:16], ["1.00", "2.00", "3.00", "4.00", "3", "0", "1.00"])
        self.assertEqual(lines[2].split()[2], "10.00")
        self.assertEqual(lines[3].split()[2:4], ["5.00x", "5.00x"])


def edited_yaml(name, path, edits):
    """config/NAME with the values of some keys replaced (each key once in the file, at any indent;
    a key written with leading spaces only at exactly that indent)."""
    with open(os.path.join(run_bench.ROOT, "config", name)) as fh:
        text = fh.read()
    for key, value in edits:
        indent = r"\s+" if key == key.lstrip() else key[:len(key) - len(key.lstrip())]
        pattern = r"(?m)^(%s%s: )[^#\n]*" % (indent, key.lstrip())
        text, n = __import__("re").subn(pattern, r"\g<1>" + value, text)
        assert n == 1, key
    with open(path, "w") as fh:
        fh.write(text)


# Every restoring and coupling term switched on: slightly heavy, the COG below and off the origin
# (full M_RB), the COB above it.
OFFSET_VEHICLE = (("weight", "113.5"), ("r_g", "[0.005, -0.003, -0.02]"),
                  ("  r_b", "[0.0, 0.0, 0.01]"))


def offset_vehicle_yaml(path, extra=()):
    """config/bluerov2_heavy.yaml with OFFSET_VEHICLE (and `extra`)."""
    edited_yaml("bluerov2_heavy.yaml", path, OFFSET_VEHICLE + tuple(extra))


def binding_yaml(mpc_path, vehicle_path):
    """config/mpc.yaml and the offset vehicle under which the corridor's and the envelope's rows
    bind in bench_nmpc's config iv within its first 30 periods: a 2 deg envelope without reference
    margin, a closing speed of 0.05 + 0.3 d_x m/s, and a long, wide funnel (mouth radius 0.5 m,
    length 2 m: b = 0.11 / m) whose corridor the connector's offset from the start reaches."""
    edited_yaml("mpc.yaml", mpc_path, (("throat_speed", "0.05"), ("speed_gain", "0.3"),
                                       ("max_roll_deg", "2.0"), ("max_pitch_deg", "2.0"),
                                       ("reference_margin_deg", "0.0")))
    offset_vehicle_yaml(vehicle_path, (("mouth_radius", "0.5"), ("length", "2.0")))


def rows_against_ours(data):
    """Largest |row - ours| over every per-step row of every instance, at our plan's states
    (the dump's ours_rows): (NumPy's, CasADi's). Raises ValueError when the settings' layout is
    not the dumped one."""
    veh = ocp_numpy.Vehicle(data["vehicle"])
    nmpc = casadi_nmpc.CasadiNmpc(data["settings"], veh)
    worst_np = worst_ca = 0.0
    for inst in data["instances"]:
        x = np.asarray(inst["ours_rows"]["x"], float)
        ours = np.asarray(inst["ours_rows"]["g"], float)
        prob = ocp_numpy.Problem(data["settings"], veh, inst)
        worst_np = max(worst_np, float(np.max(np.abs(prob.step_rows(x) - ours))))
        worst_ca = max(worst_ca, float(np.max(np.abs(nmpc.step_rows(inst, x) - ours))))
    return worst_np, worst_ca


class CppComparisonTest(unittest.TestCase):
    """Our C++ NMPC (bench_nmpc, built by scripts/setup) and the comparator on the same instances
    of the default OCP: the same model f(x, u), the same per-step rows (FOV, corridor, attitude) and
    the same optimum, for both MPC models."""

    @classmethod
    def setUpClass(cls):
        cls.tool = run_bench.find_bench_nmpc()
        if cls.tool is None:
            raise unittest.SkipTest("bench_nmpc not built (scripts/setup)")
        if not run_bench.tool_flags(cls.tool)["model"]:
            raise unittest.SkipTest("%s has no --model flag (an older build)" % cls.tool)

    def run_tool(self, model, d, binding_rows=False, steps=6):
        import subprocess
        veh = os.path.join(d, "vehicle.yaml")
        mpc = os.path.join(run_bench.ROOT, "config", "mpc.yaml")
        if binding_rows:
            mpc = os.path.join(d, "mpc.yaml")
            binding_yaml(mpc, veh)
        else:
            offset_vehicle_yaml(veh)
        out = os.path.join(d, "inst_%s%s.json" % (model, "_binding" if binding_rows else ""))
        cmd = [self.tool, "--config", "iv", "--model", model, "--steps", str(steps), "--out", out,
               "--vehicle", veh, "--mpc", mpc, "--warm-start", "primal"]
        r = subprocess.run(cmd, cwd=run_bench.ROOT, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return casadi_nmpc.load_instances(out)

    def assert_same_rows_and_optimum(self, data, label):
        s = data["settings"]
        # The default OCP: both FOV kinds, the corridor at steps 5, 3, 1 (0.2 s at dt = 0.1 s),
        # the envelope at every step; the comparator's layout is the dumped one.
        self.assertEqual([b["kind"] for b in s["step_layout"]],
                         ["ds_fov", "auv_fov", "approach_corridor", "attitude"], label)
        self.assertEqual(s["step_layout"][2]["steps"], [1, 3, 5], label)
        self.assertEqual(ocp_numpy.step_layout(s), s["step_layout"], label)
        # Our rows and the comparator's (and NumPy's) at our plans, row by row.
        worst_np, worst_ca = rows_against_ours(data)
        self.assertLess(worst_np, 1e-9, label)
        self.assertLess(worst_ca, 1e-9, label)
        # The corridor's data is the predicted DS pose's: o = p + A c, A = R(Theta).
        c = np.asarray(s["approach_corridor"]["throat_in_ds"], float)
        for inst in data["instances"]:
            for pose, o, A in zip(inst["ds_poses"], inst["corridor"]["throat"],
                                  inst["corridor"]["ds_rotation"]):
                R = ocp_numpy.rotation(pose[3:6])
                np.testing.assert_allclose(A, R, atol=1e-12)
                np.testing.assert_allclose(o, np.asarray(pose[:3]) + R @ c, atol=1e-12)
        recs = casadi_nmpc.run_file(data, tight=True, check=True)
        row = run_bench.compare(data, recs)
        self.assertEqual(row["cost_compared_tight"], len(data["instances"]), label)
        self.assertLess(row["cost_rel_diff_max_tight"], 1e-6, label)
        self.assertEqual(row["constraints"], "ds_fov+auv_fov+corridor+attitude", label)
        for r in recs:
            self.assertEqual(r["check"] + r["tight_check"], [], label)

    def test_same_model_and_same_optimum(self):
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            for model in ("fossen", "thesis"):
                data = self.run_tool(model, d)
                self.assertEqual(data["settings"]["model"], model)
                self.assertNotEqual(data["vehicle"]["r_g"], [0.0, 0.0, 0.0])
                n, diff = casadi_nmpc.check_model_samples(data)
                self.assertGreater(n, 0)
                self.assertLess(diff, casadi_nmpc.MODEL_SAMPLE_TOL, model)
                if model == "thesis":
                    for inst in data["instances"]:
                        self.assertEqual(inst["tau_hat"], [0.0] * 6)
                self.assert_same_rows_and_optimum(data, model)

    def test_binding_corridor_and_envelope_same_rows_and_optimum(self):
        # Where the corridor's and the envelope's rows bind (binding_yaml), every one of the four
        # is active (>= 0 before its slack) in some plan, and the two sides still agree on every
        # row and on the optimum.
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            data = self.run_tool("fossen", d, binding_rows=True, steps=30)
        g = np.array([inst["ours_rows"]["g"] for inst in data["instances"]])  # n x ph x 12
        steps = [i - 1 for i in data["settings"]["step_layout"][2]["steps"]]
        worst = np.concatenate([g[:, steps, 8:10].max(axis=(0, 1)), g[:, :, 10:12].max(axis=(0, 1))])
        self.assertTrue(np.all(worst > -1e-6), worst)
        self.assert_same_rows_and_optimum(data, "binding")
        # The row check sees a single row that differs: a changed corridor or envelope constant,
        # one instance's corridor data, or another choice of the corridor's steps.
        def mutated(edit):
            m = copy.deepcopy(data)
            edit(m["settings"], m["instances"][3])
            return m
        mutations = {
            "smoothing": lambda s, i: s["approach_corridor"].update(smoothing=2e-3),
            "curvature": lambda s, i: s["approach_corridor"].update(
                curvature=s["approach_corridor"]["curvature"] * 1.001),
            "throat_speed": lambda s, i: s["approach_corridor"].update(throat_speed=0.0501),
            "point_in_body": lambda s, i: s["approach_corridor"]["point_in_body"].__setitem__(
                2, 1e-3),
            "throat_velocity": lambda s, i: i["corridor"]["throat_velocity"][4].__setitem__(
                0, i["corridor"]["throat_velocity"][4][0] + 1e-4),
            "reference_margin": lambda s, i: s["attitude"].update(reference_margin=1e-3),
            "follow_limit": lambda s, i: s["attitude"].update(follow_limit=s["attitude"]["max_roll"]),
            "max_pitch": lambda s, i: s["attitude"].update(max_pitch=s["attitude"]["max_pitch"]
                                                           * 1.001),
        }
        for name, edit in mutations.items():
            self.assertGreater(min(rows_against_ours(mutated(edit))), 1e-7, name)
        for name, edit in (("step_spacing", lambda s, i: s["approach_corridor"].update(
                                step_spacing=0.3)),
                           ("steps", lambda s, i: s["step_layout"][2].update(steps=[2, 4]))):
            with self.assertRaisesRegex(ValueError, "step_interval|step_layout"):
                rows_against_ours(mutated(edit))


class RunnerTest(unittest.TestCase):
    def test_flags_read_from_help(self):
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            tool = os.path.join(d, "bench_nmpc")
            with open(tool, "w") as fh:
                fh.write("#!/bin/sh\necho 'usage: bench_nmpc --config i|ii|iii|iv --output FILE "
                         "[--steps N] [--no-tight]'\n")
            os.chmod(tool, 0o755)
            f = run_bench.tool_flags(tool)
            self.assertEqual((f["config"], f["out"], f["steps"], f["quick"], f["model"]),
                             ("--config", "--output", "--steps", None, None))
            with open(tool, "w") as fh:
                fh.write("#!/bin/sh\necho 'usage: bench_nmpc --config i --out FILE "
                         "[--model fossen|thesis]'\n")
            self.assertEqual(run_bench.tool_flags(tool)["model"], "--model")

    def test_mpc_yaml_options(self):
        import tempfile
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as fh:
            fh.write("mpc:\n  solver:\n    # bound_push: 3\n    bound_push: 1.0e-4  # note\n"
                     "    mult_bound_push: 2e-3\n    warm_start_mult_bound_pushx: 5\n")
        try:
            self.assertEqual(run_bench.mpc_yaml_solver_options(fh.name),
                             {"bound_push": 1e-4, "mult_bound_push": 2e-3})
        finally:
            os.unlink(fh.name)


if __name__ == "__main__":
    unittest.main()
