"""A provable lower bound on the mission time of a layout (derivation in docs/planner.md).

mission time = T_fly + T_MA + T_BC >= LB_fly + LB_MA + LB_BC. The flight
term is the larger of a branch-and-bound on the close-enough tour and the
closed-form bounds below:

- **close-enough branch-and-bound** (:func:`close_enough_bound`): any
  mission reads BD k at some point within r_max of it, so the distance flown
  is at least the shortest open path from the start through all K discs of
  radius r_max, in the best order. A node is an order of a subset of the
  BDs; its bound is the dual certificate of its exact placement
  (``placement.dual_lower_bound``: valid whatever the solver's accuracy), a valid
  bound for every complete order that contains it (dropping visits only
  shortens a path). A node is branched on the disc farthest from its path,
  inserted at every position (the children partition the orders). Best
  first; when time is up, the least bound over the frontier is a lower bound
  on every order. A node whose path touches every disc is a complete
  solution and is not branched;

- **reading**: every BD is read once at a rate of at most R_max, the rate
  straight below the UAV (the largest over all horizontal distances, as the
  path loss grows with distance under the default LoS model; the bound takes
  the largest rate over a fine grid of distances to stay valid otherwise):
  LB_BC = sum_k S_k / R_max;
- **flying**: BD k can only be read from within r_max of it (r_max: the
  largest horizontal distance at which C4 and C5 hold anywhere). Let q_k be
  the point from which the UAV first reads BD k, visited in some order. The
  path passes through the q_k in that order, and |q_i - q_j| >= |p_i - p_j| -
  2 r_max, |q_k - s| >= |p_k - s| - r_max. So the flown distance is at least
  the weight of a Hamiltonian path on the complete graph over {s} and the BDs
  with weights max(0, |p_i - p_j| - 2 r_max) (and max(0, |p_k - s| - r_max)
  from the start), which is at least that graph's minimum spanning tree:
  LB_fly = MST / v_u. Two more valid bounds, often stronger for the MA's
  large radius: the farthest BD must be approached to within r_max
  (|p_k - s| - r_max), and for any two BDs the path reaches one disk and then
  the other (min(|p_i - s|, |p_j - s|) + |p_i - p_j| - 3 r_max); the bound is
  the largest of the three;
- **turning**: LB_MA = 0 (the MA's first pointing at each hover point is
  free, and BDs may share a direction).
"""

import dataclasses
import heapq
import time

import numpy as np

from mauav.config import Config
from mauav.env import Layout
from mauav.physics.antennas import DEFAULT_ANTENNA, AntennaModel, get_antenna
from mauav.physics.link import coverage_radius_m, link_on_grid, xi_groups
from mauav.planners.placement import dual_lower_bound, path_lengths, place_batches, segment_distances


@dataclasses.dataclass(frozen=True)
class LowerBound:
    """Parts of the lower bound [s] and the flight-distance bound [m]."""

    fly_time_s: float
    read_time_s: float
    ma_time_s: float
    distance_m: float
    read_radius_m: float
    max_rate_bps: float
    branch_and_bound_m: float = 0.0
    """The close-enough branch-and-bound's flight-distance bound [m] (0 when not run)."""
    nodes: int = 0
    """Branch-and-bound nodes evaluated."""
    proved_optimal: bool = False
    """True when the branch-and-bound closed every node: its bound is the shortest close-enough tour."""

    @property
    def mission_time_s(self) -> float:
        return self.fly_time_s + self.read_time_s + self.ma_time_s

    def gap(self, mission_time_s: float) -> float:
        """(plan - bound) / bound."""
        return (mission_time_s - self.mission_time_s) / self.mission_time_s


def _mst_weight(weights: np.ndarray) -> float:
    """Prim's algorithm on a dense symmetric weight matrix."""
    n = weights.shape[0]
    in_tree = np.zeros(n, bool)
    in_tree[0] = True
    best = weights[0].copy()
    total = 0.0
    for _ in range(n - 1):
        cand = np.where(in_tree, np.inf, best)
        j = int(np.argmin(cand))
        total += float(cand[j])
        in_tree[j] = True
        best = np.minimum(best, weights[j])
    return total


