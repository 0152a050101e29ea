"""Planner and lower bound: known optima, feasibility, bound <= plan, better than nearest neighbour."""

import dataclasses
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from mauav.cli import main
from mauav.config import preset
from mauav.env import DataCollectionEnv, Layout, layout_from_seed
from mauav.planners import (
    PlannerOptions,
    lower_bound,
    nearest_neighbour_plan,
    plan_actions,
    plan_mission,
    refine_plan,
)
from mauav.planners.tour import local_search_order, open_tour, path_length, pyvrp_available
from mauav.policy import PlanPolicy, evaluate


def layout_of(xy, mbit=0.3):
    xy = np.asarray(xy, np.float32)
    return Layout(bd_xy_m=xy, data_bits=np.full(len(xy), mbit * 1e6, np.float32))


def config_for(k, **over):
    return preset("paper").with_overrides({"scenario.num_bds": k, **over})


QUICK = PlannerOptions(time_limit_s=0.5)


def fly(config, layout, antenna, plan):
    env = DataCollectionEnv(config.scenario.num_bds, antenna)
    params = env.make_params(config, layout=layout)
    policy = PlanPolicy("planner", plan_actions(config, layout, antenna, plan))
    return evaluate(policy, env, [params])[0][1]


def test_cluster_readable_from_one_place_is_read_without_detour():
    xy = [[100, 100], [105, 100], [100, 106], [96, 97]]
    config, layout = config_for(4), layout_of(xy)
    plan = plan_mission(config, layout, "ma", QUICK)
    s = fly(config, layout, "ma", plan)
    assert s.all_read
    # the cover planner reads all four from one hover point (and turns between them); the
    # mission-time planner may stop several times on the same straight line and turn less
    cover = fly(config, layout, "ma", plan_mission(config, layout, "ma", PlannerOptions(method="cover")))
    assert cover.hover_points == 1 and s.mission_time_s <= cover.mission_time_s + 1e-4
    # the tour is at most |centre| - r + the cluster's spread (36.06 m radius), at least the bound
    centre = math.hypot(100, 100)
    assert s.distance_m == pytest.approx(
        path_length(np.zeros(2), plan.hover_xy_m, np.arange(len(plan.hover_xy_m))), rel=1e-5
    )
    assert lower_bound(config, layout, "ma").distance_m - 1e-6 <= s.distance_m <= centre - 36.06 + 8.0


def test_fpa_on_a_line_reaches_the_optimum():
    # BDs on the bottom edge, 40 m apart: the best open path runs along the edge and stops
    # 7.17 m (the FPA's radius) short of the last BD: 180 - 7.17 = 172.83 m
    xy = [[20, 0], [60, 0], [100, 0], [140, 0], [180, 0]]
    config, layout = config_for(5), layout_of(xy)
    plan = plan_mission(config, layout, "fpa", QUICK)
    s = fly(config, layout, "fpa", plan)
    assert s.all_read and s.hover_points == 5
    assert s.distance_m == pytest.approx(172.83, abs=0.05)
    bound = lower_bound(config, layout, "fpa")
    assert bound.distance_m <= s.distance_m + 1e-6


def test_fpa_visits_every_separated_bd():
    xy = [[30, 40], [150, 20], [90, 170], [180, 180], [20, 120]]
    config, layout = config_for(5), layout_of(xy)
    plan = plan_mission(config, layout, "fpa", QUICK)
    s = fly(config, layout, "fpa", plan)
    assert s.all_read and s.hover_points == 5 and len(plan.hover_xy_m) == 5
    # every hover point lies within the FPA radius of its BD
    d = np.linalg.norm(plan.hover_xy_m[:, None] - np.asarray(xy)[None], axis=-1).min(axis=0)
    assert (d <= 7.2).all()


@pytest.mark.parametrize("antenna", ["ma", pytest.param("fpa", marks=pytest.mark.slow)])
def test_random_layouts_feasible_bound_below_and_better_than_nearest_neighbour(antenna):
    config = preset("paper")
    plans, nns = [], []
    for seed in range(3):
        layout = layout_from_seed(seed, config.scenario)
        s = fly(config, layout, antenna, plan_mission(config, layout, antenna, QUICK))
        n = fly(config, layout, antenna, nearest_neighbour_plan(config, layout, antenna))
        assert s.all_read and n.all_read
        bound = lower_bound(config, layout, antenna, time_limit_s=0.5, upper_m=s.distance_m)
        assert bound.mission_time_s <= s.mission_time_s and bound.mission_time_s <= n.mission_time_s
        plans.append(s.mission_time_s)
        nns.append(n.mission_time_s)
    assert np.mean(plans) < np.mean(nns)
    assert all(p <= q * 1.02 for p, q in zip(plans, nns, strict=True))


