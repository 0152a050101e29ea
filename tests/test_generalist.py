"""The generalist policy: equivariance, padding, the env's missions, resumable training, weights files."""

import dataclasses
import itertools
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from click.testing import CliRunner

from mauav.checkpoint import save_checkpoint
from mauav.cli.main import main
from mauav.config import preset
from mauav.env import Layout, layout_from_seed, make_env, save_layout
from mauav.env.core import initial_state, move_to
from mauav.env.flight import pointing_at
from mauav.generalist.config import GeneralistConfig
from mauav.generalist.decoding import GREEDY, SAMPLING, decode_batch
from mauav.generalist.features import hover_point
from mauav.generalist.gradients import MixedGradient, PathwiseGradient, ScoreGradient
from mauav.generalist.instances import instance_from_layout, random_instances
from mauav.generalist.model import Generalist, turning_slope
from mauav.generalist.planning import _repointed, plan_layouts, plan_with_policy
from mauav.generalist.symmetries import SYMMETRIES, symmetric, unsymmetric
from mauav.generalist.training import train_step
from mauav.generalist.weights import (
    WeightsError,
    export_weights,
    get_weights,
    load_weights,
    shipped_weights_path,
    shipped_weights_paths,
)
from mauav.physics.link import bd_radii_m
from mauav.planners.planner import plan_actions
from mauav.policy import PlanPolicy
from mauav.runs.generalist import GeneralistRun

TINY = GeneralistConfig(
    iterations=2,
    layouts_per_batch=2,
    samples=2,
    k_min=9,  # one padded size (12): one compile of the training step
    k_max=12,
    k_bucket=4,
    eval_every=2,
    eval_layouts=2,
    embed_dim=16,
    heads=2,
    layers=1,
    ff_dim=32,
)


@pytest.fixture(scope="module")
def tiny_weights(tmp_path_factory):
    """A tiny network for each antenna, as initialised, in the file a run exports (a training step is the
    costliest compile of this file, and each test worker built this fixture: the CLI training test
    trains the MA and exports its weights, the resume and fine-tuning tests train the FPA)."""
    root = tmp_path_factory.mktemp("generalist")
    out = {}
    for antenna in ("fpa", "ma"):
        run = GeneralistRun(root / antenna, antenna, TINY, 0, preset("paper"))
        out[antenna] = root / antenna / "weights.msgpack"
        export_weights(out[antenna], run.initial_state().variables, antenna, TINY, 0, [])
    return out


def _model(weights, config, k):
    env, params = make_env(config.with_overrides({"scenario.num_bds": k}), weights.antenna)
    return Generalist(weights.net, env, weights.radius_share), params


def _instance(layout, config, antenna, pad=None):
    radii = bd_radii_m(config, antenna, None, layout.num_bds)[0]
    return instance_from_layout(layout, radii, config, pad)


def _batch(*insts):
    return jax.tree.map(lambda *x: jnp.stack(x), *insts)


def test_the_symmetries_of_the_square_are_inverted_and_distinct():
    xy = jnp.array([[10.0, 30.0], [0.0, 200.0]])
    images = []
    for s in range(SYMMETRIES):
        moved = symmetric(jnp.int32(s), xy, 200.0)
        assert np.allclose(unsymmetric(jnp.int32(s), moved, 200.0), xy)
        assert np.all((moved >= 0) & (moved <= 200.0))
        images.append(tuple(np.asarray(moved[0]).round(3)))
    assert len(set(images)) == SYMMETRIES


@pytest.mark.parametrize("z", [(0.0, 0.0), (5.0, 0.0), (-40.0, 30.0), (0.3, -0.2)])
def test_a_hover_point_lies_inside_its_disc(z):
    centre, uav = jnp.array([50.0, 60.0]), jnp.array([0.0, 0.0])
    q = hover_point(centre, uav, jnp.float32(36.0), jnp.array(z), 0.99)
    assert float(jnp.linalg.norm(q - centre)) <= 0.99 * 36.0 + 1e-4


def test_permuting_the_bds_leaves_the_greedy_mission_unchanged(tiny_weights):
    config = preset("paper").with_overrides({"scenario.num_bds": 10})  # the padded size of the tests below
    w = load_weights(tiny_weights["ma"], "ma")
    layout = layout_from_seed(5, config.scenario)
    perm = np.random.default_rng(0).permutation(10)
    permuted = Layout(bd_xy_m=layout.bd_xy_m[perm], data_bits=layout.data_bits[perm])
    model, params = _model(w, config, 10)
    batch = _batch(_instance(layout, config, "ma"), _instance(permuted, config, "ma"))
    greedy, _ = decode_batch(model, w.variables, batch, jax.random.PRNGKey(0), params, 0)
    t = np.asarray(greedy.mission_time_s)
    assert bool(np.all(greedy.all_read))
    assert t[0] == pytest.approx(t[1], rel=1e-5)
    # the same BDs in the same order: choice in the permuted layout is perm's index of the original's
    first = np.asarray(greedy.choice[0])
    second = np.asarray(greedy.choice[1])
    assert np.array_equal(perm[second[second >= 0]], first[first >= 0])


