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
