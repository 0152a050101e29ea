"""Episode bookkeeping and metrics shared by the agents (pure JAX)."""

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class EpisodeStats:
    """Running return of each parallel environment's current episode."""

    running_return: jax.Array  # [num_envs]


def episode_stats_init(num_envs: int) -> EpisodeStats:
    return EpisodeStats(running_return=jnp.zeros(num_envs, jnp.float32))


@struct.dataclass
class IterationMetrics:
    """Sums over the episodes that finished in one iteration, and the learner's losses."""

    episodes: jax.Array  # number of episodes finished
    return_sum: jax.Array  # sum of their returns (unscaled reward, seconds)
    mission_time_sum: jax.Array  # sum of their mission times [s]
    distance_sum: jax.Array  # sum of their distances [m]
    all_read: jax.Array  # how many of them read every BD
    all_read_time_sum: jax.Array  # sum of mission times of those that read every BD [s]
    losses: jax.Array  # [3] algorithm-specific losses (zeros before learning starts)
    alpha: jax.Array  # SAC temperature (or AC entropy of the policy)

    def with_losses(self, losses: jax.Array, alpha: jax.Array) -> "IterationMetrics":
        return self.replace(losses=losses, alpha=alpha)


def track_episodes(stats: EpisodeStats, reward, terminated, truncated, info):
    """Add this step's rewards; report and reset the environments whose episode ended."""
    running = stats.running_return + reward
    done = terminated | truncated
    all_read = done & info["all_read"]
    finished = IterationMetrics(
        episodes=jnp.sum(done).astype(jnp.float32),
        return_sum=jnp.sum(jnp.where(done, running, 0.0)),
        mission_time_sum=jnp.sum(jnp.where(done, info["episode_mission_time_s"], 0.0)),
        distance_sum=jnp.sum(jnp.where(done, info["episode_distance_m"], 0.0)),
        all_read=jnp.sum(all_read).astype(jnp.float32),
        all_read_time_sum=jnp.sum(jnp.where(all_read, info["episode_mission_time_s"], 0.0)),
        losses=jnp.zeros(3),
        alpha=jnp.zeros(()),
    )
    return EpisodeStats(running_return=jnp.where(done, 0.0, running)), finished


def merge(metrics: IterationMetrics, axis: int = 0) -> IterationMetrics:
    """Combine a stack of iteration metrics: sums add up, losses and alpha are averaged."""
    total = jax.tree.map(lambda x: jnp.sum(x, axis=axis), metrics)
    learned = jnp.any(metrics.losses != 0, axis=-1)
    count = jnp.maximum(jnp.sum(learned, axis=axis), 1)
    losses = jnp.sum(metrics.losses, axis=axis) / count[..., None]
    return total.replace(losses=losses, alpha=jnp.mean(metrics.alpha, axis=axis))
