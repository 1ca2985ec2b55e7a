#!/usr/bin/python3
"""scripts/plot_run on synthetic runs in RunRecorder's CSV columns (synthetic_run.py): docking
time read from the log, yaw goal of +π aligned with an AUV yaw of −π, figures written with their
goal and bound lines, and bad CSVs rejected naming the column or line."""
import contextlib
import importlib.machinery
import importlib.util
import io
import math
import os
import shutil
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.realpath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import synthetic_run  # noqa: E402


def load_plot_run():
    path = os.path.join(ROOT, "scripts", "plot_run")
    loader = importlib.machinery.SourceFileLoader("plot_run", path)
    spec = importlib.util.spec_from_loader("plot_run", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


plot_run = load_plot_run()


def pixels_near(png, rgb, tol=40):
    import numpy as np
    from PIL import Image
    with Image.open(png) as im:
        a = np.asarray(im.convert("RGB")).astype(int)
    return int(np.count_nonzero(np.all(np.abs(a - np.array(rgb)) <= tol, axis=-1))), a.shape


class PlotRunTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="plot_run_")
        cls.on = synthetic_run.write(os.path.join(cls.dir, "vertical_on.csv"), tau=0.5)
        cls.off = synthetic_run.write(os.path.join(cls.dir, "vertical_off.csv"), tau=0.9)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def run_main(self, argv):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = plot_run.main(argv)
        return code, out.getvalue(), err.getvalue()

    def test_docking_time_is_the_first_docked_sample(self):
        for path, tau in ((self.on, 0.5), (self.off, 0.9)):
            t_dock = plot_run.Run(path).docking_time()
            # First 0.02 s sample at or after the analytic crossing of the 4 cm tolerance.
            self.assertGreaterEqual(t_dock, synthetic_run.docking_time(tau) - 1e-9)
            self.assertLess(t_dock, synthetic_run.docking_time(tau) + 0.02 + 1e-9)

    def test_goal_yaw_is_aligned_with_the_auv_yaw(self):
        run = plot_run.Run(self.on)
        auv, goal = plot_run.state_series(run, "yaw")
        # The log holds AUV yaw −π and DP yaw +π: the same heading, drawn as the same line.
        self.assertAlmostEqual(run["auv_yaw"][0], -math.pi, places=6)
        self.assertAlmostEqual(run["dp_yaw"][0], math.pi, places=6)
        self.assertLess(max(abs(a - g) for a, g in zip(auv, goal)), 1e-6)
        self.assertEqual(plot_run.wrap_near([3.0, -3.0, 0.5], [-3.2, 3.1, 0.4]),
                         [3.0 - 2 * math.pi, -3.0 + 2 * math.pi, 0.5])

    def test_figures_are_written_with_goal_and_bound_lines(self):
        code, out, err = self.run_main([self.on, "--compare", self.off, "--labels",
                                        "prediction on", "prediction off",
                                        "--out-dir", self.dir, "--prefix", "vertical"])
        self.assertEqual(code, 0, err)
        self.assertIn("prediction on: 301 samples over 6.00 s, docked at 2.080 s", out)
        self.assertIn("prediction off: 301 samples over 6.00 s, docked at 3.740 s", out)
        red = (214, 39, 40)  # matplotlib C3: the dashed goal and the ±40 N bounds
        for name, size in (("states", (1000, 1200)), ("thrusts", (900, 1100)),
                           ("compare", (1200, 1000))):
            png = os.path.join(self.dir, "vertical_%s.png" % name)
            self.assertTrue(os.path.isfile(png), png)
            n, shape = pixels_near(png, red)
            self.assertEqual(shape[:2], size, name)
            if name != "compare":
                self.assertGreater(n, 500, name)
        # τ̂ of the offset-free MPC is drawn when the CSV has it.
        self.assertTrue(os.path.isfile(os.path.join(self.dir, "vertical_wrench.png")))

    def test_missing_column_is_named(self):
        bad = os.path.join(self.dir, "bad.csv")
        with open(self.on) as f, open(bad, "w") as g:
            lines = f.read().splitlines()
            header = lines[0].split(",")
            i = header.index("dp_pitch")
            for line in lines:
                cells = line.split(",")
                g.write(",".join(cells[:i] + cells[i + 1:]) + "\n")
        code, _, err = self.run_main([bad, "--out-dir", self.dir])
        self.assertEqual(code, 2)
        self.assertIn("missing column dp_pitch", err)

    def test_bad_rows_are_named(self):
        bad = os.path.join(self.dir, "bad_rows.csv")
        with open(self.on) as f:
            lines = f.read().splitlines()
        with open(bad, "w") as g:
            g.write("\n".join(lines[:3] + [lines[2]] + lines[3:]) + "\n")  # t repeats on line 4
        code, _, err = self.run_main([bad, "--out-dir", self.dir])
        self.assertEqual(code, 2)
        self.assertIn("line 4: t = 0.02 does not increase", err)
        with open(bad, "w") as g:
            g.write("\n".join(lines[:5]) + "\n" + lines[5].replace(",", ",abc,", 1) + "\n")
        code, _, err = self.run_main([bad, "--out-dir", self.dir])
        self.assertEqual(code, 2)
        self.assertIn("line 6 has", err)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("auv_docking", "test_plot_run", PlotRunTest)
