"""The close-enough TSP solver on Mennell's public 2-D instances, against the best known tours.

Usage:
    git clone https://github.com/SURI-Shared/BnB_CETSP_CBFS /tmp/cbfs   # the instances (once)
    python benchmarks/cetsp_library.py --instances /tmp/cbfs/BnB_CETSP [--time-limit S]
        [--only bubbles1,team2_200] [--max-size 200] [--bound-size 100] [--bound-time 20] [--json out.json]

Each instance of ``benchmarks/data/cetsp_best_known.csv`` (folders 2D and RND)
found under ``--instances`` is solved as a closed tour from its depot by
``mauav.planners.cetsp_solver.solve_close_enough_tour`` (the mission planner's
search), with the solver's default time limit unless ``--time-limit`` is
given. The table gives our tour, the best known (Lei and Hao 2024), the gap
ours / best - 1, the time (compilation included: each instance is a fresh
size) and, up to ``--bound-size`` discs, the close-enough branch-and-bound's
certified lower bound and the best known's gap above it. The summary gives
the mean gap up to 200 targets and over all, the largest gap and the
largest time. Runs one instance after another (each uses every core).
"""

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.planners.bound import close_enough_bound
from mauav.planners.cetsp_solver import dominated_discs, read_instance, solve_close_enough_tour

BEST_KNOWN = Path(__file__).parent / "data" / "cetsp_best_known.csv"


def best_known() -> list[dict]:
    with open(BEST_KNOWN) as handle:
        rows = list(csv.DictReader(line for line in handle if not line.startswith("#")))
    return sorted(rows, key=lambda r: (int(r["targets"]), r["instance"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--instances", required=True, help="folder holding the instance files (searched recursively)"
    )
    ap.add_argument(
        "--time-limit", type=float, default=None, help="search seconds per instance (default: solver's)"
    )
    ap.add_argument("--only", default="", help="comma-separated instance names")
    ap.add_argument("--max-size", type=int, default=None, help="skip instances with more targets")
    ap.add_argument("--bound-size", type=int, default=100, help="lower bound up to this many discs searched")
    ap.add_argument("--bound-time", type=float, default=20.0, help="branch-and-bound seconds per instance")
    ap.add_argument("--json", default=None, help="write the rows here too")
    args = ap.parse_args()
    files = {p.stem: p for p in Path(args.instances).rglob("*.txt")}
    only = {n for n in args.only.split(",") if n}
    rows = []
    print(
        f"{'instance':22s} {'N':>5s} {'kept':>5s} {'ours':>10s} {'best':>10s} {'gap':>7s} {'time':>6s} {'bound':>10s} {'best/LB':>8s}"
    )
    for ref in best_known():
        name, n = ref["instance"], int(ref["targets"])
        if (only and name not in only) or (args.max_size and n > args.max_size) or name not in files:
            continue
        depot = (float(ref["depot_x"]), float(ref["depot_y"]))
        inst = read_instance(files[name], depot)
        t0 = time.perf_counter()
        tour = solve_close_enough_tour(inst.centres, inst.radii, inst.depot, True, args.time_limit)
        took = time.perf_counter() - t0
        best = float(ref["best_known"])
        row = {
            "instance": name,
            "targets": inst.size,
            "searched": tour.searched,
            "length": tour.length,
            "best_known": best,
            "gap": tour.length / best - 1.0,
            "time_s": took,
        }
        bound_txt = ""
        if tour.searched <= args.bound_size:
            kept = dominated_discs(inst.centres, inst.radii) < 0
            bnb = close_enough_bound(
                inst.centres[kept], inst.depot, inst.radii[kept], args.bound_time, tour.length, closed=True
            )
            row["lower_bound"] = bnb.lower_m
            row["proved_optimal"] = bnb.proved_optimal
            bound_txt = f"{bnb.lower_m:10.3f} {100 * (best / max(bnb.lower_m, 1e-12) - 1):7.2f}%"
        rows.append(row)
        print(
            f"{name:22s} {inst.size:5d} {tour.searched:5d} {tour.length:10.3f} {best:10.3f} "
            f"{100 * row['gap']:6.2f}% {took:5.1f}s {bound_txt}",
            flush=True,
        )
    if not rows:
        raise SystemExit(f"no instance of {BEST_KNOWN.name} found under {args.instances}")
    gaps = np.array([r["gap"] for r in rows])
    small = np.array([r["gap"] for r in rows if r["targets"] <= 200])
    print(
        f"\n{len(rows)} instances: mean gap {100 * gaps.mean():.2f}% (up to 200 targets: "
        f"{100 * small.mean() if len(small) else float('nan'):.2f}% over {len(small)}), "
        f"largest {100 * gaps.max():.2f}% ({rows[int(np.argmax(gaps))]['instance']}), "
        f"longest time {max(r['time_s'] for r in rows):.1f} s"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
