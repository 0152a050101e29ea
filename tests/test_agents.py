"""Agents: probe environments, a tiny scenario, determinism, vmapped seeds, checkpoints and resume."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from click.testing import CliRunner

import hand_episodes as hand
from mauav.agents.ac import ACConfig
from mauav.agents.networks import TwinCritic, ValueNet
from mauav.agents.registry import get_algorithm
from mauav.agents.sac import SACConfig
from mauav.agents.train import make_train
from mauav.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from mauav.cli import main
from mauav.env import DataCollectionEnv
from mauav.policy import LearnedPolicy
from mauav.runs.spec import RunSpec
from mauav.runs.state import load_run_state
from mauav.runs.training import build, train_run
from probe_envs import ProbeEnv
from xla_options import OPTIMISED

SAC_PROBE = SACConfig(
    total_steps=3000,
    num_envs=4,
    updates_per_step=1.0,
    learning_starts=200,
    batch_size=64,
    buffer_size=3000,
    reward_scale=1.0,
    init_alpha=0.01,
    hidden=(32, 32),
    critic_lr=1e-3,
)
AC_PROBE = ACConfig(
    total_steps=60000,
    num_envs=16,
    n_steps=2,
    hidden=(32, 32),
    learning_rate=3e-3,
    reward_scale=1.0,
    max_grad_norm=10.0,
)


PROBE_SEEDS = 3
"""Every probe trains this many seeds (vmapped) and each must pass: no tolerance is tuned to one key."""


def train_probe(kind, config):
    """Train on a probe env for PROBE_SEEDS seeds at once; returns the env, trainer and each seed's state."""
    env = ProbeEnv(kind)
    trainer = make_train(config, env, None, log_interval_steps=1000)
    keys = jax.random.split(jax.random.PRNGKey(0), PROBE_SEEDS)
    states, _ = jax.jit(jax.vmap(trainer.train))(keys)
    return env, trainer, [jax.tree.map(lambda x, i=i: x[i], states) for i in range(PROBE_SEEDS)]


def sac_q(config, state, obs, action):
    q = TwinCritic(config.hidden).apply(state.critic_params, jnp.asarray(obs), jnp.asarray(action))
    return np.asarray(jnp.min(q, axis=0))


def ac_v(config, state, obs):
    return np.asarray(ValueNet(config.hidden).apply(state.params["value"], jnp.asarray(obs)))


# ---------------------------------------------------------------- probes
# out of CI: the three probes below imply it (and cost 21 s more on 2 cores)
@pytest.mark.parametrize(
    "algo", [pytest.param("sac", marks=pytest.mark.slow), pytest.param("ac", marks=pytest.mark.slow)]
)
def test_probe_constant_reward(algo):
    config = SAC_PROBE if algo == "sac" else AC_PROBE
    _, _trainer, states = train_probe("constant", config)
    obs = np.zeros((4, 1))
    for state in states:
        got = (
            sac_q(config, state, obs, np.linspace(-1, 1, 4)[:, None])
            if algo == "sac"
            else ac_v(config, state, obs)
        )
        np.testing.assert_allclose(got, 1.0, atol=0.1)


@pytest.mark.parametrize("algo", ["sac", pytest.param("ac", marks=pytest.mark.slow)])  # AC: the delayed probe
def test_probe_observation_dependent_reward(algo):
    config = SAC_PROBE if algo == "sac" else AC_PROBE
    _, _trainer, states = train_probe("observation", config)
    obs = np.array([[-1.0], [1.0]])
    for state in states:
        got = sac_q(config, state, obs, np.zeros((2, 1))) if algo == "sac" else ac_v(config, state, obs)
        np.testing.assert_allclose(got, [-1.0, 1.0], atol=0.15)


@pytest.mark.parametrize("algo", ["sac", "ac"])
def test_probe_one_step_delayed_reward(algo):
    config = SAC_PROBE if algo == "sac" else AC_PROBE
    _, _trainer, states = train_probe("delayed", config)
    obs = np.array([[0.0], [1.0]])
    for state in states:
        got = sac_q(config, state, obs, np.zeros((2, 1))) if algo == "sac" else ac_v(config, state, obs)
        # V(s0) = gamma * 1 = 0.99 (SAC adds a small entropy bonus alpha * H at s1)
        np.testing.assert_allclose(got, [0.99, 1.0], atol=0.15)