def test_built_in_tour_fallback_matches_brute_force():
    import itertools

    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 100, (7, 2))
    start = np.zeros(2)
    best = min(path_length(start, pts, np.array(p)) for p in itertools.permutations(range(7)))
    local = local_search_order(start, pts)
    assert sorted(local.tolist()) == list(range(7))
    assert path_length(start, pts, local) <= best * 1.05
    auto = open_tour(start, pts, time_limit_s=0.2)
    assert path_length(start, pts, auto) <= best * 1.05


def test_planner_without_pyvrp_still_reads_everything():
    config = preset("paper")
    layout = layout_from_seed(5, config.scenario)
    plan = plan_mission(config, layout, "ma", PlannerOptions(solver="local", time_limit_s=0.5))
    assert fly(config, layout, "ma", plan).all_read


@pytest.mark.skipif(not pyvrp_available(), reason="PyVRP not installed")
def test_pyvrp_tour_is_a_permutation():
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 200, (25, 2))
    order = open_tour(np.zeros(2), pts, time_limit_s=0.2, solver="pyvrp")
    assert sorted(order.tolist()) == list(range(25))


def test_unreadable_configuration_is_a_clear_error():
    config = preset("linear-griffin")
    layout = layout_from_seed(0, config.scenario)
    with pytest.raises(ValueError, match="can read no BD"):
        plan_mission(config, layout, "fpa", QUICK)


def test_plan_cli(tmp_path):
    out = tmp_path / "plan.json"
    result = CliRunner().invoke(
        main,
        [
            "plan",
            "--layout-seed",
            "0",
            "--json",
            "--save-plan",
            str(out),
            "--time-limit",
            "1",
            "--bound-time",
            "1",
        ],
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["summary"]["all_read"] and 0 <= data["gap"] < 2
    assert data["lower_bound_s"] <= data["summary"]["mission_time_s"]
    sim = CliRunner().invoke(main, ["simulate", "--plan", str(out), "--layout-seed", "0", "--json"])
    assert json.loads(sim.output)["mission_time_s"] == pytest.approx(
        data["summary"]["mission_time_s"], rel=1e-5
    )
    for value in ("0", "nan", "inf", "-1"):
        bad = CliRunner().invoke(main, ["plan", "--layout-seed", "0", "--time-limit", value])
        assert bad.exit_code != 0 and "--time-limit" in bad.output, value


def test_cover_method_still_plans():
    config = preset("paper")
    layout = layout_from_seed(2, config.scenario)
    plan = plan_mission(config, layout, "ma", PlannerOptions(method="cover", time_limit_s=0.5))
    assert plan.method == "cover" and fly(config, layout, "ma", plan).all_read
    with pytest.raises(ValueError, match="method"):
        plan_mission(config, layout, "ma", PlannerOptions(method="nope"))


def test_more_hover_points_than_the_step_limit_falls_back_to_the_cover_plan():
    xy = [[20, 0], [60, 0], [100, 0], [140, 0], [180, 0]]
    config, layout = config_for(5, **{"mdp.max_steps": 4}), layout_of(xy)
    plan = plan_mission(config, layout, "ma", QUICK)
    assert len(plan.hover_xy_m) <= 4 and plan.method == "cover"
    assert fly(config, layout, "ma", plan).all_read


def test_refining_a_plan_keeps_every_read_and_lowers_its_mission_time():
    config = config_for(12)
    layout = layout_from_seed(3, config.scenario)
    nn = nearest_neighbour_plan(config, layout, "ma")  # hovers over the BDs: room to move
    before = fly(config, layout, "ma", nn)
    refined = refine_plan(config, layout, "ma", nn, time_limit_s=600.0, max_passes=1)  # bounded by work
    after = fly(config, layout, "ma", refined)
    assert before.all_read and after.all_read
    assert after.mission_time_s < before.mission_time_s - 0.5
    assert refined.planning_time_s >= nn.planning_time_s
    # a plan that misses a BD is not the refinement's to mend: it comes back as it was
    partial = dataclasses.replace(
        nn, hover_xy_m=nn.hover_xy_m[:1], theta_init=nn.theta_init[:1], phi_init=nn.phi_init[:1]
    )
    assert refine_plan(config, layout, "ma", partial, time_limit_s=1.0) is partial


def test_refinement_candidates_never_leave_the_area():
    # a hover point at the left edge of a BD near the bottom edge: turned about the BD it went below
    # y = 0 (the benchmark's planner on a K = 30, L = 100 m layout planned a hover point at y = -1.8 m)
    from mauav.planners.mission import _candidates

    own, q = np.array([3.0, 0.5]), np.array([0.0, 0.5])
    cands = _candidates(q, own, np.array([0.0, 0.0]), np.array([10.0, 0.2]), 4.0, 100.0)
    assert len(cands) > 0
    assert np.all((cands >= 0.0) & (cands <= 100.0))
    assert np.all(np.linalg.norm(cands - own, axis=1) <= 4.0)
