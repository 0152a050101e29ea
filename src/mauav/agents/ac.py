"""The paper's "AC" baseline: a plain on-policy advantage actor-critic (docs/physics.md reading 14).

A2C-like: parallel environments, n-step returns, a Gaussian policy with a
state-independent log standard deviation, a separate value network, one
gradient step per rollout, no replay, no entropy tuning (an optional fixed
entropy bonus, 0 by default).

For a rollout of n steps from s_t (paper Sec. III-A):

- n-step return  G_t = r_t + gamma G_{t+1}, cut at termination (G = r), bootstrapped
  with V(s_T) after the last step and with V(final observation) at truncation;
- advantage      A_t = G_t - V(s_t);
- losses         L_pi = -E[log pi(a_t|s_t) A_t] - c_H E[H(pi)],  L_V = c_V E[(G_t - V(s_t))^2].

Actions are sampled unbounded; the environment clips them to [-1, 1].
"""

from typing import Any

import jax
import jax.numpy as jnp
import optax
from flax import struct

from mauav.agents.ac_config import ACConfig
from mauav.agents.common import (
    EpisodeStats,
    IterationMetrics,
    episode_stats_init,
    merge,
    track_episodes,
)
from mauav.agents.networks import MLP, ValueNet


@struct.dataclass
class ACState:
    """Everything an AC run carries from one rollout to the next."""

    params: Any  # {"policy": ..., "log_std": ..., "value": ...}
    opt: Any
    env_state: Any
    obs: jax.Array  # [num_envs, obs_dim]
    episodes: EpisodeStats
    key: jax.Array
    env_steps: jax.Array


def _log_prob(mean, log_std, action):
    z = (action - mean) / jnp.exp(log_std)
    return jnp.sum(-0.5 * z * z - log_std - 0.5 * jnp.log(2.0 * jnp.pi), axis=-1)


def make_ac(config: ACConfig, env, env_params):
    """Build (init, iteration, act) for ``env``."""
    act_dim, obs_dim, n = env.action_dim, env.obs_dim, config.num_envs
    policy = MLP(config.hidden, act_dim)
    value = ValueNet(config.hidden)
    tx = optax.chain(optax.clip_by_global_norm(config.max_grad_norm), optax.adam(config.learning_rate))

    def init(key: jax.Array) -> ACState:
        k_pi, k_v, k_env, key = jax.random.split(key, 4)
        dummy = jnp.zeros((1, obs_dim))
        params = {
            "policy": policy.init(k_pi, dummy),
            "log_std": jnp.full((act_dim,), config.init_log_std, jnp.float32),
            "value": value.init(k_v, dummy),
        }
        obs, env_state = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(k_env, n), env_params)
        return ACState(
            params, tx.init(params), env_state, obs, episode_stats_init(n), key, jnp.zeros((), jnp.int32)
        )

    def env_step(carry, key):
        ts = carry
        k_act, k_step = jax.random.split(key)
        mean = policy.apply(ts.params["policy"], ts.obs)
        action = mean + jnp.exp(ts.params["log_std"]) * jax.random.normal(k_act, mean.shape)
        next_obs, env_state, reward, terminated, truncated, info = jax.vmap(
            env.step, in_axes=(0, 0, 0, None)
        )(jax.random.split(k_step, n), ts.env_state, action, env_params)
        episodes, finished = track_episodes(ts.episodes, reward, terminated, truncated, info)
        out = (ts.obs, action, reward * config.reward_scale, terminated, truncated, info["final_observation"])
        ts = ts.replace(env_state=env_state, obs=next_obs, episodes=episodes, env_steps=ts.env_steps + n)
        return ts, (out, finished)

    def loss_fn(params, obs, action, returns):
        mean = policy.apply(params["policy"], obs)
        v = value.apply(params["value"], obs)
        advantage = jax.lax.stop_gradient(returns - v)
        logp = _log_prob(mean, params["log_std"], action)
        entropy = jnp.sum(params["log_std"] + 0.5 * jnp.log(2.0 * jnp.pi * jnp.e))
        loss_pi = -jnp.mean(logp * advantage) - config.entropy_coef * entropy
        loss_v = jnp.mean((returns - v) ** 2)
        return loss_pi + config.value_coef * loss_v, (loss_pi, loss_v, entropy)

    def iteration(ts: ACState, t: Any = None) -> tuple[ACState, IterationMetrics]:
        key, k_roll = jax.random.split(ts.key)
        ts, ((obs, action, reward, terminated, truncated, final_obs), finished) = jax.lax.scan(
            env_step, ts, jax.random.split(k_roll, config.n_steps)
        )
        v_final = value.apply(ts.params["value"], final_obs)  # [n_steps, num_envs]
        v_last = value.apply(ts.params["value"], ts.obs)

        def backward(next_return, x):
            r, term, trunc, v_fin = x
            cont = jnp.where(trunc, v_fin, next_return)  # truncation: bootstrap from V(s_final)
            g = r + config.gamma * (1.0 - term.astype(jnp.float32)) * cont
            return g, g

        _, returns = jax.lax.scan(backward, v_last, (reward, terminated, truncated, v_final), reverse=True)
        flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731
        grads, (loss_pi, loss_v, entropy) = jax.grad(loss_fn, has_aux=True)(
            ts.params, flat(obs), flat(action), flat(jax.lax.stop_gradient(returns))
        )
        updates, opt = tx.update(grads, ts.opt, ts.params)
        ts = ts.replace(params=optax.apply_updates(ts.params, updates), opt=opt, key=key)
        metrics = merge(finished).with_learner(jnp.stack([loss_pi, loss_v, entropy]))
        return ts, metrics

    def act(params, obs: jax.Array, key: jax.Array | None = None) -> jax.Array:
        """Deterministic action: the Gaussian mean, clipped to [-1, 1]."""
        del key
        return jnp.clip(policy.apply(params["policy"], obs), -1.0, 1.0)

    return init, iteration, act
