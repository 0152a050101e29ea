"""Tours from a start point over a set of points: PyVRP, or a built-in 2-opt/Or-opt.

An open tour starts at ``start`` and ends at its last point; a closed one
flies back to ``start``. PyVRP (MIT licence, an iterated local search of the
state of the art for vehicle routing) solves it as a one-vehicle VRP (for an
open tour, its edges back to the depot cost nothing). Without PyVRP (a core dependency; the fallback serves installs without it), nearest neighbour
followed by 2-opt and Or-opt moves to a local optimum is used.
"""

import importlib.util
import itertools

import numpy as np

_SCALE = 1000.0  # PyVRP needs integer distances: millimetres


def pyvrp_available() -> bool:
    return importlib.util.find_spec("pyvrp") is not None


def path_length(start: np.ndarray, points: np.ndarray, order: np.ndarray, closed: bool = False) -> float:
    """Length [m] of the path start -> points[order[0]] -> ... -> points[order[-1]] (-> start if closed)."""
    if len(order) == 0:
        return 0.0
    seq = np.vstack([start[None], points[order], start[None] if closed else np.zeros((0, 2))])
    return float(np.sum(np.linalg.norm(np.diff(seq, axis=0), axis=1)))


def _distance_matrix(start: np.ndarray, points: np.ndarray, gaps: np.ndarray | None = None) -> np.ndarray:
    """[1 + P, 1 + P] distances between the start and the points (less ``gaps`` [P] at each point, >= 0)."""
    all_pts = np.vstack([start[None], points])
    dist = np.linalg.norm(all_pts[:, None] - all_pts[None], axis=-1)
    if gaps is not None:
        g = np.concatenate([[0.0], np.asarray(gaps, np.float64)])
        dist = np.maximum(dist - g[:, None] - g[None], 0.0)
        np.fill_diagonal(dist, 0.0)
    return dist


PYVRP_ITERATIONS_PER_S = 2000
"""PyVRP iterations that stand for one second of its search when a work bound replaces a time limit, up to
``PYVRP_RATE_POINTS`` points (measured on 2 cores: 1,000 iterations take 0.08 s at 20 points, 0.26 s at
50, 0.4 s at 200)."""

PYVRP_RATE_POINTS = 200
"""Beyond this many points an iteration costs more in proportion to the points (1,000 iterations took
2.7 s at 1,000 points), so a second stands for ``PYVRP_ITERATIONS_PER_S * PYVRP_RATE_POINTS / points``
iterations."""


def pyvrp_iterations(time_limit_s: float, points: int = 0) -> int:
    """The PyVRP iterations a work-bounded search gives a tour over ``points`` points that a time-bounded one
    gives ``time_limit_s``."""
    rate = PYVRP_ITERATIONS_PER_S * min(1.0, PYVRP_RATE_POINTS / max(int(points), 1))
    return max(50, round(rate * time_limit_s))


def _pyvrp_order(
    start: np.ndarray,
    points: np.ndarray,
    time_limit_s: float,
    seed: int,
    closed: bool,
    gaps=None,
    max_iterations: int | None = None,
) -> np.ndarray:
    from pyvrp import Client, Depot, Location, ProblemData, VehicleType, solve
    from pyvrp.stop import MaxIterations, MaxRuntime

    dist = np.rint(_distance_matrix(start, points, gaps) * _SCALE).astype(np.int64)
    if not closed:
        dist[:, 0] = 0  # an open tour's way back to the depot is free
    pts = np.vstack([start[None], points])
    data = ProblemData(
        locations=[Location(x=float(x), y=float(y)) for x, y in pts],
        clients=[Client(location=i) for i in range(1, len(pts))],
        depots=[Depot(location=0)],
        vehicle_types=[VehicleType(num_available=1)],
        distance_matrices=[dist],
        duration_matrices=[np.zeros_like(dist)],
    )
    stop = MaxRuntime(time_limit_s) if max_iterations is None else MaxIterations(max_iterations)
    result = solve(data, stop=stop, seed=seed, display=False, collect_stats=False)
    route = result.best.routes()[0]
    return np.asarray([act.idx for act in route if act.is_client()], dtype=int)


