"""Whole episodes: run a policy or a list of physical actions, and account for the mission.

Both rollouts run as one jitted ``lax.scan`` over ``mdp.max_steps`` steps
without auto-reset; steps after the episode ended are masked out. The result
is a :class:`Trajectory` (per-step arrays, for plots and reports) and a
:class:`MissionSummary` (per-episode totals).
"""

import dataclasses
from collections.abc import Callable
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav.env.core import DataCollectionEnv, EnvParams, EnvState, PhysicalAction
from mauav.exported import cached_jit
from mauav.fileio import nan_to_none
from mauav.physics.parts import ENERGY_PARTS


@dataclasses.dataclass(frozen=True)
class MissionSummary:
    """Totals of one episode (SI units)."""

    mission_time_s: float
    fly_time_s: float
    ma_time_s: float
    read_time_s: float
    energy_j: dict[str, float]
    total_energy_j: float
    distance_m: float
    hover_points: int
    steps: int
    bds_read: int
    num_bds: int
    all_read: bool
    truncated: bool
    episode_return: float

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def __str__(self) -> str:
        """``41.46 s, all 20 BDs read`` or ``20.02 s, INCOMPLETE: 2 of 20 BDs read``: a mission time is
        never shown without whether every BD was read (an incomplete mission is quick because it stops)."""
        if self.all_read:
            return f"{self.mission_time_s:.2f} s, all {self.num_bds} BDs read"
        limit = " at the step limit" if self.truncated else ""
        return f"{self.mission_time_s:.2f} s, INCOMPLETE: {self.bds_read} of {self.num_bds} BDs read{limit}"


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """Per-step record of one episode (NumPy arrays; T = steps taken)."""

    positions_m: np.ndarray  # [T+1, 2] start, then every hover point
    served: np.ndarray  # [T, K] bool: BDs read at step t
    sequence: np.ndarray  # [T, K] MA turn order at step t (-1 padded)
    pointing_rad: np.ndarray  # [T, 2] initial pointing (theta_init, phi_init) at step t [rad]
    rewards: np.ndarray  # [T]
    distance_m: np.ndarray  # [T]
    fly_time_s: np.ndarray  # [T]
    ma_time_s: np.ndarray  # [T]
    read_time_s: np.ndarray  # [T]
    energy_j: np.ndarray  # [T, 4] flight, hover, comm, MA
    bd_xy_m: np.ndarray  # [K, 2]
    data_bits: np.ndarray  # [K]
    end_xy_m: np.ndarray  # [2] where the UAV ends: its start again after a flight home (return_to_start)
    xi_db: np.ndarray  # [K] each BD's own xi [dB], NaN where it has the radio's (docs/physics.md reading 16)

    def read_at(self) -> np.ndarray:
        """[K] index of the step at which each BD was read (-1 if never)."""
        hit = self.served.any(axis=0)
        return np.where(hit, self.served.argmax(axis=0), -1)

    def to_dict(self) -> dict[str, Any]:
        out = {}
        for f in dataclasses.fields(self):
            out[f.name] = np.asarray(getattr(self, f.name)).tolist()
        out["read_at_step"] = self.read_at().tolist()
        out["xi_db"] = nan_to_none(self.xi_db)
        return out


def _scan_episode(
    env: DataCollectionEnv, params: EnvParams, state: EnvState, step_fn, xs, length, valid=None
):
    """The episode as a ``lax.scan`` of ``step_fn(state, x)``; ``valid`` [T] bool (optional): steps where it
    is False (a shorter plan's padding) end the episode, as if the plan had ended there."""

    def body(carry, x):
        state, done = carry
        if valid is not None:
            x, ok = x
            done = done | ~ok
        _obs, next_state, reward, terminated, info = step_fn(state, x)
        truncated = env.is_truncated(next_state, params)
        active = ~done
        state = jax.tree.map(lambda new, old: jnp.where(active, new, old), next_state, state)
        out = {
            "active": active,
            "reward": reward,
            "terminated": terminated,
            "truncated": truncated,
            "xy": info["hover_xy_m"],
            "served": info["served"],
            "sequence": info["sequence"],
            "pointing_rad": info["pointing_rad"],
            "distance_m": info["distance_m"],
            "fly_time_s": info["fly_time_s"],
            "ma_time_s": info["ma_time_s"],
            "read_time_s": info["read_time_s"],
            "energy_j": info["energy_j"],
        }
        return (state, done | terminated | truncated), out

    xs = xs if valid is None else (xs, valid)
    (final, _), outs = jax.lax.scan(body, (state, jnp.zeros((), bool)), xs, length=length)
    return final, outs