def test_padded_bds_are_never_chosen_and_change_nothing(tiny_weights):
    config = preset("paper").with_overrides({"scenario.num_bds": 7})
    w = load_weights(tiny_weights["fpa"], "fpa")
    layout = layout_from_seed(3, config.scenario)
    big, params_big = _model(w, config, 10)
    small, params_small = _model(w, config, 7)
    key = jax.random.PRNGKey(1)
    g10, b10 = decode_batch(
        big, w.variables, _batch(_instance(layout, config, "fpa", 10)), key, params_big, 3
    )
    g7, _ = decode_batch(
        small, w.variables, _batch(_instance(layout, config, "fpa", 7)), key, params_small, 0
    )
    for rollout in (g10, b10):
        chosen = np.asarray(rollout.choice[0])
        assert np.all(chosen[chosen >= 0] < 7) and (chosen >= 0).any()
        assert bool(rollout.all_read[0])
    assert float(g10.mission_time_s[0]) == pytest.approx(float(g7.mission_time_s[0]), rel=1e-5)


def test_multi_start_forces_the_first_bd_and_only_adds_candidates(tiny_weights):
    """POMO's multi-start: a forced first BD is served first, and best of N with the starts keeps the
    greedy rollout among its candidates, so it is never slower than greedy; padding never starts."""
    config = preset("paper").with_overrides({"scenario.num_bds": 7})
    w = load_weights(tiny_weights["ma"], "ma")
    layout = layout_from_seed(4, config.scenario)
    model, params = _model(w, config, 10)
    inst = _instance(layout, config, "ma", 10)
    sym = jnp.int32(0)

    @jax.jit
    def forced(firsts):
        encoded = model.encode(w.variables, inst, sym)
        key = jax.random.PRNGKey(0)
        return jax.vmap(lambda f: model.fly(w.variables, inst, sym, encoded, key, params, GREEDY, f))(firsts)

    ro = forced(jnp.array([0, 3, 6]))
    assert np.asarray(ro.choice[:, 0]).tolist() == [0, 3, 6] and bool(np.all(ro.all_read))
    greedy, multi = decode_batch(model, w.variables, _batch(inst), jax.random.PRNGKey(2), params, 1, True)
    assert float(multi.mission_time_s[0]) <= float(greedy.mission_time_s[0]) + 1e-6
    chosen = np.asarray(multi.choice[0])
    assert bool(multi.all_read[0]) and np.all(chosen[chosen >= 0] < 7)


@pytest.mark.parametrize("antenna", ["ma", pytest.param("fpa", marks=pytest.mark.slow)])  # FPA: no turning
def test_the_plan_flies_the_same_mission_in_the_plain_env(tiny_weights, antenna):
    """The policy's own rollout (padded env) and the plan replayed by the package's evaluation agree."""
    config = preset("paper").with_overrides({"scenario.num_bds": 9})
    # the layouts and options of the chunk test's unchunked call: the same compiled programs
    layouts = [layout_from_seed(s, config.scenario) for s in (1, 2)]
    planned = plan_layouts(
        config, layouts, antenna, samples=2, place=True, weights=tiny_weights[antenna], nudge=True
    )
    for layout, plans in zip(
        layouts, zip(planned.greedy, planned.best, planned.placed, planned.nudged, strict=True), strict=True
    ):
        env, params = make_env(config, antenna, layout)
        missions = []
        for plan in plans:
            _, summary = PlanPolicy("p", plan_actions(config, layout, antenna, plan)).rollout(
                env, params, jax.random.PRNGKey(0)
            )
            assert summary.all_read
            missions.append(summary.mission_time_s)
        greedy, best, placed, nudged = missions  # each post-step keeps the quicker plan, checked in the env
        assert best <= greedy + 1e-3 and placed <= best + 1e-3 and nudged <= placed + 1e-3


def _missions(config, layouts, antenna, plans):
    out = []
    for layout, plan in zip(layouts, plans, strict=True):
        env, params = make_env(config, antenna, layout)
        _, summary = PlanPolicy("p", plan_actions(config, layout, antenna, plan)).rollout(
            env, params, jax.random.PRNGKey(0)
        )
        assert summary.all_read
        out.append(summary.mission_time_s)
    return np.array(out)