def _nearest_neighbour(dist: np.ndarray) -> list[int]:
    n = dist.shape[0] - 1
    left = set(range(1, n + 1))
    order, cur = [], 0
    while left:
        nxt = min(left, key=lambda j: dist[cur, j])
        order.append(nxt)
        left.remove(nxt)
        cur = nxt
    return order


def _cost(dist: np.ndarray, route: list[int], closed: bool = False) -> float:
    seq = [0, *route, 0] if closed else [0, *route]
    return float(sum(dist[a, b] for a, b in itertools.pairwise(seq)))


def _two_opt_or_opt(dist: np.ndarray, route: list[int], closed: bool = False) -> list[int]:
    """Local search to a 2-opt and Or-opt (segments of 1-3) local optimum of the path."""
    best = _cost(dist, route, closed)
    improved = True
    while improved:
        improved = False
        n = len(route)
        for i in range(n - 1):
            for j in range(i + 1, n):
                cand = route[:i] + route[i : j + 1][::-1] + route[j + 1 :]
                c = _cost(dist, cand, closed)
                if c < best - 1e-9:
                    route, best, improved = cand, c, True
        for seg in (1, 2, 3):
            for i in range(len(route) - seg + 1):
                piece, rest = route[i : i + seg], route[:i] + route[i + seg :]
                for k in range(len(rest) + 1):
                    for p in (piece, piece[::-1]):
                        cand = rest[:k] + p + rest[k:]
                        c = _cost(dist, cand, closed)
                        if c < best - 1e-9:
                            route, best, improved = cand, c, True
                            break
                    else:
                        continue
                    break
    return route


def local_search_order(start: np.ndarray, points: np.ndarray, closed: bool = False, gaps=None) -> np.ndarray:
    """Built-in tour: nearest neighbour, then 2-opt and Or-opt."""
    dist = _distance_matrix(start, points, gaps)
    route = _two_opt_or_opt(dist, _nearest_neighbour(dist), closed)
    return np.asarray(route, dtype=int) - 1


def open_tour(
    start: np.ndarray,
    points: np.ndarray,
    time_limit_s: float = 1.0,
    solver: str = "auto",
    seed: int = 0,
    closed: bool = False,
    gaps: np.ndarray | None = None,
    max_iterations: int | None = None,
) -> np.ndarray:
    """Visiting order (indices into ``points``) of a short tour from ``start`` (back to it if ``closed``).

    PyVRP searches for ``time_limit_s`` [s], or for ``max_iterations`` of its
    iterations when given (a bound by work: the same tour under any load).
    ``solver``: ``"pyvrp"``, ``"local"`` (built-in) or ``"auto"`` (PyVRP when
    installed). The better of PyVRP's tour and the local search's is kept.
    ``gaps`` [P]: each point is a disc of that radius, and the distance
    between two is the gap between their discs (a close-enough estimate).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    start = np.asarray(start, dtype=float)
    if len(points) <= 1:
        return np.arange(len(points))
    if solver not in ("auto", "pyvrp", "local"):
        raise ValueError(f"solver = {solver!r} is invalid: allowed is 'auto', 'pyvrp' or 'local'")
    if solver == "pyvrp" and not pyvrp_available():
        raise ValueError("solver 'pyvrp' requested but PyVRP is not installed (pip install pyvrp)")
    # the pure-Python local search is O(n^3) per pass: with PyVRP at hand, only for small sets
    use_local = solver == "local" or not pyvrp_available() or (solver == "auto" and len(points) <= 60)
    local = local_search_order(start, points, closed, gaps) if use_local else None
    if solver == "local" or not pyvrp_available():
        return local
    vrp = _pyvrp_order(start, points, time_limit_s, seed, closed, gaps, max_iterations)
    if local is not None:
        dist = _distance_matrix(start, points, gaps)
        if _cost(dist, list(local + 1), closed) < _cost(dist, list(vrp + 1), closed):
            return local
    return vrp
