"""Order search for the close-enough tour: iterated local search around exact disc placement.

A solution is an order of the K discs (centres, one radius each); its cost is
the length of the shortest path from the start through the discs in that
order, open or (``closed``) back to the start
(:func:`mauav.planners.placement.place_visits`, exact for the order). The search
(docs/planner.md "Method"):

1. **Starts**, each improved by (2) for at most ``START_SHARE`` of the time:
   farthest insertion over the discs the path does not yet touch (dense
   layouts), a tour over the centres (PyVRP, ``tour.py``), and a tour over
   the discs by the gaps between them.
2. **Local search**, alternating two moves until neither helps:
   *relocation* (every visit may move anywhere; a segment that passes
   through its disc takes it for free; all pairs at once, the best
   non-overlapping moves applied together) and *windows* (every window of
   ``window`` consecutive visits re-ordered by every Or-opt move and 2-opt
   reversal inside it, each candidate placed exactly between the window's
   fixed neighbours, all in one batch; after the first pass only windows
   around a change are searched again).
3. **Iterated local search**: in turn ruin and recreate (the discs nearest a
   random one leave and are inserted again), a tour over the jittered visit
   points, ruin and recreate, and a double-bridge kick, each improved by (2);
   the walk accepts a tour up to ``ACCEPT_WORSE`` longer and returns to the
   best every ``RESTART_EVERY`` rounds. With at most ``EXHAUSTIVE_MAX`` discs
   every order is placed instead.
4. Until the stopping criterion (``planners/stop/``: rounds, rounds without
   improvement, wall time, or several); the best distinct orders are returned so that the
   caller can choose by mission time (turning and reading included), not by
   length alone.
"""

import dataclasses
import itertools
import math
import time

import numpy as np

from mauav.planners.placement import (
    nearest_in_discs,
    path_lengths,
    place_batches,
    segment_distances,
    segment_projections,
    warm_up,
)
from mauav.planners.stop import MaxRuntime, StoppingCriterion
from mauav.planners.tour import open_tour, pyvrp_available, pyvrp_iterations

EXACT_NODES = 20_000
"""Branch-and-bound nodes of the exact phase when the search is bounded by work, not by the clock."""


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


START_SHARE = 0.25
"""Each start's local search gets at most this share of the search time."""

ACCEPT_WORSE = 0.002
"""The iterated local search moves on to a tour at most this much longer (relative) than its current one."""

RESTART_EVERY = 30
"""... and goes back to the best tour every this many rounds."""

FINAL_SHARE = 0.15
"""On a large instance the windows search the walk's best tour once, at the end, in this share of a time
bound (to their local optimum under a work bound); the walk itself uses the cheap moves alone."""

ELITE = 6
"""On a large instance every other ruin is a recombination with one of this many best tours found."""

EXHAUSTIVE_MAX = 6
"""Up to this many BDs every order is placed (720 at most): the search is exact."""

NEIGHBOUR_MOVES_FROM = 250
"""From this many discs the local search adds 2-opt over the whole tour and relocates each visit only
next to its ``NEIGHBOURS`` nearest discs (neighbour lists): there a relocation round over every pair of
visit and segment, and a first pass over every window, cost most of the search's time."""

NEIGHBOURS = 12
"""Candidate partners of a visit in the neighbour-list moves: the discs with the nearest centres."""

OR_OPT_RUNS = (2, 3)
"""Run lengths that :meth:`TourSearch.or_opt` moves (a single visit moves in the relocation rounds)."""


def _crossing_candidates(centres: np.ndarray, radii: np.ndarray, limit: int) -> np.ndarray:
    """The centres, and for overlapping discs the two crossings of their circles shrunk by 0.1% (in both
    discs): at most ``limit`` pairs (a seeded sample beyond it)."""
    gap = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
    i, j = np.nonzero(np.triu((gap < 0.999 * (radii[:, None] + radii[None])) & (gap > 1e-12), 1))
    if len(i) > limit:
        pick = np.random.default_rng(0).choice(len(i), limit, replace=False)
        i, j = i[pick], j[pick]
    if not len(i):
        return centres.copy()
    d = centres[j] - centres[i]
    dist = gap[i, j]
    ri, rj = 0.999 * radii[i], 0.999 * radii[j]
    along = (ri**2 - rj**2 + dist**2) / (2.0 * dist)  # from centre i to the chord's midpoint
    half = np.sqrt(np.maximum(ri**2 - along**2, 0.0))
    mid = centres[i] + (along / dist)[:, None] * d
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / dist[:, None]
    return np.vstack([centres, mid + half[:, None] * normal, mid - half[:, None] * normal])


