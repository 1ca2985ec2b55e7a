#!/usr/bin/python3
"""scripts/render_results: the committed tables are up to date with their JSON; --check fails,
naming the file and the table, after a hand edit of a rendered table or a change of its JSON;
rendering replaces only the generated blocks, derives the failure text from the data and shows
a dirty tree.

  test_render_results.py [--gtest_output=xml:FILE]      (rosunit: JUnit XML for catkin run_tests)
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.realpath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
RENDER = os.path.join(ROOT, "scripts", "render_results")


def run(*args):
    return subprocess.run(["/usr/bin/python3", RENDER] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)


class RenderResults(unittest.TestCase):
    def setUp(self):
        # A copy of README.md and results/ (the scripts stay in the checkout).
        self.tmp = tempfile.mkdtemp(prefix="render_results_test_")
        shutil.copy(os.path.join(ROOT, "README.md"), self.tmp)
        shutil.copytree(os.path.join(ROOT, "results"), os.path.join(self.tmp, "results"),
                        ignore=shutil.ignore_patterns(".*", "tmp"))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, rel):
        return os.path.join(self.tmp, rel)

    def read(self, rel):
        with open(self.path(rel)) as fh:
            return fh.read()

    def write(self, rel, text):
        with open(self.path(rel), "w") as fh:
            fh.write(text)

    def test_committed_tables_are_up_to_date(self):
        r = run("--check")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("every table is up to date", r.stdout)

    def test_hand_edit_of_a_rendered_table_fails_the_check(self):
        md = self.read("results/montecarlo.md")
        row = next(l for l in md.split("\n") if l.startswith("| static | 200 |"))
        # A hand edit of one number: the docking-time cell (whatever the committed value is).
        cells = row.split("|")
        cells[4] = " 9" + cells[4].lstrip()
        self.write("results/montecarlo.md", md.replace(row, "|".join(cells)))
        r = run("--check", "--root", self.tmp)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("results/montecarlo.md: table montecarlo is out of date", r.stderr)
        # Only that table: the other blocks of the file (same JSON) still match.
        self.assertNotIn("montecarlo_failures", r.stderr)
        # Rendering restores the table, and the check passes again.
        self.assertEqual(run("--root", self.tmp).returncode, 0)
        self.assertEqual(self.read("results/montecarlo.md"), md)
        self.assertEqual(run("--check", "--root", self.tmp).returncode, 0)

    def test_changed_json_fails_the_check_and_renders_the_failures(self):
        doc = json.loads(self.read("results/montecarlo.json"))
        failed_before = sum(len(p["failures"]) for p in doc["profiles"].values())
        static = doc["profiles"]["static"]
        self.assertEqual(static["successes"], static["runs"], "the test expects a static profile without failures")
        static["successes"] -= 1
        static["success_rate"] = static["successes"] / static["runs"]
        static["failures"] = [{"seed": 17, "reason": "not docked within the timeout (timeout)",
                               "start_distance_m": 4.2, "start_yaw_offset_deg": -12.5,
                               "replay": "scripts/montecarlo --profile static --seed 17 --replay"}]
        self.write("results/montecarlo.json", json.dumps(doc))
        r = run("--check", "--root", self.tmp)
        self.assertEqual(r.returncode, 1)
        for table in ("results/montecarlo.md: table montecarlo is", "results/montecarlo.md: table montecarlo_failures is",
                      "results/README.md: table montecarlo_summary is", "README.md: table headline is"):
            self.assertIn(table, r.stderr)
        self.assertEqual(run("--root", self.tmp).returncode, 0)
        md = self.read("results/montecarlo.md")
        self.assertNotIn("No failed run", md)
        self.assertIn("%d of 800 runs failed the success criterion" % (failed_before + 1), md)
        self.assertIn("| static | 17 | not docked within the timeout (timeout) | 4.20 m | -12.5° |", md)
        self.assertIn("| static | 200 | **99.5 %** |", md)
        self.assertIn("static 99.5 %", self.read("README.md"))

    def test_solver_failures_are_not_called_no_failures(self):
        md = self.read("results/montecarlo.md")
        doc = json.loads(self.read("results/montecarlo.json"))
        n = sum(p["solver_failures"] for p in doc["profiles"].values())
        f = sum(p["fallbacks"] for p in doc["profiles"].values())
        self.assertNotIn("No failures.", md)
        if n or f:
            self.assertIn("%d of " % n, md)
            self.assertIn("and %d used the fallback command" % f, md)

    def test_prose_outside_the_markers_is_kept(self):
        md = self.read("results/montecarlo.md").replace("- **Starts**:", "- **Starts** (edited by hand):")
        self.write("results/montecarlo.md", md)
        self.assertEqual(run("--check", "--root", self.tmp).returncode, 0)
        self.assertEqual(run("--root", self.tmp).returncode, 0)
        self.assertIn("- **Starts** (edited by hand):", self.read("results/montecarlo.md"))

    def test_every_result_shows_its_commit_and_a_dirty_tree(self):
        doc = json.loads(self.read("results/realtime.json"))
        self.assertIn("commit", doc)
        doc["commit"], doc["dirty"] = "0123abc", True
        self.write("results/realtime.json", json.dumps(doc))
        self.assertEqual(run("--root", self.tmp).returncode, 0)
        md = self.read("results/realtime.md")
        self.assertIn("commit `0123abc` **with uncommitted changes", md)

    def test_missing_source_is_kept_and_reported(self):
        os.remove(self.path("results/realtime_budget8.json"))
        md = self.read("results/realtime_budget8.md")
        r = run("--check", "--root", self.tmp, self.path("results/realtime_budget8.md"))
        self.assertEqual(r.returncode, 0)
        self.assertIn("no results/realtime_budget8.json: kept as written", r.stderr)
        r = run("--check", "--strict", "--root", self.tmp, self.path("results/realtime_budget8.md"))
        self.assertEqual(r.returncode, 1)
        self.assertEqual(self.read("results/realtime_budget8.md"), md)

    def test_camera_grid_table_reads_the_camera_block_and_refuses_a_truth_run(self):
        camera = {"frames": 40, "frames_detected": 30, "detection_rate": 0.75, "longest_dropout_s": 1.2,
                  "position_error_rms_m": 0.0314, "position_error_at_docking_m": 0.0127,
                  "stale_periods": 4, "detection_ms_median": 11.5, "detection_ms_p99": 30.25}
        case = {"name": "static, ph25, both FOVs", "docked": True, "docking_time_s": 3.5,
                "physical_docking": {"latched": False, "impact_speed_mps": 0.1234}, "camera": camera}
        doc = {"commit": "0123abc", "dirty": False, "date": "2026-12-24 09:00 UTC",
               "localization": "camera", "cases": [case]}
        self.write("results/evaluation_camera.json", json.dumps(doc))
        self.write("results/grid.md", "<!-- table:evaluation_camera -->\n<!-- /table -->\n")
        self.assertEqual(run("--root", self.tmp, self.path("results/grid.md")).returncode, 0)
        row = next(l for l in self.read("results/grid.md").split("\n") if l.startswith("| static"))
        for cell in ("3.50 s", "**no**", "30 of 40 (75.0 %)", "1.20 s", "31.4 / 12.7 mm", " 4 ",
                     "0.123 m/s", "11.5 / 30.2 ms"):
            self.assertIn(cell, row)
        # A grid run on the DS's odometry has no camera figures: the table is not made up.
        doc["localization"] = "truth"
        case["camera"] = None
        self.write("results/evaluation_camera.json", json.dumps(doc))
        r = run("--check", "--strict", "--root", self.tmp, self.path("results/grid.md"))
        self.assertEqual(r.returncode, 1)
        self.assertIn("evaluate --localization camera", r.stderr)

    def test_ds_exits_are_binned_by_the_side_the_station_turns_and_the_range(self):
        # config/scenarios/lateral.yaml pushes the station's yaw positive (counter-clockwise): its
        # camera turns toward +y. A start at +y is on the side it turns toward.
        os.makedirs(self.path("config/scenarios"))
        shutil.copy(os.path.join(ROOT, "config", "scenarios", "lateral.yaml"), self.path("config/scenarios"))
        runs = [{"profile": "lateral", "start_position": [2.0, 1.0, -2.0], "start_distance_m": 2.2,
                 "fov_exit_share_ds_camera": 0.0},
                {"profile": "lateral", "start_position": [3.0, -2.0, -2.0], "start_distance_m": 3.6,
                 "fov_exit_share_ds_camera": 0.25},
                {"profile": "lateral", "start_position": [4.0, -2.5, -2.0], "start_distance_m": 5.0,
                 "fov_exit_share_ds_camera": 0.04},
                {"profile": "static", "start_position": [3.0, -2.0, -2.0], "start_distance_m": 3.6,
                 "fov_exit_share_ds_camera": 0.5}]
        os.makedirs(self.path("results/c"))
        self.write("results/c/montecarlo.json", json.dumps({"commit": "0123abc", "dirty": False,
                                                          "date": "2026-12-24 09:00 UTC", "profiles": {}}))
        self.write("results/c/montecarlo_runs.jsonl", "\n".join(json.dumps(r) for r in runs) + "\n")
        self.write("results/x.md", "<!-- table:montecarlo_ds_exits source=c/montecarlo.json -->\n<!-- /table -->\n")
        self.assertEqual(run("--root", self.tmp, self.path("results/x.md")).returncode, 0)
        rows = {tuple(c.strip() for c in l.split("|")[1:3]): [c.strip() for c in l.split("|")[3:7]]
                for l in self.read("results/x.md").split("\n") if l.startswith("| toward") or l.startswith("| away")}
        self.assertEqual(rows[("toward", "1–2.5 m")], ["1", "**0**", "0.0 %", "0.0 %"])
        self.assertEqual(rows[("away from", "2.5–4 m")], ["1", "**1**", "25.0 %", "25.0 %"])
        self.assertEqual(rows[("away from", "4–5 m")], ["1", "**0**", "4.0 %", "4.0 %"], "5 m is in the last band")
        self.assertEqual(rows[("toward", "4–5 m")], ["0", "**0**", "–", "–"])

    def test_contacts_by_ds_state_count_the_runs_of_each_source_by_profile(self):
        def pd(contacts, impact, latch):
            return {"latched": latch is not None, "latch_speed_mps": latch, "impact_speed_mps": impact,
                    "contact_episodes": contacts}
        sources = {
            "": [("static", pd(0, 0, 0.05)), ("static", pd(0, 0, 0.07)), ("lateral", pd(1, 0.04, 0.06))],
            "exact_ds/": [("static", pd(2, 0.02, 0.05)), ("static", pd(0, 0, 0.05)), ("lateral", pd(0, 0, 0.05))],
            "camera/": [("static", pd(1, 0.03, 0.06)), ("static", pd(3, 0.05, None)), ("lateral", pd(0, 0, 0.04))],
        }
        for d, runs in sources.items():
            if d:
                os.makedirs(self.path("results/" + d), exist_ok=True)
            self.write("results/%smontecarlo.json" % d, json.dumps(
                {"commit": "0123abc", "dirty": False, "date": "2026-12-24 09:00 UTC",
                 "profiles": {"static": {}, "lateral": {}}}))
            self.write("results/%smontecarlo_runs.jsonl" % d, "\n".join(
                json.dumps({"profile": p, "physical_docking": x}) for p, x in runs) + "\n")
        self.write("results/x.md", "<!-- table:contacts_by_ds_state -->\n<!-- /table -->\n")
        self.assertEqual(run("--root", self.tmp, self.path("results/x.md")).returncode, 0)
        rows = {l.split("|")[1].strip(): [c.strip() for c in l.split("|")[2:6]]
                for l in self.read("results/x.md").split("\n") if l.startswith("| static") or l.startswith("| lateral")}
        self.assertEqual(rows["static"], ["2 of 2 / 1 of 2 / 0 of 2", "– / 0.020 / 0.040 m/s",
                                          "0.000 / 0.010 / 0.040 m/s", "0.060 / 0.050 / 0.060 m/s"])
        self.assertEqual(rows["lateral"][0], "0 of 1 / 1 of 1 / 1 of 1")

    def images(self, sidecar_date=None, sidecar_commit=None):
        """docs/img with the README's images, and for each a sidecar (or none: date None)."""
        shutil.copytree(os.path.join(ROOT, "docs", "img"), self.path("docs/img"),
                        ignore=shutil.ignore_patterns("*.json"))
        names = [f for f in os.listdir(self.path("docs/img")) if f.endswith(".png")]
        if sidecar_date is not None:
            for n in names:
                self.write("docs/img/" + n[:-4] + ".json", json.dumps(
                    {"commit": sidecar_commit, "dirty": False, "date": sidecar_date,
                     "shows": ["results/sil_lockstep.json"]}))
        return names

    def test_the_speed_targets_are_judged_on_the_default_ocp(self):
        summary = lambda: self.read("results/bench.md").split("<!-- table:bench_summary -->")[1]
        self.assertIn("(ii) ph 25, the default OCP (1b)", summary())
        # Above 5x with a p99 under 4 ms, ii meets both; the FOV-only rows are judged by nothing.
        doc = json.loads(self.read("results/bench_default_ocp.json"))
        ii = next(r for r in doc["rows"] if r["config"] == "ii")
        ii["speedup_median_cpu"] = 5.2
        ii["ours"]["cpu_p99_ms"] = 3.9
        self.write("results/bench_default_ocp.json", json.dumps(doc))
        r = run("--root", self.tmp, self.path("results/bench.md"))
        self.assertEqual(r.returncode, 0, r.stderr)
        block = summary().split("<!-- /table -->")[0]
        ii_line = next(l for l in block.splitlines() if l.startswith("| (ii) ph 25, the default OCP"))
        self.assertIn("≥ 5×: **met**; p99 ≤ 4 ms: **met**", ii_line)
        iii_line = next(l for l in block.splitlines() if l.startswith("| (iii)"))
        self.assertIn("p99 ≤ 8 ms", iii_line)
        for line in block.splitlines():
            if "FOV rows only" in line:
                self.assertTrue(line.rstrip().endswith("| — |"), line)
        # Just below 5x: not met.
        ii["speedup_median_cpu"] = 4.99
        self.write("results/bench_default_ocp.json", json.dumps(doc))
        run("--root", self.tmp, self.path("results/bench.md"))
        self.assertIn("≥ 5×: **not met**; p99 ≤ 4 ms: **met**", summary())

    def test_the_bench_tail_is_broken_down_by_iterations(self):
        block = lambda: self.read("results/bench.md").split("<!-- table:bench_tail")[1].split("<!-- /table -->")[0]
        doc = json.loads(self.read("results/bench_default_ocp.json"))
        ii = next(r for r in doc["rows"] if r["config"] == "ii")
        ii["ours_by_iterations"] = [
            dict(iterations=3, solves=150, cpu_median_ms=3.1, cpu_max_ms=4.0, casadi_cpu_median_ms=12.0,
                 casadi_iters_median=3),
            dict(iterations=11, solves=50, cpu_median_ms=9.5, cpu_max_ms=21.2, casadi_cpu_median_ms=30.0,
                 casadi_iters_median=11)]
        ii["ours_tail"] = [dict(episode=0, step=0, iterations=11, cpu_ms=21.2, casadi_iterations=11,
                                casadi_cpu_ms=41.0)]
        for r in doc["rows"]:
            if r is not ii:
                r.pop("ours_by_iterations", None)
                r.pop("ours_tail", None)
        self.write("results/bench_default_ocp.json", json.dumps(doc))
        r = run("--root", self.tmp, self.path("results/bench.md"))
        self.assertEqual(r.returncode, 0, r.stderr)
        text = block()
        self.assertIn("| 3 | 150 (75.0 %) | 3.10 / 4.00 ms | 12.00 ms (3) |", text)
        self.assertIn("| 11 | 50 (25.0 %) | 9.50 / 21.20 ms | 30.00 ms (11) |", text)
        self.assertIn("step 0, 11 iterations, 21.20 ms (CasADi 11, 41.00 ms)", text)
        self.assertIn("Config ii (ph 25), 200 solves pooled", text)
        self.assertNotIn("Config iii", text)

    def test_a_campaign_page_without_its_tables_fails_the_check(self):
        # Every committed campaign directory passes.
        r = run("--check", "--root", self.tmp)
        self.assertNotIn("results/camera/montecarlo.md", r.stderr)
        # An empty page beside the JSON (a copy that lost the file) fails, naming it.
        self.write("results/camera/montecarlo.md", "")
        r = run("--check", "--root", self.tmp)
        self.assertEqual(r.returncode, 1)
        self.assertIn("results/camera/montecarlo.md: has no table:montecarlo block", r.stderr)
        self.assertIn("results/camera/montecarlo.md: its Regenerate line does not name --out "
                      "results/camera", r.stderr)
        os.remove(self.path("results/camera/montecarlo.md"))
        r = run("--check", "--root", self.tmp)
        self.assertEqual(r.returncode, 1)
        self.assertIn("results/camera/montecarlo.md: missing beside its montecarlo.json", r.stderr)

    def test_an_image_without_provenance_fails_the_check(self):
        names = self.images()
        r = run("--check", "--root", self.tmp)
        self.assertEqual(r.returncode, 1)
        self.assertIn("docs/img/%s: no provenance" % sorted(n for n in names if "vertical_compare" in n)[0],
                      r.stderr)

    def test_an_image_older_than_its_result_fails_the_check(self):
        res = json.loads(self.read("results/sil_lockstep.json"))
        # Not a git checkout: the dates decide. A day before the result: stale.
        self.images(sidecar_date="2000-01-01 00:00 UTC", sidecar_commit="0000000")
        r = run("--check", "--root", self.tmp)
        self.assertEqual(r.returncode, 1)
        self.assertIn("docs/img/vertical_compare.png (commit 0000000, 2000-01-01 00:00 UTC) is older "
                      "than results/sil_lockstep.json (commit %s" % res["commit"], r.stderr)
        # Made after the result: up to date.
        for f in os.listdir(self.path("docs/img")):
            if f.endswith(".json"):
                doc = json.loads(self.read("docs/img/" + f))
                doc["date"] = "2999-01-01 00:00 UTC"
                self.write("docs/img/" + f, json.dumps(doc))
        r = run("--check", "--root", self.tmp)
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_malformed_markers_are_errors(self):
        for bad, why in (("<!-- table:montecarlo -->\nno end\n", "without <!-- /table -->"),
                         ("<!-- table:nosuchtable -->\n<!-- /table -->\n", "unknown table kind 'nosuchtable'")):
            self.write("results/bad.md", "# x\n\n" + bad)
            r = run("--check", "--root", self.tmp)
            self.assertEqual(r.returncode, 1)
            self.assertIn("results/bad.md", r.stderr)
            self.assertIn(why, r.stderr)


