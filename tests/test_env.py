"""Environment: API conformance, hand-computed episodes, options, accounting, determinism."""

import dataclasses
import json
import math

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from click.testing import CliRunner

import hand_episodes as hand
import numpy_reference as ref
from mauav.cli import main
from mauav.config import preset
from mauav.env import DataCollectionEnv, LayoutError, layout_from_seed, load_layout, make_env, save_layout
from mauav.env.core import PhysicalAction
from mauav.env.plan import PlanError, load_plan, plan_to_actions
from mauav.env.rollout import rollout_actions, rollout_policy


def random_policy(params, obs, key):
    # params is an array whose length is the action dimension
    return jax.random.uniform(key, params.shape, minval=-1.0, maxval=1.0)


@pytest.fixture(scope="module", params=["ma", "fpa"])
def env_and_params(request):
    env = DataCollectionEnv(20, request.param)
    return env, env.default_params


# ---------------------------------------------------------------- API conformance
def test_reset_and_step_shapes_dtypes_and_bounds(env_and_params):
    env, params = env_and_params
    obs, state = env.reset(jax.random.PRNGKey(0), params)
    assert obs.shape == (62,) and obs.dtype == jnp.float32
    assert env.observation_space(params).contains(obs)
    for i in range(30):
        action = env.action_space(params).sample(jax.random.PRNGKey(i))
        obs, state, reward, terminated, truncated, info = env.step(
            jax.random.PRNGKey(100 + i), state, action, params
        )
        assert obs.shape == (62,) and env.observation_space(params).contains(obs)
        assert reward.shape == () and reward.dtype == jnp.float32
        assert terminated.dtype == jnp.bool_ and truncated.dtype == jnp.bool_
        assert info["served"].shape == (20,) and info["energy_j"].shape == (4,)


def test_no_retracing_across_steps(env_and_params):
    env, params = env_and_params

    @jax.jit
    @chex.assert_max_traces(n=1)
    def step(key, state, action):
        return env.step(key, state, action, params)

    _, state = env.reset(jax.random.PRNGKey(0), params)
    for i in range(5):
        action = jax.random.uniform(jax.random.PRNGKey(i), (env.action_dim,), minval=-1, maxval=1)
        _, state, *_ = step(jax.random.PRNGKey(i), state, action)
    chex.clear_trace_counter()


