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
import jax.numpy as jnp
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


@dataclasses.dataclass(frozen=True)
class CallbackPolicy:
    """A policy that is a Python function of the observation, outside JAX: ``predict(obs) -> action`` on
    NumPy arrays (the agent's action in [-1, 1]^d), e.g. a Stable-Baselines3 model's
    ``lambda obs: model.predict(obs, deterministic=True)[0]``. The episode is the package's own rollout
    (the same ``MissionSummary`` as every other method), calling ``predict`` once per step through
    ``jax.pure_callback``."""

    name: str
    predict: Callable[[np.ndarray], np.ndarray]

    def rollout(
        self, env: DataCollectionEnv, params: EnvParams, key: jax.Array
    ) -> tuple[Trajectory, MissionSummary]:
        shape = jax.ShapeDtypeStruct((env.action_dim,), jnp.float32)
        predict = self.predict

        def host(obs: np.ndarray) -> np.ndarray:
            action = np.asarray(predict(np.asarray(obs, np.float32)), np.float32).reshape(shape.shape)
            if not np.isfinite(action).all():
                raise ValueError(f"{self.name}: the policy returned a non-finite action {action.tolist()}")
            return action

        def act(_params: Any, obs: jax.Array, _key: jax.Array) -> jax.Array:
            return jax.pure_callback(host, shape, obs)

        return rollout_policy(env, params, act, None, key)


def evaluate(
    policy: Policy, env: DataCollectionEnv, params_list: Sequence[EnvParams], seed: int = 0
) -> list[tuple[Trajectory, MissionSummary]]:
    """Run ``policy`` once on each of ``params_list`` (e.g. several layouts)."""
    keys = jax.random.split(jax.random.PRNGKey(seed), len(params_list))
    return [policy.rollout(env, p, k) for p, k in zip(params_list, keys, strict=True)]
