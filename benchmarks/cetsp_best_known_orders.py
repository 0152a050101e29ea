"""The best known tours' own visiting orders, placed exactly: how tight each printed best known value is.

Usage:
    git clone https://github.com/leizy1008/MA-CETSP /tmp/macetsp        # the solution files (once)
    git clone https://github.com/SURI-Shared/BnB_CETSP_CBFS /tmp/cbfs    # the instances (once)
    python benchmarks/cetsp_best_known_orders.py --solutions /tmp/macetsp/solutions/benchmark \\
        --instances /tmp/cbfs/BnB_CETSP [--only bubbles9] [--out benchmarks/results/cetsp_best_known_orders.json]

Lei and Hao's solution file of an instance gives its tour as visit points
(one per searched disc, after their own reductions, in visiting order).
For every instance of ``benchmarks/data/cetsp_best_known.csv`` this reads
that tour, checks it against the instance (each disc within 1e-3 of the
path: the file prints about six digits), takes the order in which the path
first touches each disc (every disc of the file, by segment and position
along it) and places that order exactly with the search's own placement
(``TourSearch.place``, warm-started from the file's points, 2 x 3,000
iterations, in a frame shifted so that every disc lies in the positive
quadrant, as the placement's square requires; then each visit projected
into its disc in float64). The row
gives the printed value, the file's path length recomputed, and the exact
placement's length: where the placement is shorter, the printed best known
is not the shortest tour of its own order, and a gap to it reads that much
looser. ``--out`` writes every row and the command (atomically).
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from cetsp_library import best_known, checked_length

TOUCH = 1e-3
"""A disc counts as touched by the file's path within this distance (its points are printed to ~6 digits)."""


def their_tour(path: Path) -> np.ndarray:
    """[M + 1, 2] the file's points: the depot, then each visit in order."""
    lines = [line.split() for line in path.read_text().splitlines()[2:] if line.strip()]
    return np.asarray([[float(v[1]), float(v[2])] for v in lines], np.float64)


def placed_order(inst, points: np.ndarray) -> dict:
    """The file's tour as an order of every disc, and that order placed exactly."""
    import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
    from mauav.planners.placement import nearest_in_discs, segment_projections
    from mauav.planners.search import TourSearch

    path = np.vstack([points, points[:1]])
    polyline = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    t, closest, dist = segment_projections(path[0], path[1:], inst.centres)
    touching = dist <= inst.radii[:, None] + TOUCH
    if not touching.any(axis=1).all():
        return {"their_length": polyline, "their_tour_touches_every_disc": False}
    segment = touching.argmax(axis=1)
    rows = np.arange(inst.size)
    order = np.lexsort((t[rows, segment], segment))
    # the placement keeps points in the square [0, side]^2: shift the instance into the positive quadrant
    low = np.minimum((inst.centres - inst.radii[:, None]).min(axis=0), inst.depot)
    search = TourSearch(inst.centres - low, inst.depot - low, inst.radii, np.inf, closed=True)
    tour = search.place(order, closest[order, segment[order]] - low, 3000)
    tour = search.place(order, tour.visits_xy_m, 3000)
    visits = nearest_in_discs(tour.visits_xy_m + low, inst.centres[order], inst.radii[order])
    length, touched = checked_length(inst.centres, inst.radii, inst.depot, order, visits)
    return {
        "their_length": polyline,
        "their_tour_touches_every_disc": True,
        "their_order_placed": length,
        "placed_tour_checked": touched,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solutions", required=True, help="MA-CETSP's folder solutions/benchmark")
    ap.add_argument("--instances", required=True, help="the folder BnB_CETSP of the instances")
    ap.add_argument("--only", default="", help="comma-separated instance names")
    ap.add_argument("--out", default=None, help="write the results file here (JSON)")
    args = ap.parse_args()
    from mauav.planners.cetsp_solver import read_instance

    only = {n for n in args.only.split(",") if n}
    files = {p.stem: p for p in Path(args.instances).rglob("*.txt")}
    rows = []
    print(
        f"{'instance':22s} {'N':>5s} {'printed':>10s} {'file':>10s} {'placed':>10s} {'placed/printed':>14s}"
    )
    for ref in best_known():
        name = ref["instance"]
        solution = Path(args.solutions) / f"{name}.txt"
        if name not in files or not solution.exists() or (only and name not in only):
            continue
        inst = read_instance(files[name], (float(ref["depot_x"]), float(ref["depot_y"])))
        row = {"instance": name, "targets": inst.size, "best_known": float(ref["best_known"])}
        row.update(placed_order(inst, their_tour(solution)))
        if "their_order_placed" in row:
            row["placed_over_printed"] = row["their_order_placed"] / row["best_known"] - 1.0
        rows.append(row)
        placed = row.get("their_order_placed", float("nan"))
        print(
            f"{name:22s} {inst.size:5d} {row['best_known']:10.3f} {row['their_length']:10.3f} {placed:10.3f} "
            f"{100 * (placed / row['best_known'] - 1):+13.2f}%",
            flush=True,
        )
    if args.out:
        from mauav.provenance import write_results_file

        ratios = [r["placed_over_printed"] for r in rows if "placed_over_printed" in r]
        summary = {
            "instances": len(rows),
            "placed": len(ratios),
            "every_placed_tour_checked": all(r.get("placed_tour_checked", False) for r in rows),
            "lowest_placed_over_printed": min(ratios, default=None),
            "highest_placed_over_printed": max(ratios, default=None),
        }
        command = "python benchmarks/cetsp_best_known_orders.py " + " ".join(sys.argv[1:])
        write_results_file(args.out, command, summary=summary, rows=rows)
        print(f"-> {args.out}")


if __name__ == "__main__":
    main()
