"""The close-enough TSP solver on Mennell's public 2-D instances, against the best known tours.

Usage:
    git clone https://github.com/SURI-Shared/BnB_CETSP_CBFS /tmp/cbfs   # the instances (once)
    python benchmarks/cetsp_library.py --instances /tmp/cbfs/BnB_CETSP [--workers N] [--time-limit S | --max-rounds R]
        [--only bubbles1,team2_200] [--max-size 200] [--bound-size 100] [--bound-time 20]
        [--out benchmarks/results/cetsp_library.json]
    python benchmarks/cetsp_library.py --table benchmarks/results/cetsp_library.json   # its Markdown table

Every instance of ``benchmarks/data/cetsp_best_known.csv`` (folders 2D and RND:
each instance with a best known value in Lei and Hao's solution files) found
under ``--instances`` is solved as a closed tour from its depot by
``mauav.planners.cetsp_solver.solve_close_enough_tour`` (the mission planner's
search) with the solver's default budget unless ``--time-limit`` is given,
one instance per core (``--workers``, default every core; each a
single-threaded process, so that an instance's time does not depend on how
many run beside it). Each tour is checked from its visits alone: its length
recomputed and every disc touched (a visit inside it, to 1e-9 of the
instance's scale), so a tour shorter than a best known value is a new best
known, and the row says so.

The table gives our tour, the best known, the gap ours / best - 1, the time
(compilation included: each instance is a fresh size) and, up to
``--bound-size`` discs, the close-enough branch-and-bound's certified lower
bound and the best known's gap above it. The summary gives the mean gap up
to 200 targets and over all, the largest gap, and the issue's targets (every
instance within 2% of the best known, the mean within 0.5%); ``--out`` writes
every row, the summary, the command and the machine to a results file
(atomically).
"""

import argparse
import csv
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path

import numpy as np

BEST_KNOWN = Path(__file__).parent / "data" / "cetsp_best_known.csv"
TOUCH_TOLERANCE = 1e-9
"""A visit counts as inside its disc within this share of the instance's span."""


def best_known() -> list[dict]:
    with open(BEST_KNOWN) as handle:
        rows = list(csv.DictReader(line for line in handle if not line.startswith("#")))
    return sorted(rows, key=lambda r: (int(r["targets"]), r["instance"]))


def checked_length(centres, radii, depot, order, visits, closed: bool = True) -> tuple[float, bool]:
    """(the tour's length from its visits, every disc touched): the check of a reported tour."""
    span = float(np.ptp(np.vstack([centres, depot[None]]), axis=0).max())
    inside = np.linalg.norm(visits - centres[order], axis=1) <= radii[order] + TOUCH_TOLERANCE * span
    every = sorted(int(i) for i in order) == list(range(len(centres)))
    path = np.vstack([depot[None], visits, depot[None] if closed else np.zeros((0, 2))])
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))), bool(inside.all() and every)


def solve_one(task: dict) -> dict:
    """Solve one instance (in a worker process) and check its tour."""
    import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
    from mauav.planners.bound import close_enough_bound
    from mauav.planners.cetsp_solver import dominated_discs, read_instance, solve_close_enough_tour

    depot = (task["depot_x"], task["depot_y"])
    inst = read_instance(task["path"], depot)
    t0 = time.perf_counter()
    tour = solve_close_enough_tour(
        inst.centres, inst.radii, inst.depot, True, task["time_limit"], max_rounds=task["max_rounds"]
    )
    took = time.perf_counter() - t0
    length, touched = checked_length(inst.centres, inst.radii, inst.depot, tour.order, tour.visits_xy)
    best = task["best_known"]
    row = {
        "instance": task["instance"],
        "targets": inst.size,
        "searched": tour.searched,
        "length": tour.length,
        "checked_length": length,
        "every_disc_touched": touched,
        "best_known": best,
        "gap": tour.length / best - 1.0,
        # shorter than the best known beyond its printed precision (half a unit of its last digit)
        "new_best_known": bool(touched and length < best - 0.5 * 10.0 ** -task["best_known_decimals"]),
        "time_s": took,
    }
    if row["new_best_known"]:
        row["visits"] = tour.to_dict()["visits"]
        row["order"] = tour.to_dict()["order"]
    if tour.searched <= task["bound_size"]:
        kept = dominated_discs(inst.centres, inst.radii) < 0
        bnb = close_enough_bound(
            inst.centres[kept], inst.depot, inst.radii[kept], task["bound_time"], tour.length, closed=True
        )
        row["lower_bound"] = bnb.lower_m
        row["proved_optimal"] = bnb.proved_optimal
        row["best_known_above_bound"] = best / max(bnb.lower_m, 1e-12) - 1.0
    return row