def _max_rate_and_radius(
    config: Config, antenna: AntennaModel, xi_db: float | None = None
) -> tuple[float, float]:
    """(the largest rate [bit/s] at any distance, the largest readable distance r_max [m]) of one xi."""
    d = np.linspace(0.0, 2.0 * float(config.scenario.side_m) + 100.0, 20001, dtype=np.float32)
    c4, c5, rates = link_on_grid(d, float(antenna.gain_dbi(config)), config, xi_db)
    ok = (c4 >= 0) & (c5 >= 0)  # C4 and C5
    radius, _, _ = coverage_radius_m(config, antenna, xi_db)
    if radius is None or not ok.any():
        raise ValueError(f"the {antenna.label} can read no BD at all under this configuration")
    grid_step = float(d[1] - d[0])
    # the largest readable distance (the grid point after it, to be safe)
    r_max = max(radius, float(d[np.flatnonzero(ok)[-1]]) + grid_step)
    return float(rates[ok].max()) * (1 + 1e-6), r_max


def _per_bd_rate_and_radius(
    config: Config, antenna: AntennaModel, layout: Layout
) -> tuple[np.ndarray, np.ndarray]:
    """[K] largest rate and [K] r_max of each BD (its own xi, docs/physics.md reading 16)."""
    k = config.scenario.num_bds
    rates, radii = np.zeros(k), np.zeros(k)
    for xi, group in xi_groups(layout.xi_db, k):
        rates[group], radii[group] = _max_rate_and_radius(config, antenna, xi)
    return rates, radii


@dataclasses.dataclass(frozen=True)
class BranchAndBound:
    """Outcome of :func:`close_enough_bound`."""

    lower_m: float
    """Lower bound [m] on the shortest open close-enough path."""
    nodes: int
    proved_optimal: bool
    best_sequence: tuple[int, ...] | None
    """The shortest complete solution found: an order of a subset of BDs whose path touches every disc."""
    best_visits_xy_m: np.ndarray | None  # [len(best_sequence), 2]
    best_length_m: float


def close_enough_bound(
    bd_xy: np.ndarray,
    start: np.ndarray,
    radius: float | np.ndarray,
    time_limit_s: float,
    upper_m: float = np.inf,
    closed: bool = False,
    max_nodes: int | None = None,
) -> BranchAndBound:
    """Best-first branch-and-bound on the shortest close-enough path (lower bound and incumbent).

    Discs of ``radius`` [m] (one, or one per disc [K]) around ``bd_xy`` [K, 2],
    from ``start`` (and back to it if ``closed``: every node's path then ends
    pinned at the start); best-first branch-and-bound for ``time_limit_s`` [s]
    (see the module docstring). ``upper_m`` (any feasible path length) only
    prunes. The square is left out: a relaxation. ``max_nodes`` also ends
    it after about that many nodes (a bound by work; ``time_limit_s`` may
    then be ``inf``).
    """
    bd = np.asarray(bd_xy, np.float64).reshape(-1, 2)
    k = len(bd)
    radii = np.broadcast_to(np.asarray(radius, np.float64), (k,))
    start = np.asarray(start, np.float64)
    if k == 0:
        return BranchAndBound(0.0, 0, True, (), np.zeros((0, 2)), 0.0)
    deadline = time.perf_counter() + time_limit_s
    reach = np.linalg.norm(bd - start, axis=1) - radii
    first = int(np.argmax(reach))
    # the farthest disc must be reached (and, closed, left again back to the start)
    root_bound = max(float(reach[first]), 0.0) * (2.0 if closed else 1.0)
    # frontier entries: (bound, tie, sequence, visit points)
    frontier: list[tuple[float, int, tuple[int, ...], np.ndarray]] = []
    heapq.heappush(frontier, (root_bound, 0, (first,), bd[first][None]))
    complete_bound = np.inf
    upper = float(upper_m)
    best: tuple[float, tuple[int, ...] | None, np.ndarray | None] = (np.inf, None, None)
    tie, nodes = 1, 1
    home = start[None] if closed else np.zeros((0, 2))
    while frontier and time.perf_counter() < deadline and (max_nodes is None or nodes < max_nodes):
        if frontier[0][0] >= min(upper, complete_bound) - 1e-9:
            break
        popped = [heapq.heappop(frontier) for _ in range(min(32, len(frontier)))]
        children: list[tuple[int, ...]] = []
        warm: list[np.ndarray] = []
        for bound, _, seq, q in popped:
            beyond = segment_distances(start, np.vstack([q, home]), bd) - radii
            beyond[list(seq)] = -np.inf
            far = int(np.argmax(beyond))
            if beyond[far] <= 0.0:  # the path touches every disc: a complete solution
                complete_bound = min(complete_bound, bound)
                length = float(path_lengths(start, np.vstack([q, home])[None])[0])
                upper = min(upper, length)
                if length < best[0]:
                    best = (length, seq, q)
                continue
            for pos in range(len(seq) + 1):
                children.append((*seq[:pos], far, *seq[pos:]))
                warm.append(np.vstack([q[:pos], bd[far][None], q[pos:]]))
        if not children:
            continue
        n = len(children)
        lengths = np.array([len(c) + closed for c in children])
        m = k + closed
        centres = np.zeros((n, m, 2))
        child_radii = np.zeros((n, m))
        q0 = np.zeros((n, m, 2))
        for i, (c, w) in enumerate(zip(children, warm, strict=True)):
            centres[i, : len(c)] = bd[list(c)]
            child_radii[i, : len(c)] = radii[list(c)]
            q0[i, : len(c)] = w
            if closed:  # pinned at the start: radius 0
                centres[i, len(c)] = q0[i, len(c)] = start
        q, y = place_batches(
            centres, np.repeat(start[None], n, 0), child_radii, np.inf, lengths, q0, iters=200
        )
        bounds = dual_lower_bound(start, centres, child_radii, y, lengths)
        nodes += n
        for i, c in enumerate(children):
            b = max(float(bounds[i]), 0.0)
            if b < upper:
                heapq.heappush(frontier, (b, tie, c, q[i, : len(c)]))
                tie += 1
    best_open = frontier[0][0] if frontier else np.inf
    # float32 visit points may sit ~1e-5 m outside their discs: a relative 1e-6 covers that
    lb = min(best_open, complete_bound, upper) * (1.0 - 1e-6)
    optimal = not frontier or best_open >= min(upper, complete_bound) - 1e-9
    return BranchAndBound(float(max(lb, 0.0)), nodes, optimal, best[1], best[2], best[0])


