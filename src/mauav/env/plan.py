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
    has NaN there and moves by its a_f, a_r.
    """
    sc = params.config.scenario
    _, state = env.reset_env(jax.random.PRNGKey(0), params)
    actions = []
    for i, step in enumerate(steps):
        if "x_m" in step:
            x, y = step["x_m"], step["y_m"]
            if not (0.0 <= x <= sc.side_m and 0.0 <= y <= sc.side_m):
                raise PlanError(f"plan step {i}: target ({x:g}, {y:g}) m is outside [0, {sc.side_m:g}]^2")
            here = np.asarray(state.uav_xy_m, dtype=np.float64)
            dx, dy = x - here[0], y - here[1]
            a_f = min(math.hypot(dx, dy) / sc.max_move_m, 1.0)
            a_r = math.atan2(dy, dx) % (2 * math.pi)
            theta0, phi0 = step.get("theta_init"), step.get("phi_init")
            if theta0 is None or phi0 is None:
                served, theta, phi, _ = env.link_state(state, jnp.asarray([x, y], jnp.float32), params)
                served = np.asarray(served)
                if served.any():
                    first = int(np.flatnonzero(served)[np.argmin(np.asarray(phi)[served])])
                    theta0 = float(theta[first]) if theta0 is None else theta0
                    phi0 = float(phi[first]) if phi0 is None else phi0
            act = [a_f, a_r, theta0 or 0.0, phi0 or 0.0, x, y]
        else:
            act = [step["a_f"], step["a_r"], step.get("theta_init", 0.0), step.get("phi_init", 0.0)]
            act += [math.nan, math.nan]
        actions.append(act)
        phys = PhysicalAction(*(jnp.float32(v) for v in act))
        _, state, _, _terminated, _ = env.jit_step_physical(state, phys, params)
    return np.asarray(actions, dtype=np.float32)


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
