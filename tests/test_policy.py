"""``mauav.policy``: every kind of policy flies the same rollout and the same accounting."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import hand_episodes as hand
from mauav.env import DataCollectionEnv
from mauav.policy import CallbackPolicy, LearnedPolicy


def test_a_python_policy_flies_the_same_mission_as_the_same_policy_in_jax():
    """A policy outside JAX (as a Stable-Baselines3 model is) gets the package's own rollout: the same
    observations reach it, and the same actions give the same summary as a jitted policy's."""
    env = DataCollectionEnv(3, "ma")
    params = env.make_params(hand.config(**{"mdp.max_steps": 6}), layout=hand.layout())
    weights = jnp.linspace(-1.0, 1.0, env.obs_dim * env.action_dim).reshape(env.obs_dim, env.action_dim)

    def act(w, obs, key):
        return jnp.tanh(obs @ w)

    seen = []

    def predict(obs):
        seen.append(obs)
        return np.tanh(obs @ np.asarray(weights))

    _, expected = LearnedPolicy("jax", act, weights).rollout(env, params, jax.random.PRNGKey(0))
    _, summary = CallbackPolicy("python", predict).rollout(env, params, jax.random.PRNGKey(0))
    assert summary.steps == expected.steps and len(seen) >= summary.steps
    assert summary.mission_time_s == pytest.approx(expected.mission_time_s, rel=1e-6)
    assert summary.bds_read == expected.bds_read and all(o.shape == (env.obs_dim,) for o in seen)
    assert str(summary).startswith(f"{summary.mission_time_s:.2f} s, ")


def test_a_summary_never_shows_a_bare_time_for_an_incomplete_mission():
    env = DataCollectionEnv(3, "ma")
    params = env.make_params(hand.config(**{"mdp.max_steps": 2}), layout=hand.layout())
    _, summary = CallbackPolicy("still", lambda obs: np.zeros(env.action_dim)).rollout(
        env, params, jax.random.PRNGKey(0)
    )
    assert not summary.all_read and "INCOMPLETE" in str(summary) and "of 3 BDs read" in str(summary)


def test_a_non_finite_action_from_a_python_policy_is_an_error_naming_it():
    env = DataCollectionEnv(3, "ma")
    params = env.make_params(hand.config(), layout=hand.layout())
    with pytest.raises(Exception, match="non-finite action"):
        CallbackPolicy("broken", lambda obs: np.full(env.action_dim, np.nan)).rollout(
            env, params, jax.random.PRNGKey(0)
        )
