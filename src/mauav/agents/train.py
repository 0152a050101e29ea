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

from mauav.agents import ac, sac
from mauav.agents.common import IterationMetrics, merge

ALGORITHMS = ("sac", "ac")


def config_class(algo: str) -> type:
    if algo == "sac":
        return sac.SACConfig
    if algo == "ac":
        return ac.ACConfig
    raise ValueError(f"algo = {algo!r} is invalid: allowed is 'sac' or 'ac'")


def make_agent_config(algo: str, values: dict[str, Any]) -> Any:
    """The SACConfig or ACConfig of ``values``; unknown fields name the closest valid one."""
    import difflib

    from mauav.config import ConfigError

    cls = config_class(algo)
    names = sorted(f.name for f in dataclasses.fields(cls))
    for key in values:
        if key not in names:
            close = difflib.get_close_matches(key, names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"unknown {algo} hyperparameter {key!r}{hint}")
    values = dict(values)
    if "hidden" in values:
        values["hidden"] = tuple(values["hidden"])
    try:
        return cls(**values)
    except TypeError as err:
        raise ConfigError(f"{algo} hyperparameters: {err}") from None


def steps_per_iteration(config: Any) -> int:
    """Environment steps (all parallel envs) taken by one agent iteration."""
    if isinstance(config, sac.SACConfig):
        return config.num_envs
    return config.num_envs * config.n_steps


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
    """Build the trainer of ``config`` (a SACConfig or ACConfig) for ``env`` with ``env_params``."""
    if isinstance(config, sac.SACConfig):
        init, iteration, act = sac.make_sac(config, env, env_params)
    elif isinstance(config, ac.ACConfig):
        init, iteration, act = ac.make_ac(config, env, env_params)
    else:
        raise TypeError(f"unknown agent config {type(config).__name__}")
    per_iter = steps_per_iteration(config)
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