def test_jit_vmap_equals_a_loop(env_and_params):
    env, params = env_and_params
    keys = jax.random.split(jax.random.PRNGKey(3), 8)
    actions = jax.random.uniform(jax.random.PRNGKey(4), (8, env.action_dim), minval=-1, maxval=1)
    _, states = jax.vmap(env.reset, in_axes=(0, None))(keys, params)
    batched = jax.jit(jax.vmap(env.step, in_axes=(0, 0, 0, None)))(keys, states, actions, params)
    for i in range(8):
        _, state = env.reset(keys[i], params)
        single = env.step(keys[i], state, actions[i], params)
        np.testing.assert_allclose(np.asarray(batched[0][i]), np.asarray(single[0]), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(float(batched[2][i]), float(single[2]), rtol=1e-5)


def test_values_finite_over_random_episodes():
    for antenna, dim in (("ma", 4), ("fpa", 2)):
        env = DataCollectionEnv(20, antenna)
        params = dataclasses.replace(env.default_params, random_layouts=True)
        keys = jax.random.split(jax.random.PRNGKey(7), 64)

        def episode(key, env=env, params=params, dim=dim):
            return rollout_policy_arrays(env, params, dim, key)

        rewards, obs = jax.jit(jax.vmap(episode))(keys)
        assert np.isfinite(np.asarray(rewards)).all() and np.isfinite(np.asarray(obs)).all()


def rollout_policy_arrays(env, params, dim, key):
    k0, k1 = jax.random.split(key)
    _obs, state = env.reset(k0, params)

    def body(carry, k):
        state = carry
        a = jax.random.uniform(k, (dim,), minval=-1, maxval=1)
        obs, state, r, *_ = env.step(k, state, a, params)
        return state, (r, obs)

    _, out = jax.lax.scan(body, state, jax.random.split(k1, 60))
    return out


def test_fixed_layout_is_the_same_every_episode_random_is_not():
    env = DataCollectionEnv(20, "ma")
    params = env.default_params
    _, s1 = env.reset(jax.random.PRNGKey(1), params)
    _, s2 = env.reset(jax.random.PRNGKey(2), params)
    np.testing.assert_array_equal(np.asarray(s1.layout.bd_xy_m), np.asarray(s2.layout.bd_xy_m))
    rparams = dataclasses.replace(params, random_layouts=True)
    _, r1 = env.reset(jax.random.PRNGKey(1), rparams)
    _, r2 = env.reset(jax.random.PRNGKey(2), rparams)
    assert not np.allclose(np.asarray(r1.layout.bd_xy_m), np.asarray(r2.layout.bd_xy_m))
    xy = np.asarray(r1.layout.bd_xy_m)
    mbit = np.asarray(r1.layout.data_bits) / 1e6
    assert (xy >= 0).all() and (xy <= 200).all() and (mbit >= 0.1).all() and (mbit <= 0.5).all()


# ---------------------------------------------------------------- hand-computed episodes
def run_plan(antenna, plan, **overrides):
    env = DataCollectionEnv(3, antenna)
    params = env.make_params(hand.config(**overrides), layout=hand.layout())
    return rollout_actions(env, params, plan_to_actions(env, params, plan))


def test_reference_rates_used_in_the_worked_examples():
    xi = 10 ** (-1.5 / 10)
    assert ref.rate_bps(ref.path_loss_db(np.array(10.0)), xi) == pytest.approx(hand.RATE_MA_10M, rel=2e-4)
    assert ref.rate_bps(ref.path_loss_db(np.array(0.0)), xi) == pytest.approx(hand.RATE_MA_0M, rel=2e-4)
    assert ref.rate_bps(ref.path_loss_db(np.array(0.0), g_tr=5.0), xi) == pytest.approx(
        hand.RATE_FPA_0M, rel=2e-4
    )
    assert ref.propulsion_w(10.0) == pytest.approx(hand.P_CRUISE_W, abs=1e-3)
    assert ref.propulsion_w(0.0) == pytest.approx(hand.P_HOVER_W, abs=1e-3)


def test_hand_computed_ma_episode():
    traj, s = run_plan("ma", hand.MA_PLAN)
    e = hand.MA_EXPECT
    assert s.all_read and not s.truncated and s.steps == 2 and s.hover_points == e["hover_points"]
    assert s.distance_m == pytest.approx(e["distance_m"], rel=1e-5)
    assert s.fly_time_s == pytest.approx(e["fly_time_s"], rel=1e-5)
    assert s.ma_time_s == pytest.approx(e["ma_time_s"], abs=1e-5)
    assert s.read_time_s == pytest.approx(e["read_time_s"], rel=1e-3)
    assert s.mission_time_s == pytest.approx(e["mission_time_s"], abs=1e-3)
    assert s.energy_j["ma"] == pytest.approx(e["ma_energy_j"], rel=1e-5)
    assert s.energy_j["flight"] == pytest.approx(hand.P_CRUISE_W * e["fly_time_s"], rel=1e-4)
    assert s.energy_j["hover"] == pytest.approx(hand.P_HOVER_W * (1.0 + e["read_time_s"]), rel=1e-4)
    assert s.energy_j["comm"] == pytest.approx(e["read_time_s"], rel=1e-3)
    np.testing.assert_allclose(traj.rewards, e["rewards"], atol=1e-3)
    assert traj.sequence[0].tolist() == [1, 0, -1]  # greedy: B (no turn), then A
    assert traj.read_at().tolist() == [0, 0, 1]


def test_hand_computed_fpa_episode():
    traj, s = run_plan("fpa", hand.FPA_PLAN)
    e = hand.FPA_EXPECT
    assert s.all_read and s.steps == 3 and s.hover_points == e["hover_points"]
    assert s.distance_m == pytest.approx(e["distance_m"], rel=1e-5)
    assert s.ma_time_s == 0.0 and s.energy_j["ma"] == 0.0
    assert s.read_time_s == pytest.approx(e["read_time_s"], rel=1e-3)
    assert s.mission_time_s == pytest.approx(e["mission_time_s"], abs=1e-3)
    np.testing.assert_allclose(traj.rewards, e["rewards"], atol=1e-3)
    assert traj.read_at().tolist() == [0, 1, 2]


@pytest.mark.parametrize(
    ("order", "turn_time", "first"),
    [("greedy", 1.0, [1, 0]), ("index", 2.0, [0, 1]), ("optimal", 1.0, [1, 0])],
)
def test_turn_orders(order, turn_time, first):
    # index order from phi = 0: A (phi = pi, 1 s) then back to B (phi = 0, 1 s)
    traj, s = run_plan("ma", hand.MA_PLAN, **{"ma.turn_order": order})
    assert s.ma_time_s == pytest.approx(turn_time, abs=1e-5)
    assert traj.sequence[0][:2].tolist() == first


def test_azimuth_wrap_option_shortens_turns():
    # start pointing at phi = 1.9 pi: no wrap turns 0.9 pi to A and pi to B = 1.9 s (greedy: A first)
    plan = [dict(hand.MA_PLAN[0], phi_init=1.9 * math.pi), hand.MA_PLAN[1]]
    _, plain = run_plan("ma", plan)
    _, wrapped = run_plan("ma", plan, **{"ma.azimuth_wrap": True})
    assert plain.ma_time_s == pytest.approx(1.9, abs=1e-4)
    # wrap: 0.1 pi to B (phi = 0 = 2 pi), then pi to A = 1.1 s
    assert wrapped.ma_time_s == pytest.approx(1.1, abs=1e-4)


@pytest.mark.parametrize(
    ("mode", "distance", "end"), [("clip", 50.0, (0.0, 50.0)), ("reject", 0.0, (0.0, 0.0))]
)
def test_move_clip_and_reject(mode, distance, end):
    # from (0, 0), a_f = 0.25 -> 70.71 m towards 3 pi / 4: target (-50, 50) is outside the square
    plan = [{"a_f": 0.25, "a_r": 0.75 * math.pi, "theta_init": 0.0, "phi_init": 0.0}]
    traj, s = run_plan("ma", plan, **{"mdp.move_mode": mode})
    assert s.distance_m == pytest.approx(distance, abs=1e-3)
    np.testing.assert_allclose(traj.positions_m[-1], end, atol=1e-3)


def test_truncation_at_step_limit_and_termination_when_all_read():
    plan = [{"a_f": 0.0, "a_r": 0.0}] * 10
    _, s = run_plan("ma", plan, **{"mdp.max_steps": 4})
    assert s.truncated and s.steps == 4 and not s.all_read
    _, done = run_plan("ma", [*hand.MA_PLAN, {"a_f": 0.5, "a_r": 0.0}])
    assert done.all_read and done.steps == 2  # the step after termination is not taken


def test_accounting_parts_sum_to_totals_and_reward_formula():
    env = DataCollectionEnv(20, "ma")
    params = env.default_params
    traj, s = rollout_policy(env, params, random_policy, jnp.zeros(4), jax.random.PRNGKey(11))
    assert s.mission_time_s == pytest.approx(s.fly_time_s + s.ma_time_s + s.read_time_s, rel=1e-4)
    assert s.total_energy_j == pytest.approx(sum(s.energy_j.values()), rel=1e-6)
    np.testing.assert_allclose(traj.energy_j.sum(axis=0), list(s.energy_j.values()), rtol=1e-4)
    assert s.distance_m == pytest.approx(traj.distance_m.sum(), rel=1e-4)
    n = traj.served.sum(axis=1)
    finish = np.zeros(len(n))
    if s.all_read:
        finish[-1] = 500.0
    expected = 50.0 * n + finish - traj.fly_time_s - traj.ma_time_s - traj.read_time_s
    np.testing.assert_allclose(traj.rewards, expected, rtol=1e-5, atol=1e-4)
    assert s.hover_points == int((n > 0).sum())
    assert s.bds_read == int(n.sum())


def test_battery_limit_terminates():
    env = DataCollectionEnv(3, "ma")
    params = env.make_params(hand.config(**{"scenario.battery_j": 100.0}), layout=hand.layout())
    _, s = rollout_actions(env, params, plan_to_actions(env, params, hand.MA_PLAN))
    assert s.steps == 1 and not s.all_read  # the first step already spends 10.63 s * 40.6 W


# ---------------------------------------------------------------- layouts and plans
def test_layout_json_round_trip(tmp_path):
    config = hand.config()
    path = tmp_path / "layout.json"
    save_layout(hand.layout(), path, 200.0)
    loaded = load_layout(path, config.scenario)
    np.testing.assert_allclose(np.asarray(loaded.bd_xy_m), hand.BD_XY)
    np.testing.assert_allclose(np.asarray(loaded.data_bits), hand.DATA_MBIT * 1e6, rtol=1e-6)


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ({"side_m": 200}, "missing field 'bds'"),
        ({"bds": [{"x_m": 1, "y_m": 2}] * 3}, "missing field 'data_mbit'"),
        (
            {
                "bds": [{"x_m": 1, "y_m": 2, "data_mbit": 0.2}] * 2
                + [{"x_m": 250, "y_m": 2, "data_mbit": 0.2}]
            },
            "outside the square",
        ),
        ({"bds": [{"x_m": 1, "y_m": 2, "data_mbit": -0.2}] * 3}, "allowed is > 0"),
        ({"bds": [{"x_m": 1, "y_m": 2, "data_mbit": 0.2}] * 2}, "has 2 BDs"),
        ({"side_m": 100, "bds": []}, "side_m = 100"),
    ],
)
def test_bad_layout_files(tmp_path, doc, needle):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(LayoutError) as err:
        load_layout(path, hand.config().scenario)
    assert needle in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ([], "non-empty list"),
        ([{"x_m": 1}], "missing 'y_m'"),
        ([{"a_f": "x", "a_r": 0}], "not a number"),
        ([{"a_f": 2, "a_r": 0}], "outside [0, 1]"),
        ("{", "not valid JSON"),
    ],
)
def test_bad_plan_files(tmp_path, doc, needle):
    path = tmp_path / "plan.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    with pytest.raises(PlanError) as err:
        load_plan(path)
    assert needle in str(err.value)