def test_an_ensemble_keeps_the_quickest_candidate_of_its_networks(tiny_weights, tmp_path):
    """Several weights files plan as one policy: per layout the quickest of every network's candidates."""
    config = preset("paper").with_overrides({"scenario.num_bds": 9})
    layouts = [layout_from_seed(s, config.scenario) for s in (1, 2)]  # the batch shape of the tests above
    other = tmp_path / "other.msgpack"  # a second MA network: the tiny one with other initial weights
    run = GeneralistRun(tmp_path / "r", "ma", TINY, 1, preset("paper"))
    export_weights(other, run.initial_state().variables, "ma", TINY, 1, [])
    first, second = tiny_weights["ma"], other
    alone = {f: plan_layouts(config, layouts, "ma", samples=0, weights=f).greedy for f in (first, second)}
    one, two = (_missions(config, layouts, "ma", alone[f]) for f in (first, second))
    assert not np.allclose(one, two)  # the networks differ, so the choice is not trivial
    for order in ([first, second], [second, first]):  # in either order: a network left out fails one
        both = plan_layouts(config, layouts, "ma", samples=0, weights=order).greedy
        np.testing.assert_allclose(_missions(config, layouts, "ma", both), np.minimum(one, two), rtol=1e-5)
    # best of N: the first network's candidates (the same key) are among the ensemble's
    best_one = plan_layouts(config, layouts, "ma", samples=2, weights=first).best
    best_both = plan_layouts(config, layouts, "ma", samples=2, weights=[first, second]).best
    assert np.all(
        _missions(config, layouts, "ma", best_both) <= _missions(config, layouts, "ma", best_one) + 1e-3
    )
    with pytest.raises(WeightsError, match="is for the 'fpa' antenna, not 'ma'"):
        plan_layouts(config, layouts, "ma", samples=0, weights=[first, tiny_weights["fpa"]])


def test_a_batch_larger_than_a_chunk_plans_chunk_by_chunk(tiny_weights, monkeypatch):
    """Over ``CHUNK`` layouts the device sees chunks of ``CHUNK`` (the last padded): the first chunk plans as
    a batch of those layouts alone (the same key), and every plan of the batch, the padded chunk's included,
    reads every BD when flown in the env."""
    from mauav.generalist import planning

    config = preset("paper").with_overrides({"scenario.num_bds": 9})
    layouts = [layout_from_seed(s, config.scenario) for s in (1, 2, 3)]
    w = tiny_weights["ma"]
    alone = plan_layouts(config, layouts[:2], "ma", samples=2, place=True, nudge=True, weights=w)
    monkeypatch.setattr(planning, "CHUNK", 2)
    chunked = plan_layouts(config, layouts, "ma", samples=2, place=True, nudge=True, weights=w)
    for part in ("greedy", "best", "placed", "nudged"):
        got, want = getattr(chunked, part), getattr(alone, part)
        assert len(got) == 3
        for a, b in zip(got[:2], want, strict=True):
            np.testing.assert_array_equal(a.hover_xy_m, b.hover_xy_m)
    assert np.all(np.isfinite(_missions(config, layouts, "ma", chunked.nudged)))  # each one reads every BD


def test_least_turning_training_pointing_is_the_rule_the_plans_fly(tiny_weights):
    """``ma_pointing = "least-turning"`` makes the same choices as ``chosen`` (the pointing enters no feature)
    and flies the mission that the plans' repointing gives the ``chosen`` rollout, never a slower one."""
    config = preset("paper").with_overrides({"scenario.num_bds": 9, "scenario.side_m": 60.0})  # dense
    w = load_weights(tiny_weights["ma"], "ma")
    batch = _batch(*(_instance(layout_from_seed(s, config.scenario), config, "ma", 10) for s in (1, 2, 3)))
    env, params = make_env(config.with_overrides({"scenario.num_bds": 10}), "ma")
    key = jax.random.PRNGKey(0)
    chosen = Generalist(w.net, env, w.radius_share, "chosen")
    least = Generalist(w.net, env, w.radius_share, "least-turning")
    g_chosen, _ = decode_batch(chosen, w.variables, batch, key, params, 0)
    g_least, _ = decode_batch(least, w.variables, batch, key, params, 0)
    assert np.array_equal(np.asarray(g_chosen.choice), np.asarray(g_least.choice))
    repointed = _repointed(chosen, batch, g_chosen, params)
    t_chosen, t_least = np.asarray(g_chosen.mission_time_s), np.asarray(g_least.mission_time_s)
    np.testing.assert_allclose(t_least, np.asarray(repointed.mission_time_s), rtol=1e-5)
    assert np.all(t_least <= t_chosen + 1e-4) and np.any(t_least < t_chosen - 1e-3)
    with pytest.raises(ValueError, match="ma_pointing = 'nope' is invalid"):
        Generalist(w.net, env, w.radius_share, "nope")


