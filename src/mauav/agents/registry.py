"""The learning algorithms, by name: config class, trainer factory and metric names.

Everything that dispatches on an algorithm (the trainer, the run directories,
the command line, the scenario files, the experiments) reads this registry;
adding an algorithm is one module with its config class and ``make`` function,
registered here with :func:`register_algorithm`.
"""

import dataclasses
import importlib
from collections.abc import Callable
from typing import Any

from mauav.config import ConfigError
from mauav.hyperparameters import parse_hyperparameters


def _resolve(path: str) -> Any:
    module, _, attribute = path.partition(":")
    return getattr(importlib.import_module(module), attribute)


@dataclasses.dataclass(frozen=True)
class Algorithm:
    """One learning algorithm."""

    name: str
    """Registry key, on the command line and in files (``"sac"``)."""
    label: str
    """Display name (``"SAC"``)."""
    config_path: str
    """``"module:Class"`` of the hyperparameters, a frozen dataclass that validates itself and has
    ``total_steps`` and ``steps_per_iteration`` (imported when first needed: the registry is light)."""
    make_path: str
    """``"module:function"``: ``make(config, env, env_params) -> (init, iteration, act)``."""
    metric_names: tuple[str, ...]
    """Names of the learner metrics of each iteration, in the order ``iteration`` reports them."""
    description: str = ""

    @property
    def config_class(self) -> type:
        return _resolve(self.config_path)

    @property
    def make(self) -> Callable[[Any, Any, Any], tuple[Callable, Callable, Callable]]:
        return _resolve(self.make_path)

    def make_config(self, values: dict[str, Any] | None = None) -> Any:
        """The hyperparameters of ``values`` (strings are parsed); unknown names give the closest one."""
        return parse_hyperparameters(self.config_class, self.name, values)

    def config_dict(self, config: Any) -> dict[str, Any]:
        """``config`` as a JSON/TOML-ready dict (tuples as lists, None left out)."""
        out = {}
        for key, value in dataclasses.asdict(config).items():
            if value is not None:
                out[key] = list(value) if isinstance(value, tuple) else value
        return out


ALGORITHMS: dict[str, Algorithm] = {}
"""Registered algorithms by name."""


def register_algorithm(algorithm: Algorithm) -> Algorithm:
    if algorithm.name in ALGORITHMS and ALGORITHMS[algorithm.name] != algorithm:
        raise ValueError(f"an algorithm named {algorithm.name!r} is already registered")
    ALGORITHMS[algorithm.name] = algorithm
    return algorithm


def get_algorithm(name: "str | Algorithm") -> Algorithm:
    """The registered algorithm ``name``; an unknown name is one :class:`ConfigError` line."""
    if isinstance(name, Algorithm):
        return name
    if name not in ALGORITHMS:
        raise ConfigError(f"algorithm = {name!r} is invalid: allowed is {', '.join(map(repr, ALGORITHMS))}")
    return ALGORITHMS[name]


def algorithm_of(config: Any) -> Algorithm:
    """The algorithm whose config class ``config`` is."""
    for algorithm in ALGORITHMS.values():
        if isinstance(config, algorithm.config_class):
            return algorithm
    raise TypeError(f"no registered algorithm takes a {type(config).__name__}")


def algorithm_names() -> tuple[str, ...]:
    return tuple(ALGORITHMS)


register_algorithm(
    Algorithm(
        name="sac",
        label="SAC",
        config_path="mauav.agents.sac_config:SACConfig",
        make_path="mauav.agents.sac:make_sac",
        metric_names=("critic_loss", "actor_loss", "alpha_loss", "alpha"),
        description="Soft Actor-Critic (paper Algorithm 1)",
    )
)
register_algorithm(
    Algorithm(
        name="ac",
        label="AC",
        config_path="mauav.agents.ac_config:ACConfig",
        make_path="mauav.agents.ac:make_ac",
        metric_names=("policy_loss", "value_loss", "policy_entropy"),
        description="plain advantage actor-critic (the paper's AC baseline)",
    )
)
