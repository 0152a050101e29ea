"""The order search's moves for large instances (``planners/search.py``): 2-opt and relocation with
neighbour lists, and the set-cover start. Each is checked on a small instance with the size threshold
lowered, against what the move promises: a tour that touches every disc, each visit inside its disc,
never longer than the tour it started from."""

import numpy as np
import pytest

from mauav.planners import search
from mauav.planners.search import TourSearch


@pytest.fixture
def large_moves(monkeypatch):
    monkeypatch.setattr(search, "NEIGHBOUR_MOVES_FROM", 8)
    monkeypatch.setattr(search, "NEIGHBOURS", 4)


def _dense(k=30, seed=0, closed=True):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0.0, 100.0, (k, 2))
    return TourSearch(centres, np.array([50.0, 50.0]), 9.0, np.inf, iters=400, closed=closed)


def _assert_a_tour(ts: TourSearch, tour):
    assert sorted(tour.order.tolist()) == list(range(ts.k))
    inside = np.linalg.norm(tour.visits_xy_m - ts.bd[tour.order], axis=1) <= ts.radii[tour.order] + 1e-4
    assert inside.all()
    pts = np.vstack([ts.start[None], ts.polyline(tour.visits_xy_m)])
    assert tour.length_m == pytest.approx(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum(), rel=1e-6)


@pytest.mark.parametrize("closed", [True, False])
def test_two_opt_undoes_a_crossing(large_moves, closed):
    """Discs on a circle visited in order but with one stretch reversed (two crossing edges): 2-opt finds
    the circle again."""
    k = 16
    angle = 2 * np.pi * np.arange(k) / k
    centres = np.stack([50 + 40 * np.cos(angle), 50 + 40 * np.sin(angle)], axis=1)
    ts = TourSearch(centres, centres[0] + [0.0, -5.0], 1.0, np.inf, iters=400, closed=closed)
    circle = ts.place(np.arange(k))
    crossed = ts.place(np.concatenate([np.arange(4), np.arange(4, 10)[::-1], np.arange(10, k)]))
    assert crossed.length_m > circle.length_m + 1.0
    opened = ts.two_opt(crossed)
    assert opened is not None
    _assert_a_tour(ts, opened)
    assert opened.length_m == pytest.approx(circle.length_m, rel=1e-3)


def test_two_opt_says_none_at_a_local_optimum(large_moves):
    ts = _dense()
    tour = ts.place(np.arange(ts.k))
    while (better := ts.two_opt(tour)) is not None:
        assert better.length_m < tour.length_m
        tour = better
    assert ts.two_opt(tour) is None


def test_neighbour_relocation_moves_a_visit_next_to_its_neighbours(large_moves):
    """One disc visited far from its place: the neighbour-list round puts it back, shorter."""
    k = 12
    centres = np.stack([np.arange(k) * 20.0, np.zeros(k)], axis=1)
    ts = TourSearch(centres, np.array([-20.0, 0.0]), 2.0, np.inf, iters=400, closed=False)
    order = np.array([0, 1, 2, 4, 5, 6, 7, 8, 9, 10, 11, 3])  # disc 3 last: back and forth
    tour = ts.place(order)
    moved = ts._relocation_round(tour)
    assert moved is not None and moved.length_m < tour.length_m - 10.0
    _assert_a_tour(ts, moved)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_cover_start_touches_every_disc(large_moves, seed):
    ts = _dense(40, seed)
    tour = ts.cover_start()
    _assert_a_tour(ts, tour)
    improved = ts.improve(tour, float("inf"))
    _assert_a_tour(ts, improved)
    assert improved.length_m <= tour.length_m + 1e-9


def test_a_work_bounded_search_of_a_large_instance_repeats(large_moves):
    from mauav.planners.stop import MaxIterations

    first, second = (_dense(30, 3).run(MaxIterations(2), keep=1, exact_nodes=0)[0] for _ in range(2))
    np.testing.assert_array_equal(first.order, second.order)
    assert first.length_m == second.length_m


