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


def read_columns(path):
    """The CSV's columns as floats, read here with the csv module (not with plot_run)."""
    import csv
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


@contextlib.contextmanager
def captured_figures():
    """The matplotlib figures plot_run saves, by file name, with their lines' data."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    saved = {}
    original = Figure.savefig

    def savefig(fig, fname, *args, **kwargs):
        saved[os.path.basename(str(fname))] = fig
        return original(fig, fname, *args, **kwargs)

    Figure.savefig = savefig
    try:
        yield saved
    finally:
        Figure.savefig = original


def same_angle(a, b):
    return abs(math.remainder(a - b, 2.0 * math.pi)) < 1e-9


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
        for label, path in (("prediction on", self.on), ("prediction off", self.off)):
            cols = read_columns(path)
            t_dock = next(t for t, d in zip(cols["t"], cols["docked"]) if d == 1.0)
            self.assertIn("%s: %d samples over %.2f s, docked at %.3f s" % (
                label, len(cols["t"]), cols["t"][-1] - cols["t"][0], t_dock), out)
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

    def test_figures_draw_the_csv_columns(self):
        """The lines of each figure are the CSV's columns: states against the docked pose (angles
        only shifted by whole turns), commanded and applied thrusts, the bounds and the docking
        time at the first docked sample."""
        cols = read_columns(self.on)
        t_dock = next(t for t, d in zip(cols["t"], cols["docked"]) if d == 1.0)
        with captured_figures() as figs:
            code, _, err = self.run_main([self.on, "--out-dir", self.dir, "--prefix", "content"])
        self.assertEqual(code, 0, err)
        states = figs["content_states.png"]
        for i, s in enumerate(plot_run.STATES):
            ax = states.axes[i]
            auv, goal = ax.get_lines()[0], ax.get_lines()[1]
            self.assertEqual(list(auv.get_xdata()), cols["t"], s)
            for got, want in ((auv, cols["auv_" + s]), (goal, cols["dp_" + s])):
                for g, w in zip(got.get_ydata(), want):
                    if s in plot_run.ANGLES:
                        self.assertTrue(same_angle(g, w), "%s: %r drawn for %r" % (s, g, w))
                    else:
                        self.assertAlmostEqual(g, w, places=9, msg=s)
            # The dotted docking line at the first docked sample of the CSV.
            docking = [l for l in ax.get_lines() if l.get_linestyle() == ":"]
            self.assertEqual([l.get_xdata()[0] for l in docking], [t_dock], s)
        thrusts = figs["content_thrusts.png"]
        for i in range(plot_run.NU):
            lines = thrusts.axes[i].get_lines()
            self.assertEqual(list(lines[0].get_ydata()), cols["cmd_%d" % (i + 1)])
            self.assertEqual(list(lines[1].get_ydata()), cols["thrust_%d" % (i + 1)])
            bounds = sorted(l.get_ydata()[0] for l in lines if l.get_linestyle() == "--")
            self.assertEqual(bounds, [-40.0, 40.0])
        peak = max(abs(v) for i in range(1, plot_run.NU + 1) for v in cols["cmd_%d" % i])
        self.assertIn("peak |f| = %.2f N" % peak, thrusts._suptitle.get_text())
        wrench = figs["content_wrench.png"]
        drawn = {l.get_label(): list(l.get_ydata()) for ax in wrench.axes for l in ax.get_lines()}
        for name in plot_run.TAU_HAT:
            self.assertEqual(drawn[name.replace("tau_hat_", "")], cols[name], name)

    def test_contacts_and_latch_are_read_and_marked(self):
        path = synthetic_run.write(os.path.join(self.dir, "physical.csv"), tau=0.5, physical=True)
        run = plot_run.Run(path)
        intervals = run.contact_intervals()
        self.assertEqual(len(intervals), 2)
        for (a, b), (ea, eb) in zip(intervals, synthetic_run.CONTACTS):
            self.assertAlmostEqual(a, ea, places=6)
            self.assertAlmostEqual(b, eb, places=6)
        self.assertAlmostEqual(run.latch_time(), synthetic_run.LATCH_TIME, places=6)
        # The JSON's latch time wins over the column.
        with open(os.path.join(self.dir, "physical.json"), "w") as f:
            f.write('{"scenario": "static", "physical_docking": {"latched": true, "latch_time_s": 2.65}}')
        self.assertAlmostEqual(plot_run.Run(path).latch_time(), 2.65, places=9)
        code, out, err = self.run_main([path, "--out-dir", self.dir, "--prefix", "physical"])
        self.assertEqual(code, 0, err)
        # The latch line (matplotlib C2, green) and the contact shading (C3 at 15 % on white) appear
        # in the states figure, and not in the same run's figure without the columns.
        code, _, err = self.run_main([self.on, "--out-dir", self.dir, "--prefix", "plain"])
        self.assertEqual(code, 0, err)
        green, shade = (44, 160, 44), (249, 222, 222)
        n_green, _ = pixels_near(os.path.join(self.dir, "physical_states.png"), green, tol=30)
        n_green_plain, _ = pixels_near(os.path.join(self.dir, "plain_states.png"), green, tol=30)
        self.assertGreater(n_green, n_green_plain + 60)
        n_shade, _ = pixels_near(os.path.join(self.dir, "physical_states.png"), shade, tol=6)
        n_shade_plain, _ = pixels_near(os.path.join(self.dir, "plain_states.png"), shade, tol=6)
        self.assertGreater(n_shade, n_shade_plain + 500)
        # Without the columns nothing is marked.
        self.assertEqual(plot_run.Run(self.on).contact_intervals(), [])
        self.assertIsNone(plot_run.Run(self.on).latch_time())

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
