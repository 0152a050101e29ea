"""One policy interface for learned agents and planners, and one evaluation routine.

A :class:`Policy` runs one episode of an environment and returns the
trajectory and mission summary that the environment itself accounted, so
learned agents, planners and hand-made plans are compared on exactly the
same physics.
"""

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import jax
import numpy as np

from mauav.env import DataCollectionEnv, EnvParams
from mauav.env.rollout import MissionSummary, Trajectory, rollout_actions, rollout_policy


class Policy(Protocol):
    """Anything that can fly one episode: ``rollout(env, params, key)``."""

    name: str

    def rollout(
        self, env: DataCollectionEnv, params: EnvParams, key: jax.Array
    ) -> tuple[Trajectory, MissionSummary]: ...


@dataclasses.dataclass(frozen=True)
class LearnedPolicy:
    """A network policy: ``act(params, obs, key) -> action in [-1, 1]^d`` (deterministic)."""

    name: str
    act: Callable[[Any, jax.Array, jax.Array], jax.Array]
    params: Any

    def rollout(
        self, env: DataCollectionEnv, params: EnvParams, key: jax.Array
    ) -> tuple[Trajectory, MissionSummary]:
        return rollout_policy(env, params, self.act, self.params, key)


@dataclasses.dataclass(frozen=True)
class PlanPolicy:
    """A precomputed plan: physical actions [T, 4] (a_f, a_r, theta_init, phi_init), or [T, 6] with exact targets."""

    name: str
    actions: np.ndarray

    def rollout(
        self, env: DataCollectionEnv, params: EnvParams, key: jax.Array
    ) -> tuple[Trajectory, MissionSummary]:
        return rollout_actions(env, params, self.actions, key)


def evaluate(
    policy: Policy, env: DataCollectionEnv, params_list: Sequence[EnvParams], seed: int = 0
) -> list[tuple[Trajectory, MissionSummary]]:
    """Run ``policy`` once on each of ``params_list`` (e.g. several layouts)."""
    keys = jax.random.split(jax.random.PRNGKey(seed), len(params_list))
    return [policy.rollout(env, p, k) for p, k in zip(params_list, keys, strict=True)]
