"""The cover planner (the first planner, kept as ``method="cover"`` and as the fallback).

1. **Candidates**: a grid of spacing r/2 over the square, every BD position,
   and for each pair of BDs closer than 2r the two points where their
   radius-0.98 r circles cross, and their midpoint (r: the antenna's coverage
   radius from the link budget, used only to place candidates).
2. **Cover**: who is readable from where is decided by the physics (C4 and C5)
   on the candidate x BD matrix; a greedy set cover, then redundant points
   removed.
3. **Tour**: an open tour from the start over the hover points (``tour.py``).
4. **Refinement**: each hover point in turn moves towards the straight line
   between its neighbours as far as every BD it is the first to read stays
   readable; points that end up reading nothing are dropped; the tour is
   re-optimised; repeated while it improves.

It minimises the number of hover points first, which is not the mission
time's objective: the close-enough planner (``planner.py``) replaced it as
the default. It needs no disc-shaped readable region, so it also serves
configurations whose readable region is not a disc.
"""

import numpy as np

from mauav.config import Config
from mauav.env import Layout
from mauav.physics.antennas import AntennaModel
from mauav.planners.readability import readable_matrix
from mauav.planners.tour import open_tour, path_length, pyvrp_iterations

MAX_PAIR_CANDIDATES = 30_000
"""At most this many circle-crossing candidates (a seeded sample beyond it): memory stays bounded in K."""


