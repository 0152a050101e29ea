"""Close-enough tours: exact placement, dual certificates, the branch-and-bound, exhaustive optima."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mauav.config import preset
from mauav.env import DataCollectionEnv, Layout
from mauav.physics.link import coverage_radius_m
from mauav.planners import PlannerOptions, lower_bound, plan_actions, plan_mission
from mauav.planners.bound import close_enough_bound
from mauav.planners.mission import MissionModel
from mauav.planners.placement import dual_lower_bound, path_lengths, place_batches
from mauav.planners.stop import MaxIterations
from mauav.policy import PlanPolicy, evaluate


def place(centres, start, radius, side=np.inf, iters=400):
    centres = np.asarray(centres, float)
    b, m, _ = centres.shape
    q, y = place_batches(
        centres, np.repeat(start[None], b, 0), np.full((b, m), radius), side, np.full(b, m), None, iters
    )
    return q, y


def test_one_disc_is_the_distance_minus_the_radius():
    q, y = place([[[30.0, 40.0]]], np.zeros(2), 10.0)
    assert path_lengths(np.zeros(2), q)[0] == pytest.approx(40.0, abs=1e-3)
    assert dual_lower_bound(np.zeros(2), np.array([[[30.0, 40.0]]]), 10.0, y, np.array([1]))[
        0
    ] == pytest.approx(40.0, abs=1e-3)


def test_two_discs_match_a_grid_search():
    # NumPy reference: the best pair of points on a fine polar grid of each disc
    rng = np.random.default_rng(3)
    start = np.zeros(2)
    for _ in range(3):
        p = rng.uniform(0, 100, (2, 2))
        r = 12.0
        ang = np.linspace(0, 2 * np.pi, 180, endpoint=False)
        rad = np.linspace(0, r, 13)
        grid = (rad[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], -1)[None]).reshape(-1, 2)
        a, b = p[0] + grid, p[1] + grid
        best = np.min(np.linalg.norm(a, axis=1)[:, None] + np.linalg.norm(a[:, None] - b[None], axis=-1))
        q, _ = place(p[None], start, r)
        got = path_lengths(start, q)[0]
        assert got <= best + 1e-3 and got >= best - 1.0  # the grid is coarser than the exact optimum


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 12), st.floats(1.0, 40.0))
def test_dual_bound_is_below_every_path_and_tight_at_the_optimum(seed, m, r):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, 200, (4, m, 2))
    start = np.zeros(2)
    q, y = place(centres, start, r)
    primal = path_lengths(start, q)
    dual = dual_lower_bound(start, centres, r, y, np.full(4, m))
    # float32 visit points may sit ~1e-5 m outside their discs, so the float32 path can be a hair short
    assert np.all(dual <= primal + 1e-3)
    assert np.all(dual >= primal * (1 - 2e-3) - 1e-2)
    # any duals give a valid bound, even random ones
    rand = dual_lower_bound(start, centres, r, rng.normal(size=y.shape), np.full(4, m))
    assert np.all(rand <= primal + 1e-3)


def exhaustive(bd, start, r, side):
    orders = np.array(list(itertools.permutations(range(len(bd)))))
    q, _ = place(bd[orders], start, r, side)
    return orders, q, path_lengths(start, q)


@pytest.mark.parametrize("k", [3, 4, 5, 6])
def test_branch_and_bound_proves_the_exhaustive_optimum(k):
    rng = np.random.default_rng(k)
    bd = rng.uniform(0, 200, (k, 2))
    start = np.zeros(2)
    _, _, lengths = exhaustive(bd, start, 20.0, np.inf)
    result = close_enough_bound(bd, start, 20.0, 10.0)
    assert result.proved_optimal
    assert result.lower_m <= lengths.min() + 1e-6
    assert result.lower_m >= lengths.min() * (1 - 1e-3)


def layout_of(xy, mbit=0.3):
    xy = np.asarray(xy, np.float32)
    return Layout(bd_xy_m=xy, data_bits=np.full(len(xy), mbit * 1e6, np.float32))


def fly(config, layout, antenna, plan):
    env = DataCollectionEnv(config.scenario.num_bds, antenna)
    params = env.make_params(config, layout=layout)
    return evaluate(PlanPolicy("planner", plan_actions(config, layout, antenna, plan)), env, [params])[0][1]


@pytest.mark.parametrize("antenna", ["ma", "fpa"])
@pytest.mark.parametrize("k", [3, 5, pytest.param(6, marks=pytest.mark.slow)])  # 6: the same check, larger
def test_planner_matches_exhaustive_search_on_tiny_instances(antenna, k):
    rng = np.random.default_rng(10 + k)
    config = preset("paper").with_overrides({"scenario.num_bds": k})
    side = float(config.scenario.side_m)
    # clustered so that discs overlap and hover points share BDs
    bd = np.clip(rng.normal(100, 35 if antenna == "ma" else 60, (k, 2)), 0, side)
    layout = layout_of(bd)
    r, _, _ = coverage_radius_m(config, antenna)
    start = np.zeros(2)
    orders, q, _ = exhaustive(bd, start, r - 2e-3, side)
    model = MissionModel(config, bd, np.asarray(layout.data_bits), start, antenna)
    best = min(model.mission_time(o, v) for o, v in zip(orders, q, strict=True))
    s = fly(config, layout, antenna, plan_mission(config, layout, antenna, PlannerOptions(time_limit_s=0.5)))
    assert s.all_read
    assert s.mission_time_s <= best + 1e-3


@settings(max_examples=4, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([3, 8]), st.sampled_from(["ma", "fpa"]))
def test_bound_is_below_every_plan(seed, k, antenna):
    rng = np.random.default_rng(seed)
    config = preset("paper").with_overrides({"scenario.num_bds": k})
    layout = layout_of(rng.uniform(0, 200, (k, 2)))
    s = fly(config, layout, antenna, plan_mission(config, layout, antenna, PlannerOptions(time_limit_s=0.3)))
    assert s.all_read
    bound = lower_bound(config, layout, antenna, time_limit_s=0.5, upper_m=s.distance_m)
    assert bound.mission_time_s <= s.mission_time_s + 1e-6
    assert bound.distance_m <= s.distance_m + 1e-6


@pytest.mark.parametrize("k", [7, pytest.param(8, marks=pytest.mark.slow)])  # K = 8: 42 s on 2 cores
def test_search_finds_the_exhaustive_shortest_tour(k):
    # above EXHAUSTIVE_MAX the general search runs (local search, re-sequencing, branch-and-bound)
    from mauav.planners.search import TourSearch

    rng = np.random.default_rng(100 + k)
    bd = rng.uniform(0, 200, (k, 2))
    start = np.zeros(2)
    _, _, lengths = exhaustive(bd, start, 7.17, 200.0)
    # bounded by work, not the clock: 30 kicks, then 20,000 branch-and-bound nodes prove the optimum,
    # so a loaded machine cannot make it miss
    tours = TourSearch(bd, start, 7.17, 200.0).run(MaxIterations(30))
    assert tours[0].length_m <= lengths.min() + 1e-3
