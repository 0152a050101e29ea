"""A plan flown closed loop (``env.closed_loop``: plan + repair) and the clairvoyant reference
(``planners.clairvoyant``) under uncertainty."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mauav.config import ConfigError, preset
from mauav.env import Layout, layout_from_seed, make_env
from mauav.env.closed_loop import (
    PROBE_STEPS,
    approach_step_m,
    closed_loop_plan,
    detour_point,
    probe_point,
    spiral_offsets,
)
from mauav.env.rollout import rollout_actions
from mauav.env.uncertainty import (
    monte_carlo_closed_loop,
    monte_carlo_closed_loop_worlds,
    monte_carlo_plan,
    probe_steps,
    summarise_draws,
)
from mauav.physics.link import coverage_radius_m
from mauav.planners.base import PlannerOptions, hover_actions
from mauav.planners.clairvoyant import clairvoyant_draws
from mauav.planners.planner import nearest_neighbour_plan, plan_mission
from mauav.units import BITS_PER_MBIT


def test_the_spiral_starts_at_the_centre_and_covers_its_rings_nearest_first():
    pts = spiral_offsets(3)
    assert len(pts) == 37 and np.all(pts[0] == 0)
    radii = np.hypot(pts[:, 0], pts[:, 1])
    assert np.all(np.diff(radii) >= -1e-6) and radii.max() == pytest.approx(3.0)
    gaps = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1)) + np.eye(len(pts)) * 9
    assert gaps.min() == pytest.approx(1.0, abs=1e-5)  # a unit lattice


@pytest.mark.parametrize("antenna", ["ma", "fpa"])
def test_without_uncertainty_the_closed_loop_flies_the_plan_to_the_last_bit(antenna):
    config = preset("paper").with_overrides({"scenario.num_bds": 8})
    layout = layout_from_seed(4, config.scenario)
    plan = nearest_neighbour_plan(config, layout, antenna)
    env, params = make_env(config, antenna, layout)
    radii = coverage_radius_m(config, antenna)[0]
    results = monte_carlo_closed_loop(
        env, params, closed_loop_plan(plan.actions, plan.trajectory.served), radii, jax.random.PRNGKey(0), 4
    )
    assert (results.mission_time_s == np.float32(plan.summary.mission_time_s)).all()
    assert results.read.all() and (results.repairs == 0).all()
    assert (results.steps == len(plan.hover_xy_m)).all()


def far_off_world(offset_m):
    """One BD whose true position is ``offset_m`` [m] east of its nominal one; the FPA."""
    config = preset("paper").with_overrides({"scenario.num_bds": 1, "mdp.max_steps": 60})
    nominal = Layout(bd_xy_m=np.array([[100.0, 100.0]]), data_bits=np.array([0.3 * BITS_PER_MBIT]))
    env, params = make_env(config, "fpa", nominal)
    truth = dataclasses.replace(nominal, bd_xy_m=np.array([[100.0 + offset_m, 100.0]], np.float32))
    worlds = jax.tree.map(lambda leaf: jnp.asarray(leaf)[None], truth)
    actions = hover_actions(config, np.array([[100.0, 100.0]]), np.zeros(1), np.zeros(1))
    return config, env, params, actions, worlds


def test_a_bd_far_from_its_nominal_position_is_found_by_the_repair_spiral():
    """Beyond the readable radius of its nominal position, only the spiral's points can read the BD: the
    open-loop plan leaves it unread; the closed loop reads it after the approach and some spiral points."""
    config, env, params, actions, worlds = far_off_world(offset_m=12.0)
    r = float(coverage_radius_m(config, "fpa")[0])
    assert 12.0 > r  # the nominal hover point cannot read it
    _, open_loop = rollout_actions(env, params.replace(layout=jax.tree.map(lambda x: x[0], worlds)), actions)
    assert not open_loop.all_read
    served = np.ones((1, 1), bool)  # the plan expects its one point to read the BD
    plan = closed_loop_plan(actions, served)
    results = monte_carlo_closed_loop_worlds(env, params, plan, np.array([r]), worlds, None, 60)
    assert results.read.all() and results.repairs[0] >= 2 and results.steps[0] == results.repairs[0] + 1
    # the UAV never learns the true position: a BD a little closer is found in no more steps
    _, _, params2, _, worlds2 = far_off_world(offset_m=8.0)
    closer = monte_carlo_closed_loop_worlds(env, params2, plan, np.array([r]), worlds2, None, 60)
    assert closer.read.all() and closer.steps[0] <= results.steps[0]


def _gap_steps(point, centre, radius, step):
    """NumPy: how far outside the disc (``centre``, ``radius``) ``point`` lies, in ``step``s."""
    return (np.hypot(*(np.asarray(point, np.float64) - centre)) - radius) / step


@pytest.mark.parametrize("margin_steps", [0.0, 2.0])
def test_probes_sit_on_the_leg_at_each_whole_step_outside_the_disc(margin_steps):
    """A leg toward a plan point on a BD's disc (or ``margin_steps`` inside it): the probes are on the leg,
    each where the gap first falls to 5, 4, ... steps, down to the last above the plan point's; another BD
    not in the mask is ignored; an empty mask has none."""
    centre, radius, step = np.array([110.0, 5.0]), 20.0, 2.0
    centres = jnp.asarray([centre, [0.0, 60.0]], jnp.float32)
    radii, steps = jnp.asarray([radius, 20.0]), jnp.asarray([step, step])
    mask = jnp.asarray([True, False])
    # the plan point: on the line toward the centre, margin_steps inside the disc
    target = centre + (radius - margin_steps * step) * np.array([-1.0, 0.0])
    here = np.array([0.0, 5.0])
    got = []
    for _ in range(12):
        q, useful = probe_point(jnp.asarray(here), jnp.asarray(target), centres, radii, steps, mask, 5)
        if not bool(useful):
            break
        q = np.asarray(q, np.float64)
        assert q[1] == pytest.approx(5.0, abs=1e-4) and here[0] < q[0] < target[0]  # on the leg, ahead
        got.append(_gap_steps(q, centre, radius, step))
        here = q
    want = np.arange(5, -margin_steps, -1.0)  # 5 ... 1 (on the disc) or 5 ... -1 (two steps inside)
    np.testing.assert_allclose(got, want, atol=1e-3)
    assert all(g <= w + 1e-4 for g, w in zip(got, want, strict=True))  # never short of the level
    _, useful = probe_point(
        jnp.asarray([0.0, 5.0]), jnp.asarray(target), centres, radii, steps, jnp.zeros(2, bool), 5
    )
    assert not bool(useful)


def test_a_bd_closer_than_its_nominal_position_is_read_at_a_probe_on_the_way():
    """FPA, one BD 3 m closer to the start than its nominal position: with probes the UAV reads it on the
    way, before the plan point, and its mission is shorter; without, it flies to the plan point."""
    config, env, params, actions, worlds = far_off_world(offset_m=-3.0)
    r = float(coverage_radius_m(config, "fpa")[0])
    plan = closed_loop_plan(actions, np.ones((1, 1), bool))
    plain = monte_carlo_closed_loop_worlds(env, params, plan, np.array([r]), worlds, None, 60, probes=0)
    probing = monte_carlo_closed_loop_worlds(env, params, plan, np.array([r]), worlds, None, 60, probes=5)
    assert plain.read.all() and probing.read.all() and plain.steps[0] == 1
    assert probing.mission_time_s[0] < plain.mission_time_s[0] - 0.1
    assert (probing.repairs == 0).all()
    # a BD beyond the radius of the plan point is not read at a probe on the way: the repair reads it
    config, env, params, actions, worlds = far_off_world(offset_m=12.0)
    away = monte_carlo_closed_loop_worlds(env, params, plan, np.array([r]), worlds, None, 60, probes=5)
    assert away.read.all() and away.repairs[0] >= 1


@pytest.mark.parametrize("steps", [5, 16, 17, 33])
def test_the_step_limit_holds_inside_a_block_of_decisions(steps):
    """Decisions run in blocks (``DECISION_BLOCK``); a limit inside a block still ends the flight there."""
    config, env, params, actions, worlds = far_off_world(offset_m=32.0)
    r = float(coverage_radius_m(config, "fpa")[0])
    plan = closed_loop_plan(actions, np.ones((1, 1), bool))
    short = monte_carlo_closed_loop_worlds(env, params, plan, np.array([r]), worlds, None, steps, probes=0)
    full = monte_carlo_closed_loop_worlds(env, params, plan, np.array([r]), worlds, None, 60, probes=0)
    assert full.read.all() and full.steps[0] > 33  # the BD needs more decisions than any limit here
    assert short.steps[0] == steps and not short.read.any()


def test_probes_are_on_by_default_only_where_a_read_can_fail():
    base = preset("paper")
    assert probe_steps(base) == 0
    assert probe_steps(base.with_overrides({"scenario.position_error_m": 1.0})) == PROBE_STEPS
    assert probe_steps(base.with_overrides({"radio.shadowing_db": 4.0})) == PROBE_STEPS
    assert probe_steps(base, 3) == 3
    for bad in (-1, 1.5, True):
        with pytest.raises(ConfigError, match="probes"):
            probe_steps(base, bad)


def test_a_repair_step_moves_half_a_sigma_and_a_fiftieth_of_the_radius():
    assert approach_step_m(2.0, np.array([36.0, 7.0])) == pytest.approx([1.0 + 0.72, 1.0 + 0.14])
    assert approach_step_m(0.0, np.array([36.0])) == pytest.approx([0.72])


def _arc_reference(a, b, centre, radius, facing, spread, n=20001):
    """NumPy: the leg a -> x -> b's shortest over x on the arc (dense angles), and whether the segment ab
    meets the disc through the arc."""
    middle = np.arctan2(facing[1], facing[0])
    phi = middle + np.linspace(-spread, spread, n)
    x = centre + radius * np.stack([np.cos(phi), np.sin(phi)], -1)
    legs = np.hypot(*(x - a).T) + np.hypot(*(x - b).T)
    t = np.linspace(0, 1, 20001)[:, None]
    on_seg = a + t * (b - a)
    hits = np.hypot(*(on_seg - centre).T) <= radius
    return legs.min(), x[legs.argmin()], on_seg[hits.argmax()] if hits.any() else None


@pytest.mark.parametrize(
    "a, b, enters",
    [
        ((0.0, 0.0), (40.0, 3.0), False),  # passes beside the disc: the leg bends to the arc's end
        (
            (-3.946, -7.018),
            (15.211, -12.765),
            False,
        ),  # facing the arc's middle: its best point inside the arc
        ((0.0, 0.0), (0.0, 30.0), False),  # into the disc, but beside the arc
        ((-10.0, 0.0), (30.0, 10.0), True),  # enters the disc through the arc: no detour
    ],
)
def test_a_repair_point_is_the_arc_s_point_of_the_shortest_leg(a, b, enters):
    a, b = np.array(a), np.array(b)
    centre, radius, facing, spread = np.array([20.0, 38.0]), 36.0, np.array([-0.3, -1.0]), 0.25
    facing = facing / np.hypot(*facing)
    got = np.asarray(
        detour_point(jnp.asarray(a), jnp.asarray(b), jnp.asarray(centre), radius, jnp.asarray(facing), spread)
    )
    best, _, entry = _arc_reference(a, b, centre, radius, facing, spread)
    leg = np.hypot(*(got - a)) + np.hypot(*(got - b))
    angle = np.arctan2(*(got - centre)[::-1]) - np.arctan2(facing[1], facing[0])
    assert abs(np.mod(angle + np.pi, 2 * np.pi) - np.pi) <= spread + 1e-5  # on the arc
    assert np.hypot(*(got - centre)) == pytest.approx(radius, abs=1e-3)  # on the circle
    through_arc = entry is not None and bool(
        abs(
            np.mod(np.arctan2(*(entry - centre)[::-1]) - np.arctan2(*facing[::-1]) + np.pi, 2 * np.pi) - np.pi
        )
        <= spread
    )
    assert through_arc == enters
    if enters:
        np.testing.assert_allclose(got, entry, atol=0.05)  # where the leg enters the disc
        assert leg == pytest.approx(np.hypot(*(b - a)), abs=1e-3)
    else:
        assert leg == pytest.approx(best, abs=1e-4)
    # a disc of radius 0 (a spiral point) is its centre
    np.testing.assert_allclose(
        detour_point(jnp.asarray(a), jnp.asarray(b), jnp.asarray(centre), 0.0, jnp.asarray(facing), spread),
        centre,
        atol=1e-5,
    )


@pytest.mark.parametrize(
    "overrides",
    [
        {"scenario.position_error_m": 1.0},
        {"radio.shadowing_db": 4.0, "radio.los_state": "drawn"},
    ],
)
def test_the_closed_loop_reads_every_bd_where_the_open_loop_plan_fails(overrides):
    """FPA, K = 6: position error of 1 m (a seventh of the radius) or 4 dB shadowing with a drawn LoS state."""
    base = preset("paper").with_overrides({"scenario.num_bds": 6})
    layout = layout_from_seed(2, base.scenario)
    plan = plan_mission(base, layout, "fpa", PlannerOptions(max_rounds=3))
    config = base.with_overrides(overrides)
    env, params = make_env(config, "fpa", layout)
    key, draws, steps = jax.random.PRNGKey(7), 300, 50
    open_loop = summarise_draws(monte_carlo_plan(env, params, plan.actions, key, draws, steps))
    radii = coverage_radius_m(base, "fpa")[0]
    flight = closed_loop_plan(plan.actions, plan.trajectory.served)
    closed = summarise_draws(monte_carlo_closed_loop(env, params, flight, radii, key, draws, steps))
    assert open_loop["complete_share"] < 0.9
    assert closed["complete_share"] == 1.0 and closed["repairs_mean"] > 0
    # repairs cost time, true positions off the plan's path can save some: the mean stays near the plan's
    assert closed["mission_time_s_mean"] == pytest.approx(plan.summary.mission_time_s, rel=0.25)


def test_the_clairvoyant_planner_without_uncertainty_is_the_planner_and_with_it_beats_the_closed_loop():
    """FPA, K = 4 (the search is exhaustive): told the true positions, the planner is never slower than
    the closed loop on the same draw (a 1% tolerance: the planner minimises the tour and then the mission
    time; with position error alone nothing it plans can fail)."""
    base = preset("paper").with_overrides({"scenario.num_bds": 4})
    layout = layout_from_seed(1, base.scenario)
    options = PlannerOptions(max_rounds=3)
    plan = plan_mission(base, layout, "fpa", options)
    key = jax.random.PRNGKey(3)
    same, seconds = clairvoyant_draws(base, layout, "fpa", key, 2, options)
    assert (same.mission_time_s == np.float32(plan.summary.mission_time_s)).all() and len(seconds) == 2
    config = base.with_overrides({"scenario.position_error_m": 1.5})
    env, params = make_env(config, "fpa", layout)
    draws, steps = 6, 50
    told, _ = clairvoyant_draws(config, layout, "fpa", key, draws, options, steps)
    flight = closed_loop_plan(plan.actions, plan.trajectory.served)
    closed = monte_carlo_closed_loop(
        env, params, flight, coverage_radius_m(base, "fpa")[0], key, draws, steps
    )
    assert told.read.all() and closed.read.all() and (told.repairs == 0).all()
    assert (told.mission_time_s <= 1.01 * closed.mission_time_s).all()


def test_plan_draws_reports_open_closed_and_clairvoyant_on_the_same_draws():
    from click.testing import CliRunner

    from mauav.cli import main

    # the layout, error, draws and work bound of the clairvoyant test above: the same compiled flights
    args = ["plan", "--layout-seed", "1", "--antenna", "fpa", "--set", "scenario.num_bds=4",
            "--set", "scenario.position_error_m=1.5", "--max-rounds", "3"]  # fmt: skip
    result = CliRunner().invoke(main, [*args, "--draws", "6", "--clairvoyant", "--json"])
    assert result.exit_code == 0, result.output
    import json

    methods = json.loads(result.output)["monte_carlo"]
    assert list(methods) == [
        "open loop",
        "closed loop (plan + repair)",
        "clairvoyant planner (told the true positions)",
    ]
    assert all(m["draws"] == 6 for m in methods.values())
    assert methods["closed loop (plan + repair)"]["complete_share"] == 1.0
    assert methods["clairvoyant planner (told the true positions)"]["planning_time_s_mean"] > 0
    text = CliRunner().invoke(main, [*args, "--draws", "6"])  # the same draws: the same compiled flights
    assert (
        text.exit_code == 0 and "closed loop (plan + repair)" in text.output and "repair steps" in text.output
    )
    lonely = CliRunner().invoke(main, [*args, "--clairvoyant"])
    assert lonely.exit_code != 0 and "--clairvoyant needs --draws N" in lonely.output
    many = CliRunner().invoke(main, ["plan", "--layout-seeds", "0:2", "--draws", "5", "--out", "x.jsonl"])
    assert many.exit_code != 0 and "--draws is for one layout" in many.output


def test_one_draw_is_saved_with_its_true_and_nominal_positions_and_viewed(tmp_path):
    """``simulate --draws N --draw-trajectory I --save-trajectory F``: draw I's closed-loop flight, the same
    mission as that draw in the Monte Carlo, with the nominal positions and the failed reads, in the viewer."""
    import json

    from click.testing import CliRunner

    from mauav.cli import main

    cfg = preset("paper").with_overrides({"scenario.num_bds": 6, "scenario.position_error_m": 5.0})
    layout = layout_from_seed(2, cfg.scenario)
    env, params = make_env(cfg, "fpa", layout)
    nominal = nearest_neighbour_plan(cfg, layout, "fpa")
    flight = closed_loop_plan(nominal.actions, nominal.trajectory.served)
    radii = coverage_radius_m(cfg, "fpa")[0]
    mc = monte_carlo_closed_loop(env, params, flight, radii, jax.random.PRNGKey(4), 8)
    index = int(np.flatnonzero(mc.repairs > 0)[0])  # a draw with a failed read (5 m against 7 m)
    plan = tmp_path / "plan.json"
    config = ["--set", "scenario.num_bds=6", "--antenna", "fpa", "--layout-seed", "2"]
    made = CliRunner().invoke(
        main, ["plan", *config, "--method", "nearest", "--save-plan", str(plan), "--json"]
    )
    assert made.exit_code == 0, made.output
    world = ["--set", "scenario.position_error_m=5", "--draws", "8", "--draw-seed", "4"]
    draw = tmp_path / "draw.json"
    args = ["simulate", "--plan", str(plan), *config, *world, "--save-trajectory", str(draw)]
    result = CliRunner().invoke(main, [*args, "--draw-trajectory", str(index), "--json"])
    assert result.exit_code == 0, result.output
    saved = json.loads(draw.read_text())
    t = saved["trajectory"]
    assert np.asarray(t["nominal_bd_xy_m"]).shape == (6, 2) and t["nominal_bd_xy_m"] != t["bd_xy_m"]
    assert saved["summary"]["all_read"] and f"draw {index} of 8" in saved["method"]
    assert all(1 <= s <= saved["summary"]["steps"] and 0 <= b < 6 for s, b in t["failed_reads"])
    assert len(t["failed_reads"]) >= 1
    # the saved flight is that draw's closed-loop mission in the Monte Carlo
    assert saved["summary"]["mission_time_s"] == pytest.approx(mc.mission_time_s[index], abs=1e-4)
    page = tmp_path / "draw.html"
    viewed = CliRunner().invoke(main, ["view", str(draw), "--out", str(page)])
    assert viewed.exit_code == 0, viewed.output
    html_text = page.read_text()
    assert html_text.count('class="bd-nominal"') == 6 and 'class="failed-read"' in html_text
    assert "nominal positions" in html_text
    bad = CliRunner().invoke(main, [*args, "--draw-trajectory", "8"])
    assert bad.exit_code != 0 and "--draw-trajectory 8 is invalid" in bad.output
    lonely = CliRunner().invoke(main, ["simulate", "--plan", str(plan), *config, "--draw-trajectory", "1"])
    assert lonely.exit_code != 0 and "needs --draws N and --save-trajectory FILE" in lonely.output