def test_layout_seed_is_deterministic():
    config = hand.config()
    a = layout_from_seed(5, config.scenario)
    b = layout_from_seed(5, config.scenario)
    np.testing.assert_array_equal(np.asarray(a.bd_xy_m), np.asarray(b.bd_xy_m))


# ---------------------------------------------------------------- the simulate command
@pytest.mark.parametrize(
    ("antenna", "plan", "expect"),
    [("ma", hand.MA_PLAN, hand.MA_EXPECT), ("fpa", hand.FPA_PLAN, hand.FPA_EXPECT)],
)
def test_simulate_cli_reproduces_hand_episodes(tmp_path, antenna, plan, expect):
    plan_file, layout_file = tmp_path / "plan.json", tmp_path / "layout.json"
    plan_file.write_text(json.dumps(plan))
    save_layout(hand.layout(), layout_file, 200.0)
    args = [
        "simulate",
        "--plan",
        str(plan_file),
        "--layout",
        str(layout_file),
        "--antenna",
        antenna,
        "--set",
        "scenario.num_bds=3",
        "--json",
    ]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["all_read"] and data["mission_time_s"] == pytest.approx(expect["mission_time_s"], abs=1e-3)
    assert data["distance_m"] == pytest.approx(expect["distance_m"], rel=1e-5)
    text = CliRunner().invoke(main, [*args[:-1], "--save-trajectory", str(tmp_path / "flown.json")])
    assert "all BDs read" in text.output and f"{expect['mission_time_s']:.2f} s" in text.output
    viewed = CliRunner().invoke(main, ["view", str(tmp_path / "flown.json")])
    assert viewed.exit_code == 0 and (tmp_path / "flown.html").read_text().count('class="bd"') == 3