@pytest.mark.parametrize("algo", ["sac", "ac"])
def test_probe_action_dependent_reward(algo):
    config = SAC_PROBE if algo == "sac" else AC_PROBE
    _, trainer, states = train_probe("action", config)
    for state in states:
        action = trainer.act(trainer.actor_params(state), jnp.zeros((1, 1)), None)
        assert float(action[0, 0]) == pytest.approx(0.3, abs=0.12)


# ---------------------------------------------------------------- a tiny scenario
def tiny():
    env = DataCollectionEnv(3, "ma")
    params = env.make_params(hand.config(**{"mdp.max_steps": 10}), layout=hand.layout())
    return env, params


def test_sac_learns_the_three_bd_scenario():
    env, params = tiny()
    config = SACConfig(total_steps=12000, learning_starts=1000, num_envs=4, updates_per_step=0.5)
    trainer = make_train(config, env, params, log_interval_steps=2000)
    keys = jax.random.split(jax.random.PRNGKey(0), 3)[:2]  # two seeds, vmapped: each must learn
    states, metrics = jax.jit(jax.vmap(trainer.train), compiler_options=OPTIMISED)(keys)
    for seed in range(2):
        actor = jax.tree.map(lambda x, s=seed: x[s], states.actor_params)
        _, summary = LearnedPolicy("sac", trainer.act, actor).rollout(env, params, jax.random.PRNGKey(0))
        assert summary.all_read, seed
        # the hand plan of tests/hand_episodes.py takes 22.28 s; random flight takes minutes. The bound
        # leaves room for the CPU's float rounding: one CPU gave 35.0 s for seed 1 where another gave < 30 s
        assert summary.mission_time_s < 40.0, (seed, summary.mission_time_s)
        mean_time = np.asarray(metrics.mission_time_sum[seed]) / np.maximum(
            np.asarray(metrics.episodes[seed]), 1
        )
        assert mean_time[-1] < 0.5 * mean_time[0], (seed, mean_time)


def test_ac_improves_on_the_paper_scenario():
    # On the 3-BD layout AC settles on not flying at all (return 0 beats the flight penalties it
    # sees before it ever reaches a BD); on the paper's 20-BD scenario it learns within 600k steps.
    # One seed: the claim is a trend across 12 log windows of 50k steps, each window's mean itself
    # over many episodes of 16 parallel envs, so one run already averages a lot; 3 seeds would
    # triple the test's 10 s. The SAC tests above run 3 seeds.
    env = DataCollectionEnv(20, "ma")
    config = ACConfig(total_steps=600_000, num_envs=16, n_steps=5)
    trainer = make_train(config, env, env.default_params, log_interval_steps=50_000)
    _, metrics = jax.jit(trainer.train, compiler_options=OPTIMISED)(jax.random.PRNGKey(0))
    episodes = np.maximum(np.asarray(metrics.episodes), 1)
    frac = np.asarray(metrics.all_read) / episodes
    ret = np.asarray(metrics.return_sum) / episodes
    assert frac[-3:].mean() > frac[:2].mean() + 0.2
    assert ret[-3:].mean() > ret[:2].mean() + 200


