#!/usr/bin/python3
"""One CSV format for every run: `montecarlo --replay --csv FILE` (in-process) writes the columns
of the ROS run recorder (sim/run_csv.h), scripts/plot_run reads and plots it, and its values agree
with each other (the docked flag with the connector error, the applied thrust within the bounds,
the docked-pose columns with the DS's).

  test_replay_csv.py [--tool=PATH_TO_montecarlo] [--gtest_output=xml:FILE]
"""
import importlib.machinery
import importlib.util
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.realpath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PLOT_RUN = os.path.join(ROOT, "scripts", "plot_run")
TOOL = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--tool=")),
            os.path.join(ROOT, ".ws", "devel", "lib", "auv_docking", "montecarlo"))

STATES = ["x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r"]
# The shared columns, in order (sim/run_csv.h), as the ROS run recorder writes them.
SHARED = (["t"] + ["%s_%s" % (who, s) for who in ("auv", "ds", "dp") for s in STATES]
          + ["cmd_%d" % i for i in range(1, 9)] + ["thrust_%d" % i for i in range(1, 9)]
          + ["connector_dx", "connector_dy", "connector_dz", "docked", "fov_excess_deg_auv_camera",
             "fov_excess_deg_ds_camera", "tau_hat_fx", "tau_hat_fy", "tau_hat_fz", "tau_hat_mx",
             "tau_hat_my", "tau_hat_mz", "contact", "latched"])
DOCK_TOLERANCE = 0.04  # config/bluerov2_heavy.yaml docking tolerance per component [m]
THRUST_BOUND = 40.0


def load_plot_run():
    loader = importlib.machinery.SourceFileLoader("plot_run_script", PLOT_RUN)
    spec = importlib.util.spec_from_loader("plot_run_script", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


class ReplayCsv(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="replay_csv_test_")
        cls.csv = os.path.join(cls.tmp, "replay.csv")
        # The static profile docks within a few simulated seconds; the timeout bounds the run.
        r = subprocess.run([TOOL, "--root", ROOT, "--profile", "static", "--seed", "1", "--replay",
                            "--csv", cls.csv, "--timeout", "8", "--settle", "0.5"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert r.returncode == 0, r.stderr[-3000:]
        cls.stdout = r.stdout

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_header_starts_with_the_shared_columns(self):
        with open(self.csv) as fh:
            header = fh.readline().strip().split(",")
        self.assertEqual(header[:len(SHARED)], SHARED)
        # The replay's own columns come after them.
        self.assertIn("iterations", header[len(SHARED):])

    def test_plot_run_plots_the_replay(self):
        r = subprocess.run([sys.executable, PLOT_RUN, self.csv, "--out-dir", self.tmp],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("replay_states.png", "replay_thrusts.png"):
            self.assertGreater(os.path.getsize(os.path.join(self.tmp, name)), 1000, name)
        # tau_hat is nan in a replay: no wrench figure.
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "replay_wrench.png")))

    def test_columns_agree_with_each_other(self):
        cols = load_plot_run().read_csv(self.csv)
        n = len(cols["t"])
        self.assertGreater(n, 10)
        for i in range(n):
            err = max(abs(cols[c][i]) for c in ("connector_dx", "connector_dy", "connector_dz"))
            self.assertEqual(cols["docked"][i] == 1.0, err < DOCK_TOLERANCE, "row %d" % i)
            for k in range(1, 9):
                self.assertLessEqual(abs(cols["thrust_%d" % k][i]), THRUST_BOUND + 1e-6)
            # The docked pose is fixed to the DS: its yaw keeps the same offset from the DS's.
            offset = math.remainder(cols["dp_yaw"][i] - cols["ds_yaw"][i], 2 * math.pi)
            offset0 = math.remainder(cols["dp_yaw"][0] - cols["ds_yaw"][0], 2 * math.pi)
            self.assertAlmostEqual(math.remainder(offset - offset0, 2 * math.pi), 0.0, places=6)
        # The replay docks, as its printout says, and the CSV shows it.
        self.assertIn(1.0, cols["docked"])
        # The thrust is applied: not all zero once the controller runs.
        self.assertGreater(max(abs(v) for v in cols["thrust_1"]), 0.0)


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("auv_docking", "replay_csv", ReplayCsv)
