"""Real missions: the close-enough TSP solver, return to base and BDs of unequal parameters."""

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.optimize import minimize

from mauav.cli import main
from mauav.config import preset
from mauav.env import Layout, make_env
from mauav.env.layout import LayoutError, layout_to_json, load_layout
from mauav.env.plan import plan_to_actions
from mauav.env.rollout import rollout_actions
from mauav.physics.link import bd_radii_m, coverage_radius_m
from mauav.planners import PlannerOptions, lower_bound, plan_mission
from mauav.planners.cetsp_solver import (
    InstanceError,
    dominated_discs,
    read_instance,
    solve_close_enough_tour,
)
from mauav.units import BITS_PER_MBIT
from numpy_reference import path_loss_db, readable

DATA = Path(__file__).parent / "data" / "cetsp"


# ---------------------------------------------------------------- NumPy references
def reference_tour_length(centres, radii, depot, order, closed):
    """The shortest tour through the discs in ``order``: SLSQP on the convex problem (independent of
    the package's primal-dual placement), smoothed norms, from the centres."""
    p, r = centres[list(order)], radii[list(order)]
    m = len(order)

    def length(x):
        q = x.reshape(m, 2)
        pts = np.vstack([depot, q, depot]) if closed else np.vstack([depot, q])
        return float(np.sum(np.sqrt(np.sum(np.diff(pts, axis=0) ** 2, axis=1) + 1e-14)))

    cons = [
        {"type": "ineq", "fun": lambda x, i=i: r[i] ** 2 - np.sum((x.reshape(m, 2)[i] - p[i]) ** 2)}
        for i in range(m)
    ]
    res = minimize(
        length, p.ravel(), constraints=cons, method="SLSQP", options={"maxiter": 500, "ftol": 1e-12}
    )
    q = res.x.reshape(m, 2)
    d = np.linalg.norm(q - p, axis=1)
    q = p + (q - p) * np.minimum(1.0, r / np.maximum(d, 1e-300))[:, None]  # feasible to rounding
    return length(q.ravel())


def reference_optimum(centres, radii, depot, closed):
    """The best over every order; an order whose disc-gap bound (each leg at least the gap between
    its discs) already exceeds the best so far is skipped, as it cannot be shorter."""
    best = np.inf
    for order in itertools.permutations(range(len(radii))):
        pts = (
            np.vstack([depot, centres[list(order)], depot])
            if closed
            else np.vstack([depot, centres[list(order)]])
        )
        r = np.concatenate([[0.0], radii[list(order)], [0.0]])[: len(pts)]
        gaps = np.maximum(np.linalg.norm(np.diff(pts, axis=0), axis=1) - r[:-1] - r[1:], 0.0)
        if gaps.sum() < best:
            best = min(best, reference_tour_length(centres, radii, depot, order, closed))
    return best


def numpy_radius(xi_db, gain_dbi=10.0, altitude=30.0):
    """The largest horizontal distance where C4 and C5 hold for a BD of backscatter efficiency xi_db
    (bisection on the NumPy twin of the link budget; the readable region is a disc here)."""
    lo, hi = 0.0, 500.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        ok = readable(path_loss_db(np.array([mid]), H=altitude, g_tr=gain_dbi), 10 ** (xi_db / 10))[0]
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo


# ---------------------------------------------------------------- close-enough TSP
@pytest.mark.parametrize("closed", [True, False])
# K = 6: the reference's 720 orders took 4 min on a loaded 2-core machine; kept out of CI
@pytest.mark.parametrize("k", [3, 4, 5, pytest.param(6, marks=pytest.mark.slow)])
def test_tours_match_every_order_with_unequal_radii(k, closed):
    rng = np.random.default_rng(100 * k + closed)
    centres = rng.uniform(0.0, 100.0, (k, 2))
    radii = rng.uniform(2.0, 15.0, k)
    depot = rng.uniform(0.0, 100.0, 2)
    tour = solve_close_enough_tour(centres, radii, depot, closed, time_limit_s=2.0)
    expected = reference_optimum(centres, radii, depot, closed)
    assert tour.length == pytest.approx(expected, rel=2e-4, abs=1e-3)
    assert sorted(tour.order.tolist()) == list(range(k))
    assert np.all(np.linalg.norm(tour.visits_xy - centres[tour.order], axis=1) <= radii[tour.order] + 1e-9)