def test_the_mission_time_is_differentiable_through_the_hover_points():
    """What ``offset_gradient = pathwise`` relies on: the env's mission time differentiated through the
    hover points matches central differences (FPA: no turning; the read set stays the same), and stays
    finite where a hover point is where the UAV already is (the first one at the start)."""
    config = preset("paper").with_overrides({"scenario.num_bds": 5, "scenario.side_m": 120.0})
    layout = layout_from_seed(2, config.scenario)
    env, params = make_env(config, "fpa", layout)
    order = np.argsort(np.asarray(layout.bd_xy_m)[:, 0])
    hovers = jnp.asarray(np.asarray(layout.bd_xy_m)[order] + 3.0, jnp.float32)

    start = jnp.array([config.scenario.start_x_m, config.scenario.start_y_m], jnp.float32)

    def mission(h):
        state = initial_state(start, jnp.zeros(5, bool), params.layout)
        for t in range(len(order)):
            act = move_to(state.uav_xy_m, h[t], 0.0, 0.0, config)
            _, state, _, _, _ = env.step_physical(state, act, params)
        return state.mission_time_s

    assert bool(mission(hovers) > 0)
    grad = np.asarray(jax.grad(mission)(hovers))
    eps = 0.05
    for t, axis in [(0, 0), (2, 1), (4, 0)]:
        step = jnp.zeros_like(hovers).at[t, axis].set(eps)
        numeric = (float(mission(hovers + step)) - float(mission(hovers - step))) / (2 * eps)
        assert grad[t, axis] == pytest.approx(numeric, rel=0.05, abs=2e-3)
    still = np.asarray(jax.grad(mission)(hovers.at[0].set(start)))
    assert np.all(np.isfinite(still))


def test_the_turning_slope_makes_the_mas_mission_differentiable():
    """The MA's env detaches its turning; ``turning_slope`` (zero in value) adds the slope of the turns along
    the order served. Env mission + slope, differentiated through the hover points, matches central
    differences of the env's mission (a dense layout: each hover point reads several BDs and turns)."""
    config = preset("paper").with_overrides({"scenario.num_bds": 6, "scenario.side_m": 40.0})
    layout = layout_from_seed(3, config.scenario)
    env, params = make_env(config, "ma", layout)
    bd = jnp.asarray(layout.bd_xy_m)
    inst = _instance(layout, config, "ma")
    start = jnp.array([config.scenario.start_x_m, config.scenario.start_y_m], jnp.float32)
    hovers = jnp.array([[19.0, 21.0]], jnp.float32)  # reads all 6 (readable radius about 36 m), turning
    first = [0]

    def mission(h, slope=True):
        state = initial_state(start, jnp.zeros(6, bool), params.layout)
        extra = 0.0
        for t, j in enumerate(first):
            theta, phi = pointing_at(h[t], bd[j], config.scenario.altitude_m)
            _, state, _, _, info = env.step_physical(
                state, move_to(state.uav_xy_m, h[t], theta, phi, config), params
            )
            extra = extra + turning_slope(env, h[t], inst, info, theta, phi, params)
            assert float(info["ma_time_s"]) > 0
        assert bool(jnp.all(state.read))
        return state.mission_time_s + (extra if slope else 0.0)

    assert float(mission(hovers)) == pytest.approx(float(mission(hovers, False)))
    grad = np.asarray(jax.grad(mission)(hovers))
    eps = 0.01
    for t, axis in [(0, 0), (0, 1)]:
        step = jnp.zeros_like(hovers).at[t, axis].set(eps)
        numeric = (float(mission(hovers + step, False)) - float(mission(hovers - step, False))) / (2 * eps)
        assert grad[t, axis] == pytest.approx(numeric, rel=0.05, abs=2e-3)
    turning_only = np.asarray(jax.grad(mission)(hovers)) - np.asarray(
        jax.grad(lambda h: mission(h, False))(hovers)
    )
    assert np.abs(turning_only).max() > 1e-3  # the slope carries the turning: without it the check fails


@pytest.mark.slow  # 46 s on 2 cores; the pathwise step itself is checked in CI above
def test_the_turning_slope_can_be_left_out_of_the_pathwise_gradient(tiny_weights):
    """``generalist.turning_slope = false``: the same rollout, a gradient without the MA's turning."""
    config = preset("paper").with_overrides({"scenario.num_bds": 6, "scenario.side_m": 40.0})  # dense: turns
    w = load_weights(tiny_weights["ma"], "ma")
    inst = _instance(layout_from_seed(3, config.scenario), config, "ma", 10)
    env, params = make_env(config.with_overrides({"scenario.num_bds": 10}), "ma")
    sym, key = jnp.zeros((), jnp.int32), jax.random.PRNGKey(0)

    def mission(variables, slope):
        model = Generalist(w.net, env, w.radius_share, turning_slope=slope)
        encoded = model.encode(variables, inst, sym)
        return model.fly(
            variables, inst, sym, encoded, key, params, GREEDY, -1, PathwiseGradient()
        ).mission_time_s

    (with_slope, g1), (without, g0) = (jax.value_and_grad(mission)(w.variables, s) for s in (True, False))
    assert float(with_slope) == pytest.approx(float(without))
    pairs = zip(jax.tree.leaves(g1), jax.tree.leaves(g0), strict=True)
    diff = max(float(jnp.max(jnp.abs(a - b))) for a, b in pairs)
    assert np.isfinite(diff) and diff > 1e-6


