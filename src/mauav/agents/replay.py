"""A fixed-size circular replay buffer held in JAX arrays (jit-safe)."""

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class Replay:
    """Transitions (s, a, r, s', terminated) in circular storage."""

    obs: jax.Array  # [N, obs_dim]
    action: jax.Array  # [N, act_dim]
    reward: jax.Array  # [N]
    next_obs: jax.Array  # [N, obs_dim]
    terminated: jax.Array  # [N] float: 1 where s' is terminal (no bootstrap)
    position: jax.Array  # next write index
    size: jax.Array  # number of valid entries

    @property
    def capacity(self) -> int:
        return int(self.reward.shape[0])


def replay_init(capacity: int, obs_dim: int, act_dim: int) -> Replay:
    zeros = jnp.zeros
    return Replay(
        obs=zeros((capacity, obs_dim), jnp.float32),
        action=zeros((capacity, act_dim), jnp.float32),
        reward=zeros((capacity,), jnp.float32),
        next_obs=zeros((capacity, obs_dim), jnp.float32),
        terminated=zeros((capacity,), jnp.float32),
        position=jnp.zeros((), jnp.int32),
        size=jnp.zeros((), jnp.int32),
    )


def replay_add(buf: Replay, obs, action, reward, next_obs, terminated) -> Replay:
    """Insert a batch of B transitions (leading axis B) at the write position."""
    b = obs.shape[0]
    idx = (buf.position + jnp.arange(b)) % buf.capacity
    return buf.replace(
        obs=buf.obs.at[idx].set(obs),
        action=buf.action.at[idx].set(action),
        reward=buf.reward.at[idx].set(reward),
        next_obs=buf.next_obs.at[idx].set(next_obs),
        terminated=buf.terminated.at[idx].set(terminated.astype(jnp.float32)),
        position=(buf.position + b) % buf.capacity,
        size=jnp.minimum(buf.size + b, buf.capacity),
    )


def replay_sample(buf: Replay, key: jax.Array, batch_size: int):
    """Uniform sample of ``batch_size`` stored transitions."""
    idx = jax.random.randint(key, (batch_size,), 0, jnp.maximum(buf.size, 1))
    return buf.obs[idx], buf.action[idx], buf.reward[idx], buf.next_obs[idx], buf.terminated[idx]
