"""Episode bookkeeping and metrics shared by the agents (pure JAX)."""

import math
import numbers
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from mauav.config import ConfigError

Rule = tuple[Callable[[Any], bool], str]
"""A hyperparameter's check and the text naming what is allowed."""


def _number(ok: Callable[[float], bool]) -> Callable[[Any], bool]:
    def check(v: Any) -> bool:
        return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and ok(float(v))

    return check


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def integer(low: int, high: int | None = None) -> Rule:
    """An integer in [low, high]."""
    text = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"

    def ok(v: Any) -> bool:
        return _is_int(v) and v >= low and (high is None or v <= high)

    return ok, text


def number(low: float, high: float, low_open: bool = False) -> Rule:
    """A finite number in [low, high] (or (low, high] with ``low_open``)."""
    bracket = "(" if low_open else "["
    check = _number(lambda v: (v > low if low_open else v >= low) and v <= high)
    return check, f"a number in {bracket}{low:g}, {high:g}]"


def choice(*allowed: Any) -> Rule:
    """One of ``allowed`` (compared with its type: True is not 1)."""

    def ok(v: Any) -> bool:
        return any(type(v) is type(a) and v == a for a in allowed)

    return ok, "one of " + ", ".join(repr(a) for a in allowed)


def widths() -> Rule:
    """A non-empty sequence of layer widths in [1, 4096]."""

    def ok(v: Any) -> bool:
        return len(v) > 0 and all(_is_int(w) and 1 <= w <= 4096 for w in v)

    return ok, "a non-empty list of integers in [1, 4096]"


def check_hyperparameters(config: Any, section: str, rules: dict[str, Rule]) -> None:
    """Raise one :class:`ConfigError` line for the first field of ``config`` that breaks its rule."""
    for name, (ok, allowed) in rules.items():
        value = getattr(config, name)
        if value is None and name in getattr(config, "_OPTIONAL", ()):
            continue
        try:
            good = ok(value)
        except TypeError:
            good = False
        if not good:
            raise ConfigError(f"{section}.{name} = {value!r} is invalid: allowed is {allowed}")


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
    """Combine a stack of iteration metrics: sums add up, learner metrics are averaged over updates."""
    total = jax.tree.map(lambda x: jnp.sum(x, axis=axis), metrics)
    weights = jnp.expand_dims(metrics.learned, -1)
    count = jnp.maximum(jnp.sum(metrics.learned, axis=axis), 1.0)
    learner = jnp.sum(metrics.learner * weights, axis=axis) / count[..., None]
    return total.replace(learner=learner)