@partial(jax.jit, static_argnames=("env", "policy"))
def _policy_episode(env, params, policy, policy_params, key):
    k_reset, k_steps = jax.random.split(key)
    _obs, state = env.reset_env(k_reset, params)

    def step_fn(state, k):
        obs = env.get_obs(state, params)
        action = policy(policy_params, obs, k)
        return env.step_env(k, state, action, params)

    keys = jax.random.split(k_steps, params.config.mdp.max_steps)
    return state, _scan_episode(env, params, state, step_fn, keys, None)


def _actions_episode(env, params, actions: PhysicalAction, key, valid=None):
    _, state = env.reset_env(key, params)

    def step_fn(state, act):
        return env.step_physical(state, act, params)

    return state, _scan_episode(env, params, state, step_fn, actions, None, valid)


@cached_jit(static_argnames=("env",))
def _physical_episode(env, params, actions: PhysicalAction, key):
    """One episode of physical actions [T] (all of them valid)."""
    return _actions_episode(env, params, actions, key)


@cached_jit(static_argnames=("env",))
def _physical_episodes(env, params, layouts, actions: PhysicalAction, valid, key):
    """Episodes of a batch of layouts [B] (the rest of ``params`` shared), actions [B, T], ``valid`` [B, T]."""
    return jax.vmap(lambda lay, act, ok: _actions_episode(env, params.replace(layout=lay), act, key, ok))(
        layouts, actions, valid
    )


def _finish(
    env: DataCollectionEnv, initial: EnvState, final: EnvState, outs
) -> tuple[Trajectory, MissionSummary]:
    outs = jax.tree.map(np.asarray, outs)
    steps = int(outs["active"].sum())
    sl = slice(0, steps)
    start = np.asarray(initial.uav_xy_m)[None]
    traj = Trajectory(
        positions_m=np.concatenate([start, outs["xy"][sl]]),
        served=outs["served"][sl],
        sequence=outs["sequence"][sl],
        pointing_rad=outs["pointing_rad"][sl],
        rewards=outs["reward"][sl],
        distance_m=outs["distance_m"][sl],
        fly_time_s=outs["fly_time_s"][sl],
        ma_time_s=outs["ma_time_s"][sl],
        read_time_s=outs["read_time_s"][sl],
        energy_j=outs["energy_j"][sl],
        bd_xy_m=np.asarray(final.layout.bd_xy_m),
        data_bits=np.asarray(final.layout.data_bits),
        end_xy_m=np.asarray(final.uav_xy_m),
        xi_db=np.full(env.num_bds, np.nan, np.float32)
        if final.layout.xi_db is None
        else np.asarray(final.layout.xi_db),
    )
    energy = np.asarray(final.energy_j, dtype=np.float64)
    read = np.asarray(final.read)
    summary = MissionSummary(
        mission_time_s=float(final.mission_time_s),
        fly_time_s=float(traj.fly_time_s.sum()),
        ma_time_s=float(traj.ma_time_s.sum()),
        read_time_s=float(traj.read_time_s.sum()),
        energy_j={name: float(e) for name, e in zip(ENERGY_PARTS, energy, strict=True)},
        total_energy_j=float(energy.sum()),
        distance_m=float(final.distance_m),
        hover_points=int(final.hover_points),
        steps=steps,
        bds_read=int(read.sum()),
        num_bds=env.num_bds,
        all_read=bool(read.all()),
        truncated=bool(steps > 0 and outs["truncated"][steps - 1]),
        episode_return=float(traj.rewards.astype(np.float64).sum()),
    )
    return traj, summary


PolicyFn = Callable[[Any, jax.Array, jax.Array], jax.Array]
"""``policy(policy_params, obs, key) -> action in [-1, 1]^d``; must be jit-traceable."""


def rollout_policy(
    env: DataCollectionEnv, params: EnvParams, policy: PolicyFn, policy_params: Any, key: jax.Array
) -> tuple[Trajectory, MissionSummary]:
    """Run ``policy`` for one episode (at most ``mdp.max_steps`` steps)."""
    initial, (final, outs) = _policy_episode(env, params, policy, policy_params, key)
    return _finish(env, initial, final, outs)