def test_a_pathwise_training_step_is_finite_and_moves_the_offsets(tiny_weights):
    """The MA's (the FPA's env gradient is checked above; the MA's turning is detached from it)."""
    antenna = "ma"
    model_config = dataclasses.replace(TINY, offset_gradient="pathwise")
    run = GeneralistRun(Path("unused"), antenna, model_config, 0, preset("paper"), tiny_weights[antenna])
    state = run.initial_state()
    pad, lo, hi = run.buckets(0)
    model, params = run.model(pad)
    insts = random_instances(jax.random.PRNGKey(0), 2, pad, lo, hi, run.radius_m, model_config, params.config)
    after, metrics = train_step(
        model, 1e-3, 1.0, state, insts, jax.random.PRNGKey(1), params, 2, False, PathwiseGradient()
    )
    assert all(np.isfinite(float(v)) for v in metrics.values()) and float(metrics["grad_norm"]) > 0
    moved = jax.tree.map(lambda a, b: bool(jnp.any(a != b)), after.variables, state.variables)
    assert any(jax.tree.leaves(moved))


def test_the_mixed_offset_gradient_weights_the_score_and_the_pathwise_terms(tiny_weights):
    """``mixed``: the same rollout as ``score`` and ``pathwise``; its log-probability keeps ``score_share`` of the
    offset's (pathwise: none, score: all); a run's spec leaves the default share out and keeps any other."""
    config = preset("paper").with_overrides({"scenario.num_bds": 6})
    w = load_weights(tiny_weights["fpa"], "fpa")
    inst = _instance(layout_from_seed(5, config.scenario), config, "fpa")
    env, params = make_env(config, "fpa")
    model = Generalist(w.net, env, w.radius_share)
    sym, key = jnp.zeros((), jnp.int32), jax.random.PRNGKey(3)
    encoded = model.encode(w.variables, inst, sym)

    def fly(pathwise, share):
        gradient = (MixedGradient(share) if share else PathwiseGradient()) if pathwise else ScoreGradient()
        return model.fly(w.variables, inst, sym, encoded, key, params, SAMPLING, -1, gradient)

    score, path, mixed = fly(False, 0.0), fly(True, 0.0), fly(True, 0.3)
    assert float(score.mission_time_s) == float(path.mission_time_s)
    assert np.array_equal(score.choice, mixed.choice) and np.allclose(
        score.hover_xy_m, mixed.hover_xy_m, equal_nan=True
    )
    offset = float(score.log_prob) - float(path.log_prob)
    assert abs(offset) > 1e-3  # the offsets' log-probability is in the score's and not in the pathwise one's
    assert float(mixed.log_prob) == pytest.approx(float(path.log_prob) + 0.3 * offset, rel=1e-5)
    assert GeneralistConfig().score_share == 0.5  # the default share, left out of a run's spec at that value
    run = GeneralistRun(Path("unused"), "fpa", dataclasses.replace(TINY, offset_gradient="mixed"), 0, config)
    assert "score_share" not in run.spec()["generalist"]
    other = dataclasses.replace(TINY, offset_gradient="mixed", score_share=0.25)
    assert GeneralistRun(Path("unused"), "fpa", other, 0, config).spec()["generalist"]["score_share"] == 0.25


def test_fine_tuning_starts_from_a_weights_file_and_multi_start_trains(tiny_weights, tmp_path):
    """--init-weights: step 0 is the file's network, the run records the file's hash (a resume must match),
    a file of other sizes is one line; a multi-start (POMO) step trains from there."""
    config = preset("paper")
    ms = dataclasses.replace(TINY, iterations=1, multistart=True)
    run = GeneralistRun(tmp_path / "ft", "fpa", ms, 0, config, init_weights=tiny_weights["fpa"])
    start = load_weights(tiny_weights["fpa"], "fpa").variables
    leaves = zip(jax.tree.leaves(run.initial_state().variables), jax.tree.leaves(start), strict=True)
    assert all(np.array_equal(x, y) for x, y in leaves)
    assert len(run.spec()["init_weights"]["sha256"]) == 64
    state = run.train(progress=False)
    assert int(state.iteration) == 1
    moved = zip(jax.tree.leaves(state.variables), jax.tree.leaves(start), strict=True)
    assert not all(np.array_equal(x, y) for x, y in moved)
    wider = dataclasses.replace(TINY, embed_dim=32)
    with pytest.raises(ValueError, match="another network"):
        GeneralistRun(tmp_path / "x", "ma", wider, 0, config, init_weights=tiny_weights["ma"])
    with pytest.raises(WeightsError, match="for the 'fpa' antenna"):
        GeneralistRun(tmp_path / "y", "ma", TINY, 0, config, init_weights=tiny_weights["fpa"])