def lower_bound(
    config: Config,
    layout: Layout,
    antenna: str | AntennaModel = DEFAULT_ANTENNA,
    time_limit_s: float = 2.0,
    upper_m: float = np.inf,
    max_nodes: int | None = None,
) -> LowerBound:
    """The lower bound on the mission time of ``layout`` with ``antenna``.

    time_limit_s: branch-and-bound time [s] (0: closed-form bounds only);
    upper_m: the length [m] of any complete mission's path, to prune (optional);
    max_nodes: the branch-and-bound's nodes at most (a bound by work: with ``time_limit_s`` = inf the
    same bound under any load).
    """
    sc = config.scenario
    antenna = get_antenna(antenna)
    rates, radii = _per_bd_rate_and_radius(config, antenna, layout)
    closed = bool(sc.return_to_start)
    bd = np.asarray(layout.bd_xy_m, dtype=np.float64)
    start = np.array([sc.start_x_m, sc.start_y_m])
    pts = np.vstack([start[None], bd])
    dist = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    reduced = np.maximum(dist[1:, 1:] - radii[:, None] - radii[None], 0.0)
    to_start = dist[0, 1:]
    reach = np.maximum(to_start - radii, 0.0)
    weights = np.zeros((len(bd) + 1, len(bd) + 1))
    weights[1:, 1:], weights[0, 1:], weights[1:, 0] = reduced, reach, reach
    np.fill_diagonal(weights, 0.0)
    between = dist[1:, 1:]
    # disc i reached first: |s p_i| - r_i, then disc j: |p_i p_j| - r_i - r_j (and the other order)
    ri, rj = radii[:, None], radii[None]
    pairs = between + np.minimum(to_start[:, None] - 2.0 * ri - rj, to_start[None] - ri - 2.0 * rj)
    length = max(
        # a closed tour is a path and a return: at least the spanning tree too
        _mst_weight(weights),
        # the farthest BD must be approached to within its r_max (and, closed, left again)
        float(np.max(reach)) * (2.0 if closed else 1.0),
        # any two BDs, in the better order
        float(np.max(pairs)),
        0.0,
    )
    bnb, nodes, optimal = 0.0, 0, False
    if time_limit_s > 0:
        result = close_enough_bound(
            bd, start, radii, time_limit_s, upper_m, closed=closed, max_nodes=max_nodes
        )
        bnb, nodes, optimal = result.lower_m, result.nodes, result.proved_optimal
        length = max(length, bnb)
    read = float(np.sum(np.asarray(layout.data_bits, dtype=np.float64) / rates))
    rate, r_max = float(rates.max()), float(radii.max())
    return LowerBound(
        fly_time_s=length / float(sc.speed_m_s),
        read_time_s=read,
        ma_time_s=0.0,
        distance_m=length,
        read_radius_m=r_max,
        max_rate_bps=rate,
        branch_and_bound_m=bnb,
        nodes=nodes,
        proved_optimal=optimal,
    )
