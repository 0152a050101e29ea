"""A fixed-size circular replay buffer held in JAX arrays (jit-safe).

The write position and the fill level are not stored in the buffer: they are
functions of the global iteration index, which the training loop passes in
unbatched. Under ``vmap`` over seeds the writes then stay in-place
``dynamic_update_slice``s; with a batched position XLA turns them into
scatters that copy the whole buffer at every step (measured: 3x slower at
100k transitions).
"""

import dataclasses
from collections.abc import Callable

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
    )


def replay_add(buf: Replay, position: jax.Array, obs, action, reward, next_obs, terminated) -> Replay:
    """Write a block of B transitions at ``position`` (capacity must be a multiple of B)."""

    def put(store, block):
        start = (position,) + (0,) * (store.ndim - 1)
        return jax.lax.dynamic_update_slice(store, block.astype(store.dtype), start)

    return Replay(
        obs=put(buf.obs, obs),
        action=put(buf.action, action),
        reward=put(buf.reward, reward),
        next_obs=put(buf.next_obs, next_obs),
        terminated=put(buf.terminated, terminated.astype(jnp.float32)),
    )


def replay_sample(buf: Replay, size: jax.Array, key: jax.Array, batch_size: int):
    """Uniform sample of ``batch_size`` of the first ``size`` stored transitions."""
    idx = jax.random.randint(key, (batch_size,), 0, jnp.maximum(size, 1))
    return buf.obs[idx], buf.action[idx], buf.reward[idx], buf.next_obs[idx], buf.terminated[idx]


@dataclasses.dataclass(frozen=True)
class PriorData:
    """Fixed prior transitions (e.g. a planner's mission) and, optionally, a guide for behaviour cloning.

    ``guide(obs [B, obs_dim]) -> (action [B, act_dim], defined [B] bool)``: a
    demonstrator's action at any observed state (jittable).
    """

    transitions: Replay
    guide: Callable[[jax.Array], tuple[jax.Array, jax.Array]] | None = None