def test_a_resumed_training_continues_exactly(tmp_path):
    config = preset("paper")
    four = dataclasses.replace(TINY, iterations=4)
    GeneralistRun(tmp_path / "straight", "fpa", four, 0, config).train(progress=False)
    GeneralistRun(tmp_path / "halves", "fpa", TINY, 0, config).train(progress=False)
    GeneralistRun(tmp_path / "halves", "fpa", four, 0, config).train(resume=True, progress=False)
    a = load_weights(tmp_path / "straight" / "weights.msgpack", "fpa").variables
    b = load_weights(tmp_path / "halves" / "weights.msgpack", "fpa").variables
    assert all(np.array_equal(x, y) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True))
    rows = (tmp_path / "halves" / "metrics.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["2", "4"]
    # another seed is another run: refused, naming what differs
    with pytest.raises(ValueError, match=r"another run .*seed: 0 -> 1"):
        GeneralistRun(tmp_path / "halves", "fpa", four, 1, config).train(resume=True, progress=False)
    faster = dataclasses.replace(four, learning_rate=1e-3)
    with pytest.raises(ValueError, match=r"generalist\.learning_rate: 0\.0002 -> 0\.001"):
        GeneralistRun(tmp_path / "halves", "fpa", faster, 0, config).train(resume=True, progress=False)


def test_an_interrupted_training_keeps_a_checkpoint_and_no_final_weights(tmp_path, monkeypatch):
    import mauav.runs.generalist as generalist_run
    from mauav.runs.training import Interrupted

    config, out = preset("paper"), tmp_path / "r"
    monkeypatch.setattr(generalist_run, "stop_requested", lambda: True)  # Ctrl-C during the first step
    with pytest.raises(Interrupted, match=r"stopped at step 1 of 2.*--resume"):
        GeneralistRun(out, "fpa", TINY, 0, config).train(progress=False)
    assert (out / "checkpoint.msgpack").is_file() and (out / "latest-weights.msgpack").is_file()
    assert not (out / "weights.msgpack").exists()  # a partial network never sits at the final path
    assert (out / "metrics.jsonl").read_text() == ""  # no evaluation yet (every 2 steps)
    monkeypatch.setattr(generalist_run, "stop_requested", lambda: False)
    GeneralistRun(out, "fpa", TINY, 0, config).train(resume=True, progress=False)
    assert load_weights(out / "weights.msgpack", "fpa").meta["iteration"] == 2


def test_every_hyperparameter_has_a_rule_and_configs_validate_themselves():
    from mauav.generalist.config import _RULES

    assert set(_RULES) == {f.name for f in dataclasses.fields(GeneralistConfig)}
    with pytest.raises(ValueError, match=r"generalist\.layers = 0 is invalid: allowed is an integer >= 1"):
        GeneralistConfig(layers=0)


def test_the_seed_ranges_are_disjoint_and_bounded():
    from mauav.generalist.seeds import SEED_RANGES, layout_seeds

    spans = sorted(SEED_RANGES.values())
    assert all(a[1] <= b[0] for a, b in itertools.pairwise(spans))
    assert layout_seeds("benchmark", 3) == [2_000_000, 2_000_001, 2_000_002]
    with pytest.raises(ValueError, match="it holds 100000"):
        layout_seeds("validation", 100_001)


@pytest.mark.parametrize(
    ("args", "owner"),
    [
        (["plan", "--layout-seed", "0", "--set", "generalist.samples=4"], "`mauav train-generalist`"),
        (["train", "--set", "generalist.samples=4"], "`mauav train-generalist`"),
        (["train-generalist", "--set", "sac.batch_size=4"], "`mauav train`"),
    ],
)
def test_hyperparameters_are_refused_by_commands_that_do_not_take_them(args, owner):
    result = CliRunner().invoke(main, args)
    assert result.exit_code != 0 and owner in result.output and result.output.count("\n") == 1


def test_bad_weights_files_are_one_line_errors(tiny_weights, tmp_path):
    with pytest.raises(WeightsError, match="is for the 'ma' antenna, not 'fpa'"):
        load_weights(tiny_weights["ma"], "fpa")
    corrupt = tmp_path / "corrupt.msgpack"
    corrupt.write_bytes(tiny_weights["ma"].read_bytes()[:-50])
    with pytest.raises(WeightsError, match="corrupt"):
        load_weights(corrupt, "ma")
    with pytest.raises(WeightsError, match="does not exist"):
        load_weights(tmp_path / "missing.msgpack", "ma")
    # a file that says one network shape and holds another
    w = load_weights(tiny_weights["ma"], "ma")
    meta = dict(w.meta, net={**w.meta["net"], "embed_dim": 32})
    wrong = tmp_path / "wrong.msgpack"
    save_checkpoint(wrong, w.variables, meta)
    with pytest.raises(WeightsError, match="does not match"):
        load_weights(wrong, "ma")
    not_weights = tmp_path / "run-checkpoint.msgpack"
    save_checkpoint(not_weights, w.variables, {"spec": {}})
    with pytest.raises(WeightsError, match="not a generalist weights file"):
        load_weights(not_weights, "ma")
    result = CliRunner().invoke(
        main,
        ["plan", "--layout-seed", "0", "--method", "policy", "--antenna", "fpa", "--weights", str(corrupt)],
    )
    assert result.exit_code != 0
    assert result.output.count("\n") == 1 and "corrupt" in result.output


# K = 200: the same path, padded larger (a slow check)
@pytest.mark.parametrize("k", [5, pytest.param(200, marks=pytest.mark.slow)])
def test_plan_method_policy_on_small_and_large_layouts(tiny_weights, tmp_path, k):
    config = preset("paper").with_overrides({"scenario.num_bds": k, "mdp.max_steps": max(50, k)})
    layout_file = tmp_path / "layout.json"
    save_layout(layout_from_seed(11, config.scenario), layout_file, 200.0)
    args = ["plan", "--method", "policy", "--layout", str(layout_file), "--set", f"scenario.num_bds={k}",
            "--set", f"mdp.max_steps={max(50, k)}", "--weights", str(tiny_weights["ma"]), "--samples", "0",
            "--bound-time", "0.2", "--save-plan", str(tmp_path / "plan.json"), "--json",
            *(["--refine", "0.2", "--nudge"] if k == 5 else [])]  # fmt: skip
    if k == 5:  # --weights twice: an ensemble (of one network here), said in the label
        shown = CliRunner().invoke(
            main, [a for a in args if a != "--json"] + ["--weights", str(tiny_weights["ma"])]
        )
        assert (
            shown.exit_code == 0 and "(greedy, 2 networks, placed, nudged, refined 0.2 s)" in shown.output
        ), shown.output
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["finished"] and report["method"] == "policy"
    assert report["summary"]["bds_read"] == k
    steps = json.loads((tmp_path / "plan.json").read_text())["steps"]
    assert len(steps) == report["summary"]["hover_points"]


def test_too_many_hover_points_for_the_episode_is_a_clear_error(tiny_weights):
    config = preset("paper").with_overrides({"scenario.num_bds": 30, "mdp.max_steps": 2})
    with pytest.raises(ValueError, match=r"raise mdp\.max_steps"):
        plan_with_policy(config, layout_from_seed(0, config.scenario), "fpa", 0, weights=tiny_weights["fpa"])


@pytest.mark.parametrize("antenna", ["ma", "fpa"])
def test_a_shipped_file_read_as_saved_is_the_network_s_parameters(antenna):
    """A shipped weights file is read without the network's template (``load_weights(shipped=True)``): the
    same parameters, leaf by leaf (structure, shape, dtype, value), as restoring it into the template."""
    for path in shipped_weights_paths(antenna):
        fast = load_weights(path, antenna, shipped=True)
        checked = load_weights(path, antenna)
        assert jax.tree.structure(fast.variables) == jax.tree.structure(checked.variables)
        for a, b in zip(jax.tree.leaves(fast.variables), jax.tree.leaves(checked.variables), strict=True):
            assert np.shape(a) == np.shape(b) and np.asarray(a).dtype == np.asarray(b).dtype
            np.testing.assert_array_equal(a, b)
        assert fast.net == checked.net and fast.radius_share == checked.radius_share


# the FPA's: out of CI (13 s on 2 cores); the main job's test plans with the FPA's shipped weights too
@pytest.mark.parametrize("antenna", ["ma", pytest.param("fpa", marks=pytest.mark.slow)])
def test_the_shipped_weights_plan_the_paper_layout(antenna):
    if not shipped_weights_path(antenna).is_file():
        pytest.fail(f"the package ships no generalist weights for {antenna}")
    config = preset("paper")
    layout = layout_from_seed(0, config.scenario)
    w = get_weights(antenna)
    assert w.meta["iteration"] > 0
    files = shipped_weights_paths(antenna)  # the MA's two networks (an ensemble), the FPA's one
    assert len(files) == {"ma": 2, "fpa": 1}[antenna]
    assert all(get_weights(antenna, f).meta["iteration"] > 0 for f in files)
    gradients = [get_weights(antenna, f).meta["generalist"]["offset_gradient"] for f in files]
    assert gradients == {"ma": ["pathwise", "mixed"], "fpa": ["pathwise"]}[antenna]
    plan = plan_with_policy(config, layout, antenna, samples=2)
    env, params = make_env(config, antenna, layout)
    _, summary = PlanPolicy("p", plan_actions(config, layout, antenna, plan)).rollout(
        env, params, jax.random.PRNGKey(0)
    )
    assert summary.all_read


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("generalist.samples=1", "shared baseline needs >= 2"),
        ("generalist.k_min=60", "k_min = 60 is invalid"),
        ("generalist.radius_share=1.5", "radius_share = 1.5 is invalid"),
        ("generalist.learning_rate=nan", "learning_rate = nan is invalid"),
        ("generalist.nope=3", "unknown key 'generalist.nope'"),
        ("generalist.ma_pointing=best", "ma_pointing = 'best' is invalid"),
        ("generalist.offset_gradient=exact", "offset_gradient = 'exact' is invalid"),
        ("generalist.turning_slope=maybe", "turning_slope = 'maybe' is invalid"),
        ("generalist.score_share=1.5", "score_share = 1.5 is invalid"),
        ("generalist.score_share=0", "score_share = 0.0 is invalid"),
        ("generalist.score_share=0.3", "score_share = 0.3 has no effect with offset_gradient = 'score'"),
    ],
)
def test_train_generalist_refuses_bad_hyperparameters(tmp_path, item, message):
    result = CliRunner().invoke(main, ["train-generalist", "--out", str(tmp_path / "r"), "--set", item])
    assert result.exit_code != 0
    assert message in result.output and result.output.count("\n") == 1