def _best_or_opt_gain(ts: TourSearch, tour) -> float:
    """The largest saving of one Or-opt move over the tour's current points (a run of 2 or 3 visits moved,
    either way round, into any edge it does not touch; an open tour's last visit stays), by brute force."""
    pts = np.vstack([ts.start[None], ts.polyline(tour.visits_xy_m)])
    last = len(pts) - 1

    def length(seq):
        return np.linalg.norm(np.diff(pts[seq], axis=0), axis=1).sum()

    base = length(np.arange(last + 1))
    best = 0.0
    for run in search.OR_OPT_RUNS:
        for s in range(0, last - run):
            piece = list(range(s + 1, s + run + 1))
            rest = [p for p in range(last + 1) if p not in piece]
            for e in range(last):
                if s <= e <= s + run:
                    continue
                at = rest.index(e) + 1  # after point e
                for p in (piece, piece[::-1]):
                    best = max(best, base - length(np.asarray(rest[:at] + p + rest[at:])))
    return best


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_or_opt_takes_at_least_the_best_run_move(monkeypatch, closed, seed):
    """With every disc a neighbour the Or-opt pass sees every move of a run of 2 or 3: its tour is at least
    the brute-force best move's saving shorter (the best move is applied first; later passes and the exact
    placement only shorten), and None means no move saves anything."""
    k = 11
    monkeypatch.setattr(search, "NEIGHBOUR_MOVES_FROM", 4)
    monkeypatch.setattr(search, "NEIGHBOURS", k - 1)
    rng = np.random.default_rng(seed)
    ts = TourSearch(
        rng.uniform(0, 100, (k, 2)), np.array([50.0, 50.0]), 4.0, np.inf, iters=400, closed=closed
    )
    tour = ts.place(rng.permutation(k))
    for _ in range(20):
        gain = _best_or_opt_gain(ts, tour)
        moved = ts.or_opt(tour)
        if moved is None:
            assert gain < 1e-6
            break
        assert gain > 1e-9
        _assert_a_tour(ts, moved)
        assert moved.length_m <= tour.length_m - gain + 1e-6
        tour = moved
    else:
        pytest.fail("or_opt kept finding moves")
    assert ts.or_opt(tour) is None


def test_or_opt_puts_a_run_back_in_its_place(large_moves):
    """Two discs of a line visited at the far end, reversed: Or-opt moves the pair back, shorter."""
    k = 12
    centres = np.stack([20.0 + np.arange(k) * 20.0, np.full(k, 10.0)], axis=1)  # inside the square [0, inf)^2
    ts = TourSearch(centres, np.array([0.0, 10.0]), 2.0, np.inf, iters=400, closed=True)
    order = np.array([0, 1, 2, 5, 6, 7, 8, 9, 10, 4, 3, 11])
    tour = ts.place(order)
    moved = ts.or_opt(tour)
    assert moved is not None and moved.length_m < tour.length_m - 10.0
    _assert_a_tour(ts, moved)


def test_recombination_removes_the_discs_of_the_edges_the_tours_do_not_share(large_moves):
    """Two tours that differ by one reversed stretch (8..12): only the discs at its ends (7, 8, 12, 13) have
    an edge the other tour lacks, so only they leave; the rest keep their order, and the child is a tour."""
    ts = _dense(24, 5)
    base = ts.place(np.arange(ts.k))
    other = ts.place(np.concatenate([np.arange(8), np.arange(8, 13)[::-1], np.arange(13, ts.k)]))
    kept = []
    recreate = ts.recreate
    ts.recreate = lambda sequence, visits: kept.append(list(sequence)) or recreate(sequence, visits)
    child = ts.recombine(base, other)
    assert kept == [[b for b in range(ts.k) if b not in (7, 8, 12, 13)]]
    _assert_a_tour(ts, child)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_string_removal_takes_out_consecutive_visits_only(large_moves, seed):
    """The string ruin leaves out 3 to max(5, K / 8) consecutive visits and keeps the rest in order; the
    recreated tour is a tour."""
    ts = _dense(40, seed)
    tour = ts.place(np.random.default_rng(seed).permutation(ts.k))
    kept = []
    recreate = ts.recreate
    ts.recreate = lambda sequence, visits: kept.append(list(sequence)) or recreate(sequence, visits)
    child = ts.ruin_string(tour)
    (sequence,) = kept
    positions = [int(np.flatnonzero(tour.order == b)[0]) for b in sequence]
    left = sorted(set(range(ts.k)) - set(positions))
    assert positions == sorted(positions)
    assert 3 <= len(left) <= max(5, ts.k // 8) and left == list(range(left[0], left[-1] + 1))
    _assert_a_tour(ts, child)
