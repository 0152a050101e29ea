"""Order search for the close-enough tour: iterated local search around exact disc placement.

A solution is an order of the K BDs; its cost is the length of the shortest
open path from the start through their discs in that order
(:func:`mauav.planners.cetsp.place_visits`, exact for the order). The search:

1. **Start**: an open tour over the BD positions (PyVRP, see ``tour.py``).
2. **Windowed local search**: every window of ``window`` consecutive visits
   is re-ordered by every Or-opt move (a run of 1-3 visits, reversed or not,
   moved elsewhere in the window) and every 2-opt reversal inside it; each
   candidate is placed exactly between the fixed neighbours of the window,
   all candidates of all windows in one batch. The best improving moves of
   non-overlapping windows are applied and the whole path is placed again;
   repeated until no window improves.
3. **Re-sequencing**: an open tour over the current visit points (jittered
   by up to the disc radius after the first time) gives a new order, placed
   and improved by (2); kept when shorter (iterated local search, with a
   double-bridge kick of the best order every other round).
   With at most ``EXHAUSTIVE_MAX`` BDs every order is placed instead.
4. Repeated until the time limit; the best distinct orders are returned
   so that the caller can choose by mission time (turning and reading
   included), not by length alone.
"""

import dataclasses
import itertools
import time

import numpy as np

from mauav.planners.cetsp import path_lengths, place_batches, segment_projections, warm_up
from mauav.planners.tour import open_tour


@dataclasses.dataclass(frozen=True)
class Tour:
    """An order of the BDs with its exact visit points."""

    order: np.ndarray  # [K] BD indices in visiting order
    visits_xy_m: np.ndarray  # [K, 2] visit point of each position
    length_m: float


def window_moves(width: int) -> np.ndarray:
    """[P, width] permutations of a window: Or-opt (runs of 1-3) and 2-opt moves, identity first."""
    base = list(range(width))
    moves = {tuple(base)}
    for run in (1, 2, 3):
        for i in range(width - run + 1):
            piece, rest = base[i : i + run], base[:i] + base[i + run :]
            for k in range(len(rest) + 1):
                for p in (piece, piece[::-1]):
                    moves.add(tuple(rest[:k] + p + rest[k:]))
    for i, j in itertools.combinations(range(width), 2):
        moves.add(tuple(base[:i] + base[i : j + 1][::-1] + base[j + 1 :]))
    ordered = [tuple(base), *sorted(m for m in moves if m != tuple(base))]
    return np.asarray(ordered, dtype=np.int64)


EXHAUSTIVE_MAX = 6
"""Up to this many BDs every order is placed (720 at most): the search is exact."""