class Provenance(unittest.TestCase):
    """scripts/provenance.py: what counts as a dirty tree, and the refusal."""

    def setUp(self):
        sys.path.insert(0, os.path.join(ROOT, "scripts"))
        import provenance
        self.p = provenance
        self.repo = tempfile.mkdtemp(prefix="provenance_test_")
        os.makedirs(os.path.join(self.repo, "results"))
        for f in ("code.txt", "results/r.json"):
            with open(os.path.join(self.repo, f), "w") as fh:
                fh.write("v1\n")
        git = ["git", "-C", self.repo, "-c", "user.name=t", "-c", "user.email=t@t"]
        subprocess.run(["git", "init", "-q", self.repo], check=True)
        subprocess.run(git + ["add", "."], check=True)
        subprocess.run(git + ["commit", "-q", "-m", "c"], check=True)

    def tearDown(self):
        shutil.rmtree(self.repo, ignore_errors=True)

    def edit(self, f):
        with open(os.path.join(self.repo, f), "a") as fh:
            fh.write("v2\n")

    def test_clean_tree_and_result_edits_are_clean(self):
        info = self.p.commit_info(self.repo)
        self.assertEqual(len(info["commit"]), 7)
        self.assertFalse(info["dirty"])
        self.edit("results/r.json")  # outputs do not make the tree dirty
        with open(os.path.join(self.repo, "untracked.txt"), "w") as fh:
            fh.write("x")
        self.assertFalse(self.p.commit_info(self.repo)["dirty"])

    def test_edited_code_is_dirty_and_refused_without_allow_dirty(self):
        self.edit("code.txt")
        info = self.p.commit_info(self.repo)
        self.assertTrue(info["dirty"])
        self.assertEqual(info["dirty_files"], ["code.txt"])
        self.assertEqual(self.p.require_clean(self.repo, True, "tool")["dirty"], True)
        with self.assertRaises(SystemExit) as e:
            self.p.require_clean(self.repo, False, "tool")
        self.assertEqual(e.exception.code, 2)
        doc = self.p.stamp({}, info)
        self.assertEqual((doc["commit"], doc["dirty"], doc["dirty_files"]), (info["commit"], True, ["code.txt"]))


def suite():
    return unittest.TestSuite([unittest.TestLoader().loadTestsFromTestCase(c) for c in (RenderResults, Provenance)])


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("auv_docking", "render_results", "__main__.suite")