# ---------------------------------------------------------------- determinism and seeds
# slow: 47 s of CI's loaded cores; in CI the resume test checks SAC's exact reproduction and the probes train
# their seeds vmapped
@pytest.mark.parametrize(
    "algo", [pytest.param("sac", marks=pytest.mark.slow), pytest.param("ac", marks=pytest.mark.slow)]
)
def test_same_seed_same_result_and_vmapped_seeds_differ(algo):
    env, params = tiny()
    config = (
        SACConfig(total_steps=1000, learning_starts=250, num_envs=2, hidden=(16, 16), batch_size=64)
        if algo == "sac"
        else ACConfig(total_steps=4000, num_envs=4, hidden=(16, 16))
    )
    trainer = make_train(config, env, params, log_interval_steps=500 if algo == "sac" else 1000)
    train = jax.jit(trainer.train)
    a = train(jax.random.PRNGKey(1))
    b = train(jax.random.PRNGKey(1))
    for x, y in zip(
        jax.tree.leaves(trainer.actor_params(a[0])), jax.tree.leaves(trainer.actor_params(b[0])), strict=True
    ):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    keys = jnp.stack([jax.random.PRNGKey(1), jax.random.PRNGKey(2)])
    train_seeds = jax.jit(jax.vmap(trainer.train))
    both, _ = train_seeds(keys)
    leaves = jax.tree.leaves(trainer.actor_params(both))
    assert not np.allclose(np.asarray(leaves[0][0]), np.asarray(leaves[0][1]))
    # (a vmapped seed is not bit-identical to the same seed alone: batched kernels round
    # differently and training amplifies it; the same batch twice is identical)
    again, _ = train_seeds(keys)
    np.testing.assert_array_equal(
        np.asarray(leaves[0]), np.asarray(jax.tree.leaves(trainer.actor_params(again))[0])
    )


# ---------------------------------------------------------------- runs, checkpoints, resume
def small_spec(algo="sac", seeds=2):
    agent = (
        SACConfig(
            total_steps=3000,
            learning_starts=500,
            num_envs=2,
            buffer_size=4000,
            hidden=(16, 16),
            batch_size=64,
        )
        if algo == "sac"
        else ACConfig(total_steps=6000, num_envs=4, hidden=(16, 16))
    )
    return RunSpec(
        algo=algo,
        antenna="ma",
        agent=get_algorithm(algo).config_dict(agent),
        scenario=hand.config().to_dict(),
        layout_seed=3,
        seeds=seeds,
        log_interval_steps=1000,
    )


@pytest.mark.parametrize("algo", ["sac", pytest.param("ac", marks=pytest.mark.slow)])  # AC: same code path
def test_resume_continues_and_matches_an_uninterrupted_run(tmp_path, algo):
    spec = small_spec(algo)
    train_run(spec, tmp_path / "full", progress=False)
    train_run(spec, tmp_path / "cut", progress=False, stop_after_windows=1)
    rows = [json.loads(line) for line in (tmp_path / "cut" / "metrics.jsonl").read_text().splitlines()]
    assert {r["window"] for r in rows} == {0}
    summary = train_run(None, tmp_path / "cut", resume=True, progress=False)
    assert summary["env_steps"] == (3000 if algo == "sac" else 6000)
    full = (tmp_path / "full" / "metrics.jsonl").read_text().splitlines()
    cut = (tmp_path / "cut" / "metrics.jsonl").read_text().splitlines()
    strip = lambda lines: [{k: v for k, v in json.loads(x).items() if k != "wall_s"} for x in lines]  # noqa: E731
    assert strip(full) == strip(cut)
    _, _, trainer = build(spec)
    s_full, _ = load_run_state(tmp_path / "full", spec, trainer)
    s_cut, _ = load_run_state(tmp_path / "cut", spec, trainer)
    for x, y in zip(jax.tree.leaves(s_full), jax.tree.leaves(s_cut), strict=True):
        np.testing.assert_array_equal(x, y)


def test_checkpoint_errors_are_one_line(tmp_path):
    state = {"w": np.ones((2, 3), np.float32)}
    path = tmp_path / "c.msgpack"
    save_checkpoint(path, state, {"step": 1})
    loaded, meta = load_checkpoint(path, state)
    assert meta == {"step": 1} and np.array_equal(loaded["w"], state["w"])
    with pytest.raises(CheckpointError, match="does not match"):
        load_checkpoint(path, {"w": np.ones((3, 3), np.float32)})
    path.write_bytes(b"\x00garbage" * 10)
    with pytest.raises(CheckpointError, match=r"corrupt|not a mauav checkpoint"):
        load_checkpoint(path, state)
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "none.msgpack", state)


