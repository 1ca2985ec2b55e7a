#!/usr/bin/env python3
"""Side-by-side benchmark: our C++ Ipopt NMPC (bench_nmpc) against CasADi + Ipopt on the same
solve instances. Entry point: scripts/bench (which makes sure CasADi is installed).

For each configuration (i)-(iv) and MPC model (fossen, thesis) it runs
`bench_nmpc --config NAME --model MODEL` (closed-loop episodes, every solve instance dumped to JSON
with our timing, iterations, cost and status, plus our cost at tol = 1e-8), then solves every
instance with CasADi from the same initial guess, timed at the loop's tolerance and re-solved
untimed at tol = 1e-8, and prints one table per model and, for both models, the two side by side.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import casadi_nmpc  # noqa: E402
import make_instances  # noqa: E402
import ocp_numpy  # noqa: E402
import bench_table  # noqa: E402
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import provenance  # noqa: E402
from bench_table import COST_FLOOR, fmt  # noqa: E402

CONFIG_NAMES = ["i", "ii", "iii", "iv"]
MODEL_NAMES = ["fossen", "thesis"]
QUICK_STEPS = {"i": 60, "ii": 60, "iii": 40, "iv": 20}


def find_bench_nmpc(explicit=None):
    """bench_nmpc: --bench-nmpc, $BENCH_NMPC, then the catkin workspace."""
    cands = []
    if explicit:
        cands.append(explicit)
    if os.environ.get("BENCH_NMPC"):
        cands.append(os.environ["BENCH_NMPC"])
    cands.append(os.path.join(ROOT, ".ws", "devel", "lib", "auv_docking", "bench_nmpc"))
    for c in cands:
        if os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


def tool_flags(tool):
    """Read bench_nmpc --help to learn its flag names (output file, step count)."""
    try:
        out = subprocess.run([tool, "--help"], capture_output=True, text=True, timeout=30)
        text = out.stdout + out.stderr
    except (OSError, subprocess.TimeoutExpired):
        text = ""
    flags = set(re.findall(r"--[a-z][a-z0-9_-]*", text))

    def pick(options, default):
        for o in options:
            if o in flags:
                return o
        return default

    return {
        "config": pick(["--config"], "--config"),
        "out": pick(["--out", "--output", "--json", "--dump"], "--out"),
        "steps": pick(["--steps", "--n-steps", "--num-steps", "--max-steps"], None),
        "quick": pick(["--quick"], None),
        "model": pick(["--model"], None),
        "help": text,
    }


def mpc_yaml_solver_options(path=os.path.join(ROOT, "config", "mpc.yaml")):
    """bound_push and mult_bound_push of config/mpc.yaml (bench_nmpc's loop sets them on Ipopt but
    does not dump them): the CasADi side gets the same. A tiny reader, PyYAML not needed."""
    found = {}
    try:
        with open(path) as fh:
            for line in fh:
                m = re.match(r"\s*(bound_push|mult_bound_push)\s*:\s*([-+0-9.eE]+)\s*(#.*)?$", line)
                if m:
                    found[m.group(1)] = float(m.group(2))
    except OSError:
        pass
    return found


def run_ours(tool, flags, config, out_path, steps, quick, extra, model=None):
    """One bench_nmpc run: closed-loop episodes of `config` with the MPC model `model` (None:
    config/mpc.yaml's), instances dumped to out_path."""
    cmd = [tool, flags["config"], config, flags["out"], out_path]
    if model is not None:
        cmd += [flags["model"], model]
    if steps is not None:
        cmd += [flags["steps"], str(steps)]
    elif quick and flags["quick"]:
        cmd += [flags["quick"]]
    elif quick and flags["steps"]:
        cmd += [flags["steps"], str(QUICK_STEPS[config])]
    cmd += extra
    print("[bench] " + " ".join(cmd), flush=True)
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0 or not os.path.isfile(out_path):
        sys.stderr.write(r.stdout[-3000:] + r.stderr[-3000:])
        raise RuntimeError("bench_nmpc failed for config %s (exit %d)" % (config, r.returncode))


def stats(ms, iters, statuses):
    ms = np.asarray(ms, float)
    ok = ms[np.isfinite(ms)]
    if ok.size == 0:
        nan = float("nan")
        return dict(median_ms=nan, p90_ms=nan, p99_ms=nan, max_ms=nan, iters_median=nan,
                    failures=len(statuses), solves=len(statuses))
    return dict(median_ms=float(np.median(ok)), p90_ms=float(np.percentile(ok, 90)),
                p99_ms=float(np.percentile(ok, 99)), max_ms=float(ok.max()),
                iters_median=float(np.median(iters)) if len(iters) else float("nan"),
                failures=int(sum(not casadi_nmpc.is_success(s) for s in statuses)),
                solves=len(statuses))


def rel_diff(a, b):
    return abs(a - b) / max(abs(a), abs(b), COST_FLOOR)


def tail_breakdown(insts, recs):
    """Where our slow solves come from: our CPU time per solve by our Ipopt iteration count (with
    CasADi's on the same instances), and the slowest 1 % of our solves (the p99 tail) with the
    closed-loop step each instance was dumped at."""
    by = {}
    for i, r in zip(insts, recs):
        by.setdefault(int(i["ours"]["iters"]), []).append((i["ours"]["cpu_ms"], r["cpu_ms"], r["iters"]))
    rows = []
    for it in sorted(by):
        v = by[it]
        rows.append(dict(iterations=it, solves=len(v),
                         cpu_median_ms=float(np.median([a for a, _, _ in v])),
                         cpu_max_ms=float(max(a for a, _, _ in v)),
                         casadi_cpu_median_ms=float(np.median([b for _, b, _ in v])),
                         casadi_iters_median=float(np.median([c for _, _, c in v]))))
    order = sorted(range(len(insts)), key=lambda k: -insts[k]["ours"]["cpu_ms"])
    tail = []
    for k in order[:max(1, int(np.ceil(0.01 * len(insts))))]:
        tail.append(dict(episode=insts[k].get("episode"), step=insts[k].get("step"),
                         iterations=int(insts[k]["ours"]["iters"]), cpu_ms=float(insts[k]["ours"]["cpu_ms"]),
                         casadi_iterations=int(recs[k]["iters"]), casadi_cpu_ms=float(recs[k]["cpu_ms"])))
    return {"ours_by_iterations": rows, "ours_tail": tail}


def compare(data, recs):
    """Summary of one configuration: ours vs CasADi stats, speed-up, cost differences."""
    s = data["settings"]
    insts = data["instances"]
    have_ours = all("ours" in i and i["ours"] for i in insts)
    cas = stats([r["ms"] for r in recs], [r["iters"] for r in recs], [r["status"] for r in recs])
    cas["ipopt_median_ms"] = float(np.median([r["ipopt_ms"] for r in recs]))
    cas["cpu_median_ms"] = float(np.median([r["cpu_ms"] for r in recs]))
    cas["cpu_p99_ms"] = float(np.percentile([r["cpu_ms"] for r in recs], 99))
    out = {
        "name": data.get("name"),
        "model": s.get("model"),
        "ph": int(s["ph"]), "ch": int(s["ch"]), "dt": float(s["dt"]),
        "constraints": "+".join(b["kind"].replace("approach_", "")
                                for b in ocp_numpy.step_layout(s)) or "bounds",
        "soft": bool(s["soft"]), "integrator": s["integrator"], "tol": float(s["tol"]),
        "casadi": cas,
    }
    if not have_ours:
        out.update(ours=None, speedup_median=None, cost_rel_diff_max=None,
                   cost_rel_diff_max_tight=None)
        return out
    ours = stats([i["ours"]["ms"] for i in insts], [i["ours"]["iters"] for i in insts],
                 [i["ours"]["status"] for i in insts])
    out["ours"] = ours
    out["speedup_median"] = cas["median_ms"] / ours["median_ms"] if ours["median_ms"] > 0 else None
    if all("cpu_ms" in i["ours"] for i in insts):  # optional: CPU time of our solves
        ours["cpu_median_ms"] = float(np.median([i["ours"]["cpu_ms"] for i in insts]))
        ours["cpu_p99_ms"] = float(np.percentile([i["ours"]["cpu_ms"] for i in insts], 99))
        out["speedup_median_cpu"] = cas["cpu_median_ms"] / ours["cpu_median_ms"] \
            if ours["cpu_median_ms"] > 0 else None
        out.update(tail_breakdown(insts, recs))
    # Cost differences only where both sides converged (a failure is counted, not compared).
    loop = [rel_diff(i["ours"]["cost"], r["cost"]) for i, r in zip(insts, recs)
            if casadi_nmpc.is_success(i["ours"]["status"]) and casadi_nmpc.is_success(r["status"])]
    tight = []
    for i, r in zip(insts, recs):
        ot = i.get("ours_tight")
        if ot and "tight" in r and casadi_nmpc.is_success(ot.get("status")) \
                and casadi_nmpc.is_success(r["tight"]["status"]):
            tight.append(rel_diff(ot["cost"], r["tight"]["cost"]))
    out["cost_rel_diff_max"] = max(loop) if loop else None
    out["cost_rel_diff_max_tight"] = max(tight) if tight else None
    out["cost_compared"] = len(loop)
    out["cost_compared_tight"] = len(tight)
    return out


def print_table(rows):
    for line in bench_table.table_lines(rows):
        print(line)


def print_side_by_side(rows, models):
    """Ours and CasADi per configuration, the models' columns side by side."""
    stats_cols = (("med", "median_ms", "%.2f"), ("p90", "p90_ms", "%.2f"), ("p99", "p99_ms", "%.2f"),
                  ("max", "max_ms", "%.2f"), ("it", "iters_median", "%g"), ("fail", "failures", "%d"),
                  ("cpu med", "cpu_median_ms", "%.2f"))
    by = {(r["config"], r.get("model")): r for r in rows}
    configs = []
    for r in rows:
        if r["config"] not in configs:
            configs.append(r["config"])
    head = ["cfg", "side"]
    for m in models:
        head += ["%s %s" % (m, stats_cols[0][0])] + [c[0] for c in stats_cols[1:]]
    lines = []
    for c in configs:
        for side in ("ours", "casadi", "casadi/ours"):
            line = [c, side]
            for m in models:
                r = by.get((c, m))
                for _, key, spec in stats_cols:
                    if r is None:
                        line.append("-")
                    elif side == "casadi/ours":
                        o, k = (r["ours"] or {}).get(key), r["casadi"].get(key)
                        ok = key.endswith("_ms") and bool(o) and k is not None
                        line.append(fmt(k / o if ok else None, "%.2fx"))
                    else:
                        line.append(fmt((r[side] or {}).get(key), spec))
            lines.append(line)
    widths = [max(len(h), *(len(l[k]) for l in lines)) for k, h in enumerate(head)]
    print("  ".join(h.rjust(w) for h, w in zip(head, widths)))
    for l in lines:
        print("  ".join(v.rjust(w) for v, w in zip(l, widths)))
    print("wall ms per solve (cpu med: CPU time of the solve); it = median Ipopt iterations; "
          "fail = solves not solved/acceptable; casadi/ours = ratio of the times (the speed-up)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--json", metavar="FILE", help="also write the summary as JSON (rows, notes, commit)")
    ap.add_argument("--allow-dirty", action="store_true",
                    help="with --json: run on a tree with uncommitted changes (the JSON says so)")
    ap.add_argument("--quick", action="store_true", help="fewer closed-loop steps per config")
    ap.add_argument("--steps", type=int, help="closed-loop steps per configuration")
    ap.add_argument("--configs", default=",".join(CONFIG_NAMES),
                    help="comma-separated subset of i,ii,iii,iv")
    ap.add_argument("--model", default="both", choices=MODEL_NAMES + ["both"],
                    help="MPC model of both sides: fossen, thesis or both (default: both, one "
                         "table each and the two side by side)")
    ap.add_argument("--bench-nmpc", help="path of the bench_nmpc executable")
    ap.add_argument("--instances-dir", help="keep the instance files here (default: a temp dir)")
    ap.add_argument("--from-instances", nargs="+", metavar="FILE",
                    help="skip bench_nmpc, compare these existing instance files")
    ap.add_argument("--generated", action="store_true",
                    help="no C++ tool: generate instances with bench/make_instances.py "
                         "(CasADi columns only)")
    ap.add_argument("--scenario", default="static", choices=["static", "lateral", "vertical"],
                    help="scenario for --generated")
    ap.add_argument("--check", action="store_true",
                    help="NumPy self-check of every CasADi solution (dynamics, constraints)")
    ap.add_argument("--ours-warm-start", choices=["primal", "primal_dual", "config"],
                    default="primal",
                    help="warm start of our loop: primal (default: the same primal guess as "
                         "CasADi gets), primal_dual (also the shifted multipliers, which CasADi "
                         "does not get) or config (config/mpc.yaml's choice)")
    ap.add_argument("--repeat", type=int, default=1, metavar="N",
                    help="N rounds per configuration, ours then CasADi in turn, timings pooled "
                         "(the cost check at tol 1e-8 in the first round)")
    ap.add_argument("--tool-arg", action="append", default=[],
                    help="extra argument passed to bench_nmpc (repeatable)")
    args = ap.parse_args(argv)
    commit = provenance.require_clean(ROOT, args.allow_dirty or not args.json, "bench")
    configs = [c for c in args.configs.split(",") if c]
    for c in configs:
        if c not in CONFIG_NAMES:
            ap.error("--configs: unknown configuration %r (expected i, ii, iii, iv)" % c)
    if args.repeat < 1:
        ap.error("--repeat: must be >= 1, got %d" % args.repeat)
    if args.steps is not None and args.steps < 1:
        ap.error("--steps: must be >= 1, got %d" % args.steps)
    models = MODEL_NAMES if args.model == "both" else [args.model]
    work = args.instances_dir or os.path.join("/tmp", "auv_docking_bench_%d" % os.getpid())
    os.makedirs(work, exist_ok=True)

    files = []  # (config label, instance file or a function of the round giving one)
    if args.from_instances:
        # Each file says its own model (settings.model); --model is not applied to them.
        files = [(os.path.splitext(os.path.basename(f))[0], f) for f in args.from_instances]
    elif args.generated:
        for c in configs:
            for m in models:
                steps = args.steps or (QUICK_STEPS[c] if args.quick else 4 * QUICK_STEPS[c])
                path = os.path.join(work, "gen_%s_%s.json" % (c, m))
                print("[bench] generating %d instances of config %s, model %s (%s, CasADi closed "
                      "loop)" % (steps, c, m, args.scenario), flush=True)
                data = make_instances.generate(c, steps, args.scenario, overrides=dict(model=m))
                with open(path, "w") as fh:
                    json.dump(data, fh)
                files.append((c, path))
    else:
        tool = find_bench_nmpc(args.bench_nmpc)
        if tool is None:
            sys.stderr.write("[bench] bench_nmpc not found (run scripts/setup, or pass "
                             "--bench-nmpc PATH, or use --generated for the CasADi side alone)\n")
            return 2
        flags = tool_flags(tool)
        if args.steps is not None and not flags["steps"]:
            sys.stderr.write("[bench] %s --help shows no step-count flag; cannot pass --steps\n"
                             % tool)
            return 2
        if not flags["model"]:
            sys.stderr.write("[bench] %s --help shows no --model flag (an older build?): cannot "
                             "run the %s model(s); rebuild it (scripts/setup)\n"
                             % (tool, ", ".join(models)))
            return 2
        extra = list(args.tool_arg)
        if args.ours_warm_start != "config":
            extra += ["--warm-start", args.ours_warm_start]
        for c in configs:
            for m in models:
                # Run lazily, round by round, so that our runs and CasADi's alternate in time
                # (--repeat): slow phases of a shared machine then hit both sides alike.
                def produce(r, c=c, m=m):
                    path = os.path.join(work, "ours_%s_%s_%d.json" % (c, m, r))
                    run_ours(tool, flags, c, path, args.steps, args.quick, extra, m)
                    return path
                files.append((c, produce))

    yaml_opts = {} if args.generated else mpc_yaml_solver_options()
    rows = []
    first_paths = []
    for label, source in files:
        t0 = time.time()
        merged, recs = None, []
        round_cpu = []  # per round: (ours, CasADi) median CPU ms
        for r in range(args.repeat):
            path = source(r) if callable(source) else source
            if r == 0:
                first_paths.append(path)
            data = casadi_nmpc.load_instances(path)
            n = len(data["instances"])
            model = data["settings"].get("model")
            if r == 0:
                n_smp, f_diff = casadi_nmpc.check_model_samples(data)
                if n_smp:
                    print("[bench] %s, model %s: f(x, u) of ours and CasADi at %d points: largest "
                          "difference %.1e" % (label, model, n_smp, f_diff), flush=True)
            filled = {k: v for k, v in yaml_opts.items() if k not in data["settings"]}
            if filled:
                data["settings"].update(filled)
                if r == 0:
                    print("[bench] %s: from config/mpc.yaml (not in the dump): %s"
                          % (label, ", ".join("%s=%g" % kv for kv in sorted(filled.items()))))
            # The tol = 1e-8 cost check needs one round only.
            print("[bench] CasADi on %s, model %s: %d instances (timed at tol %g%s)%s"
                  % (label, model, n, float(data["settings"]["tol"]),
                     ", re-solved at 1e-8" if r == 0 else "",
                     " round %d of %d" % (r + 1, args.repeat) if args.repeat > 1 else ""),
                  flush=True)
            round_recs = casadi_nmpc.run_file(data, tight=(r == 0), check=args.check)
            recs += round_recs
            if all("cpu_ms" in (i.get("ours") or {}) for i in data["instances"]):
                round_cpu.append((float(np.median([i["ours"]["cpu_ms"] for i in data["instances"]])),
                                  float(np.median([x["cpu_ms"] for x in round_recs]))))
            if merged is None:
                merged = data
            else:
                merged["instances"] += data["instances"]
        data = merged
        row = compare(data, recs)
        row["rounds"] = args.repeat
        row["model_f_diff_max"] = f_diff if n_smp else None
        if round_cpu:
            # A shared machine's noise only slows a side down: the fastest round of each side is
            # the estimate of its own speed least disturbed by the others.
            row["rounds_cpu_median_ms"] = {"ours": [o for o, _ in round_cpu],
                                           "casadi": [c for _, c in round_cpu]}
            best_ours = min(o for o, _ in round_cpu)
            row["speedup_best_rounds_cpu"] = min(c for _, c in round_cpu) / best_ours \
                if best_ours > 0 else None
        row["config"] = label
        row["casadi_run_s"] = time.time() - t0
        row["ours_warm_start"] = None if args.generated or args.from_instances \
            else args.ours_warm_start
        if args.check:
            bad = sum(bool(r.get("check") or r.get("tight_check")) for r in recs)
            row["self_check_failures"] = bad
            print("[bench] self-check %s (%s): %d of %d instances with problems"
                  % (label, row["model"], bad, n))
            for k, r in enumerate(recs):
                if r.get("check") or r.get("tight_check"):
                    print("   %d: %s" % (k, "; ".join(r.get("check", []) + r.get("tight_check", []))))
                    break
        rows.append(row)
    notes = []

    def note(line):
        notes.append(line)
        print(line)

    row_models = []
    for r in rows:
        if r.get("model") not in row_models:
            row_models.append(r.get("model"))
    for m in row_models:
        print()
        print("MPC model: %s" % m)
        print_table([r for r in rows if r.get("model") == m])
    if len(row_models) > 1:
        print()
        print("Both models side by side")
        print_side_by_side(rows, row_models)
    checked = [r for r in rows if r.get("model_f_diff_max") is not None]
    if checked:
        note("model check, f(x, u) of ours vs CasADi at bench_nmpc's sample points, largest "
              "|difference| / max(1, |f|): %s"
             % ", ".join("%s (%s) %.1e" % (r["config"], r.get("model"), r["model_f_diff_max"])
                         for r in checked))
    for line in bench_table.round_lines(rows):
        print(line)
    if not args.generated and not args.from_instances:
        casadi_duals = args.ours_warm_start == "primal_dual"
        note("ours: warm start %s (CasADi: %s); "
              "both sides with the dump's Ipopt options%s"
              % (args.ours_warm_start,
                 "the same primal guess and the same shifted multipliers (warm_start_init_point yes)"
                 if casadi_duals else "the same primal guess, Ipopt initialises the duals",
                 " + " + ", ".join("%s=%g" % kv for kv in
                                                       sorted(yaml_opts.items()))
                 if yaml_opts else ""))
        dumped = rows and first_paths and casadi_nmpc.load_instances(first_paths[0])["settings"]
        if dumped and "ipopt_options" in dumped:
            note("Ipopt options of both sides (from the dump): %s; bound_push family %g, "
                  "warm_start_mult_bound_push %g; held_input_copies %s"
                  % (", ".join("%s=%s" % kv for kv in sorted(dumped["ipopt_options"].items())),
                     dumped.get("bound_push", float("nan")),
                     dumped.get("mult_bound_push", float("nan")),
                     dumped.get("held_input_copies")))
            if dumped.get("linear_solver_ours", "mumps") != "mumps":
                note("KKT solver: ours %s (SparseLdl, our sparse LDL^T installed as Ipopt's MA27, "
                      "include/auv_docking/kkt/sparse_ldl.h); CasADi MUMPS with the options above"
                      % dumped["linear_solver_ours"])
            if "ipopt_clock_ours" in dumped:
                note("Ipopt timing clock: ours %s (Ipopt 3.11 times its sections always; wall = "
                      "monotonic clock, process = its getrusage calls; interposed: %s); CasADi's "
                      "Ipopt 3.14 default timing_statistics=no"
                      % (dumped["ipopt_clock_ours"], dumped.get("ipopt_clock_interposed")))
    tight_bad = ["%s (%s)" % (r["config"], r.get("model")) for r in rows
                 if r["cost_rel_diff_max_tight"] is not None and r["cost_rel_diff_max_tight"] >= 1e-6]
    if tight_bad:
        print("WARNING: cost difference at tol 1e-8 >= 1e-6 for %s: the two sides do not solve the "
              "same problem" % ", ".join(tight_bad))
    f_bad = ["%s (%s)" % (r["config"], r.get("model")) for r in rows
             if r["model_f_diff_max"] is not None
             and r["model_f_diff_max"] > casadi_nmpc.MODEL_SAMPLE_TOL]
    if f_bad:
        print("WARNING: f(x, u) of ours and CasADi differ by more than %g for %s: not the same model"
              % (casadi_nmpc.MODEL_SAMPLE_TOL, ", ".join(f_bad)))
    if args.json:
        doc = provenance.stamp({"command": " ".join(["scripts/bench"] + (argv if argv is not None else sys.argv[1:])),
                                "rows": rows, "notes": notes}, commit)
        with open(args.json, "w") as fh:
            json.dump(doc, fh, indent=1)
            fh.write("\n")
        print("[bench] wrote %s" % args.json)
        provenance.render_committed(os.path.dirname(os.path.abspath(args.json)))
    return 1 if tight_bad or f_bad else 0


if __name__ == "__main__":
    sys.exit(main())
