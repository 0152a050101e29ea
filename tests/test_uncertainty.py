"""Missions under uncertainty (``env.uncertainty``): Monte Carlo worlds around a nominal layout."""

import jax
import numpy as np
import pytest
from click.testing import CliRunner

from mauav.cli import main
from mauav.config import ConfigError, preset
from mauav.env import Layout, layout_from_seed, make_env
from mauav.env.plan import plan_to_actions
from mauav.env.rollout import rollout_actions
from mauav.env.uncertainty import check_draws, draw_worlds, monte_carlo_plan, summarise_draws, uncertain
from mauav.physics.link import coverage_radius_m
from mauav.planners.base import hover_actions
from mauav.units import BITS_PER_MBIT


def one_bd(antenna="fpa", **overrides):
    config = preset("paper").with_overrides({"scenario.num_bds": 1, "mdp.max_steps": 3, **overrides})
    layout = Layout(bd_xy_m=np.array([[100.0, 100.0]]), data_bits=np.array([0.3 * BITS_PER_MBIT]))
    env, params = make_env(config, antenna, layout)
    return config, env, params


def test_without_uncertainty_every_draw_is_the_nominal_mission_to_the_last_bit():
    config = preset("paper")
    layout = layout_from_seed(3, config.scenario)
    env, params = make_env(config, "ma", layout)
    steps = [{"x_m": float(x), "y_m": float(y)} for x, y in np.asarray(layout.bd_xy_m)]
    actions = plan_to_actions(env, params, steps)
    _, nominal = rollout_actions(env, params, actions)
    assert not uncertain(config)
    results = monte_carlo_plan(env, params, actions, jax.random.PRNGKey(5), 16)
    assert (results.mission_time_s == np.float32(nominal.mission_time_s)).all()
    assert results.read.all() and summarise_draws(results)["complete_share"] == 1.0


@pytest.mark.parametrize("model", ["gaussian", "disc"])
def test_the_share_of_draws_read_matches_the_probability_of_the_error_staying_within_the_radius(model):
    """One BD, the UAV hovering over its nominal position: it is read exactly when the drawn error is
    within the readable radius r, with probability 1 - exp(-r^2 / 2 sigma^2) for a Gaussian error of sigma
    per axis and r^2 / R^2 for an error uniform in a disc of radius R."""
    sigma = 6.0
    config, env, params = one_bd(
        "fpa", **{"scenario.position_error_m": sigma, "scenario.position_error_model": model}
    )
    r = coverage_radius_m(config, "fpa")[0]
    expected = 1 - np.exp(-(r**2) / (2 * sigma**2)) if model == "gaussian" else min(1.0, r**2 / sigma**2)
    actions = hover_actions(config, np.array([[100.0, 100.0]]), np.array([np.pi / 2]), np.array([0.0]))
    n = 4000
    stats = summarise_draws(monte_carlo_plan(env, params, actions, jax.random.PRNGKey(0), n))
    tolerance = 4 * np.sqrt(max(expected * (1 - expected), 1e-4) / n)
    assert stats["complete_share"] == pytest.approx(expected, abs=tolerance)
    assert stats["unread_mean"] == pytest.approx(1 - stats["complete_share"])


def test_the_true_positions_are_drawn_once_per_mission_and_only_the_reads_show_them():
    config, env, params = one_bd("fpa", **{"scenario.position_error_m": 50.0})
    worlds, channel = draw_worlds(config, params.layout, jax.random.PRNGKey(1), 200)
    moved = np.linalg.norm(np.asarray(worlds.bd_xy_m)[:, 0] - [100.0, 100.0], axis=1)
    assert channel is None and moved.mean() > 30  # far from nominal in most draws
    # the plan (and anything planning) sees the nominal layout; a far-off BD is simply not read
    actions = hover_actions(config, np.array([[100.0, 100.0]]), np.array([np.pi / 2]), np.array([0.0]))
    results = monte_carlo_plan(env, params, actions, jax.random.PRNGKey(1), 200)
    assert np.array_equal(results.read[:, 0], moved <= coverage_radius_m(config, "fpa")[0] + 1e-3)


def test_shadowing_fails_a_read_at_the_edge_about_half_the_time():
    """At the edge of the readable radius the mean link meets C4/C5 with no margin, so a symmetric
    shadowing draw fails it about half the time; without shadowing it is always read; 20 m beyond the
    edge (4.5 dB short at 30 m altitude) shadowing rarely brings it in."""
    config, env, params = one_bd("fpa", **{"radio.shadowing_db": 4.0})
    r = coverage_radius_m(config, "fpa")[0]

    def share(offset, params=params):
        point = np.array([[100.0 + offset, 100.0]])
        actions = hover_actions(config, point, np.array([np.pi / 2]), np.array([0.0]))
        results = monte_carlo_plan(env, params, actions, jax.random.PRNGKey(2), 2000)
        return summarise_draws(results)["complete_share"]

    edge, beyond = share(r - 0.01), share(r + 20.0)
    assert 0.4 < edge < 0.6 and beyond < edge - 0.25
    _, _, mean_channel = one_bd("fpa")
    assert share(r - 0.01, mean_channel) == 1.0


def test_bad_uncertainty_options_are_one_line_errors():
    for args in (
        ["--set", "scenario.position_error_m=-1"],
        ["--set", "scenario.position_error_m=nan"],
        ["--set", "radio.shadowing_db=-2"],
        ["--set", "radio.los_state=sometimes"],
        ["--draws", "0"],
    ):
        result = CliRunner().invoke(main, ["simulate", "--plan", "missing.json", *args])
        assert result.exit_code == 2 and "Traceback" not in result.output, result.output
        assert len(result.output.strip().splitlines()) == 1, result.output
    with pytest.raises(ConfigError, match="draws = 0 is invalid"):
        check_draws(0, 20, 50)
    with pytest.raises(ConfigError, match="GiB of worlds"):
        check_draws(1_000_000, 2000, 10_000)


def test_simulate_draws_reports_the_open_loop_share(tmp_path):
    plan = tmp_path / "plan.json"
    made = CliRunner().invoke(
        main, ["plan", "--layout-seed", "7", "--method", "nearest", "--save-plan", str(plan), "--json"]
    )
    assert made.exit_code == 0, made.output
    result = CliRunner().invoke(
        main,
        [
            "simulate",
            "--plan",
            str(plan),
            "--layout-seed",
            "7",
            "--draws",
            "50",
            "--set",
            "scenario.position_error_m=3",
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    import json

    methods = json.loads(result.output)["monte_carlo"]
    assert methods["closed loop (plan + repair)"]["draws"] == 50
    stats = methods["open loop"]
    assert (
        stats["draws"] == 50
        and 0.0 <= stats["complete_share"] <= 1.0
        and len(stats["unread_share_per_bd"]) == 20
    )