class TourSearch:
    """Close-enough tours over discs of one radius around ``bd_xy`` from ``start``, inside [0, side]^2."""

    def __init__(
        self,
        bd_xy: np.ndarray,
        start: np.ndarray,
        radius: float,
        side: float,
        window: int = 7,
        iters: int = 300,
        seed: int = 0,
        tour_solver: str = "auto",
    ) -> None:
        self.bd = np.asarray(bd_xy, np.float64)
        self.start = np.asarray(start, np.float64)
        self.radius = float(radius)
        self.side = float(side)
        self.k = len(self.bd)
        self.width = min(window, self.k)
        self.moves = window_moves(self.width)
        self.iters = iters
        self.rng = np.random.default_rng(seed)
        self.tour_solver = tour_solver

    def warm_up(self) -> None:
        """Compile every batch shape the search will use, so that its time limit is search time."""
        warm_up(self.k)
        warm_up(self.width + 1)

    # exact placement --------------------------------------------------------------------------
    def _place_batch(self, centres, starts, radii, lengths, q0=None) -> tuple[np.ndarray, np.ndarray]:
        """Place a batch; returns (q [B, m, 2], path lengths [B])."""
        q, _ = place_batches(centres, starts, radii, self.side, lengths, q0, self.iters)
        return q, path_lengths(starts, q, lengths)

    def place(self, order: np.ndarray, q0: np.ndarray | None = None) -> Tour:
        """The exact visit points of ``order`` (warm-started from ``q0`` [K, 2] in order, if given)."""
        centres = self.bd[order][None]
        q, length = self._place_batch(
            centres,
            self.start[None],
            np.full((1, self.k), self.radius),
            np.array([self.k]),
            None if q0 is None else q0[None],
        )
        return Tour(np.asarray(order), q[0], float(length[0]))

    def complete(self, sequence: tuple[int, ...], visits_xy: np.ndarray) -> Tour:
        """A full order from a path over a subset of BDs that touches every other disc.

        Each other BD joins the order on the first segment that passes within
        its radius, at the segment's closest point (no extra distance), and
        the whole order is placed again.
        """
        poly = np.vstack([self.start[None], np.asarray(visits_xy, np.float64)])
        members = set(sequence)
        others = [k for k in range(self.k) if k not in members]
        t, closest, dist = segment_projections(self.start, visits_xy, self.bd[others])
        inserted: dict[int, list[tuple[float, int, np.ndarray]]] = {i: [] for i in range(len(sequence))}
        for row, k in enumerate(others):
            touching = np.flatnonzero(dist[row] <= self.radius + 1e-6)
            seg = int(touching[0]) if len(touching) else int(np.argmin(dist[row]))
            inserted[seg].append((float(t[row, seg]), k, closest[row, seg]))
        order, q0 = [], []
        for i, k in enumerate(sequence):
            for _, j, point in sorted(inserted[i], key=lambda e: e[0]):
                order.append(j)
                q0.append(point)
            order.append(k)
            q0.append(poly[i + 1])
        return self.place(np.asarray(order), np.asarray(q0))

    # windowed local search ----------------------------------------------------------------------
    def _window_candidates(self, tour: Tour):
        w, k = self.width, self.k
        starts_i = np.arange(0, k - w + 1)
        anchored = starts_i + w < k  # the window ends before the path does: pin the next visit
        m = w + 1
        n_win, n_mov = len(starts_i), len(self.moves)
        idx = starts_i[:, None, None] + self.moves[None]  # [n_win, P, w] positions in the tour
        centres = np.zeros((n_win, n_mov, m, 2))
        centres[:, :, :w] = self.bd[tour.order[idx]]
        radii = np.full((n_win, n_mov, m), self.radius)
        nxt = np.where(anchored, starts_i + w, k - 1)
        centres[:, :, w] = tour.visits_xy_m[nxt][:, None]
        radii[:, :, w] = 0.0
        lengths = np.where(anchored, m, w)[:, None].repeat(n_mov, 1)
        prev = np.where(starts_i > 0, starts_i - 1, 0)
        starts = np.where((starts_i > 0)[:, None], tour.visits_xy_m[prev], self.start[None])
        starts = np.repeat(starts[:, None], n_mov, 1)
        q0 = np.zeros_like(centres)
        q0[:, :, :w] = tour.visits_xy_m[idx]
        q0[:, :, w] = centres[:, :, w]
        flat = (centres.reshape(-1, m, 2), starts.reshape(-1, 2), radii.reshape(-1, m), lengths.reshape(-1))
        return starts_i, flat, q0.reshape(-1, m, 2)

    def improve(self, tour: Tour, deadline: float) -> Tour:
        """Windowed Or-opt / 2-opt with exact placement, until no window improves or time is up."""
        if self.k < 2:
            return tour
        while time.perf_counter() < deadline:
            starts_i, (centres, starts, radii, lengths), q0 = self._window_candidates(tour)
            _, cost = self._place_batch(centres, starts, radii, lengths, q0)
            cost = cost.reshape(len(starts_i), len(self.moves))
            delta = cost - cost[:, :1]  # move 0 is the identity, placed the same way
            best_move = np.argmin(delta, axis=1)
            gain = -delta[np.arange(len(starts_i)), best_move]
            order = tour.order.copy()
            q = tour.visits_xy_m.copy()
            taken: list[int] = []
            for i in np.argsort(-gain):
                if gain[i] <= 1e-4:
                    break
                s = int(starts_i[i])
                if any(abs(s - t) < self.width + 2 for t in taken):
                    continue
                taken.append(s)
                perm = s + self.moves[best_move[i]]
                order[s : s + self.width] = tour.order[perm]
                q[s : s + self.width] = tour.visits_xy_m[perm]
            if not taken:
                break
            new = self.place(order, q)
            if new.length_m >= tour.length_m - 1e-4:
                break
            tour = new
        return tour

    # re-sequencing and kicks --------------------------------------------------------------------
    def _tour_over(self, points: np.ndarray, time_limit_s: float) -> np.ndarray:
        return open_tour(self.start, points, time_limit_s, self.tour_solver, int(self.rng.integers(1 << 30)))

    def _double_bridge(self, order: np.ndarray) -> np.ndarray:
        if self.k < 8:
            return self.rng.permutation(order) if self.k > 2 else order.copy()
        a, b, c = np.sort(self.rng.choice(np.arange(1, self.k), 3, replace=False))
        return np.concatenate([order[:a], order[b:c], order[a:b], order[c:]])

    def run(
        self, time_limit_s: float, keep: int = 6, exact_share: float = 0.5, max_rounds: int | None = None
    ) -> list[Tour]:
        """The ``keep`` best distinct tours found within ``time_limit_s`` [s], shortest first.

        ``exact_share`` of the time goes to the close-enough branch-and-bound
        (``bound.close_enough_bound``, with the search's best as its upper
        bound), whose best complete solution, when it finds one, joins the pool.
        ``max_rounds`` also ends the local search after that many kicks, so a
        run is bounded by work rather than by the clock (tests on a loaded machine).
        """
        from mauav.planners.bound import close_enough_bound

        t0 = time.perf_counter()
        if self.k <= EXHAUSTIVE_MAX:
            return self.exhaustive()
        pool = self._iterated_local_search(time_limit_s * (1.0 - exact_share), max_rounds)
        best = min(pool.values(), key=lambda t: t.length_m)
        remaining = t0 + time_limit_s - time.perf_counter()
        if remaining > 0 and self.k > 2:
            exact = close_enough_bound(self.bd, self.start, self.radius, remaining, best.length_m + 1e-3)
            if exact.best_sequence is not None:
                tour = self.complete(exact.best_sequence, exact.best_visits_xy_m)
                tour = self.improve(tour, time.perf_counter() + 0.2 * time_limit_s)
                pool.setdefault(tuple(tour.order), tour)
        return sorted(pool.values(), key=lambda t: t.length_m)[:keep]

    def exhaustive(self) -> list[Tour]:
        """Every order, placed exactly, shortest first (for K <= EXHAUSTIVE_MAX)."""
        orders = np.array(list(itertools.permutations(range(self.k))), dtype=int).reshape(-1, self.k)
        n = len(orders)
        q, lengths = self._place_batch(
            self.bd[orders],
            np.repeat(self.start[None], n, 0),
            np.full((n, self.k), self.radius),
            np.full(n, self.k),
        )
        return [Tour(orders[i], q[i], float(lengths[i])) for i in np.argsort(lengths)]

    def _iterated_local_search(
        self, time_limit_s: float, max_rounds: int | None = None
    ) -> dict[tuple[int, ...], Tour]:
        t0 = time.perf_counter()
        deadline = t0 + time_limit_s
        tsp_time = float(np.clip(0.02 * self.k, 0.05, 2.0))
        first = self.place(self._tour_over(self.bd, tsp_time))
        best = self.improve(first, deadline)
        pool = {tuple(best.order): best}
        rounds = 0
        while time.perf_counter() < deadline and self.k > 2 and (max_rounds is None or rounds < max_rounds):
            rounds += 1
            if rounds % 2:
                jitter = self.rng.uniform(-1.0, 1.0, (self.k, 2)) * self.radius * self.rng.uniform(0.1, 1.0)
                pts = np.clip(best.visits_xy_m + jitter, 0.0, self.side)
                order = best.order[self._tour_over(pts, tsp_time)]
            else:
                order = self._double_bridge(best.order)
            pos = {int(b): i for i, b in enumerate(best.order)}
            q0 = best.visits_xy_m[[pos[int(b)] for b in order]]
            cand = self.improve(self.place(order, q0), deadline)
            pool.setdefault(tuple(cand.order), cand)
            if cand.length_m < best.length_m - 1e-4:
                best = cand
        return pool
