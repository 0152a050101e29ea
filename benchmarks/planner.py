"""Planner speed and quality: the close-enough planner beside the first (cover) planner, the bound and its gap.

Usage: python benchmarks/planner.py [--layouts 10,3,1] [--sizes 20,50,200] [--bound-time 2]
                                    [--results benchmarks/results/planner.json] [--table RESULTS.json]

Every method is called through the planning registry (``mauav.planning``), under its default bound (a
bound by work: the same tables on any machine). For each K (L scaled to keep the paper's density, L = 200 sqrt(K / 20);
``mdp.max_steps`` = max(50, 3 K)) and each antenna, the mean over the first
layout seeds of: planning time (after compilation, which the first call of a
process pays once), mission time, tour, hover points of the new planner and
of the cover planner, nearest neighbour, the lower bound, the gap
(plan - bound) / bound and how often the branch-and-bound proved the
shortest close-enough tour. Every mission time comes from the environment. ``--results`` writes the
rows to a results file (with the command and the machine); ``--table`` prints a results file's rows as
the Markdown table of docs/planner.md.
"""

import argparse
import json
import math
import sys
import time

import numpy as np

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.config import preset
from mauav.env import layout_from_seed
from mauav.planners import lower_bound
from mauav.planners.tour import pyvrp_available
from mauav.planning import get_method


def plan_with(name: str, config, layout, antenna, **options):
    """A registered method's plan (flown once: its summary is the env's) and its wall time [s]."""
    method = get_method(name)
    t0 = time.perf_counter()
    plan = method.planner.plan(config, layout, antenna, method.make_options(options))
    return plan.summary, time.perf_counter() - t0


def run(k: int, antenna: str, layouts: int, bound_time: float) -> dict[str, float]:
    side = 200.0 * math.sqrt(k / 20.0)
    config = preset("paper").with_overrides(
        {"scenario.num_bds": k, "scenario.side_m": side, "mdp.max_steps": max(50, 3 * k)}
    )
    warm = layout_from_seed(10_000, config.scenario)
    plan_with("cetsp", config, warm, antenna, max_rounds=1)  # compile outside the timing
    keys = (
        "t_plan",
        "plan",
        "dist",
        "hover",
        "t_cover",
        "cover",
        "cover_dist",
        "nn",
        "bound",
        "proved",
        "all",
    )
    out: dict[str, list[float]] = {key: [] for key in keys}
    for seed in range(layouts):
        layout = layout_from_seed(seed, config.scenario)
        s, seconds = plan_with("cetsp", config, layout, antenna)
        out["t_plan"].append(seconds)
        c, seconds = plan_with("cover", config, layout, antenna)
        out["t_cover"].append(seconds)
        n, _ = plan_with("nearest", config, layout, antenna)
        bound = lower_bound(config, layout, antenna, time_limit_s=bound_time, upper_m=s.distance_m)
        out["plan"].append(s.mission_time_s)
        out["dist"].append(s.distance_m)
        out["hover"].append(s.hover_points)
        out["cover"].append(c.mission_time_s)
        out["cover_dist"].append(c.distance_m)
        out["nn"].append(n.mission_time_s)
        out["bound"].append(bound.mission_time_s)
        out["proved"].append(float(bound.proved_optimal))
        out["all"].append(float(s.all_read and c.all_read and n.all_read))
    gaps = [(p - b) / b for p, b in zip(out["plan"], out["bound"], strict=True)]
    return {key: float(np.mean(v)) for key, v in out.items()} | {"side": side, "gap": float(np.mean(gaps))}


def shorter_than(r: dict) -> dict[str, float]:
    """How much shorter the planner's mean mission is than the cover planner's and nearest neighbour's."""
    return {"shorter_than_cover": 1 - r["plan"] / r["cover"], "shorter_than_nearest": 1 - r["plan"] / r["nn"]}


def table(rows: list[dict]) -> str:
    """The Markdown table of docs/planner.md from a results file's rows."""
    lines = [
        "| K | L [m] | antenna | layouts | plan time | mission | tour | hover points | cover planner (time, "
        "mission, tour) | nearest neighbour | bound | gap | tour proved shortest |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['k']} | {r['side']:.0f} | {r['antenna'].upper()} | {r['layouts']} | {r['t_plan']:.2f} s | "
            f"{r['plan']:.2f} s | {r['dist']:.1f} m | {r['hover']:.1f} | {r['t_cover']:.2f} s, {r['cover']:.2f} s, "
            f"{r['cover_dist']:.1f} m | {r['nn']:.2f} s | {r['bound']:.2f} s | {r['gap']:.1%} | {r['proved']:.0%} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", default="10,3,1", help="layouts per size, in the order of --sizes")
    parser.add_argument("--sizes", default="20,50,200")
    parser.add_argument("--bound-time", type=float, default=2.0)
    parser.add_argument("--results", help="write the rows to this results file (JSON)")
    parser.add_argument(
        "--table", metavar="RESULTS", help="print this results file's rows as Markdown, and stop"
    )
    args = parser.parse_args()
    if args.table:
        print(table(json.loads(open(args.table).read())["rows"]))
        return
    sizes = [int(x) for x in args.sizes.split(",")]
    counts = [int(x) for x in args.layouts.split(",")]
    counts += [counts[-1]] * (len(sizes) - len(counts))
    print(f"PyVRP installed: {pyvrp_available()}; means over the first layout seeds")
    head = (
        f"{'K':>4} {'L':>5} {'ant':>4} {'n':>3} | {'time':>6} {'mission':>8} {'tour':>7} {'hover':>5} | "
        f"{'cover t':>7} {'mission':>8} {'tour':>7} | {'NN':>7} | {'bound':>7} {'gap':>6} {'proved':>6} {'all':>4}"
    )
    print(head)
    rows = []
    for k, count in zip(sizes, counts, strict=True):
        for antenna in ("ma", "fpa"):
            r = run(k, antenna, count, args.bound_time)
            rows.append({"k": k, "antenna": antenna, "layouts": count, **r, **shorter_than(r)})
            print(
                f"{k:4d} {r['side']:5.0f} {antenna:>4} {count:3d} | {r['t_plan']:5.2f}s {r['plan']:7.2f}s "
                f"{r['dist']:6.1f}m {r['hover']:5.1f} | {r['t_cover']:6.2f}s {r['cover']:7.2f}s "
                f"{r['cover_dist']:6.1f}m | {r['nn']:6.2f}s | {r['bound']:6.2f}s {r['gap']:6.1%} "
                f"{r['proved']:6.0%} {r['all']:4.0%}",
                flush=True,
            )
    if args.results:
        from mauav.provenance import write_results_file

        write_results_file(args.results, "python benchmarks/planner.py " + " ".join(sys.argv[1:]), rows=rows)
        print(f"-> {args.results}")


if __name__ == "__main__":
    main()
