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
    """The pure functions of one algorithm on one environment.

    A run of ``total_steps`` is ``full_windows`` log windows of
    ``steps_per_window`` steps and, when the log interval does not divide the
    run, one last shorter window of ``tail_steps``: it trains exactly what was asked.
    """

    init: Callable[[jax.Array], Any]
    run_windows: Callable[[Any, int, Any], tuple[Any, IterationMetrics]]
    """``run_windows(state, num_windows, first_window)``: full windows; ``first_window`` must not be batched."""
    run_last: Callable[[Any, Any], tuple[Any, IterationMetrics]]
    """``run_last(state, window)``: the last, shorter window (metrics with a window axis of 1)."""
    act: Callable[[Any, jax.Array, jax.Array], jax.Array]
    steps_per_window: int
    full_windows: int
    tail_steps: int
    total_steps: int

    @property
    def total_windows(self) -> int:
        return self.full_windows + (self.tail_steps > 0)

    def window_end_steps(self, window: int) -> int:
        """Environment steps done at the end of log window ``window`` (0-based)."""
        return min((window + 1) * self.steps_per_window, self.total_steps)

    def actor_params(self, state: Any) -> Any:
        """The parameters ``act`` needs, from a train state."""
        return state.actor_params if hasattr(state, "actor_params") else state.params

    def train(self, key: jax.Array) -> tuple[Any, IterationMetrics]:
        """A whole run from ``key``: jit it, and vmap it over keys for several seeds."""
        state, metrics = self.run_windows(self.init(key), self.full_windows, 0)
        if self.tail_steps:
            state, last = self.run_last(state, self.full_windows)
            metrics = jax.tree.map(lambda a, b: jnp.concatenate([a, b]), metrics, last)
        return state, metrics


@dataclasses.dataclass(frozen=True)
class WindowPlan:
    """How a run of ``total_steps`` splits into log windows (all in env steps)."""

    steps_per_window: int
    full_windows: int
    tail_steps: int  # the last, shorter window (0: none)
    total_steps: int

    @property
    def total_windows(self) -> int:
        return self.full_windows + (self.tail_steps > 0)


def window_plan(total_steps: int, steps_per_iteration: int, log_interval_steps: int) -> WindowPlan:
    """The log windows of a run: whole windows of the log interval, then one shorter window.

    The window length is the log interval itself, never clipped to the run: a
    run shorter than one interval is one short last window, so extending it
    later cannot silently change the windows it already logged.
    """
    total_iters = max(1, total_steps // steps_per_iteration)
    iters_per_window = max(1, log_interval_steps // steps_per_iteration)
    full_windows, tail_iters = divmod(total_iters, iters_per_window)
    return WindowPlan(
        iters_per_window * steps_per_iteration,
        full_windows,
        tail_iters * steps_per_iteration,
        total_iters * steps_per_iteration,
    )


def make_train(config: Any, env, env_params, log_interval_steps: int = 5_000, prior: Any = None) -> Trainer:
    """Build the trainer of ``config`` (any registered algorithm's config) for ``env`` with ``env_params``.

    ``config.total_steps`` must be a whole number of iterations (the configs check it).
    ``prior``: fixed prior transitions and a guide (a :class:`~mauav.agents.replay.PriorData`),
    for an algorithm whose config asks for them.
    """
    extra = {} if prior is None else {"prior": prior}
    init, iteration, act = algorithm_of(config).make(config, env, env_params, **extra)
    per_iter = config.steps_per_iteration
    windows = window_plan(config.total_steps, per_iter, log_interval_steps)
    iters_per_window = windows.steps_per_window // per_iter
    tail_iters = windows.tail_steps // per_iter

    def scan_window(state, w, length: int):
        ts = w * iters_per_window + jnp.arange(length)
        state, metrics = jax.lax.scan(iteration, state, ts)
        return state, merge(metrics)

    def run_windows(state, num_windows: int, first_window):
        window = lambda s, w: scan_window(s, w, iters_per_window)  # noqa: E731
        return jax.lax.scan(window, state, first_window + jnp.arange(num_windows))

    def run_last(state, window):
        state, metrics = scan_window(state, window, max(tail_iters, 1))
        return state, jax.tree.map(lambda x: x[None], metrics)

    return Trainer(
        init,
        run_windows,
        run_last,
        act,
        windows.steps_per_window,
        windows.full_windows,
        windows.tail_steps,
        windows.total_steps,
    )
