"""Real missions: return to base and BDs of unequal parameters (the close-enough TSP solver: test_cetsp_solver.py)."""

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mauav.cli import main
from mauav.config import preset
from mauav.env import Layout, make_env
from mauav.env.layout import LayoutError, layout_to_json, load_layout
from mauav.env.plan import plan_to_actions
from mauav.env.rollout import rollout_actions
from mauav.physics.link import bd_radii_m, coverage_radius_m
from mauav.planners import PlannerOptions, lower_bound, plan_mission
from mauav.units import BITS_PER_MBIT
from numpy_reference import path_loss_db, readable

DATA = Path(__file__).parent / "data" / "cetsp"


def numpy_radius(xi_db, gain_dbi=10.0, altitude=30.0):
    """The largest horizontal distance where C4 and C5 hold for a BD of backscatter efficiency xi_db
    (bisection on the NumPy twin of the link budget; the readable region is a disc here)."""
    lo, hi = 0.0, 500.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        ok = readable(path_loss_db(np.array([mid]), H=altitude, g_tr=gain_dbi), 10 ** (xi_db / 10))[0]
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo


# ---------------------------------------------------------------- return to base
def one_bd_mission(return_to_start: bool):
    config = preset("paper").with_overrides(
        {"scenario.num_bds": 1, "scenario.return_to_start": return_to_start}
    )
    layout = Layout(bd_xy_m=np.array([[60.0, 80.0]]), data_bits=np.array([0.3 * BITS_PER_MBIT]))
    env, params = make_env(config, "ma", layout)
    steps = [{"x_m": 60.0, "y_m": 80.0, "theta_init": np.pi / 2, "phi_init": 0.0}]
    return rollout_actions(env, params, plan_to_actions(env, params, steps))


def test_return_to_base_counts_the_flight_home():
    _, there = one_bd_mission(False)
    _, home = one_bd_mission(True)
    # hand-computed: 100 m out to (60, 80), read straight below, 100 m back at 10 m/s
    assert there.distance_m == pytest.approx(100.0, abs=1e-3)
    assert home.distance_m == pytest.approx(200.0, abs=1e-3)
    assert home.fly_time_s == pytest.approx(20.0, abs=1e-4)
    assert home.read_time_s == pytest.approx(there.read_time_s)
    assert home.mission_time_s == pytest.approx(there.mission_time_s + 10.0, abs=1e-4)
    assert home.energy_j["flight"] == pytest.approx(2.0 * there.energy_j["flight"], rel=1e-5)
    assert home.all_read


def test_the_planner_closes_its_tour_and_the_bound_holds():
    config = preset("paper").with_overrides({"scenario.num_bds": 8, "scenario.return_to_start": True})
    from mauav.env import layout_from_seed

    layout = layout_from_seed(3, config.scenario)
    plan = plan_mission(config, layout, "ma", PlannerOptions(time_limit_s=2.0))
    env, params = make_env(config, "ma", layout)
    _, summary = rollout_actions(env, params, plan_to_actions(env, params, plan.steps()))
    start = np.zeros(2)
    loop = np.vstack([start, plan.hover_xy_m, start])
    assert summary.all_read
    assert summary.distance_m == pytest.approx(
        np.sum(np.linalg.norm(np.diff(loop, axis=0), axis=1)), rel=1e-5
    )
    assert plan.tour_length_m == pytest.approx(summary.distance_m, rel=1e-5)
    bound = lower_bound(config, layout, "ma", time_limit_s=2.0, upper_m=plan.tour_length_m)
    assert bound.mission_time_s <= summary.mission_time_s + 1e-6
    open_bound = lower_bound(config.with_overrides({"scenario.return_to_start": False}), layout, "ma", 2.0)
    assert bound.distance_m > open_bound.distance_m  # the way home counts in the bound too


# ---------------------------------------------------------------- unequal BDs
def test_each_bds_radius_follows_its_own_xi():
    config = preset("paper")
    xi = np.array([np.nan, -1.5, -4.0, -8.0, -1.5])
    radii, contiguous = bd_radii_m(config, "ma", xi, 5)
    assert contiguous
    assert radii[0] == radii[1] == pytest.approx(coverage_radius_m(config, "ma")[0])
    for value, radius in zip(xi[1:], radii[1:], strict=True):
        assert radius == pytest.approx(numpy_radius(value), abs=2e-3)
    assert radii[1] > radii[2] > radii[3]  # a weaker reflection is read from closer only


