"""The close-enough travelling salesman problem (CETSP) on its own: discs of any radii, open or closed.

A tour from a depot must touch every disc (centre p_i, radius r_i): it visits
a point q_i with |q_i - p_i| <= r_i, in some order, and (closed) flies back
to the depot. :func:`solve_close_enough_tour` is the mission planner's own
search (``search.TourSearch``: exact placement of the visit points for an
order, windowed Or-opt / 2-opt, re-sequencing) on such a set of discs, after
two exact reductions (docs/planner.md "Close-enough TSP"):

- **dominated discs**: a disc that contains another disc is touched by any
  tour that touches the smaller one, so it is left out of the search and
  joins the tour at the visit point of a disc inside it (Lei and Hao 2024
  remove these too);
- **scale**: the instance is shifted and scaled so that its bounding box is
  ``_SCALE_M`` wide, the scale the placement's step sizes were tuned for,
  and lengths are scaled back (a tour's length scales exactly).

:func:`read_instance` reads the text format of Mennell's (2009) benchmark
instances, as published in the public CETSP repositories: one disc per line,
``x y z radius demand``; lines starting with ``//`` are comments, one of
which may give the depot (``//Depot is x, y, z``). The plane is used: z is
ignored, as in the published 2-D results.
"""

import dataclasses
import math
import os
import re
import time
from pathlib import Path

import numpy as np

from mauav.config import ConfigError
from mauav.fileio import read_text
from mauav.planners.placement import nearest_in_discs
from mauav.planners.search import EXACT_NODES, NEIGHBOUR_MOVES_FROM, TourSearch
from mauav.planners.stop import MaxIterations, MaxRuntime, MultipleCriteria

_SCALE_M = 200.0
"""Width [m] of the bounding box the search works in (the paper's square)."""

_POLISH_ITERS = 3000
"""Iterations of the final exact placement of the best order (warm-started)."""


class InstanceError(ConfigError):
    """A close-enough TSP instance file or array is invalid (one-line message)."""


@dataclasses.dataclass(frozen=True)
class CetspInstance:
    """Discs (centres [N, 2], radii [N]) and a depot [2] (None when the file gives none)."""

    centres: np.ndarray
    radii: np.ndarray
    depot: np.ndarray | None
    name: str = "instance"

    @property
    def size(self) -> int:
        return len(self.radii)


@dataclasses.dataclass(frozen=True)
class CloseEnoughTour:
    """A tour that touches every disc: the order, the visit point of each, and its length."""

    order: np.ndarray
    """[N] disc indices in visiting order (every disc once)."""
    visits_xy: np.ndarray
    """[N, 2] the visit point of each position, inside its disc (dominated discs share a point)."""
    length: float
    """Length of depot -> visits -> (depot, if closed), in the instance's units."""
    closed: bool
    searched: int
    """Discs left after removing the dominated ones (the search's size)."""
    solve_time_s: float

    def to_dict(self) -> dict:
        return {
            "length": self.length,
            "closed": self.closed,
            "order": [int(i) for i in self.order],
            "visits": [[float(x), float(y)] for x, y in self.visits_xy],
            "discs_searched": self.searched,
            "solve_time_s": self.solve_time_s,
        }


def default_rounds(searched: int) -> int:
    """Rounds of the iterated local search when no bound is given, for ``searched`` discs (a work bound: the
    same tour under any load).

    Below ``search.NEIGHBOUR_MOVES_FROM`` discs (each round's local search places its windows exactly):
    9,000 / N, between 20 and 150. From there (the cheap moves alone, whose round costs about
    N^1.5): 110 (300 / N)^1.5, at least 10 (110 rounds at 300 discs, 51 at 500, 18 at 1,000). Measured
    on the 2-core test machine beside one other search, a default search ends within about 50 s up to
    1,000 discs (docs/planner.md "Close-enough TSP").
    """
    searched = max(int(searched), 1)
    if searched < NEIGHBOUR_MOVES_FROM:
        return max(20, min(150, round(9000 / searched)))
    return max(10, round(110 * (300 / searched) ** 1.5))


