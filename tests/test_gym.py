"""The Gymnasium ids and adapter."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mauav  # noqa: F401  (registers the ids)


@pytest.mark.parametrize("env_id", ["mauav/MAUAV-MA-v0", "mauav/MAUAV-FPA-v0"])
def test_check_env(env_id):
    env = gymnasium.make(env_id, num_bds=10, side_m=150.0)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (32,)


def test_kwargs_reach_the_config():
    env = gymnasium.make(
        "mauav/MAUAV-FPA-v0", num_bds=5, side_m=120.0, preset_name="linear-griffin", max_steps=7
    ).unwrapped
    assert env.config.scenario.side_m == 120.0 and env.config.radio.xi_model == "linear"
    assert env.action_space.shape == (2,)
    env.reset(seed=0)
    steps = 0
    truncated = terminated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(np.zeros(2, np.float32))
        steps += 1
    assert truncated and steps == 7


def test_reset_seed_determinism():
    def run(seed):
        env = gymnasium.make("mauav/MAUAV-MA-v0", random_layouts=True).unwrapped
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = [obs]
        for _ in range(5):
            obs, reward, *_ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
            out.append(obs)
            out.append(np.array([reward]))
        return np.concatenate(out)

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_nan_action_raises_and_out_of_range_is_clipped():
    env = gymnasium.make("mauav/MAUAV-MA-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN or infinity"):
        env.step(np.array([np.nan, 0, 0, 0], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    env.reset(seed=0)
    big = env.step(np.array([5.0, -3.0, 9.0, -9.0], np.float32))
    env.reset(seed=0)
    clipped = env.step(np.array([1.0, -1.0, 1.0, -1.0], np.float32))
    np.testing.assert_array_equal(big[0], clipped[0])
    assert big[1] == clipped[1]
