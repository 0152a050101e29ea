"""The one flight of a sequence of hover points in the env: every plan, policy and post-step flies through it.

:func:`fly_hover_points` flies hover points in order from a state, as one
``lax.scan`` of ``DataCollectionEnv.step_physical`` (jit- and vmap-able):
a point marked unused, a point that would read nothing, and a point whose
own BD is already read (``own``) are skipped (a done mask, so the shapes
stay fixed), and the MA starts, at each point flown, pointed at the BD read
there whose start gives the least turning time of serving them all
(``physics.start_pointing``: the planner's rule); the FPA has no pointing and
records the first BD read there. The generalist's pointing, placement and
nudge post-steps fly with it; a plan from any method is then one
``rollout_actions`` of the actions this flight implies
(``planners.base.hover_actions``).
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp

from mauav.env.core import DataCollectionEnv, EnvParams, EnvState, move_to
from mauav.physics.geometry import pointing_angles_rad
from mauav.physics.start_pointing import least_turning_start, start_pointing


class Flight(NamedTuple):
    """The end of a flight and what happened at each of its T hover points."""

    final: EnvState  # the state after the last point flown
    flown: jax.Array  # [T] bool: the point was flown (it read a BD)
    pointing_rad: jax.Array  # [T, 2] the MA's initial (theta, phi) at each point [rad]


def pointing_at(hover: jax.Array, bd: jax.Array, altitude: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The MA's initial (theta, phi) [rad] pointed at ``bd`` from ``hover`` (straight down if it is below)."""
    return start_pointing(*pointing_angles_rad(hover, bd, altitude))


def fly_hover_points(
    env: DataCollectionEnv,
    params: EnvParams,
    state: EnvState,
    hovers: jax.Array,
    used: jax.Array,
    own: jax.Array | None = None,
) -> Flight:
    """Fly ``hovers`` [T, 2] [m] where ``used`` [T] from ``state`` (see the module docstring).

    ``own`` [T] (optional): the BD each point is for; a point whose BD is already read is skipped.
    """
    cfg = params.config
    bd = state.layout.bd_xy_m
    owners = jnp.full(hovers.shape[0], -1, jnp.int32) if own is None else own.astype(jnp.int32)

    def step(state, visit):
        point, use, j = visit
        served = env.link_state(state, point, params)[0]
        go = use & jnp.any(served) & ((j < 0) | ~state.read[jnp.maximum(j, 0)])
        if env.antenna.steerable:
            theta0, phi0 = least_turning_start(point, served, bd, cfg, env.antenna)
        else:  # no turning: recorded pointed at the first BD read there
            theta0, phi0 = pointing_at(point, bd[jnp.argmax(served)], cfg.scenario.altitude_m)
        _, new_state, _, _, _ = env.step_physical(
            state, move_to(state.uav_xy_m, point, theta0, phi0, cfg), params
        )
        new_state = jax.tree.map(lambda a, b: jnp.where(go, b, a), state, new_state)
        return new_state, (go, jnp.stack([theta0, phi0]))

    final, (flown, pointing) = jax.lax.scan(step, state, (hovers, used, owners))
    return Flight(final, flown, pointing)