def _init_worker() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's


def _line(row: dict) -> str:
    bound = ""
    if "lower_bound" in row:
        bound = f"{row['lower_bound']:10.3f} {100 * (row['best_known'] / max(row['lower_bound'], 1e-12) - 1):7.2f}%"
    flag = (
        "  NEW BEST KNOWN" if row["new_best_known"] else ("" if row["every_disc_touched"] else "  NOT A TOUR")
    )
    return (
        f"{row['instance']:22s} {row['targets']:5d} {row['searched']:5d} {row['length']:10.3f} "
        f"{row['best_known']:10.3f} {100 * row['gap']:6.2f}% {row['time_s']:5.1f}s {bound}{flag}"
    )


def summarise(rows: list[dict]) -> dict:
    gaps = np.array([r["gap"] for r in rows])
    small = [r["gap"] for r in rows if r["targets"] <= 200]
    worst = rows[int(np.argmax(gaps))]
    return {
        "instances": len(rows),
        "mean_gap": float(gaps.mean()),
        "mean_gap_up_to_200": float(np.mean(small)) if small else None,
        "instances_up_to_200": len(small),
        "largest_gap": float(gaps.max()),
        "largest_gap_instance": worst["instance"],
        "over_2_percent": sorted(r["instance"] for r in rows if r["gap"] > 0.02),
        "over_5_percent": sorted(r["instance"] for r in rows if r["gap"] > 0.05),
        "longest_time_s": max(r["time_s"] for r in rows),
        "every_tour_checked": all(r["every_disc_touched"] for r in rows),
        "new_best_known": sorted(r["instance"] for r in rows if r["new_best_known"]),
    }


