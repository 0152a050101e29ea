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
    learner: jax.Array  # [n] the algorithm's learner metrics, named by its registry entry
    learned: jax.Array  # iterations in which the learner updated (learner is their mean)

    def with_learner(self, values: jax.Array, learned: jax.Array | bool = True) -> "IterationMetrics":
        """Attach this iteration's learner metrics (``learned`` False: no update happened)."""
        return self.replace(
            learner=jnp.asarray(values, jnp.float32), learned=jnp.asarray(learned, jnp.float32)
        )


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
        learner=jnp.zeros(0),
        learned=jnp.zeros(()),
    )
    return EpisodeStats(running_return=jnp.where(done, 0.0, running)), finished


def merge(metrics: IterationMetrics, axis: int = 0) -> IterationMetrics:
    """Combine a stack of iteration metrics: sums add up, learner metrics are averaged over updates (over
    every iteration where none updated, so a window before the first update reports the values the
    learner holds, e.g. SAC's initial temperature, not zeros)."""
    total = jax.tree.map(lambda x: jnp.sum(x, axis=axis), metrics)
    weights = jnp.expand_dims(metrics.learned, -1)
    updates = jnp.sum(metrics.learned, axis=axis)
    learned = jnp.sum(metrics.learner * weights, axis=axis) / jnp.maximum(updates, 1.0)[..., None]
    held = jnp.mean(metrics.learner, axis=axis)
    return total.replace(learner=jnp.where((updates > 0)[..., None], learned, held))
