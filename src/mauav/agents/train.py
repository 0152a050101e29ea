"""``make_train``: one fully jitted training run per seed, vmappable over seeds.

The run is a ``lax.scan`` over log windows, each a ``lax.scan`` over agent
iterations (PureJaxRL style); the metrics of every window come out as
stacked arrays: the training curve as data.
"""

import dataclasses
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp

from mauav.agents.common import IterationMetrics, merge
from mauav.agents.registry import algorithm_of


@dataclasses.dataclass(frozen=True)
class Trainer:
    """The pure functions of one algorithm on one environment."""

    init: Callable[[jax.Array], Any]
    run_windows: Callable[[Any, int, Any], tuple[Any, IterationMetrics]]
    """``run_windows(state, num_windows, first_window)``; ``first_window`` must not be batched."""
    act: Callable[[Any, jax.Array, jax.Array], jax.Array]
    steps_per_window: int
    total_windows: int

    def actor_params(self, state: Any) -> Any:
        """The parameters ``act`` needs, from a train state."""
        return state.actor_params if hasattr(state, "actor_params") else state.params

    def train(self, key: jax.Array) -> tuple[Any, IterationMetrics]:
        """A whole run from ``key``: jit it, and vmap it over keys for several seeds."""
        return self.run_windows(self.init(key), self.total_windows, 0)


def make_train(config: Any, env, env_params, log_interval_steps: int = 5_000) -> Trainer:
    """Build the trainer of ``config`` (any registered algorithm's config) for ``env`` with ``env_params``."""
    init, iteration, act = algorithm_of(config).make(config, env, env_params)
    per_iter = config.steps_per_iteration
    iters_per_window = max(1, log_interval_steps // per_iter)
    steps_per_window = iters_per_window * per_iter
    total_windows = max(1, config.total_steps // steps_per_window)

    def run_windows(state, num_windows: int, first_window):
        def window(state, w):
            ts = w * iters_per_window + jnp.arange(iters_per_window)
            state, metrics = jax.lax.scan(iteration, state, ts)
            return state, merge(metrics)

        return jax.lax.scan(window, state, first_window + jnp.arange(num_windows))

    return Trainer(init, run_windows, act, steps_per_window, total_windows)