def markdown_table(record: dict) -> str:
    """The results file's rows as the Markdown table of docs/planner.md, and its summary line."""
    lines = [
        "| instance | targets | searched | ours | best known | gap | time [s] | lower bound | best known above it |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in record["rows"]:
        bound = above = "–"
        if "lower_bound" in r:
            bound = f"{r['lower_bound']:.3f}" + (" (proved)" if r.get("proved_optimal") else "")
            above = f"{100 * r['best_known_above_bound']:.2f}%"
        lines.append(
            f"| {r['instance']} | {r['targets']} | {r['searched']} | {r['length']:.3f} | {r['best_known']:.3f} "
            f"| {100 * r['gap']:+.2f}% | {r['time_s']:.1f} | {bound} | {above} |"
        )
    s = record["summary"]
    lines.append("")
    lines.append(
        f"{s['instances']} instances; mean gap {100 * s['mean_gap']:.2f}% over all, "
        f"{100 * s['mean_gap_up_to_200']:.2f}% over the {s['instances_up_to_200']} with up to 200 targets; "
        f"largest {100 * s['largest_gap']:.2f}% ({s['largest_gap_instance']}); {len(s['over_5_percent'])} above "
        f"5%, {len(s['over_2_percent'])} above 2%; longest time {s['longest_time_s']:.1f} s."
    )
    return "\n".join(lines)


def main() -> None:
    if sys.argv[1:2] == ["--table"]:  # print a results file's table (docs/planner.md)
        print(markdown_table(json.loads(Path(sys.argv[2]).read_text())))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--instances", required=True, help="folder holding the instance files (searched recursively)"
    )
    ap.add_argument(
        "--time-limit", type=float, default=None, help="search seconds per instance (default: solver's)"
    )
    ap.add_argument(
        "--max-rounds", type=int, default=None, help="bound each search by rounds (work), not by time"
    )
    ap.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)), help="instances at once")
    ap.add_argument("--only", default="", help="comma-separated instance names")
    ap.add_argument("--max-size", type=int, default=None, help="skip instances with more targets")
    ap.add_argument("--bound-size", type=int, default=100, help="lower bound up to this many discs searched")
    ap.add_argument("--bound-time", type=float, default=20.0, help="branch-and-bound seconds per instance")
    ap.add_argument("--out", default=None, help="write the results file here (JSON)")
    args = ap.parse_args()
    files = {p.stem: p for p in Path(args.instances).rglob("*.txt")}
    only = {n for n in args.only.split(",") if n}
    tasks = [
        {
            "instance": ref["instance"],
            "path": str(files[ref["instance"]]),
            "depot_x": float(ref["depot_x"]),
            "depot_y": float(ref["depot_y"]),
            "best_known": float(ref["best_known"]),
            "best_known_decimals": len(ref["best_known"].partition(".")[2]),
            "time_limit": args.time_limit,
            "max_rounds": args.max_rounds,
            "bound_size": args.bound_size,
            "bound_time": args.bound_time,
        }
        for ref in best_known()
        if ref["instance"] in files
        and (not only or ref["instance"] in only)
        and not (args.max_size and int(ref["targets"]) > args.max_size)
    ]
    if not tasks:
        raise SystemExit(f"no instance of {BEST_KNOWN.name} found under {args.instances}")
    from mauav.runs.jobs import SINGLE_THREAD_XLA_FLAGS

    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " " + SINGLE_THREAD_XLA_FLAGS).strip()
    print(
        f"{'instance':22s} {'N':>5s} {'kept':>5s} {'ours':>10s} {'best':>10s} {'gap':>7s} {'time':>6s} "
        f"{'bound':>10s} {'best/LB':>8s}"
    )
    rows = []
    context = multiprocessing.get_context("spawn")
    with context.Pool(max(1, args.workers), initializer=_init_worker, maxtasksperchild=1) as pool:
        for row in pool.imap_unordered(solve_one, tasks):
            rows.append(row)
            print(_line(row), flush=True)
    rows.sort(key=lambda r: (r["targets"], r["instance"]))
    summary = summarise(rows)
    print(
        f"\n{summary['instances']} instances: mean gap {100 * summary['mean_gap']:.2f}% (up to 200 targets: "
        f"{100 * (summary['mean_gap_up_to_200'] or float('nan')):.2f}% over {summary['instances_up_to_200']}), "
        f"largest {100 * summary['largest_gap']:.2f}% ({summary['largest_gap_instance']}), "
        f"longest time {summary['longest_time_s']:.1f} s; every tour checked: {summary['every_tour_checked']}"
    )
    targets = {
        "every instance within 2% of the best known": not summary["over_2_percent"],
        "mean within 0.5%": summary["mean_gap"] <= 0.005,
    }
    for name, met in targets.items():
        print(f"target: {name:44s} {'met' if met else 'MISSED'}")
    if summary["new_best_known"]:
        print("new best known tours (checked from their visits): " + ", ".join(summary["new_best_known"]))
    if args.out:
        from mauav import __version__
        from mauav.fileio import write_json_atomic
        from mauav.provenance import compute_environment

        record = {
            "mauav_version": __version__,
            "command": "python benchmarks/cetsp_library.py " + " ".join(sys.argv[1:]),
            "summary": summary,
            "targets": targets,
            "rows": rows,
            "machine": compute_environment(),
        }
        write_json_atomic(args.out, record)
        print(f"-> {args.out}")


if __name__ == "__main__":
    main()