def test_a_dominated_disc_joins_the_tour_at_the_inner_discs_point():
    centres = np.array([[50.0, 0.0], [52.0, 0.0], [0.0, 60.0]])
    radii = np.array([10.0, 3.0, 5.0])  # disc 1 lies inside disc 0
    assert dominated_discs(centres, radii).tolist() == [1, -1, -1]
    tour = solve_close_enough_tour(centres, radii, np.zeros(2), True, time_limit_s=1.0)
    assert tour.searched == 2
    pos = {int(b): i for i, b in enumerate(tour.order)}
    assert np.allclose(tour.visits_xy[pos[0]], tour.visits_xy[pos[1]])
    assert tour.length == pytest.approx(
        reference_optimum(centres[1:], radii[1:], np.zeros(2), True), rel=2e-4
    )


def test_identical_discs_keep_one():
    centres = np.array([[10.0, 10.0], [10.0, 10.0]])
    assert dominated_discs(centres, np.array([2.0, 2.0])).tolist() == [-1, 0]


def test_the_library_instance_is_read_and_solved_to_its_best_known():
    inst = read_instance(DATA / "concentricCircles1.txt")
    assert inst.size == 16
    assert inst.depot.tolist() == [100.0, 100.0]  # from its '//Depot is' line
    assert np.allclose(inst.radii, inst.radii[0])
    tour = solve_close_enough_tour(inst.centres, inst.radii, inst.depot, True, time_limit_s=5.0)
    assert tour.length == pytest.approx(53.158, rel=1e-3)  # Lei and Hao (2024)


def test_cetsp_command_writes_the_tour_as_json(tmp_path):
    out = tmp_path / "tour.json"
    result = CliRunner().invoke(
        main,
        ["cetsp", str(DATA / "concentricCircles1.txt"), "--time-limit", "3", "--json", "--out", str(out)],
    )
    assert result.exit_code == 0, result.output
    doc = json.loads(result.output)
    assert doc == json.loads(out.read_text())
    assert doc["length"] == pytest.approx(53.158, rel=1e-3)
    assert doc["closed"] and doc["discs"] == 16 and len(doc["order"]) == 16


@pytest.mark.parametrize(
    ("text", "extra", "needle"),
    [
        ("", [], "has no discs"),
        ("1 2 0\n", ["--depot", "0,0"], "expected 'x y z radius [demand]'"),
        ("1 2 0 abc 1\n", ["--depot", "0,0"], "not a list of numbers"),
        ("1 2 0 -1 1\n", ["--depot", "0,0"], "radius -1 is negative"),
        ("1 2 0 nan 1\n", ["--depot", "0,0"], "numbers must be finite"),
        ("1 2 0 3 1\n", [], "names no depot: give --depot"),
        ("1 2 0 3 1\n", ["--depot", "1,x"], "is not a point"),
        ("1 2 0 3 1\n", ["--depot", "0,0", "--time-limit", "0"], "number of seconds"),
    ],
)
def test_bad_instance_files_are_one_line_errors(tmp_path, text, extra, needle):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    result = CliRunner().invoke(main, ["cetsp", str(path), *extra])
    assert result.exit_code == 2
    assert needle in result.output
    assert "Traceback" not in result.output and len(result.output.strip().splitlines()) == 1


def test_a_missing_or_binary_instance_file_is_one_line(tmp_path):
    with pytest.raises(InstanceError, match=r"does not exist|not found|no such"):
        read_instance(tmp_path / "none.txt")
    binary = tmp_path / "bin.txt"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InstanceError, match="not UTF-8"):
        read_instance(binary)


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
