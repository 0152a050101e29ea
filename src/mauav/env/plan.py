"""Plans: hand-made or external trajectories evaluated under exactly the package's physics.

A plan file is a JSON list of steps (or ``{"steps": [...], ...}`` with extra
metadata, as ``mauav plan`` writes). Each step is either

- an action in physical units: ``{"a_f": 0.1, "a_r": 0.79, "theta_init": 1.2, "phi_init": 0.3}``
  (a_f in [0, 1], angles in radians; theta_init and phi_init are ignored for the FPA), or
- a target hover point: ``{"x_m": 40.0, "y_m": 25.0}`` with optional
  ``"theta_init"`` and ``"phi_init"`` [rad]. Without them the MA starts pointed
  at the BD of smallest azimuth among those it will read there, so that, with
  no wrap-around, it sweeps upward through the azimuths.

Targets must lie inside the square [0, L]^2.
"""

import math
import os
from functools import partial
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import ConfigError
from mauav.env.core import DataCollectionEnv, EnvParams, PhysicalAction
from mauav.fileio import read_document


class PlanError(ConfigError):
    """A plan file or step is invalid (one-line message)."""


_ACTION_KEYS = ("a_f", "a_r", "theta_init", "phi_init")


PLAN_KEYS = ("steps", "antenna", "layout")
"""The keys of a plan file's top-level object (as ``mauav plan --save-plan`` writes it): ``layout`` is
the fingerprint of the layout it was planned for (``layout_fingerprint``)."""


class PlanFile(NamedTuple):
    """A plan file as read: its steps, the antenna and layout fingerprint it names (None: none)."""

    steps: list[dict[str, float]]
    antenna: str | None
    layout: str | None = None


def load_plan(path: str | os.PathLike[str], max_steps: int | None = None) -> PlanFile:
    """Read a plan file (its steps and antenna); problems raise :class:`PlanError`.

    Reading is strict: numbers must be JSON numbers (not strings or booleans),
    unknown keys are named, the antenna must be a registered one, and a plan of
    more than ``max_steps`` steps (the env's ``mdp.max_steps``) is refused
    before anything is simulated.
    """
    from mauav.physics.antennas import antenna_names

    source = f"plan file {str(Path(path))!r}"
    doc = read_document(path, "plan file", PlanError)
    antenna = None
    if isinstance(doc, dict):
        unknown = sorted(set(doc) - set(PLAN_KEYS))
        if unknown:
            raise PlanError(
                f"{source}: unknown key(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(PLAN_KEYS)}"
            )
        fingerprint = doc.get("layout")
        if "layout" in doc and not isinstance(fingerprint, str):
            raise PlanError(f"{source}: layout = {fingerprint!r} is invalid: allowed is a layout fingerprint")
        antenna = doc.get("antenna")
        if "antenna" in doc and (not isinstance(antenna, str) or antenna not in antenna_names()):
            raise PlanError(
                f"{source}: antenna = {antenna!r} is invalid: allowed is {', '.join(antenna_names())}"
            )
    steps = doc.get("steps") if isinstance(doc, dict) else doc
    if not isinstance(steps, list) or not steps:
        raise PlanError(f"{source}: expected a non-empty list of steps")
    if max_steps is not None and len(steps) > max_steps:
        raise PlanError(
            f"{source} has {len(steps)} steps, more than mdp.max_steps = {max_steps} (an episode's limit; "
            "raise it with --set mdp.max_steps=N, at most 100000)"
        )
    layout = doc.get("layout") if isinstance(doc, dict) else None
    return PlanFile([_check_step(step, i, source) for i, step in enumerate(steps)], antenna, layout)


def _check_step(step: Any, i: int, source: str) -> dict[str, float]:
    if not isinstance(step, dict):
        raise PlanError(f"{source}: step {i} must be an object")
    unknown = sorted(set(step) - {*_ACTION_KEYS, "x_m", "y_m"})
    if unknown:
        raise PlanError(
            f"{source}: step {i} has unknown key(s) {', '.join(map(repr, unknown))}; allowed: "
            f"{', '.join((*_ACTION_KEYS, 'x_m', 'y_m'))}"
        )
    is_target = "x_m" in step or "y_m" in step
    needed = ("x_m", "y_m") if is_target else ("a_f", "a_r")
    for key in needed:
        if key not in step:
            raise PlanError(f"{source}: step {i} is missing {key!r} (give a_f, a_r or x_m, y_m)")
    if is_target and ("a_f" in step or "a_r" in step):
        raise PlanError(f"{source}: step {i} gives both a target (x_m, y_m) and a move (a_f, a_r): give one")
    out = {}
    for key, value in step.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise PlanError(f"{source}: step {i} field {key!r} = {value!r} is not a number")
        try:
            number = float(value)
        except OverflowError:  # an integer beyond float's range
            number = math.inf
        if not math.isfinite(number):
            shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
            raise PlanError(f"{source}: step {i} field {key!r} = {shown} is not finite")
        out[key] = number
    if not is_target and not 0.0 <= out["a_f"] <= 1.0:
        raise PlanError(f"{source}: step {i} a_f = {out['a_f']} is outside [0, 1]")
    return out