def rollout_actions(
    env: DataCollectionEnv, params: EnvParams, actions: np.ndarray, key: jax.Array | None = None
) -> tuple[Trajectory, MissionSummary]:
    """Run a [T, 4] array of physical actions (a_f, a_r, theta_init, phi_init), or [T, 6] with the
    exact targets (x, y) [m] of the moves appended (NaN where a step moves by a_f, a_r only).

    Steps after the episode ends are ignored; a plan longer than ``mdp.max_steps``
    is truncated there; a shorter one simply ends after its last step.
    """
    acts = _checked_actions(actions, int(params.config.mdp.max_steps))
    phys = PhysicalAction(*(acts[:, i] for i in range(6)))
    key = jax.random.PRNGKey(0) if key is None else key
    initial, (final, outs) = _physical_episode(env, params, phys, key)
    return _finish(env, initial, final, outs)


def rollout_action_batch(
    env: DataCollectionEnv, params: EnvParams, layouts: list, actions: list[np.ndarray]
) -> list[tuple[Trajectory, MissionSummary]]:
    """:func:`rollout_actions` of each layout with its own actions, all in one program: ``params`` is
    the shared configuration (its layout unused), ``layouts`` [B] the layouts (of one K), ``actions`` [B]
    arrays of [T_b, 4 or 6] physical actions. The same missions as one call each (each is padded to a
    common length with steps that end it)."""
    limit = int(params.config.mdp.max_steps)
    checked = [_checked_actions(a, limit) for a in actions]
    length = _batch_length(limit, max(len(a) for a in checked))
    padded = np.zeros((len(checked), length, 6), np.float32)
    padded[:, :, 4:] = np.nan
    valid = np.zeros((len(checked), length), bool)
    for b, acts in enumerate(checked):
        padded[b, : len(acts)] = acts
        valid[b, : len(acts)] = True
    phys = PhysicalAction(*(padded[:, :, i] for i in range(6)))
    stacked = jax.tree.map(lambda *x: np.stack([np.asarray(v) for v in x]), *layouts)
    initial, (final, outs) = _physical_episodes(env, params, stacked, phys, valid, jax.random.PRNGKey(0))
    initial, final, outs = jax.tree.map(np.asarray, (initial, final, outs))
    at = lambda tree, b: jax.tree.map(lambda x: x[b], tree)  # noqa: E731
    return [_finish(env, at(initial, b), at(final, b), at(outs, b)) for b in range(len(checked))]


def _batch_length(limit: int, steps: int) -> int:
    """The padded length of a batch whose longest plan has ``steps`` steps: a few compiled lengths."""
    return min(limit, -(-steps // 10) * 10)


def prepare_action_batch(env: DataCollectionEnv, params: EnvParams, layouts: list, steps: int) -> None:
    """Compile, in a background thread (``CachedJit.prepare``), the program that :func:`rollout_action_batch`
    runs for ``layouts`` and plans whose longest has ``steps`` steps, so that call finds it ready."""
    length = _batch_length(int(params.config.mdp.max_steps), steps)
    shape = (len(layouts), length)
    phys = PhysicalAction(*(jax.ShapeDtypeStruct(shape, jnp.float32) for _ in range(6)))
    valid = jax.ShapeDtypeStruct(shape, jnp.bool_)
    stacked = jax.tree.map(lambda *x: np.stack([np.asarray(v) for v in x]), *layouts)
    key = jax.eval_shape(lambda: jax.random.PRNGKey(0))
    _physical_episodes.prepare(env, params, stacked, phys, valid, key)


def _checked_actions(actions: np.ndarray, max_steps: int) -> np.ndarray:
    """[T, 6] float32 actions (targets NaN where [T, 4] gave none), at most ``max_steps``; one-line errors."""
    acts = np.asarray(actions, dtype=np.float32)
    if acts.ndim == 1 or acts.shape[-1] not in (4, 6):
        acts = acts.reshape(-1, 4)
    if acts.shape[1] == 4:
        acts = np.concatenate([acts, np.full((len(acts), 2), np.nan, np.float32)], axis=1)
    if not np.isfinite(acts[:, :4]).all() or np.isinf(acts[:, 4:]).any():
        raise ValueError("actions must be finite numbers")
    acts = acts[:max_steps]
    if len(acts) == 0:
        raise ValueError("a plan needs at least one step")
    return acts
