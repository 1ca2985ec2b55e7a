#!/usr/bin/python3
"""scripts/montecarlo --shard K/N and --merge: three shards of a small campaign (3 seeds x 2
profiles, short timeout), merged, equal the unsharded campaign run by run (every field that does
not measure the machine's time) and in the summary; the shards are disjoint and cover the seeds;
a merge of an incomplete or mixed set of shards is refused, naming the problem.

  test_montecarlo_shard.py [--tool=PATH_TO_montecarlo] [--gtest_output=xml:FILE]
"""
import importlib.machinery
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.realpath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SCRIPT = os.path.join(ROOT, "scripts", "montecarlo")
TOOL = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--tool=")),
            os.path.join(ROOT, ".ws", "devel", "lib", "auv_docking", "montecarlo"))
# A tiny campaign: the short timeout keeps it to a minute or two of CPU; long enough that every
# run docks, so the docking figures of every run line are compared.
CAMPAIGN = ["--runs", "3", "--profile", "static", "--profile", "current", "--timeout", "6",
            "--settle", "0.5", "--workers", "2", "--allow-dirty"]


def load_script():
    loader = importlib.machinery.SourceFileLoader("montecarlo_script", SCRIPT)
    spec = importlib.util.spec_from_loader("montecarlo_script", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


MC = load_script()


def montecarlo(*args):
    r = subprocess.run(["/usr/bin/python3", SCRIPT, "--tool", TOOL] + list(args),
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return r


def runs_of(out):
    with open(os.path.join(out, "montecarlo_runs.jsonl")) as fh:
        return [json.loads(l) for l in fh]


def without(d, keys):
    return {k: v for k, v in d.items() if k not in keys}


class MontecarloShards(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="montecarlo_shard_test_")
        cls.full = os.path.join(cls.tmp, "full")
        cls.shards = [os.path.join(cls.tmp, "shard_%d" % k) for k in (1, 2, 3)]
        cls.merged = os.path.join(cls.tmp, "merged")
        r = montecarlo(*(CAMPAIGN + ["--out", cls.full]))
        assert r.returncode == 0, r.stderr[-3000:]
        for k, d in enumerate(cls.shards, start=1):
            r = montecarlo(*(CAMPAIGN + ["--shard", "%d/3" % k, "--out", d]))
            assert r.returncode == 0, r.stderr[-3000:]
        r = montecarlo("--merge", *cls.shards, "--out", cls.merged)
        assert r.returncode == 0, r.stderr[-3000:]

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_shard_seeds_are_disjoint_and_cover_the_campaign(self):
        for first, last, n in ((1, 3, 3), (1, 200, 3), (5, 104, 7), (1, 10, 10)):
            slices = [MC.shard_seeds(first, last, (k, n)) for k in range(1, n + 1)]
            flat = sorted(s for sl in slices for s in sl)
            self.assertEqual(flat, list(range(first, last + 1)))
            self.assertEqual(len(flat), len(set(flat)))
            self.assertLessEqual(max(map(len, slices)) - min(map(len, slices)), 1)

    def test_each_shard_ran_only_its_seeds(self):
        for k, d in enumerate(self.shards, start=1):
            seeds = {(r["profile"], r["seed"]) for r in runs_of(d)}
            self.assertEqual(seeds, {("static", k), ("current", k)})
            with open(os.path.join(d, "montecarlo.json")) as fh:
                doc = json.load(fh)
            self.assertEqual(doc["shard"], {"index": k, "count": 3, "seeds": [k]})
            self.assertTrue(doc["complete"])

    def test_merged_shards_equal_the_unsharded_campaign_run_by_run(self):
        full, merged = runs_of(self.full), runs_of(self.merged)
        self.assertEqual(len(full), 6)
        self.assertEqual([(r["profile"], r["seed"]) for r in merged], [(r["profile"], r["seed"]) for r in full])
        for a, b in zip(full, merged):
            self.assertEqual(without(a, MC.TIMING_RUN_FIELDS), without(b, MC.TIMING_RUN_FIELDS),
                             "%s seed %d" % (a["profile"], a["seed"]))
        # Every run of the campaign docks within the timeout, so the docking figures of every
        # run are compared; and the merged set has exactly the campaign's seeds, each once.
        self.assertEqual([r for r in full if not r["docked"]], [])
        self.assertEqual(sorted((r["profile"], r["seed"]) for r in merged),
                         sorted((p, s) for p in ("static", "current") for s in (1, 2, 3)))
        # The outcome of each run is in what is compared (not a timing field left out).
        for key in ("docked", "docking_time_s", "seed", "profile"):
            self.assertNotIn(key, MC.TIMING_RUN_FIELDS)

    def test_merged_summary_equals_the_unsharded_one(self):
        with open(os.path.join(self.full, "montecarlo.json")) as fh:
            full = json.load(fh)
        with open(os.path.join(self.merged, "montecarlo.json")) as fh:
            merged = json.load(fh)
        machine = ("wall_time_s", "load_average_at_end", "date", "workers", "host", "shards")
        self.assertEqual(without(full, machine + ("profiles",)), without(merged, machine + ("profiles",)))
        self.assertEqual(set(full["profiles"]), {"static", "current"})
        for p in full["profiles"]:
            self.assertEqual(without(full["profiles"][p], MC.TIMING_SUMMARY_FIELDS),
                             without(merged["profiles"][p], MC.TIMING_SUMMARY_FIELDS), p)
        self.assertEqual([s["index"] for s in merged["shards"]], [1, 2, 3])
        self.assertTrue(merged["complete"])
        # The merged markdown is rendered from the merged JSON, naming its shards.
        with open(os.path.join(self.merged, "montecarlo.md")) as fh:
            md = fh.read()
        self.assertIn("3 shards merged", md)
        self.assertIn("| static | 3 |", md)

    def test_incomplete_or_mixed_shards_are_refused(self):
        r = montecarlo("--merge", self.shards[0], self.shards[2], "--out", os.path.join(self.tmp, "bad1"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("need shards 1..3 once each; missing [2]", r.stderr)
        r = montecarlo("--merge", self.shards[0], self.shards[0], self.shards[2], "--out", os.path.join(self.tmp, "bad2"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("repeated [1]", r.stderr)
        # A shard of another campaign (other timeout) cannot join.
        other = os.path.join(self.tmp, "other")
        shutil.copytree(self.shards[1], other)
        path = os.path.join(other, "montecarlo.json")
        with open(path) as fh:
            doc = json.load(fh)
        doc["timeout_s"] = 7.0
        with open(path, "w") as fh:
            json.dump(doc, fh)
        r = montecarlo("--merge", self.shards[0], other, self.shards[2], "--out", os.path.join(self.tmp, "bad3"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("differ in timeout_s", r.stderr)
        r = montecarlo("--merge", self.full, "--out", os.path.join(self.tmp, "bad4"))
        self.assertIn("is not a shard", r.stderr)

    def test_a_campaign_file_names_its_own_command_files_and_replay_flags(self):
        template = "# T\n\nRegenerate: `scripts/montecarlo` (the default campaign's).\n\nrest\n"
        doc = {"campaign_command": "scripts/montecarlo --runs 20 --mismatch 0.2 --localization camera "
                                   "--profile lateral --config NOFOV"}
        out = MC.with_regenerate_line(template, doc, os.path.join(ROOT, "results", "x"))
        line = out.split("\n")[2]
        self.assertIn("`scripts/montecarlo --runs 20 --mismatch 0.2 --localization camera --profile lateral "
                      "--config NOFOV --out results/x` (`results/x/montecarlo.json`", line)
        self.assertIn("`scripts/montecarlo --profile NAME --seed S --replay --mismatch 0.2 --localization "
                      "camera --config NOFOV`.", line)
        self.assertTrue(out.startswith("# T\n\nRegenerate: ") and out.endswith("\n\nrest\n"))
        nominal = MC.with_regenerate_line(template, {"campaign_command": "scripts/montecarlo"},
                                          os.path.join(ROOT, "results")).split("\n")[2]
        self.assertTrue(nominal.startswith("Regenerate: `scripts/montecarlo` (`results/montecarlo.json`"))
        self.assertTrue(nominal.endswith("`scripts/montecarlo --profile NAME --seed S --replay`."))
        # The campaign of setUpClass, written outside the checkout, names its directory DIR.
        with open(os.path.join(self.full, "montecarlo.md")) as fh:
            self.assertIn("--timeout 6 --settle 0.5 --profile static --profile current --out DIR`",
                          fh.read().split("\n")[2])

    def test_bad_shard_arguments_are_refused(self):
        for arg, why in (("0/3", "1 <= K <= N"), ("4/3", "1 <= K <= N"), ("2", "expected K/N")):
            r = montecarlo("--shard", arg, "--runs", "3", "--out", os.path.join(self.tmp, "x"))
            self.assertEqual(r.returncode, 2)
            self.assertIn(why, r.stderr)
        r = montecarlo("--shard", "2/5", "--runs", "3", "--out", os.path.join(self.tmp, "x"))
        self.assertIn("more shards than seeds", r.stderr)


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("auv_docking", "montecarlo_shard", MontecarloShards)
