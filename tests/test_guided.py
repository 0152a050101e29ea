"""Learning from the planner (docs/agents.md, study): prior transitions in the replay, a guide that
continues the plan from any state, behaviour cloning toward it, and the prior data of a run on disk."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from click.testing import CliRunner

import hand_episodes as hand
from mauav.agents.replay import PriorData, Replay
from mauav.agents.sac import SACConfig
from mauav.agents.train import make_train
from mauav.cli import main
from mauav.config import ConfigError
from mauav.env import make_env
from mauav.env.plan import plan_to_actions, plan_transitions
from mauav.planners.guide import make_plan_guide, plan_guide_data
from mauav.policy import LearnedPolicy


def hand_prior(antenna="ma", plan=None):
    config = hand.config(**{"mdp.action": "target", "mdp.max_steps": 10})
    env, params = make_env(config, antenna, hand.layout())
    plan = plan or (hand.MA_PLAN if antenna == "ma" else hand.FPA_PLAN)
    acts = plan_to_actions(env, params, plan)
    data = plan_transitions(env, params, acts)
    guide = make_plan_guide(env, params, plan_guide_data(env, params, acts))
    transitions = Replay(**{k: jnp.asarray(v) for k, v in data.items()})
    return env, params, PriorData(transitions, guide)


def test_the_guide_follows_the_plan_and_returns_to_what_is_left():
    # the FPA plan, its first point 5 m from BD A (60, 80) (still within the 7.17 m disc)
    _, _, prior = hand_prior("fpa", [{"x_m": 65.0, "y_m": 80.0}, *hand.FPA_PLAN[1:]])
    obs = prior.transitions.obs
    action, defined = prior.guide(obs)
    np.testing.assert_allclose(np.asarray(action), np.asarray(prior.transitions.action), atol=1e-6)
    assert bool(jnp.all(defined))
    # BD A (the first plan point's) unread but B and C read, the UAV anywhere: back to A's point
    off_plan = np.asarray(obs[-1]).copy()
    off_plan[:2] = [0.9, 0.1]
    off_plan[2:5] = [0.0, 1.0, 1.0]
    back, _ = prior.guide(jnp.asarray(off_plan)[None])
    np.testing.assert_allclose(np.asarray(back[0]), np.asarray(prior.transitions.action[0]), atol=1e-6)
    # near A's plan point (65, 80) but A unread (the point was missed): 3 m towards A, then above A
    for here, expect in (((65.5, 80.0), (62.0, 80.0)), ((62.3, 80.0), (60.0, 80.0))):
        missed = off_plan.copy()
        missed[:2] = np.asarray(here) / 200.0
        step, _ = prior.guide(jnp.asarray(missed)[None])
        np.testing.assert_allclose(np.asarray(step[0, :2]) * 100.0 + 100.0, expect, atol=1e-3)
    done = off_plan.copy()
    done[2:5] = 1.0
    assert not bool(prior.guide(jnp.asarray(done)[None])[1][0])


@pytest.mark.slow  # 77 s of CI's loaded cores: the algorithm is checked in CI by the cloning test (test_cloning_alone_...)
def test_guided_sac_imitates_the_plan_and_reads_every_bd():
    env, params, prior = hand_prior("ma")
    config = SACConfig(
        total_steps=3000, num_envs=2, learning_starts=200, batch_size=64, buffer_size=3000,
        hidden=(32, 32), updates_per_step=1.0, prior_data="planner", bc_weight=100.0,
        critic_layer_norm=True,
    )  # fmt: skip
    trainer = make_train(config, env, params, log_interval_steps=1000, prior=prior)
    keys = jax.random.split(jax.random.PRNGKey(0), 3)  # three seeds, vmapped: each must imitate
    states, _ = jax.jit(jax.vmap(trainer.train))(keys)
    for seed in range(3):
        actor = jax.tree.map(lambda x, s=seed: x[s], states.actor_params)
        action = trainer.act(actor, prior.transitions.obs, None)
        # within 0.5 m of the planned hover points (1 action unit = 100 m)
        assert float(jnp.max(jnp.abs(action[:, :2] - prior.transitions.action[:, :2]))) < 5e-3, seed
        summary = LearnedPolicy("guided", trainer.act, actor).rollout(env, params, jax.random.PRNGKey(0))[1]
        assert summary.all_read and summary.steps == 2, seed


def test_cloning_alone_without_rl_loss_or_prior_transitions_still_copies_the_plan():
    env, params, prior = hand_prior("ma")
    config = SACConfig(
        total_steps=3000, num_envs=2, learning_starts=200, batch_size=64, buffer_size=3000,
        hidden=(32, 32), prior_data="planner", bc_weight=100.0, prior_fraction=0.0, actor_rl_weight=0.0,
    )  # fmt: skip
    trainer = make_train(config, env, params, log_interval_steps=1000, prior=prior)
    state, _ = jax.jit(trainer.train)(jax.random.PRNGKey(0))
    action = trainer.act(state.actor_params, prior.transitions.obs, None)
    # within 3 m of the planned hover points (less precise than with the prior transitions in the batch)
    assert float(jnp.max(jnp.abs(action[:, :2] - prior.transitions.action[:, :2]))) < 3e-2
    summary = LearnedPolicy("bc", trainer.act, state.actor_params).rollout(
        env, params, jax.random.PRNGKey(0)
    )[1]
    assert summary.all_read and summary.steps == 2


def test_prior_data_options_are_checked():
    env, params, prior = hand_prior("ma")
    with pytest.raises(ConfigError, match="needs the prior transitions"):
        make_train(SACConfig(prior_data="planner"), env, params)
    with pytest.raises(ConfigError, match=r"sac\.prior_data = 'none'"):
        make_train(SACConfig(), env, params, prior=prior)
    with pytest.raises(ConfigError, match="needs a guide"):
        make_train(
            SACConfig(prior_data="planner", bc_weight=1.0), env, params, prior=PriorData(prior.transitions)
        )
    with pytest.raises(ConfigError, match=r"sac\.prior_data = 'expert' is invalid: allowed is one of 'none'"):
        SACConfig(prior_data="expert")
    with pytest.raises(ConfigError, match=r"sac\.critic_layer_norm = 1 is invalid"):
        SACConfig(critic_layer_norm=1)
    with pytest.raises(ConfigError, match=r"sac\.actor_rl_weight = 0 leaves the actor nothing to learn"):
        SACConfig(actor_rl_weight=0.0)
    with pytest.raises(ConfigError, match=r"sac\.actor_rl_weight = 0 leaves"):
        SACConfig(actor_rl_weight=0.0, prior_data="planner")  # and no cloning


GUIDED = [
    "--set", "scenario.num_bds=3", "--set", "mdp.action=target", "--set", "sac.num_envs=2",
    "--set", "sac.learning_starts=200", "--set", "sac.buffer_size=2000", "--set", "sac.batch_size=32",
    "--set", "sac.hidden=16,16", "--set", "sac.prior_data=planner", "--set", "sac.bc_weight=10",
    "--log-interval", "400", "--quiet",
]  # fmt: skip


def test_a_run_keeps_its_prior_data_and_refuses_a_corrupt_one(tmp_path):
    out = tmp_path / "guided"
    train = lambda *extra: CliRunner().invoke(main, ["train", "--out", str(out), *GUIDED, *extra])  # noqa: E731
    result = train("--steps", "400")
    assert result.exit_code == 0, result.output
    prior = json.loads((out / "prior.json").read_text())
    assert prior["source"] == "planner" and prior["all_read"] and len(prior["reward"]) >= 1
    # the teacher itself, flown: its mission is what the learner's return copies
    assert prior["teacher"]["all_read"] and prior["teacher"]["episode_return"] == pytest.approx(
        prior["episode_return"], rel=1e-5
    )
    before = (out / "prior.json").read_bytes()
    result = train("--steps", "800", "--resume")
    assert result.exit_code == 0, result.output
    assert (out / "prior.json").read_bytes() == before  # the run keeps the data it started with
    (out / "prior.json").write_text('{"obs": [[1, 2]]}')
    result = train("--steps", "1200", "--resume")  # training needs the teacher: a corrupt one is refused
    assert result.exit_code != 0
    assert "prior data" in result.output and len(result.output.strip().splitlines()) == 1
    # evaluation never needs it: neither a corrupt nor a missing prior.json blocks it, nor is re-planned
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out)])
    assert result.exit_code == 0, result.output
    (out / "prior.json").unlink()
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out), "--json"])
    assert result.exit_code == 0, result.output
    assert not (out / "prior.json").exists()
    result = CliRunner().invoke(main, ["train", "--out", str(tmp_path / "r"), *GUIDED, "--random-layouts"])
    assert result.exit_code != 0 and "needs a fixed layout" in result.output


def test_setups_apply_before_the_users_overrides_and_the_cli_lists_them_all():
    from mauav.cli.train import train_command
    from mauav.config import preset
    from mauav.experiments.main_job import main_jobs
    from mauav.runs.setups import SETUPS, apply_setup

    (option,) = [p for p in train_command.params if p.name == "setup"]
    assert list(option.type.choices) == list(SETUPS) and option.default == "paper"
    config, agents = apply_setup(SETUPS["guided"], preset("paper"), ("sac", "ac"))
    assert config.mdp.action == "target" and agents["sac"]["prior_data"] == "planner" and agents["ac"] == {}
    assert SETUPS["guided"].with_user_overrides(("mdp.action=polar",))[-1] == "mdp.action=polar"
    jobs = main_jobs(preset("paper"))
    learn = {j.method.label: j for j in jobs if j.kind == "learn"}
    assert set(learn) == {
        "SAC + MA (planner-guided)",
        "SAC + FPA (planner-guided)",
        "SAC + MA (paper setup)",
        "SAC + FPA (paper setup)",
    }
    assert learn["SAC + MA (planner-guided)"].agent["prior_data"] == "planner"
    assert learn["SAC + MA (paper setup)"].agent.get("prior_data") == "none"
    assert learn["SAC + MA (paper setup)"].scenario["mdp"]["action"] == "polar"


def test_idle_observation_counts_steps_that_read_nothing_and_the_guide_recovers_by_it():
    config = hand.config(**{"mdp.action": "target", "mdp.observe_idle": True})
    env, params = make_env(config, "fpa", hand.layout())
    obs, state = env.reset(jax.random.PRNGKey(0), params)
    assert obs.shape == (env.obs_dim,) == (3 * 3 + 3,) and float(obs[-1]) == 0.0
    nowhere = env.from_physical(env.to_physical(jnp.array([-1.0, -1.0]), state, params), params)
    seen = []
    for _ in range(4):
        obs, state, *_ = env.step_env(None, state, nowhere, params)
        seen.append(float(obs[-1]))
    np.testing.assert_allclose(seen, [1 / 3, 2 / 3, 1.0, 1.0], atol=1e-6)
    with pytest.raises(ValueError, match="observe_idle"):
        make_env(hand.config(), "fpa", hand.layout())[0].make_params(config, hand.layout())
    # the guide reads the idle count: after one miss 3 m towards the BD, after two right above it
    plan = [{"x_m": 65.0, "y_m": 80.0}, *hand.FPA_PLAN[1:]]
    acts = plan_to_actions(env, params, plan)
    guide = make_plan_guide(env, params, plan_guide_data(env, params, acts))
    start = np.asarray(env.reset(jax.random.PRNGKey(0), params)[0])
    for idle, expect in ((0, (65.0, 80.0)), (1, (62.0, 80.0)), (2, (60.0, 80.0))):
        probe = start.copy()
        probe[:2] = [100.0 / 200.0, 20.0 / 200.0]  # anywhere: the count decides
        probe[-1] = idle / 3
        action, _ = guide(jnp.asarray(probe)[None])
        np.testing.assert_allclose(np.asarray(action[0, :2]) * 100.0 + 100.0, expect, atol=1e-3)


@pytest.mark.slow  # 24 s on 2 cores: a compatibility check of an older checkpoint layout
def test_a_checkpoint_saved_before_the_idle_counter_still_loads(tmp_path):
    from flax import serialization

    from mauav.checkpoint import load_checkpoint, save_checkpoint

    env, params, _ = hand_prior("ma")
    trainer = make_train(SACConfig(total_steps=8, num_envs=2, buffer_size=8), env, params)
    state = trainer.init(jax.random.PRNGKey(0))
    old = serialization.to_state_dict(state)
    del old["env_state"]["idle_steps"]  # as written by mauav 0.1.0
    save_checkpoint(tmp_path / "old.msgpack", old, {"spec": {}})
    loaded, _ = load_checkpoint(tmp_path / "old.msgpack", state)
    np.testing.assert_array_equal(np.asarray(loaded.env_state.idle_steps), np.zeros(2))
    np.testing.assert_array_equal(np.asarray(loaded.env_state.uav_xy_m), np.asarray(state.env_state.uav_xy_m))


def _worst_case_over_misses(env, params, actions, radius_m):
    """Per step: (the served set is the same at every miss of radius_m, the worst step time [s])."""
    from mauav.env.core import PhysicalAction
    from mauav.planners.robust import _misses

    _, state = env.reset_env(jax.random.PRNGKey(0), params)
    rows = []
    for act in actions:
        sets, times = [], []
        for miss in _misses(radius_m):
            moved = np.array(act)
            moved[4:6] += miss
            _, _, _, _, info = env.jit_step_physical(state, PhysicalAction(*map(jnp.float32, moved)), params)
            sets.append(np.asarray(info["served"]))
            times.append(float(info["fly_time_s"] + info["ma_time_s"] + info["read_time_s"]))
        rows.append((all((s == sets[0]).all() for s in sets), max(times)))
        _, state, *_ = env.jit_step_physical(state, PhysicalAction(*map(jnp.float32, act)), params)
    return rows


def test_robust_hover_points_read_the_same_bds_when_missed_and_avoid_the_azimuth_cut():
    from mauav.planners.robust import robust_actions

    # MA: the hand plan's first point has B due east (azimuth 0, the MA starting there): a miss
    # northwards puts B just below 2 pi, nearly a full extra turn (no wrap-around)
    config = hand.config(**{"mdp.action": "target"})
    env, params = make_env(config, "ma", hand.layout())
    acts = plan_to_actions(env, params, hand.MA_PLAN)
    before = _worst_case_over_misses(env, params, acts, 0.5)
    robust = robust_actions(env, params, acts, 0.5)
    after = _worst_case_over_misses(env, params, robust, 0.5)
    assert before[0][1] > 10.6 + 1.0 + 0.9  # flight, the turn from B to A, and the cut's extra half turn
    assert all(same for same, _ in after)
    assert after[0][1] < before[0][1] - 1.0
    assert np.hypot(*(robust[0, 4:6] - acts[0, 4:6])) <= 3.0 + 1e-6  # moved at most SEARCH_M
    # FPA: a point 7.0 m from A (disc 7.17 m) moves to where a 0.5 m miss still reads A
    env, params = make_env(config, "fpa", hand.layout())
    acts = plan_to_actions(env, params, [{"x_m": 67.0, "y_m": 80.0}, *hand.FPA_PLAN[1:]])
    assert not _worst_case_over_misses(env, params, acts, 0.5)[0][0]
    robust = robust_actions(env, params, acts, 0.5)
    assert all(same for same, _ in _worst_case_over_misses(env, params, robust, 0.5))
    assert 6.0 < np.hypot(*(robust[0, 4:6] - hand.BD_XY[0])) <= 7.17 - 0.5  # inside, not much further in
    np.testing.assert_array_equal(robust_actions(env, params, acts, 0.0), acts)  # radius 0: as planned


def test_the_learning_rate_falls_linearly_to_its_final_fraction():
    config = SACConfig(total_steps=10_000, num_envs=4, learning_starts=1000, final_lr_fraction=0.1)
    assert config.total_updates == (2500 - 249) * config.updates_per_iteration
    schedule = config.learning_rate(3e-4)
    np.testing.assert_allclose([schedule(0), schedule(config.total_updates)], [3e-4, 3e-5], rtol=1e-6)
    assert SACConfig().learning_rate(3e-4) == 3e-4  # constant by default (the paper's)
    with pytest.raises(ConfigError, match=r"sac\.final_lr_fraction = 2 is invalid"):
        SACConfig(final_lr_fraction=2)