def test_train_generalist_trains_and_resumes_from_the_command_line(tmp_path):
    changed = {f.name: getattr(TINY, f.name) for f in dataclasses.fields(TINY)
               if getattr(TINY, f.name) != getattr(GeneralistConfig(), f.name)}  # fmt: skip
    sets = [f"--set=generalist.{name}={value}" for name, value in changed.items()]
    # the first run takes them from a [generalist] table of a scenario file, as mauav train takes [sac]
    toml = tmp_path / "tiny.toml"
    toml.write_text("[generalist]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in changed.items()))
    out = tmp_path / "run"
    # the FPA and TINY, as the resume test trains: the same compiled training step
    first = CliRunner().invoke(
        main, ["train-generalist", "--antenna", "fpa", "--out", str(out), "--quiet", "--config", str(toml)]
    )
    assert first.exit_code == 0, first.output
    assert "2 of 2 steps" in first.output
    again = CliRunner().invoke(
        main, ["train-generalist", "--antenna", "fpa", "--out", str(out), "--quiet", *sets]
    )
    assert again.exit_code != 0 and "--resume" in again.output
    more = [s if "iterations" not in s else "--set=generalist.iterations=4" for s in sets]
    resumed = CliRunner().invoke(
        main, ["train-generalist", "--antenna", "fpa", "--out", str(out), "--quiet", "--resume", *more]
    )
    assert resumed.exit_code == 0, resumed.output
    assert "4 of 4 steps" in resumed.output
    assert load_weights(out / "seed-0" / "weights.msgpack", "fpa").meta["iteration"] == 4


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["train-generalist", "--set", "scenario.num_bds=30"], "draws K and L per layout"),
        (["train-generalist", "--set", "scenario.return_to_start=true"], "return_to_start is not supported"),
        (
            ["plan", "--layout-seed", "0", "--method", "policy", "--time-limit", "3"],
            "--time-limit is not an option of method 'policy'",
        ),
        (
            ["plan", "--layout-seed", "0", "--samples", "4"],
            "--samples is not an option of method 'cetsp'",
        ),
        (
            ["plan", "--layout-seed", "0", "--refine", "0.5"],
            "--refine is not an option of method 'cetsp'",
        ),
        (
            ["plan", "--layout-seed", "0", "--nudge"],
            "--nudge is not an option of method 'cetsp'",
        ),
    ],
)
def test_options_that_do_not_apply_are_refused(tmp_path, args, message):
    result = CliRunner().invoke(
        main, [*args, *(["--out", str(tmp_path / "r")] if args[0] == "train-generalist" else [])]
    )
    assert result.exit_code != 0
    assert message in result.output and result.output.count("\n") == 1
    assert not (tmp_path / "r").exists()