def test_a_layout_file_with_per_bd_parameters_round_trips(tmp_path):
    config = preset("paper").with_overrides({"scenario.num_bds": 2})
    doc = {
        "bds": [
            {"x_m": 10, "y_m": 10, "data_mbit": 2.0, "xi_db": -8.0},
            {"x_m": 50, "y_m": 20, "data_mbit": 0.2},
        ]
    }
    path = tmp_path / "layout.json"
    path.write_text(json.dumps(doc))
    layout = load_layout(path, config.scenario)
    assert np.asarray(layout.xi_db)[0] == -8.0 and np.isnan(np.asarray(layout.xi_db)[1])
    assert layout_to_json(layout, 200.0)["bds"][0]["xi_db"] == -8.0
    assert "xi_db" not in layout_to_json(layout, 200.0)["bds"][1]
    for bad, needle in [
        ({"xi_db": 3.0}, "allowed is a number in"),
        ({"xi_db": "a"}, "xi_db = 'a': allowed is a finite number"),
        ({"gain": 1}, "unknown field 'gain'"),
    ]:
        doc["bds"][1] = {"x_m": 50, "y_m": 20, "data_mbit": 0.2, **bad}
        path.write_text(json.dumps(doc))
        with pytest.raises(LayoutError, match=needle):
            load_layout(path, config.scenario)


def test_a_weak_bd_is_read_from_closer_and_the_plan_reads_everyone():
    config = preset("paper").with_overrides({"scenario.num_bds": 3})
    xy = np.array([[40.0, 40.0], [120.0, 60.0], [160.0, 150.0]])
    bits = np.array([0.2, 3.0, 0.3]) * BITS_PER_MBIT
    weak = Layout(bd_xy_m=xy, data_bits=bits, xi_db=np.array([np.nan, -10.0, np.nan]))
    env, params = make_env(config, "ma", weak)
    radius_weak = bd_radii_m(config, "ma", np.array([-10.0]), 1)[0][0]
    radius = coverage_radius_m(config, "ma")[0]
    assert radius_weak < radius
    # from between the two radii, the default BD is read and the weak one is not
    probe = xy[1] + np.array([0.5 * (radius + radius_weak), 0.0])
    _, st = env.reset_env(None, params)
    served, *_ = env.link_state(st, probe, params)
    assert not bool(served[1])
    plain = Layout(bd_xy_m=xy, data_bits=bits)
    _, plain_params = make_env(config, "ma", plain)
    _, plain_state = env.reset_env(None, plain_params)
    assert bool(env.link_state(plain_state, probe, plain_params)[0][1])
    plan = plan_mission(config, weak, "ma", PlannerOptions(time_limit_s=1.0))
    _, summary = rollout_actions(env, params, plan_to_actions(env, params, plan.steps()))
    assert summary.all_read
    near = np.linalg.norm(plan.hover_xy_m - xy[1], axis=1).min()
    assert near <= radius_weak + 1e-3  # it went close enough for the weak BD
    bound = lower_bound(config, weak, "ma", time_limit_s=1.0)
    assert bound.mission_time_s <= summary.mission_time_s + 1e-6


def test_both_mission_options_run_through_plan_simulate_and_view(tmp_path):
    """A return-to-base mission over BDs with their own xi, end to end through the commands."""
    layout = {
        "bds": [
            {"x_m": 30.0, "y_m": 40.0, "data_mbit": 0.3, "xi_db": -8.0},
            {"x_m": 150.0, "y_m": 60.0, "data_mbit": 1.0},
            {"x_m": 90.0, "y_m": 170.0, "data_mbit": 0.2},
        ]
    }
    (tmp_path / "layout.json").write_text(json.dumps(layout))
    common = ["--layout", str(tmp_path / "layout.json"), "--set", "scenario.num_bds=3"]
    common += ["--set", "scenario.return_to_start=true"]
    runner = CliRunner()
    plan_args = ["plan", *common, "--time-limit", "1", "--bound-time", "1"]
    plan_args += [
        "--save-plan",
        str(tmp_path / "plan.json"),
        "--save-trajectory",
        str(tmp_path / "traj.json"),
    ]
    plan = runner.invoke(main, [*plan_args, "--json"])
    assert plan.exit_code == 0, plan.output
    traj = json.loads((tmp_path / "traj.json").read_text())
    trajectory = traj.get("trajectory", traj)
    assert trajectory["end_xy_m"] == [0.0, 0.0]
    assert trajectory["xi_db"] == [-8.0, None, None]
    sim = runner.invoke(main, ["simulate", "--plan", str(tmp_path / "plan.json"), *common, "--json"])
    assert sim.exit_code == 0, sim.output
    flown = json.loads(sim.output)
    hover = np.array(
        [[s["x_m"], s["y_m"]] for s in json.loads((tmp_path / "plan.json").read_text())["steps"]]
    )
    loop = np.vstack([np.zeros(2), hover, np.zeros(2)])
    summary = flown.get("summary", flown)
    assert summary["distance_m"] == pytest.approx(
        np.linalg.norm(np.diff(loop, axis=0), axis=1).sum(), rel=1e-5
    )
    view = runner.invoke(main, ["view", str(tmp_path / "traj.json"), "--out", str(tmp_path / "view.html")])
    assert view.exit_code == 0, view.output
    page = (tmp_path / "view.html").read_text()
    assert 'class="path-home"' in page and 'class="bd-reach"' in page
