"""The close-enough TSP solver (``planners.cetsp_solver``) and ``mauav cetsp``: shortest tours at small N
against an independent NumPy/SciPy reference, dominated discs, the library instance, files and scales."""

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.optimize import minimize

from mauav.cli import main
from mauav.planners.cetsp_solver import (
    InstanceError,
    default_rounds,
    dominated_discs,
    read_instance,
    solve_close_enough_tour,
)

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


# ---------------------------------------------------------------- close-enough TSP
@pytest.mark.parametrize("closed", [True, False])
# K = 5 and 6: the reference's 120 and 720 orders took 33 s and 4 min on a 2-core machine; kept out of CI
@pytest.mark.parametrize(
    "k", [3, 4, pytest.param(5, marks=pytest.mark.slow), pytest.param(6, marks=pytest.mark.slow)]
)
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


def test_a_work_bound_gives_the_same_tour_twice_and_bad_bounds_are_one_line():
    inst = read_instance(DATA / "concentricCircles1.txt")
    tours = [
        solve_close_enough_tour(inst.centres, inst.radii, inst.depot, True, max_rounds=3) for _ in range(2)
    ]
    assert tours[0].order.tolist() == tours[1].order.tolist() and tours[0].length == tours[1].length
    assert tours[0].length == pytest.approx(53.158, rel=1e-3)  # the best known, within 3 rounds
    for bad in (-1, 1.5, True):
        with pytest.raises(InstanceError, match="max_rounds"):
            solve_close_enough_tour(inst.centres, inst.radii, inst.depot, True, max_rounds=bad)
    result = CliRunner().invoke(main, ["cetsp", str(DATA / "concentricCircles1.txt"), "--max-rounds", "-2"])
    assert result.exit_code == 2 and "--max-rounds" in result.output


def test_cetsp_command_writes_the_tour_as_json(tmp_path):
    out = tmp_path / "tour.json"
    result = CliRunner().invoke(
        main,
        [
            "cetsp",
            str(DATA / "concentricCircles1.txt"),
            "--time-limit",
            "3",
            "--json",
            "--out",
            str(out),
            "--plot",
            str(tmp_path / "tour.svg"),
        ],
    )
    assert result.exit_code == 0, result.output
    doc = json.loads(result.output)
    assert doc == json.loads(out.read_text())
    assert doc["length"] == pytest.approx(53.158, rel=1e-3)
    assert doc["closed"] and doc["discs"] == 16 and len(doc["order"]) == 16
    assert (tmp_path / "tour.svg").read_text().lstrip().startswith("<?xml")  # the tour drawn
    refused = CliRunner().invoke(main, ["cetsp", str(DATA / "concentricCircles1.txt"), "--plot", "t.jpg"])
    assert refused.exit_code == 2 and "give a .png or .svg file" in refused.output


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


@pytest.mark.parametrize("scale", [1e-9, 1.0, 1e6])
def test_the_tour_is_the_same_at_any_scale(scale):
    """Two discs a nanometre (or a metre, or a thousand kilometres) apart are two discs: the closed tour
    from the origin goes out to the far one and back, and every visit lies inside its disc."""
    centres = np.array([[1.0, 0.0], [2.0, 0.0]]) * scale
    radii = np.array([1e-3, 1e-3]) * scale
    assert dominated_discs(centres, radii).tolist() == [-1, -1]
    tour = solve_close_enough_tour(centres, radii, np.zeros(2), True, time_limit_s=1.0)
    assert tour.searched == 2
    assert tour.length == pytest.approx(2 * (2.0 - 1e-3) * scale, rel=1e-6)
    assert np.all(
        np.linalg.norm(tour.visits_xy - centres[tour.order], axis=1) <= radii[tour.order] * (1 + 1e-9)
    )
    path = np.vstack([np.zeros((1, 2)), tour.visits_xy, np.zeros((1, 2))])
    assert tour.length == pytest.approx(
        float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))), rel=1e-12
    )


def test_a_span_float64_cannot_resolve_is_refused():
    centres = np.array([[1e12, 0.0], [1e12 + 1e-4, 0.0]])
    with pytest.raises(InstanceError, match="too small a span for float64"):
        solve_close_enough_tour(centres, np.array([1e-6, 1e-6]), np.array([1e12, 0.0]), True, 1.0)


def test_the_default_bound_is_by_work(monkeypatch):
    """With neither bound given the search runs ``default_rounds`` of the searched discs (the same tour twice,
    whatever the clock); the default falls as the instance grows and stays between its bounds."""
    import mauav.planners.cetsp_solver as solver

    asked = []
    monkeypatch.setattr(solver, "default_rounds", lambda searched: asked.append(searched) or 2)
    inst = read_instance(DATA / "concentricCircles1.txt")
    first, second = (solve_close_enough_tour(inst.centres, inst.radii, inst.depot, True) for _ in range(2))
    assert asked == [inst.size - int((dominated_discs(inst.centres, inst.radii) >= 0).sum())] * 2
    np.testing.assert_array_equal(first.order, second.order)
    assert first.length == second.length
    monkeypatch.undo()
    rounds = [default_rounds(n) for n in range(1, 2001)]
    assert all(10 <= r <= 150 for r in rounds)
    small, large = rounds[:249], rounds[249:]  # below and from 250 searched discs
    assert all(np.diff(small) <= 0) and all(np.diff(large) <= 0)