def test_simulate_cli_errors_are_one_line(tmp_path):
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(json.dumps([{"x_m": 500, "y_m": 0}]))
    result = CliRunner().invoke(main, ["simulate", "--plan", str(plan_file), "--layout-seed", "0"])
    assert result.exit_code != 0 and "outside [0, 200]^2" in result.output
    assert len(result.output.strip().splitlines()) == 1
    result = CliRunner().invoke(main, ["simulate", "--plan", str(plan_file)])
    assert "give --layout FILE or --layout-seed N" in result.output


def test_physical_step_matches_normalised_step():
    env = DataCollectionEnv(20, "ma")
    params = env.default_params
    _, state = env.reset(jax.random.PRNGKey(0), params)
    u = jnp.array([-0.5, 0.2, 0.4, -0.8])
    phys = env.to_physical(u)
    assert float(phys.a_f) == pytest.approx(0.25)
    assert float(phys.a_r) == pytest.approx(1.2 * math.pi, rel=1e-6)
    assert float(phys.theta_init) == pytest.approx(0.7 * math.pi / 2, rel=1e-6)
    a = env.step_env(None, state, u, params)
    b = env.step_physical(state, PhysicalAction(phys.a_f, phys.a_r, phys.theta_init, phys.phi_init), params)
    np.testing.assert_allclose(np.asarray(a[0]), np.asarray(b[0]))


