"""Text tables of benchmark summaries (the rows run_bench.py writes with --json), stdlib only:
printed by bench/run_bench.py and rendered into results/bench.md by scripts/render_results."""
import math

# Relative cost differences use max(|J_ours|, |J_casadi|, COST_FLOOR) as denominator: near the
# docked pose J -> 0 and a pure ratio would measure the barrier's O(n mu) residue, not the problem.
COST_FLOOR = 1.0


def fmt(v, spec="%.2f"):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return spec % v


def table_lines(rows):
    """The summary table; a model column when the rows name their MPC model."""
    with_model = any("model" in r for r in rows)
    head = ("cfg",) + (("model",) if with_model else ()) + ("ph/ch/dt", "constraints", "n",
            "ours med", "p90", "p99", "max", "it", "fail",
            "casadi med", "p90", "p99", "max", "it", "fail",
            "speedup", "dJ loop", "dJ 1e-8",
            "ours cpu med", "p99", "casadi cpu med", "p99", "cpu speedup")
    lines = []
    for r in rows:
        o = r["ours"] or {}
        c = r["casadi"]
        lines.append((r["config"],) + ((str(r.get("model")),) if with_model else ()) +
                     ("%d/%d/%g" % (r["ph"], r["ch"], r["dt"]), r["constraints"],
                      str(c["solves"]),
                      fmt(o.get("median_ms")), fmt(o.get("p90_ms")), fmt(o.get("p99_ms")),
                      fmt(o.get("max_ms")), fmt(o.get("iters_median"), "%g"),
                      fmt(o.get("failures"), "%d"),
                      fmt(c["median_ms"]), fmt(c["p90_ms"]), fmt(c["p99_ms"]), fmt(c["max_ms"]),
                      fmt(c["iters_median"], "%g"), fmt(c["failures"], "%d"),
                      fmt(r["speedup_median"], "%.2fx"), fmt(r["cost_rel_diff_max"], "%.1e"),
                      fmt(r["cost_rel_diff_max_tight"], "%.1e"),
                      fmt(o.get("cpu_median_ms")), fmt(o.get("cpu_p99_ms")),
                      fmt(c.get("cpu_median_ms")), fmt(c.get("cpu_p99_ms")),
                      fmt(r.get("speedup_median_cpu"), "%.2fx")))
    widths = [max(len(h), *(len(l[k]) for l in lines)) for k, h in enumerate(head)]
    out = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
    out += ["  ".join(v.rjust(w) for v, w in zip(l, widths)) for l in lines]
    out.append("times in ms (wall clock around the solver call; cpu = process/thread CPU time of the "
               "solve, robust to machine load); it = median Ipopt iterations; "
               "dJ = max |J_ours - J_casadi| / max(|J|, %g) at the loop tol and at tol 1e-8" % COST_FLOOR)
    return out


def round_lines(rows):
    out = []
    for r in rows:
        rc = r.get("rounds_cpu_median_ms")
        if rc and len(rc["ours"]) > 1:
            out.append("%s%s: CPU median per round, ours / CasADi [ms]: %s; fastest round of each side: "
                       "%.2f / %.2f ms = %.2fx"
                       % (r["config"], " (%s)" % r["model"] if "model" in r else "", ", ".join("%.2f / %.2f" % oc for oc in zip(rc["ours"], rc["casadi"])),
                          min(rc["ours"]), min(rc["casadi"]), r["speedup_best_rounds_cpu"]))
    return out