def _close_pairs(bd_xy: np.ndarray, max_dist: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs i < j of BDs closer than ``max_dist`` (and not coincident), in row blocks."""
    rows_i, rows_j = [], []
    for start in range(0, len(bd_xy), 512):
        block = bd_xy[start : start + 512]
        dist = np.linalg.norm(block[:, None] - bd_xy[None], axis=-1)
        i, j = np.nonzero((dist < max_dist) & (dist > 1e-9))
        i = i + start
        keep = j > i
        rows_i.append(i[keep])
        rows_j.append(j[keep])
    return np.concatenate(rows_i), np.concatenate(rows_j)


def candidate_points(bd_xy: np.ndarray, radius: float, side: float) -> np.ndarray:
    """Grid, BD positions and pairwise circle crossings, inside the square (bounded in number)."""
    step = max(radius / 2.0, side / 200.0)
    g = np.arange(0.0, side + 1e-9, step)
    grid = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    pts = [grid, bd_xy]
    r = 0.98 * radius
    i, j = _close_pairs(bd_xy, 2 * r)
    if len(i) > MAX_PAIR_CANDIDATES // 3:
        pick = np.random.default_rng(0).choice(len(i), MAX_PAIR_CANDIDATES // 3, replace=False)
        i, j = i[pick], j[pick]
    if len(i):
        diff = bd_xy[j] - bd_xy[i]
        dist = np.linalg.norm(diff, axis=-1)
        mid = 0.5 * (bd_xy[i] + bd_xy[j])
        half = np.sqrt(np.maximum(r * r - (dist / 2) ** 2, 0.0))[:, None]
        normal = np.stack([-diff[:, 1], diff[:, 0]], -1) / dist[:, None]
        pts += [mid + half * normal, mid - half * normal, mid]
    return np.clip(np.vstack(pts), 0.0, side)


def greedy_cover(readable: np.ndarray, points: np.ndarray, start: np.ndarray) -> list[int]:
    """Greedy set cover (most new BDs; ties: nearest to the start), then redundant points removed."""
    k = readable.shape[1]
    if not readable.any(axis=0).all():
        missing = np.flatnonzero(~readable.any(axis=0))
        raise ValueError(f"BD {int(missing[0])} cannot be read from anywhere in the square with this antenna")
    covered = np.zeros(k, bool)
    chosen: list[int] = []
    near = np.linalg.norm(points - start, axis=1)
    while not covered.all():
        gain = (readable & ~covered).sum(axis=1)
        best = np.flatnonzero(gain == gain.max())
        pick = int(best[np.argmin(near[best])])
        chosen.append(pick)
        covered |= readable[pick]
    for c in sorted(chosen, key=lambda c: readable[c].sum()):
        rest = [x for x in chosen if x != c]
        if rest and readable[rest].any(axis=0).all():
            chosen = rest
    return chosen


def _first_reads(readable_rows: np.ndarray) -> np.ndarray:
    """[H, K] bool: the BDs each hover point is the first (in tour order) to read."""
    seen = np.zeros(readable_rows.shape[1], bool)
    out = np.zeros_like(readable_rows)
    for h, row in enumerate(readable_rows):
        out[h] = row & ~seen
        seen |= row
    return out


def _refine(
    hover: np.ndarray, start: np.ndarray, bd_xy: np.ndarray, config: Config, antenna: AntennaModel, xi_db
) -> np.ndarray:
    """One pass: move each hover point towards the segment joining its neighbours (close-enough TSP)."""
    hover = hover.copy()
    fractions = np.linspace(0.0, 1.0, 41)
    # Computed once per pass: each point keeps every BD it was first to read readable, so
    # every BD stays covered whatever the other points do.
    firsts = _first_reads(readable_matrix(hover, bd_xy, config, antenna, xi_db))
    for h in range(len(hover)):
        prev = start if h == 0 else hover[h - 1]
        first = firsts[h]
        if not first.any():
            continue
        closing = config.scenario.return_to_start and h + 1 == len(hover)
        if h + 1 < len(hover) or closing:
            nxt = start if closing else hover[h + 1]
            seg = nxt - prev
            t = np.clip(np.dot(hover[h] - prev, seg) / max(np.dot(seg, seg), 1e-12), 0.0, 1.0)
            goal = prev + t * seg
        else:
            goal = prev  # the last point only has a predecessor
        trials = hover[h] + fractions[:, None] * (goal - hover[h])
        ok = readable_matrix(trials, bd_xy, config, antenna, xi_db)[:, first].all(axis=1)
        # the farthest trial before the first infeasible one (trial 0 is the current point)
        stop = len(ok) if ok.all() else int(np.argmin(ok))
        hover[h] = trials[max(stop - 1, 0)]
    return hover


def _drop_empty(
    hover: np.ndarray, bd_xy: np.ndarray, config: Config, antenna: AntennaModel, xi_db
) -> np.ndarray:
    first = _first_reads(readable_matrix(hover, bd_xy, config, antenna, xi_db))
    return hover[first.any(axis=1)]


def cover_hover_points(
    config: Config,
    layout: Layout,
    antenna: AntennaModel,
    radius: float,
    time_limit_s: float,
    solver: str,
    seed: int,
    passes: int,
    by_work: bool = False,
) -> np.ndarray:
    """Hover points [H, 2] in visiting order: cover, tour, refinement (see the module docstring).

    radius: the antenna's coverage radius [m] (places candidates only); the layout's own
    xi per BD and ``scenario.return_to_start`` (a closed tour) are honoured. With ``by_work`` PyVRP
    runs for the iterations that stand for ``time_limit_s`` (``tour.pyvrp_iterations``), not the clock.
    """
    sc = config.scenario
    bd_xy = np.asarray(layout.bd_xy_m, dtype=np.float64)
    xi_db = layout.xi_db
    closed = bool(sc.return_to_start)
    start = np.array([sc.start_x_m, sc.start_y_m], dtype=np.float64)
    points = candidate_points(bd_xy, radius, float(sc.side_m))
    readable = readable_matrix(points, bd_xy, config, antenna, xi_db)
    chosen = points[greedy_cover(readable, points, start)]

    def tour(hover, first=False):
        # refinement re-tours small sets with the fast local search; PyVRP gets the first
        # tour (and larger sets) with the full time limit
        use = solver
        if not first and use == "auto" and len(hover) <= 60:
            use = "local"
        iterations = pyvrp_iterations(time_limit_s, len(hover)) if by_work else None
        return hover[open_tour(start, hover, time_limit_s, use, seed, closed, max_iterations=iterations)]

    hover = tour(chosen, first=True)
    best_len = path_length(start, hover, np.arange(len(hover)), closed)
    for _ in range(passes):
        refined = _refine(hover, start, bd_xy, config, antenna, xi_db)
        moved = tour(_drop_empty(refined, bd_xy, config, antenna, xi_db))
        length = path_length(start, moved, np.arange(len(moved)), closed)
        if length >= best_len - 1e-3:
            break
        hover, best_len = moved, length
    return hover