def plan_to_actions(env: DataCollectionEnv, params: EnvParams, steps: list[dict[str, float]]) -> np.ndarray:
    """Resolve steps into physical actions [T, 6], following the state step by step.

    A target step reaches its (x, y) exactly (the last two columns); an action step
    has NaN there and moves by its a_f, a_r. The walk through the states is one
    compiled ``lax.scan`` (:func:`_walk`), so a plan of 100,000 steps resolves in seconds; a_f and
    a_r of a target step are then computed in float64 from where the float32 state stood, as
    ``planners.base.hover_actions`` does.
    """
    sc = params.config.scenario
    nan = math.nan
    target = np.array([[s.get("x_m", nan), s.get("y_m", nan)] for s in steps], np.float64).reshape(-1, 2)
    is_target = np.array(["x_m" in s for s in steps], bool)
    outside = is_target & ~np.all((target >= 0.0) & (target <= sc.side_m), axis=1)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        x, y = target[i]
        raise PlanError(f"plan step {i}: target ({x:g}, {y:g}) m is outside [0, {sc.side_m:g}]^2")
    given = [(s.get("theta_init"), s.get("phi_init")) for s in steps]
    moves = np.array([[s.get("a_f", 0.0), s.get("a_r", 0.0)] for s in steps], np.float32).reshape(-1, 2)
    angles = np.array([[nan if t is None else t, nan if p is None else p] for t, p in given], np.float32)
    here, first = _walk(
        env,
        params,
        jnp.asarray(is_target),
        jnp.asarray(target.astype(np.float32)),
        jnp.asarray(moves),
        jnp.asarray(angles.reshape(-1, 2)),
    )
    here, first = np.asarray(here, np.float64), np.asarray(first)
    actions = []
    for i, step in enumerate(steps):
        theta0, phi0 = given[i]
        if is_target[i]:
            x, y = step["x_m"], step["y_m"]
            dx, dy = x - here[i, 0], y - here[i, 1]
            a_f = min(math.hypot(dx, dy) / sc.max_move_m, 1.0)
            a_r = math.atan2(dy, dx) % (2 * math.pi)
            if (theta0 is None or phi0 is None) and np.isfinite(first[i]).all():
                theta0 = float(first[i, 0]) if theta0 is None else theta0
                phi0 = float(first[i, 1]) if phi0 is None else phi0
            actions.append([a_f, a_r, theta0 or 0.0, phi0 or 0.0, x, y])
        else:
            actions.append([step["a_f"], step["a_r"], theta0 or 0.0, phi0 or 0.0, math.nan, math.nan])
    return np.asarray(actions, dtype=np.float32).reshape(-1, 6)


@partial(jax.jit, static_argnames=("env",))
def _walk(env: DataCollectionEnv, params: EnvParams, is_target, target, moves, angles):
    """Fly the steps from the reset state: where the UAV is before each step [T, 2] and, at each target,
    the (theta, phi) of the BD of smallest azimuth read there [T, 2] (NaN where it reads none)."""
    _, state = env.reset_env(jax.random.PRNGKey(0), params)

    def step(state, row):
        aim, xy, move, angle = row
        served, theta, phi, _ = env.link_state(state, xy, params)
        first = jnp.argmin(jnp.where(served, phi, jnp.inf))
        default = jnp.where(jnp.any(served), jnp.stack([theta[first], phi[first]]), jnp.nan)
        start = jnp.where(jnp.isnan(angle), default, angle)
        start = jnp.where(jnp.isnan(start), 0.0, start)
        exact = jnp.where(aim, xy, jnp.nan)
        act = PhysicalAction(move[0], move[1], start[0], start[1], exact[0], exact[1])
        _, new_state, _, _, _ = env.step_physical(state, act, params)
        return new_state, (state.uav_xy_m, jnp.where(aim, default, jnp.nan))

    _, (here, first) = jax.lax.scan(step, state, (is_target, target, moves, angles))
    return here, first


def plan_transitions(env: DataCollectionEnv, params: EnvParams, actions: np.ndarray) -> dict[str, np.ndarray]:
    """The transitions (obs, action, reward, next_obs, terminated) of physical actions [T, 6] with exact targets,
    replayed through the agent's action space (:meth:`DataCollectionEnv.from_physical`).

    What the agent's action does, not the plan, decides each transition: a move the
    agent's action space cannot express exactly lands where that action takes it.
    Stops when the episode terminates or truncates.
    """
    _, state = env.reset_env(jax.random.PRNGKey(0), params)
    obs = env.get_obs(state, params)
    rows: dict[str, list] = {"obs": [], "action": [], "reward": [], "next_obs": [], "terminated": []}
    for act in np.asarray(actions, dtype=np.float32):
        agent_action = env.from_physical(PhysicalAction(*(jnp.float32(v) for v in act)), params)
        next_obs, state, reward, terminated, _ = _agent_step(env, state, agent_action, params)
        for name, value in zip(rows, (obs, agent_action, reward, next_obs, terminated), strict=True):
            rows[name].append(np.asarray(value, np.float32))
        obs = next_obs
        if bool(terminated) or bool(env.is_truncated(state, params)):
            break
    return {name: np.stack(values) for name, values in rows.items()}


@partial(jax.jit, static_argnames=("env",))
def _agent_step(env: DataCollectionEnv, state, action, params):
    return env.step_env(None, state, action, params)