def dominated_discs(centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """[N] for each disc the index of a non-dominated disc inside it, or -1 when it contains none.

    Disc i is inside disc j when |p_i - p_j| + r_i <= r_j; of two identical
    discs the one with the lower index counts as inside. The disc returned
    is the smallest inside (by radius, then index), which contains no other.
    """
    centres = np.asarray(centres, np.float64)
    radii = np.asarray(radii, np.float64)
    n = len(radii)
    out = np.full(n, -1)
    if n < 2:
        return out
    # a tolerance relative to the instance's own size, so that dominance means the same at any scale
    # (an absolute floor made two discs a nanometre apart one disc)
    scale = max(float(np.ptp(centres, axis=0).max()), float(radii.max()))
    tol = 1e-9 * (scale if scale > 0 else 1.0)
    idx = np.arange(n)
    for j in range(n):
        d = np.linalg.norm(centres - centres[j], axis=1)
        smaller = (radii < radii[j] - tol) | ((np.abs(radii - radii[j]) <= tol) & (idx < j))
        inside = np.flatnonzero((d + radii <= radii[j] + tol) & smaller & (idx != j))
        if inside.size:
            out[j] = int(inside[np.lexsort((inside, radii[inside]))[0]])
    return out


def _check_discs(centres, radii, depot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    centres = np.asarray(centres, np.float64)
    radii = np.asarray(radii, np.float64)
    depot = np.asarray(depot, np.float64)
    if centres.ndim != 2 or centres.shape[1] != 2 or radii.shape != (len(centres),):
        raise InstanceError(
            f"discs: centres must be [N, 2] and radii [N]; got {centres.shape} and {radii.shape}"
        )
    if depot.shape != (2,):
        raise InstanceError(f"depot must be one point (x, y); got shape {depot.shape}")
    if not (np.isfinite(centres).all() and np.isfinite(radii).all() and np.isfinite(depot).all()):
        raise InstanceError("discs: centres, radii and the depot must be finite numbers")
    if (radii < 0).any():
        i = int(np.flatnonzero(radii < 0)[0])
        raise InstanceError(f"disc {i} has radius {radii[i]:g}; radii must be >= 0")
    points = np.vstack([centres + radii[:, None], centres - radii[:, None], depot[None]])
    extent = float(np.ptp(points, axis=0).max())
    magnitude = float(np.abs(points).max())
    if 0 < extent < 1e-9 * magnitude:
        raise InstanceError(
            f"the instance spans {extent:g} at coordinates of magnitude {magnitude:g}: too small a span for "
            "float64 to resolve; shift the coordinates nearer the origin"
        )
    return centres, radii, depot


def solve_close_enough_tour(
    centres: np.ndarray,
    radii: np.ndarray,
    depot: np.ndarray,
    closed: bool = True,
    time_limit_s: float | None = None,
    seed: int = 0,
    solver: str = "auto",
    window: int = 7,
    max_rounds: int | None = None,
) -> CloseEnoughTour:
    """A short tour from ``depot`` [2] touching every disc (``centres`` [N, 2], ``radii`` [N]).

    ``closed``: back to the depot at the end; ``max_rounds``: the bound by work (rounds of the iterated
    local search; PyVRP and the branch-and-bound bounded by iterations and nodes), the same tour under any
    load; default :func:`default_rounds` unless ``time_limit_s`` is given; ``time_limit_s``: a bound by
    the clock [s] instead (with ``max_rounds`` as well, whichever ends first); ``solver``: the open-tour
    solver of the re-sequencing (``tour.open_tour``). The tour's length is recomputed in float64 from
    visit points projected into their discs.
    """
    t0 = time.perf_counter()
    centres, radii, depot = _check_discs(centres, radii, depot)
    n = len(radii)
    if time_limit_s is not None and not (math.isfinite(time_limit_s) and time_limit_s > 0):
        raise InstanceError(f"time_limit_s = {time_limit_s!r} is invalid: allowed is a number > 0")
    if max_rounds is not None and (
        isinstance(max_rounds, bool) or not isinstance(max_rounds, int) or max_rounds < 0
    ):
        raise InstanceError(f"max_rounds = {max_rounds!r} is invalid: allowed is an integer >= 0")
    if n == 0:
        return CloseEnoughTour(np.zeros(0, int), np.zeros((0, 2)), 0.0, closed, 0, time.perf_counter() - t0)
    inner = dominated_discs(centres, radii)
    kept = np.flatnonzero(inner < 0)
    if max_rounds is None and time_limit_s is None:
        max_rounds = default_rounds(len(kept))
    if max_rounds is None:
        stop = MaxRuntime(float(time_limit_s))
    else:
        stop = MaxIterations(max_rounds)
        if time_limit_s is not None:
            stop = MultipleCriteria([stop, MaxRuntime(float(time_limit_s))])
    # shift and scale to the search's frame (lengths scale exactly)
    lo = np.minimum((centres - radii[:, None]).min(axis=0), depot)
    hi = np.maximum((centres + radii[:, None]).max(axis=0), depot)
    scale = _SCALE_M / max(float((hi - lo).max()), 1e-12)
    to_frame = lambda xy: (xy - lo) * scale  # noqa: E731
    search = TourSearch(
        to_frame(centres[kept]),
        to_frame(depot),
        radii[kept] * scale,
        np.inf,
        window,
        seed=seed,
        tour_solver=solver,
        closed=closed,
    )
    search.warm_up()
    small = len(kept) <= 24  # the branch-and-bound only helps small instances
    best = search.run(
        stop, keep=1, exact_share=0.25 if small else 0.0, exact_nodes=EXACT_NODES if small else 0
    )[0]
    # the best order's placement, run longer from where the search left it
    visits = search.place(best.order, best.visits_xy_m, _POLISH_ITERS).visits_xy_m / scale + lo
    # float64 projection into each disc: the reported tour is feasible to rounding
    visits = nearest_in_discs(visits, centres[kept[best.order]], radii[kept[best.order]])
    order, points = _with_dominated(kept[best.order], visits, inner)
    path = np.vstack([depot[None], points, depot[None] if closed else np.zeros((0, 2))])
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    return CloseEnoughTour(order, points, length, closed, len(kept), time.perf_counter() - t0)


def _with_dominated(order: np.ndarray, visits: np.ndarray, inner: np.ndarray):
    """Insert each dominated disc right after the disc inside it, at the same visit point."""
    joins: dict[int, list[int]] = {}
    for j in np.flatnonzero(inner >= 0):
        joins.setdefault(int(inner[j]), []).append(int(j))
    out_order, out_points = [], []
    for i, q in zip(order, visits, strict=True):
        out_order.append(int(i))
        out_points.append(q)
        for j in joins.get(int(i), []):
            out_order.append(j)
            out_points.append(q)
    return np.asarray(out_order, int), np.asarray(out_points, np.float64).reshape(-1, 2)


_DEPOT = re.compile(r"^//\s*depot\s+is\s+(.+)$", re.IGNORECASE)


def read_instance(path: str | os.PathLike[str], depot: tuple[float, float] | None = None) -> CetspInstance:
    """Read a CETSP instance file (module docstring); ``depot`` overrides the file's own.

    Any problem is one :class:`InstanceError` line naming the file and line.
    """
    source = f"instance file {str(Path(path))!r}"
    text = read_text(path, "instance file", InstanceError)
    rows, file_depot = [], None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("//"):
            match = _DEPOT.match(line)
            if match:
                values = _numbers(match.group(1).replace(",", " "), source, number)
                if len(values) < 2:
                    raise InstanceError(f"{source}, line {number}: the depot needs x and y")
                file_depot = np.asarray(values[:2])
            continue
        values = _numbers(line, source, number)
        if len(values) < 4:
            raise InstanceError(
                f"{source}, line {number}: expected 'x y z radius [demand]', got {len(values)} numbers"
            )
        if values[3] < 0:
            raise InstanceError(f"{source}, line {number}: radius {values[3]:g} is negative")
        rows.append((values[0], values[1], values[3]))
    if not rows:
        raise InstanceError(f"{source}: has no discs (expected lines 'x y z radius demand')")
    arr = np.asarray(rows, np.float64)
    chosen = np.asarray(depot, np.float64) if depot is not None else file_depot
    return CetspInstance(arr[:, :2], arr[:, 2], chosen, Path(path).stem)


def _numbers(text: str, source: str, number: int) -> list[float]:
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise InstanceError(f"{source}, line {number}: not a list of numbers: {text[:60]!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise InstanceError(f"{source}, line {number}: numbers must be finite")
    return values
