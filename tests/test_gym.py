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
    check_env(gymnasium.make(env_id, num_bds=10, side_m=150.0, render_mode="rgb_array").unwrapped)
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


def test_render_rgb_array_and_the_success_info():
    """The ecosystem's conventions: ``render_mode="rgb_array"`` gives an image of the area and the path,
    reset's info says nothing is read, each step's says ``all_read`` and the last one ``is_success``."""
    env = gymnasium.make("mauav/MAUAV-FPA-v0", num_bds=3, max_steps=4, render_mode="rgb_array").unwrapped
    assert env.metadata["render_modes"] == ["rgb_array"]
    _, info = env.reset(seed=0)
    assert info == {"bds_read": 0, "all_read": False}
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    done, info = False, {}
    while not done:
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.3], np.float32))
        assert isinstance(info["all_read"], bool) and 0 <= info["bds_read"] <= 3
        done = terminated or truncated
    assert info["is_success"] == info["all_read"]
    assert not np.array_equal(env.render(), first)  # the path flown is drawn
    assert gymnasium.make("mauav/MAUAV-MA-v0").unwrapped.render() is None
    from mauav.env.gym import GymnasiumEnv

    with pytest.raises(ValueError, match="render_mode"):
        GymnasiumEnv(render_mode="depth_array")