# AC + FPA: the same command path (a slow check); AC's training is checked in CI by test_ac_improves_...
@pytest.mark.parametrize(
    ("algo", "antenna"), [("sac", "ma"), pytest.param("ac", "fpa", marks=pytest.mark.slow)]
)
def test_train_then_evaluate_cli(tmp_path, algo, antenna):
    out = tmp_path / "run"
    steps = "2000" if algo == "sac" else "4000"
    args = [
        "train",
        "--algo",
        algo,
        "--antenna",
        antenna,
        "--steps",
        steps,
        "--seeds",
        "2",
        "--quiet",
        "--out",
        str(out),
        "--log-interval",
        "1000" if algo == "sac" else "800",  # whole iterations (AC: 80 steps each)
        "--set",
        "scenario.num_bds=5",
    ]
    if algo == "sac":
        args += ["--set", "sac.learning_starts=500", "--set", "sac.buffer_size=5000"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert (out / "checkpoint.msgpack").is_file() and (out / "metrics.csv").is_file()
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data) == {"seed0", "seed1"} and data["seed0"]["num_bds"] == 5
    report = json.loads((out / "evaluation.json").read_text())
    assert len(report["seed0"]["trajectory"]["positions_m"]) == data["seed0"]["steps"] + 1
    viewed = CliRunner().invoke(main, ["view", str(out)])
    assert viewed.exit_code == 0 and "2 mission(s)" in viewed.output and (out / "mission.html").is_file()
    again = CliRunner().invoke(main, args)
    assert again.exit_code != 0 and "--resume" in again.output


def test_train_cli_bad_input(tmp_path):
    result = CliRunner().invoke(main, ["train", "--set", "sac.batchsize=3", "--out", str(tmp_path / "x")])
    assert result.exit_code != 0 and "did you mean 'batch_size'" in result.output
    result = CliRunner().invoke(main, ["train", "--set", "sac.tau=2", "--out", str(tmp_path / "x")])
    assert result.exit_code == 2 and "sac.tau = 2.0 is invalid" in result.output
    result = CliRunner().invoke(main, ["plan", "--set", "sac.tau=0.1", "--layout-seed", "0"])
    assert result.exit_code == 2 and "hyperparameters are set in `mauav train` only" in result.output
    result = CliRunner().invoke(main, ["train", "--resume", "--out", str(tmp_path / "none")])
    assert result.exit_code != 0 and "nothing to resume" in result.output
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "run.json").write_text(json.dumps(small_spec().to_json()))
    (tmp_path / "bad" / "checkpoint.msgpack").write_bytes(b"broken")
    result = CliRunner().invoke(main, ["train", "--resume", "--out", str(tmp_path / "bad")])
    assert result.exit_code != 0 and "corrupt" in result.output and "Traceback" not in result.output


def test_one_toml_file_for_scenario_and_agent(tmp_path):
    cfg = tmp_path / "exp.toml"
    cfg.write_text(
        "[scenario]\nnum_bds = 4\n[sac]\nlearning_starts = 300\nbuffer_size = 2000\nhidden = [16, 16]\n"
    )
    out = tmp_path / "run"
    args = [
        "train",
        "--config",
        str(cfg),
        "--steps",
        "1000",
        "--quiet",
        "--out",
        str(out),
        "--log-interval",
        "500",
    ]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    spec = json.loads((out / "run.json").read_text())
    assert spec["agent"]["hidden"] == [16, 16] and spec["agent"]["learning_starts"] == 300
    assert spec["scenario"]["scenario"]["num_bds"] == 4


def test_a_window_with_no_update_reports_the_learners_values_not_zeros():
    """Before the first update SAC's temperature is its initial value (0.1), and the window says so."""
    import jax.numpy as jnp

    from mauav.agents.common import IterationMetrics, merge

    zeros = jnp.zeros(3)

    def iteration(learner, learned):
        return IterationMetrics(
            zeros, zeros, zeros, zeros, zeros, zeros, jnp.asarray(learner), jnp.asarray(learned)
        )

    none = merge(iteration([[0.0, 0.1]] * 3, [0.0, 0.0, 0.0]))
    assert np.allclose(none.learner, [0.0, 0.1])
    some = merge(iteration([[0.0, 0.1], [2.0, 0.2], [4.0, 0.3]], [0.0, 1.0, 1.0]))
    assert np.allclose(some.learner, [3.0, 0.25])  # the mean over the iterations that updated