# ---------------------------------------------------------------- learning options (docs/agents.md study)
def test_relative_observation_is_the_displacement_to_each_bd():
    config = hand.config(**{"mdp.observation": "relative"})
    env, params = make_env(config, "ma", hand.layout())
    obs, _ = env.reset(jax.random.PRNGKey(0), params)
    d_max = 200.0 * math.sqrt(2.0)
    expect = np.concatenate([[0.0, 0.0], [0, 0, 0], hand.BD_XY[:, 0] / d_max, hand.BD_XY[:, 1] / d_max])
    np.testing.assert_allclose(np.asarray(obs), expect, atol=1e-6)
    assert float(np.min(env.observation_space(params).low)) == -1.0 and env.obs_dim == obs.shape[0]


def test_shaping_telescopes_to_the_start_potential():
    """With gamma = 1, the shaped return minus the paper's return is -Phi(s0) = w d_nearest / v_u."""
    import jax.numpy as jnp

    from mauav.env.plan import plan_to_actions
    from mauav.env.rollout import rollout_actions

    returns = {}
    for w in (0.0, 2.0):
        config = hand.config(**{"mdp.shaping": w, "mdp.gamma": 1.0})
        env, params = make_env(config, "ma", hand.layout())
        acts = plan_to_actions(env, params, hand.MA_PLAN)
        returns[w] = rollout_actions(env, params, acts)[1].episode_return
    nearest = float(jnp.min(jnp.linalg.norm(jnp.asarray(hand.BD_XY), axis=1)))
    assert returns[2.0] - returns[0.0] == pytest.approx(2.0 * nearest / 10.0, rel=1e-4)


def test_target_action_reaches_its_point_and_from_physical_inverts_it():
    config = hand.config(**{"mdp.action": "target"})
    env, params = make_env(config, "ma", hand.layout())
    _, state = env.reset(jax.random.PRNGKey(0), params)
    u = np.array([-0.6, 0.2, 0.4, -0.8], np.float32)  # (x, y) = (40, 120) m
    _, moved, _, _, info = env.step_env(None, state, u, params)
    np.testing.assert_allclose(np.asarray(moved.uav_xy_m), [40.0, 120.0], atol=1e-4)
    assert float(info["distance_m"]) == pytest.approx(math.hypot(40.0, 120.0), rel=1e-5)
    phys = env.to_physical(u, state, params)
    assert float(phys.a_f) == pytest.approx(math.hypot(40.0, 120.0) / (200.0 * math.sqrt(2.0)), rel=1e-5)
    np.testing.assert_allclose(np.asarray(env.from_physical(phys, params)), u, atol=1e-5)
    polar_env, polar_params = make_env(hand.config(), "ma", hand.layout())
    polar = polar_env.to_physical(u)
    np.testing.assert_allclose(np.asarray(polar_env.from_physical(polar, polar_params)), u, atol=1e-5)
    with pytest.raises(ValueError, match="needs the state"):
        env.to_physical(u, None, params)