def _gaps(points: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Distances between ``points[u]`` and ``points[v]``."""
    return np.linalg.norm(points[u] - points[v], axis=-1)


class TourSearch:
    """Close-enough tours over discs around ``bd_xy`` from ``start``, inside [0, side]^2.

    ``radius``: one radius [m] or one per disc [K]; ``closed``: the tour flies
    back to ``start`` (its return leg counts in every length).
    """

    def __init__(
        self,
        bd_xy: np.ndarray,
        start: np.ndarray,
        radius: float | np.ndarray,
        side: float,
        window: int = 7,
        iters: int = 300,
        seed: int = 0,
        tour_solver: str = "auto",
        closed: bool = False,
    ) -> None:
        self.bd = np.asarray(bd_xy, np.float64).reshape(-1, 2)
        self.start = np.asarray(start, np.float64)
        self.k = len(self.bd)
        self.radii = np.broadcast_to(np.asarray(radius, np.float64), (self.k,)).copy()
        self.side = float(side)
        self.closed = bool(closed)
        self.width = min(window, self.k)
        self.moves = window_moves(self.width)
        self.iters = iters
        self.neighbours = None  # [K, NEIGHBOURS] nearest discs by centre, for the neighbour-list moves
        if self.k >= NEIGHBOUR_MOVES_FROM:
            gap = np.linalg.norm(self.bd[:, None] - self.bd[None], axis=-1)
            np.fill_diagonal(gap, np.inf)
            self.neighbours = np.argsort(gap, axis=1)[:, :NEIGHBOURS]
        self.rng = np.random.default_rng(seed)
        self.tour_solver = tour_solver
        self.by_work = False  # set by ``run``: PyVRP then counts iterations, not seconds

    @property
    def large(self) -> bool:
        """A large instance (from ``NEIGHBOUR_MOVES_FROM`` discs): neighbour-list moves, the cheap walk."""
        return self.neighbours is not None

    def warm_up(self) -> None:
        """Compile every batch shape the search will use, so that its time limit is search time."""
        warm_up(self.k + self.closed)
        warm_up(self.width + 1)

    # exact placement --------------------------------------------------------------------------
    def _place_batch(
        self, centres, starts, radii, lengths, q0=None, iters=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Place a batch; returns (q [B, m, 2], path lengths [B])."""
        q, _ = place_batches(centres, starts, radii, self.side, lengths, q0, iters or self.iters)
        return q, path_lengths(starts, q, lengths)

    def _orders_batch(self, orders: np.ndarray, q0: np.ndarray | None = None):
        """Placement inputs of full orders [B, K]: a closed tour ends pinned at the start (radius 0)."""
        b = len(orders)
        centres, radii = self.bd[orders], self.radii[orders]
        if self.closed:
            home = np.repeat(self.start[None, None], b, 0)
            centres = np.concatenate([centres, home], axis=1)
            radii = np.concatenate([radii, np.zeros((b, 1))], axis=1)
            if q0 is not None:
                q0 = np.concatenate([q0, home], axis=1)
        return centres, np.repeat(self.start[None], b, 0), radii, np.full(b, self.k + self.closed), q0

    def place(self, order: np.ndarray, q0: np.ndarray | None = None, iters: int | None = None) -> Tour:
        """The exact visit points of ``order`` (warm-started from ``q0`` [K, 2] in order, if given;
        ``iters``: placement iterations, default the search's)."""
        order = np.asarray(order, int)
        batch = self._orders_batch(order[None], None if q0 is None else q0[None])
        q, length = self._place_batch(*batch, iters=iters)
        return Tour(order, q[0, : self.k], float(length[0]))

    def polyline(self, visits_xy: np.ndarray) -> np.ndarray:
        """The visit points [m, 2] as the flown polyline after the start (the start again if closed)."""
        visits_xy = np.asarray(visits_xy, np.float64).reshape(-1, 2)
        return np.vstack([visits_xy, self.start[None]]) if self.closed else visits_xy

    def complete(self, sequence: tuple[int, ...], visits_xy: np.ndarray) -> Tour:
        """A full order from a path over a subset of BDs that touches every other disc.

        Each other BD joins the order on the first segment that passes within
        its radius, at the segment's closest point (no extra distance), and
        the whole order is placed again.
        """
        flown = self.polyline(visits_xy)
        poly = np.vstack([self.start[None], flown])
        members = set(sequence)
        others = [k for k in range(self.k) if k not in members]
        inserted: dict[int, list[tuple[float, int, np.ndarray]]] = {i: [] for i in range(len(flown))}
        if others:
            t, closest, dist = segment_projections(self.start, flown, self.bd[others])
            for row, k in enumerate(others):
                touching = np.flatnonzero(dist[row] <= self.radii[k] + 1e-6)
                seg = int(touching[0]) if len(touching) else int(np.argmin(dist[row]))
                inserted[seg].append((float(t[row, seg]), k, closest[row, seg]))
        order, q0 = [], []
        for i in range(len(flown)):
            for _, j, point in sorted(inserted[i], key=lambda e: e[0]):
                order.append(j)
                q0.append(point)
            if i < len(sequence):
                order.append(sequence[i])
                q0.append(poly[i + 1])
        return self.place(np.asarray(order), np.asarray(q0))

    def place_subset(self, sequence: list[int], q0: np.ndarray) -> tuple[np.ndarray, float]:
        """Exact visit points [m, 2] and length of a path through the discs of ``sequence`` only.

        Padded to the full tour's shape (unused positions are ignored), so
        that every subset reuses one compilation.
        """
        seq = np.asarray(sequence, int)
        m, size = len(seq), self.k + self.closed
        centres, radii, q = np.zeros((1, size, 2)), np.zeros((1, size)), np.zeros((1, size, 2))
        centres[0, :m], radii[0, :m], q[0, :m] = self.bd[seq], self.radii[seq], q0
        if self.closed:
            centres[0, m] = q[0, m] = self.start
        used = np.array([m + self.closed])
        placed, length = self._place_batch(centres, self.start[None], radii, used, q)
        return placed[0, :m], float(length[0])

    def insertion_start(self) -> Tour:
        """A start for dense instances: farthest insertion over the discs the path does not yet touch.

        The path starts at the disc farthest from the start; the disc farthest
        outside the path is then inserted where it lengthens the path least
        (at its point nearest that segment) and the path is placed again,
        until it touches every disc; the others join it (:meth:`complete`).
        """
        reach = np.linalg.norm(self.bd - self.start, axis=1) - self.radii
        first = int(np.argmax(reach))
        return self.recreate([first], self.bd[[first]])

    def cover_start(self) -> Tour:
        """A start for large dense instances: a tour over a small set of points that touches every disc.

        The candidate points are the centres and, for each pair of overlapping discs, the two points
        where their circles (shrunk by 0.1%) cross, which lie in both; a greedy set cover
        (``cover.greedy_cover``) picks few of them, a tour (PyVRP) orders those, and each point stands for
        one disc it is the first to touch; the other discs join the order where the path touches them
        (:meth:`complete`)."""
        from mauav.planners.cover import MAX_PAIR_CANDIDATES, greedy_cover

        points = _crossing_candidates(self.bd, self.radii, MAX_PAIR_CANDIDATES)
        hits = np.zeros((len(points), self.k), bool)
        for lo in range(0, len(points), 2048):  # in blocks: a [P, K] distance matrix could be large
            block = points[lo : lo + 2048]
            hits[lo : lo + 2048] = np.linalg.norm(block[:, None] - self.bd[None], axis=-1) <= self.radii[None]
        chosen = np.asarray(greedy_cover(hits, points, self.start))
        chosen = chosen[self._tour_over(points[chosen], float(np.clip(0.004 * self.k, 0.1, 2.0)), first=True)]
        seen = np.zeros(self.k, bool)
        sequence, visits = [], []
        for point, row in zip(points[chosen], hits[chosen], strict=True):
            new = np.flatnonzero(row & ~seen)
            if len(new):  # the disc it stands for: the nearest of those it is the first to touch
                sequence.append(int(new[np.argmin(np.linalg.norm(self.bd[new] - point, axis=1))]))
                visits.append(point)
            seen |= row
        return self.complete(tuple(sequence), np.asarray(visits))

    def ruin_and_recreate(self, tour: Tour) -> Tour:
        """A perturbation: take the discs nearest a random one out of the tour, insert them again.

        Between 3 and max(5, K / 8) discs leave; the rest keep their order and
        points, and :meth:`recreate` inserts the left-out discs the path no
        longer touches (a large-neighbourhood move that can rebuild a whole
        region's sequence, where the windows only reorder neighbours).
        """
        n_out = int(self.rng.integers(3, max(5, self.k // 8) + 1))
        centre = self.bd[int(self.rng.integers(self.k))]
        out = set(np.argsort(np.linalg.norm(self.bd - centre, axis=1))[:n_out].tolist())
        return self._reinsert(tour, [i for i, b in enumerate(tour.order) if int(b) not in out])

    def _reinsert(self, tour: Tour, keep) -> Tour:
        """``tour`` with only the positions ``keep`` kept (their order and points), the discs left out
        inserted again by :meth:`recreate`; ``tour`` itself when nothing is kept."""
        if not len(keep):
            return tour
        return self.recreate([int(b) for b in tour.order[keep]], tour.visits_xy_m[keep])

    def ruin_string(self, tour: Tour) -> Tour:
        """A perturbation: take a string of consecutive visits out of the tour, insert them again.

        Between 3 and max(5, K / 8) consecutive visits leave (a random stretch); the path then flies
        straight across the gap and :meth:`recreate` inserts the left-out discs it no longer touches,
        farthest first: a stretch that zig-zags through overlapping discs can come back as a few
        straight legs (the string removals of Christiaens and Vanden Berghe's SISR, for one route).
        """
        n_out = int(self.rng.integers(3, max(5, self.k // 8) + 1))
        first = int(self.rng.integers(self.k - n_out + 1))
        return self._reinsert(tour, np.r_[0:first, first + n_out : self.k])

    def recombine(self, tour: Tour, other: Tour) -> Tour:
        """A child of two tours: ``tour``'s order without the discs where it disagrees with ``other``.

        A visit disagrees when an edge to its predecessor or successor in ``tour`` (the start counts as
        a disc) is no edge of ``other``: those discs leave (at most max(5, K / 8) of them, the nearest
        a random one of them), the rest keep their order and points, and :meth:`recreate` inserts the
        left-out discs the path no longer touches. The edges both tours share are kept (an
        edge-preserving crossover, as edge assembly crossover keeps its parents' edges); the walk
        spends its ruin where good tours differ, not anywhere.
        """

        def edges(order: np.ndarray) -> set[tuple[int, int]]:
            seq = [-1, *(int(b) for b in order)] + ([-1] if self.closed else [])
            return {(min(a, b), max(a, b)) for a, b in itertools.pairwise(seq)}

        ends = {disc for edge in edges(tour.order) - edges(other.order) for disc in edge}
        differ = [int(b) for b in tour.order if int(b) in ends]
        if not differ:
            return self.ruin_and_recreate(tour)
        limit = max(5, self.k // 8)
        if len(differ) > limit:
            differ = np.asarray(differ)
            centre = self.bd[int(self.rng.choice(differ))]
            differ = differ[np.argsort(np.linalg.norm(self.bd[differ] - centre, axis=1))[:limit]]
        out = {int(b) for b in differ}
        return self._reinsert(tour, [i for i, b in enumerate(tour.order) if int(b) not in out])

    def recreate(self, sequence: list[int], visits: np.ndarray) -> Tour:
        """Insert the disc farthest outside the path at its cheapest place, until the path touches every disc.

        The path is placed exactly again after every tenth of its length in
        insertions (each insertion is at a feasible point, so the path stays
        valid in between); the whole order is placed at the end.
        """
        sequence = list(sequence)
        visits = np.asarray(visits, np.float64).reshape(-1, 2)
        pending = 0
        while True:
            flown = self.polyline(visits)
            beyond = segment_distances(self.start, flown, self.bd) - self.radii
            beyond[sequence] = -np.inf
            far = int(np.argmax(beyond))
            if beyond[far] <= 1e-9:
                break
            poly = np.vstack([self.start[None], flown])
            a, b = poly[:-1], poly[1:]
            _, closest, _ = segment_projections(self.start, flown, self.bd[far][None])
            point = nearest_in_discs(closest[0], self.bd[far], self.radii[far])
            cost = np.linalg.norm(point - a, axis=1) + np.linalg.norm(b - point, axis=1)
            cands = [(float(c), s) for s, c in enumerate(cost - np.linalg.norm(b - a, axis=1))]
            if not self.closed:  # or at the end of an open path
                tail = nearest_in_discs(visits[-1:], self.bd[far], self.radii[far])
                cands.append((float(np.linalg.norm(tail[0] - visits[-1])), len(sequence)))
                point = np.vstack([point, tail])
            _, s = min(cands)
            sequence.insert(s, far)
            visits = np.insert(visits, s, point[s], axis=0)
            pending += 1
            if pending >= max(1, len(sequence) // 10):
                visits, _ = self.place_subset(sequence, visits)
                pending = 0
        return self.complete(tuple(sequence), visits)

    # windowed local search ----------------------------------------------------------------------
    def _window_candidates(self, tour: Tour, starts_i: np.ndarray):
        w, k = self.width, self.k
        anchored = starts_i + w < k  # the window ends before the path does: pin the next visit
        m = w + 1
        n_win, n_mov = len(starts_i), len(self.moves)
        if self.closed:  # the last window ends pinned at the start
            anchored = np.ones_like(anchored)
        idx = starts_i[:, None, None] + self.moves[None]  # [n_win, P, w] positions in the tour
        centres = np.zeros((n_win, n_mov, m, 2))
        centres[:, :, :w] = self.bd[tour.order[idx]]
        radii = np.zeros((n_win, n_mov, m))
        radii[:, :, :w] = self.radii[tour.order[idx]]
        anchor = self.polyline(tour.visits_xy_m)
        nxt = np.where(anchored, starts_i + w, k - 1)
        centres[:, :, w] = anchor[nxt][:, None]
        lengths = np.where(anchored, m, w)[:, None].repeat(n_mov, 1)
        prev = np.where(starts_i > 0, starts_i - 1, 0)
        starts = np.where((starts_i > 0)[:, None], tour.visits_xy_m[prev], self.start[None])
        starts = np.repeat(starts[:, None], n_mov, 1)
        q0 = np.zeros_like(centres)
        q0[:, :, :w] = tour.visits_xy_m[idx]
        q0[:, :, w] = centres[:, :, w]
        flat = (centres.reshape(-1, m, 2), starts.reshape(-1, 2), radii.reshape(-1, m), lengths.reshape(-1))
        return starts_i, flat, q0.reshape(-1, m, 2)

    def improve(
        self, tour: Tour, deadline: float, dirty: np.ndarray | None = None, thorough: bool = True
    ) -> Tour:
        """Windowed moves and relocations, alternated until neither improves or time is up.

        ``dirty``: the positions to search windows around first (all when None). On a large
        instance (neighbour lists) the cheap moves (:meth:`improve_cheap`) come first and stand in for
        the relocations; ``thorough=False`` stops there (the windows, each candidate placed exactly,
        cost most of the search's time and are kept for tours that may become the best).
        """
        if self.k < 2:
            return tour
        if self.large:
            cheap = self.improve_cheap(tour, deadline)
            if cheap is not None:
                dirty = None if dirty is None else dirty | self.changed_positions(tour.order, cheap.order)
                tour = cheap
            if not thorough:
                return tour
            settle = self.improve_cheap
        else:
            settle = self.relocate
            moved = self.relocate(tour, deadline)  # cheap: settle the relocations before the windows
            if moved is not None:
                dirty = None if dirty is None else dirty | self.changed_positions(tour.order, moved.order)
                tour = moved
        while time.perf_counter() < deadline:
            tour = self.improve_windows(tour, deadline, dirty)
            moved = settle(tour, deadline)
            if moved is None:
                return tour
            dirty = self.changed_positions(tour.order, moved.order)
            tour = moved
        return tour

    def improve_cheap(self, tour: Tour, deadline: float) -> Tour | None:
        """2-opt, Or-opt and relocation over the current visit points (each pass's order placed exactly
        once), until none shortens the tour or time is up; None when none helped (large instances)."""
        improved = None
        while time.perf_counter() < deadline:
            length = tour.length_m
            for move in (self.two_opt, self.or_opt, lambda t: self.relocate(t, deadline)):
                new = move(tour)
                if new is not None and new.length_m < tour.length_m - 1e-6:
                    tour = improved = new
            if tour.length_m >= length - 1e-6:
                break
        return improved

    def _pass_points(self, order: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
        """A pass's view of a tour: the polyline's points (``pts[p]`` is position p - 1's visit, ``pts[0]``
        the start, a closed tour's last point the start again), the last point's index (edges e:
        ``pts[e] -> pts[e + 1]``, e < last) and each disc's point index [K]."""
        pts = np.vstack([self.start[None], self.polyline(q)])
        where = np.empty(self.k, int)
        where[order] = np.arange(self.k) + 1
        return pts, len(pts) - 1, where

    def two_opt(self, tour: Tour, max_passes: int = 50) -> Tour | None:
        """Reverse stretches of the tour while its polyline through the current visit points shortens
        (2-opt with neighbour lists: the edge after a visit against the edges after its ``NEIGHBOURS``
        nearest discs' visits; the non-overlapping best moves of a pass applied together), then place the
        new order exactly; None when no move helps. The visit points stay in their discs, so each pass's
        length is an upper bound of the new order's, and the placement can only shorten it."""
        order, q = tour.order.copy(), tour.visits_xy_m.copy()
        k, moved = self.k, False
        for _ in range(max_passes):
            pts, last, where = self._pass_points(order, q)
            i = np.repeat(np.arange(k + 1), NEIGHBOURS)  # edge after the start and after each visit
            owner = np.concatenate([[order[0]], order])  # a start's neighbours: the first disc's
            j = where[self.neighbours[owner].reshape(-1)]
            lo, hi = np.minimum(i, j), np.maximum(i, j)
            ok = hi >= lo + 2
            if self.closed:
                ok &= hi < last
            lo, hi = lo[ok], hi[ok]
            tail = hi >= last  # an open tour: reverse its end (no edge after hi)
            nxt = np.minimum(hi + 1, last)
            gain = (
                _gaps(pts, lo, lo + 1)
                + np.where(tail, 0.0, _gaps(pts, hi, nxt))
                - _gaps(pts, lo, hi)
                - np.where(tail, 0.0, _gaps(pts, lo + 1, nxt))
            )
            if not (gain > 1e-9).any():
                break
            taken = np.zeros(last + 2, bool)
            new = order.copy()
            newq = q.copy()
            for m in np.argsort(-gain):
                if gain[m] <= 1e-9:
                    break
                a, b = int(lo[m]), int(hi[m])  # reverse points a + 1 .. b, positions a .. b - 1
                if taken[a : b + 2].any():
                    continue
                taken[a : b + 2] = True
                new[a:b] = order[a:b][::-1]
                newq[a:b] = q[a:b][::-1]
            order, q, moved = new, newq, True
        if not moved:
            return None
        placed = self.place(order, q)
        return placed if placed.length_m < tour.length_m - 1e-6 else None

    def or_opt(self, tour: Tour, max_passes: int = 50) -> Tour | None:
        """Move runs of ``OR_OPT_RUNS`` consecutive visits (either way round) between the visits of
        their discs' ``NEIGHBOURS`` nearest discs while the polyline through the current visit points
        shortens, then place the new order exactly; None when no move helps.

        A run of points P_{s+1} .. P_{s+L} between P_s and P_{s+L+1} saves |P_s P_{s+1}| +
        |P_{s+L} P_{s+L+1}| - |P_s P_{s+L+1}| on leaving and costs |P_e P_{s+1}| + |P_{s+L} P_{e+1}| -
        |P_e P_{e+1}| (or reversed) in edge e; the non-overlapping best moves of a pass are applied
        together. The points stay in their discs, so each pass's length bounds the new order's (as in
        :meth:`two_opt`); an open tour's last run stays at the end.
        """
        order, q = tour.order.copy(), tour.visits_xy_m.copy()
        k, moved = self.k, False
        for _ in range(max_passes):
            pts, last, where = self._pass_points(order, q)
            moves = []
            for run in OR_OPT_RUNS:
                s = np.arange(0, last - run)  # run points s + 1 .. s + run, its successor s + run + 1
                if not len(s):
                    continue
                head, tail, nxt = s + 1, s + run, s + run + 1
                leave = _gaps(pts, s, head) + _gaps(pts, tail, nxt) - _gaps(pts, s, nxt)
                near = np.concatenate(
                    [where[self.neighbours[order[head - 1]]], where[self.neighbours[order[tail - 1]]]], axis=1
                )
                edges = np.concatenate([near - 1, near], axis=1)  # the edges ending and starting there
                e = edges.reshape(-1)
                rows = np.repeat(np.arange(len(s)), edges.shape[1])
                ok = (e >= 0) & (e < last) & ((e < s[rows]) | (e > nxt[rows] - 1))
                e, rows = e[ok], rows[ok]
                h, t = head[rows], tail[rows]
                base = _gaps(pts, e, e + 1)
                forward = _gaps(pts, e, h) + _gaps(pts, t, e + 1) - base
                backward = _gaps(pts, e, t) + _gaps(pts, h, e + 1) - base
                gain = leave[rows] - np.minimum(forward, backward)
                good = gain > 1e-9
                moves.append((gain[good], s[rows][good], e[good], (backward < forward)[good], run))
            gains = np.concatenate([m[0] for m in moves]) if moves else np.zeros(0)
            if not len(gains):  # (only moves that gain were kept)
                break
            starts = np.concatenate([m[1] for m in moves])
            targets = np.concatenate([m[2] for m in moves])
            flips = np.concatenate([m[3] for m in moves])
            runs = np.concatenate([np.full(len(m[0]), m[4]) for m in moves])
            taken = np.zeros(last + 2, bool)
            keys = np.arange(k, dtype=np.float64)  # position p sorts at key p
            for m in np.argsort(-gains):
                a, e, run = int(starts[m]), int(targets[m]), int(runs[m])
                if taken[a : a + run + 2].any() or taken[e : e + 2].any():
                    continue
                taken[a : a + run + 2] = True
                taken[e : e + 2] = True
                # positions a .. a + run - 1 go between positions e - 1 and e
                share = (np.arange(run) + 1.0) / (run + 1.0)
                keys[a : a + run] = e - 1.0 + (share[::-1] if flips[m] else share)
            perm = np.argsort(keys, kind="stable")
            order, q, moved = order[perm], q[perm], True
        if not moved:
            return None
        placed = self.place(order, q)
        return placed if placed.length_m < tour.length_m - 1e-6 else None

    def relocate(self, tour: Tour, deadline: float) -> Tour | None:
        """Move visits anywhere in the tour while the length falls; None when no move helps.

        A visit's removal saves |a q| + |q b| - |a b| (a, b its neighbours);
        its disc's insertion into another segment AB costs nothing when AB
        passes through the disc (the visit moves onto it) and otherwise
        |A q'| + |q' B| - |A B| for q' the disc's point nearest AB (an upper
        bound on the exact insertion). The best non-overlapping moves of all
        visits are applied together (their changes add up: they touch
        different segments) and the tour is placed exactly again.
        """
        improved = None
        while time.perf_counter() < deadline:
            moved = self._relocation_round(tour)
            if moved is None or moved.length_m >= tour.length_m - 1e-6:
                return improved
            tour = improved = moved
        return improved

    def _relocation_round(self, tour: Tour) -> Tour | None:
        k = self.k
        poly = np.vstack([self.start[None], self.polyline(tour.visits_xy_m)])  # [S + 1, 2]
        a, b = poly[:-1], poly[1:]  # segments s: poly[s] -> poly[s + 1]
        seg_len = np.linalg.norm(b - a, axis=1)
        p = self.bd[tour.order]  # [K, 2] disc of each position
        r = self.radii[tour.order]
        q = tour.visits_xy_m
        # removal saving of position i (poly index i + 1)
        before = seg_len[:k]
        after = np.zeros(k)
        shortcut = np.zeros(k)
        n_after = min(len(seg_len) - 1, k)  # positions with a segment after them
        after[:n_after] = seg_len[1 : n_after + 1]
        shortcut[:n_after] = np.linalg.norm(poly[2 : n_after + 2] - poly[:n_after], axis=1)
        saving = before + after - shortcut
        if self.neighbours is not None:  # large instances: only next to the nearest discs' visits
            return self._neighbour_relocation(tour, poly, saving, p, r)
        # insertion cost of each position's disc into each segment [K, S]
        _, closest, dist = segment_projections(self.start, poly[1:], p)
        point = nearest_in_discs(closest, p[:, None], r[:, None])
        cost = (
            np.linalg.norm(point - a[None], axis=-1)
            + np.linalg.norm(b[None] - point, axis=-1)
            - seg_len[None]
        )
        cost = np.where(dist <= r[:, None], 0.0, cost)
        cols = np.arange(len(seg_len))
        own = (cols[None] == np.arange(k)[:, None]) | (cols[None] == np.arange(k)[:, None] + 1)
        cost = np.where(own, np.inf, cost)
        if not self.closed:  # an open tour may also end at the disc
            tail_cost = np.maximum(np.linalg.norm(q[-1][None] - p, axis=1) - r, 0.0)
            tail_cost[k - 1] = np.inf
            tail_pt = nearest_in_discs(q[-1][None], p, r)
            cost = np.concatenate([cost, tail_cost[:, None]], axis=1)
            point = np.concatenate([point, tail_pt[:, None]], axis=1)
        best_seg = np.argmin(cost, axis=1)
        gain = saving - cost[np.arange(k), best_seg]
        return self._apply_relocations(tour, gain, best_seg, point[np.arange(k), best_seg])

    def _apply_relocations(
        self, tour: Tour, gain: np.ndarray, segment: np.ndarray, point: np.ndarray
    ) -> Tour | None:
        """Move each position i into ``segment[i]`` at ``point[i]``, best ``gain`` first, the moves that
        touch no segment another move touched, and place the new order (None: no move gains)."""
        if not (gain > 1e-6).any():
            return None
        used: set[int] = set()
        keys = np.arange(self.k, dtype=np.float64)
        points = tour.visits_xy_m.copy()
        for i in np.argsort(-gain):
            if gain[i] <= 1e-6:
                break
            s = int(segment[i])
            touched = {i, i + 1, i + 2, s, s + 1}  # poly indices: its neighbours' and the target's
            if touched & used:
                continue
            used |= touched
            keys[i] = s - 0.5  # between poly[s] (position s - 1) and poly[s + 1] (position s)
            points[i] = point[i]
        perm = np.argsort(keys, kind="stable")
        return self.place(tour.order[perm], points[perm])

    def _neighbour_relocation(
        self, tour: Tour, poly: np.ndarray, saving: np.ndarray, p: np.ndarray, r: np.ndarray
    ) -> Tour | None:
        """The relocation round of a large instance: each visit's disc tried in the two segments at each
        of its ``NEIGHBOURS`` nearest discs' visits (O(K) pairs, not O(K^2)); ``p`` [K, 2] and ``r`` [K]
        are each position's disc (centre and radius), ``saving`` [K] its removal's saving; otherwise as
        :meth:`_relocation_round` (an open tour's end is not a candidate here)."""
        k = self.k
        n_seg = len(poly) - 1
        where = np.empty(k, int)
        where[tour.order] = np.arange(k)
        near = where[self.neighbours[tour.order]]  # [K, NB] positions of each position's neighbours
        segs = np.concatenate([near, near + 1], axis=1)  # the segments ending and starting at them
        positions = np.arange(k)[:, None]
        valid = (segs < n_seg) & (segs != positions) & (segs != positions + 1)
        segs = np.where(valid, segs, 0)
        a, b = poly[segs], poly[segs + 1]  # [K, C, 2]
        p, r = p[:, None], r[:, None]  # each position's disc
        ab = b - a
        t = np.clip(np.sum((p - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-12), 0.0, 1.0)
        closest = a + t[..., None] * ab
        dist = np.linalg.norm(p - closest, axis=-1)
        point = nearest_in_discs(closest, p, r)
        seg_len = np.linalg.norm(ab, axis=-1)
        cost = np.linalg.norm(point - a, axis=-1) + np.linalg.norm(b - point, axis=-1) - seg_len
        cost = np.where(dist <= r, 0.0, cost)
        cost = np.where(valid, cost, np.inf)
        pick = np.argmin(cost, axis=1)
        rows = np.arange(k)
        return self._apply_relocations(tour, saving - cost[rows, pick], segs[rows, pick], point[rows, pick])

    def improve_windows(self, tour: Tour, deadline: float, dirty: np.ndarray | None = None) -> Tour:
        """Windowed Or-opt / 2-opt with exact placement, until no window improves or time is up.

        ``dirty`` [K] bool marks the positions whose neighbours changed: only
        windows that overlap them are searched at first (all when None), then
        those around each applied move (don't-look windows).
        """
        if self.k < 2:
            return tour
        all_starts = np.arange(0, self.k - self.width + 1)
        dirty = np.ones(self.k, bool) if dirty is None else np.asarray(dirty, bool)
        while time.perf_counter() < deadline:
            span = np.convolve(dirty.astype(int), np.ones(self.width, int), mode="full")[self.width - 1 :]
            starts_i = all_starts[span[all_starts] > 0]
            if not len(starts_i):
                break
            _, (centres, starts, radii, lengths), q0 = self._window_candidates(tour, starts_i)
            # short windows from warm starts: a third of the full placement's iterations rank the moves
            _, cost = self._place_batch(centres, starts, radii, lengths, q0, max(self.iters // 3, 50))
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
            dirty = np.zeros(self.k, bool)
            for t in taken:
                dirty[max(t - 1, 0) : t + self.width + 1] = True
        return tour

    def changed_positions(self, old: np.ndarray, new: np.ndarray) -> np.ndarray:
        """[K] bool: the positions of ``new`` whose predecessor or successor differs from ``old``'s."""

        def neighbours(order):
            ext = np.concatenate([[-1], order, [-1]])
            prev, nxt = np.empty(self.k, int), np.empty(self.k, int)
            prev[order], nxt[order] = ext[:-2], ext[2:]
            return prev, nxt

        p0, n0 = neighbours(np.asarray(old))
        p1, n1 = neighbours(np.asarray(new))
        bd = np.asarray(new)
        same = ((p0[bd] == p1[bd]) & (n0[bd] == n1[bd])) | ((p0[bd] == n1[bd]) & (n0[bd] == p1[bd]))
        return ~same

    # re-sequencing and kicks --------------------------------------------------------------------
    def _tour_over(
        self, points: np.ndarray, time_limit_s: float, gaps: np.ndarray | None = None, first: bool = False
    ) -> np.ndarray:
        """A tour over ``points``; after the first, PyVRP alone when it is at hand (its search is the faster)."""
        seed = int(self.rng.integers(1 << 30))
        solver = self.tour_solver
        if not first and solver == "auto" and pyvrp_available():
            solver = "pyvrp"
        iterations = pyvrp_iterations(time_limit_s, len(points)) if self.by_work else None
        return open_tour(self.start, points, time_limit_s, solver, seed, self.closed, gaps, iterations)

    def _double_bridge(self, order: np.ndarray) -> np.ndarray:
        if self.k < 8:
            return self.rng.permutation(order) if self.k > 2 else order.copy()
        a, b, c = np.sort(self.rng.choice(np.arange(1, self.k), 3, replace=False))
        return np.concatenate([order[:a], order[b:c], order[a:b], order[c:]])

    def run(
        self,
        stop: StoppingCriterion | float,
        keep: int = 6,
        exact_share: float = 0.5,
        exact_nodes: int = EXACT_NODES,
    ) -> list[Tour]:
        """The ``keep`` best distinct tours found before ``stop`` ends the search, shortest first.

        ``stop``: a stopping criterion (``planners/stop/``), called once per
        round of the iterated local search, or a number of seconds
        (:class:`MaxRuntime`). The close-enough branch-and-bound
        (``bound.close_enough_bound``, with the search's best as its upper
        bound) then runs for ``exact_share`` of the time of a time-bounded
        search, or for ``exact_nodes`` nodes of a work-bounded one (0: not at
        all); its best complete solution, when it finds one, joins the pool.
        Under a work bound (no clock in ``stop``) the same input gives the
        same tours under any load.
        """
        from mauav.planners.bound import close_enough_bound

        stop = MaxRuntime(float(stop)) if isinstance(stop, int | float) else stop
        t0 = time.perf_counter()
        deadline = stop.deadline
        self.by_work = stop.bounded_by_work
        if self.k <= EXHAUSTIVE_MAX:
            return self.exhaustive()
        share = 0.0 if self.by_work else exact_share
        walk = 1.0 - share - (FINAL_SHARE if self.large else 0.0)
        local_deadline = t0 + walk * (deadline - t0) if math.isfinite(deadline) else math.inf
        pool = self._iterated_local_search(stop, local_deadline)
        best = min(pool.values(), key=lambda t: t.length_m)
        if self.large:  # the windows once, on the walk's best tour, at the end
            best = self.improve(best, deadline)
            pool.setdefault(tuple(best.order), best)
        remaining = deadline - time.perf_counter()
        exact = self.k > 2 and (exact_nodes > 0 if self.by_work else exact_share > 0 and remaining > 0)
        if exact:
            exact = close_enough_bound(
                self.bd,
                self.start,
                self.radii,
                remaining,
                best.length_m + 1e-3,
                closed=self.closed,
                max_nodes=exact_nodes if self.by_work else None,
            )
            if exact.best_sequence is not None:
                tour = self.complete(exact.best_sequence, exact.best_visits_xy_m)
                finish = math.inf if self.by_work else time.perf_counter() + 0.2 * (deadline - t0)
                tour = self.improve(tour, finish)
                pool.setdefault(tuple(tour.order), tour)
        return sorted(pool.values(), key=lambda t: t.length_m)[:keep]

    def exhaustive(self) -> list[Tour]:
        """Every order, placed exactly, shortest first (for K <= EXHAUSTIVE_MAX)."""
        orders = np.array(list(itertools.permutations(range(self.k))), dtype=int).reshape(-1, self.k)
        q, lengths = self._place_batch(*self._orders_batch(orders))
        return [Tour(orders[i], q[i, : self.k], float(lengths[i])) for i in np.argsort(lengths)]

    def _kick(
        self, kind: int, current: Tour, pool: dict[tuple[int, ...], Tour], tsp_time: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The perturbation of a round of the iterated local search, by ``kind`` (the round mod 4): an order
        and its starting visit points. 0: ruin and recreate a region; 1: a tour over the visit points,
        jittered; 2: a large instance's recombination with one of the ``ELITE`` best tours found, else as
        0; 3: a large instance's string removal, else a double bridge."""
        if kind == 2 and self.large:
            elite = sorted(pool.values(), key=lambda t: t.length_m)[:ELITE]
            elite = [t for t in elite if not np.array_equal(t.order, current.order)]
            if elite:
                moved = self.recombine(current, elite[int(self.rng.integers(len(elite)))])
                return moved.order, moved.visits_xy_m
        if kind in (0, 2):
            moved = self.ruin_and_recreate(current)
            return moved.order, moved.visits_xy_m
        if kind == 3 and self.large:
            moved = self.ruin_string(current)
            return moved.order, moved.visits_xy_m
        if kind == 1:
            scale = self.radii[current.order][:, None] * self.rng.uniform(0.1, 1.0)
            jitter = self.rng.uniform(-1.0, 1.0, (self.k, 2)) * scale
            pts = np.clip(current.visits_xy_m + jitter, 0.0, self.side)
            order = current.order[self._tour_over(pts, tsp_time)]
        else:
            order = self._double_bridge(current.order)
        pos = {int(b): i for i, b in enumerate(current.order)}
        return order, current.visits_xy_m[[pos[int(b)] for b in order]]

    def _iterated_local_search(self, stop: StoppingCriterion, deadline: float) -> dict[tuple[int, ...], Tour]:
        t0 = time.perf_counter()
        time_limit_s = deadline - t0  # inf under a work bound
        first_time = float(np.clip(0.02 * self.k, 0.05, 2.0))
        tsp_time = float(np.clip(0.002 * self.k, 0.02, 0.5))  # a re-sequencing round starts near a good order
        # several starts, each improved for at most START_SHARE of the time; the best walks on
        starts = [
            self.insertion_start,
            lambda: self.place(self._tour_over(self.bd, first_time, first=True)),
            lambda: self.place(self._tour_over(self.bd, first_time, self.radii)),
        ]
        if self.large:
            starts.insert(1, self.cover_start)
        pool: dict[tuple[int, ...], Tour] = {}
        for make in starts:
            if time.perf_counter() < deadline or not pool:
                finish = min(deadline, time.perf_counter() + START_SHARE * time_limit_s)
                tour = self.improve(make(), finish, thorough=not self.large)  # windows: in ``run``
                # (under a work bound each start is improved to its local optimum)
                pool.setdefault(tuple(tour.order), tour)
        best = current = min(pool.values(), key=lambda t: t.length_m)
        rounds = 0
        while self.k > 2 and time.perf_counter() < deadline and not stop(best.length_m):
            rounds += 1
            order, q0 = self._kick(rounds % 4, current, pool, tsp_time)
            dirty = self.changed_positions(current.order, order)
            cand = self.improve(self.place(order, q0), deadline, dirty, thorough=not self.large)
            pool.setdefault(tuple(cand.order), cand)
            # the walk may step to a slightly longer tour (it escapes a local optimum that way)
            if cand.length_m < current.length_m * (1.0 + ACCEPT_WORSE):
                current = cand
            if cand.length_m < best.length_m - 1e-4:
                best = cand
            if rounds % RESTART_EVERY == 0:
                current = best
        return pool