def test_plan_transitions_replay_the_plan_through_the_agent_actions():
    from mauav.env.plan import plan_to_actions, plan_transitions
    from mauav.env.rollout import rollout_actions

    for action_mode in ("polar", "target"):
        env, params = make_env(hand.config(**{"mdp.action": action_mode}), "ma", hand.layout())
        acts = plan_to_actions(env, params, hand.MA_PLAN)
        data = plan_transitions(env, params, acts)
        summary = rollout_actions(env, params, acts)[1]
        assert data["terminated"][-1] == 1.0 and data["terminated"][:-1].sum() == 0
        # the target action reaches the plan's points exactly; the polar one only within float32
        # rounding, which on this hand layout (a BD at the edge of a turn) costs 1 s of turning
        tolerance = 1e-4 if action_mode == "target" else 1.0 / 600
        assert float(np.sum(data["reward"])) == pytest.approx(summary.episode_return, rel=tolerance)
        np.testing.assert_array_equal(data["obs"][1:], data["next_obs"][:-1])
        assert data["action"].shape == (len(acts), 4) and np.all(np.abs(data["action"]) <= 1.0)


def test_a_plan_resolves_in_one_compiled_scan_not_a_step_per_call(monkeypatch):
    """simulate of a 100,000-step plan took 7 minutes through a jitted call per step; the walk is one scan
    (no per-step call), and gives the same actions and mission as before."""
    from mauav.env.core import DataCollectionEnv

    env = DataCollectionEnv(3, "ma")
    params = env.make_params(hand.config(), layout=hand.layout())
    expected = rollout_actions(env, params, plan_to_actions(env, params, hand.MA_PLAN))[1]

    def no_step(*args, **kwargs):
        raise AssertionError("plan_to_actions stepped through Python")

    monkeypatch.setattr(DataCollectionEnv, "jit_step_physical", no_step)
    steps = hand.MA_PLAN + [{"a_f": 0.0, "a_r": 0.0}] * 3000  # hovering in place after the mission
    actions = plan_to_actions(env, params, steps)
    assert actions.shape == (len(steps), 6) and np.isnan(actions[len(hand.MA_PLAN) :, 4:]).all()
    summary = rollout_actions(env, params, actions[: len(hand.MA_PLAN)])[1]
    assert summary.mission_time_s == expected.mission_time_s and summary.bds_read == expected.bds_read


@pytest.mark.parametrize("antenna", ["ma", "fpa"])
def test_a_batch_of_flights_equals_one_flight_each(antenna):
    """``rollout_action_batch`` (one program, plans padded to one length) flies every plan exactly as
    ``rollout_actions`` does alone, a shorter unfinished plan included."""
    from mauav.env.rollout import rollout_action_batch
    from mauav.planners.planner import nearest_neighbour_plan

    config = preset("paper")
    layouts = [layout_from_seed(s, config.scenario) for s in range(4)]
    actions = [nearest_neighbour_plan(config, lay, antenna).actions for lay in layouts]
    actions[2] = actions[2][:5]  # stops before every BD is read
    env, params = make_env(config, antenna, layouts[0])
    batch = rollout_action_batch(env, params, layouts, actions)
    assert not batch[2][1].all_read and all(s.all_read for i, (_, s) in enumerate(batch) if i != 2)
    for layout, acts, (traj, summary) in zip(layouts, actions, batch, strict=True):
        env1, params1 = make_env(config, antenna, layout)
        traj1, summary1 = rollout_actions(env1, params1, acts)
        assert summary == summary1
        for field in dataclasses.fields(traj):
            np.testing.assert_array_equal(getattr(traj, field.name), getattr(traj1, field.name))
