"""Robust hover points: a plan moved, point by point, to where a small miss changes nothing.

A plan made by an optimiser lies on knife edges: its hover points sit just inside
the readable discs of the BDs they read, just outside the discs of others, and
the MA's first BD may sit at an azimuth just above 0, where a move of a few
centimetres puts it just below 2 pi (with no wrap-around, docs/physics.md
reading 6, that costs nearly a full turn). A policy that copies the plan to
within a fraction of a metre then reads other BDs than the plan did, or pays
that turn. :func:`robust_actions` moves each hover point within
``search_m`` of where it was, to the point that minimises the worst case, over
misses of up to ``radius_m`` (the centre and 16 points on that circle), of
the step's time plus the flight to the next hover point, among the points where
every such miss reads exactly the plan's BDs; the MA keeps aiming at the BD the
plan aimed at. A point with no such neighbour stays where it was.
"""

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from mauav.env.core import DataCollectionEnv, EnvParams, PhysicalAction, move_to

SEARCH_M = 3.0
"""How far [m] a hover point may move."""
GRID_M = 0.25
"""Spacing [m] of the candidate points."""
MISS_DIRECTIONS = 16
"""Points on the miss circle (besides its centre)."""


def _offsets(radius_m: float, spacing_m: float) -> np.ndarray:
    """Grid offsets [N, 2] within ``radius_m`` (the centre first)."""
    n = int(np.floor(radius_m / spacing_m))
    ticks = spacing_m * np.arange(-n, n + 1)
    grid = np.stack(np.meshgrid(ticks, ticks), -1).reshape(-1, 2)
    grid = grid[np.hypot(grid[:, 0], grid[:, 1]) <= radius_m + 1e-9]
    order = np.argsort(np.hypot(grid[:, 0], grid[:, 1]), kind="stable")
    return grid[order].astype(np.float32)


def _misses(radius_m: float) -> np.ndarray:
    angles = 2.0 * np.pi * np.arange(MISS_DIRECTIONS) / MISS_DIRECTIONS
    ring = radius_m * np.stack([np.cos(angles), np.sin(angles)], -1)
    return np.concatenate([np.zeros((1, 2)), ring]).astype(np.float32)


@partial(jax.jit, static_argnames=("env",))
def _candidates(env: DataCollectionEnv, state, points, aim, misses, next_xy, has_next, params: EnvParams):
    """For each candidate point [C, 2]: (served sets [C, M, K], worst step + next flight time [C],
    the MA's initial pointing there: theta [C], phi [C])."""
    sc = params.config.scenario

    def pointing(point):
        _, theta, phi, _ = env.link_state(state, point, params)
        straight_down = aim < 0
        b = jnp.maximum(aim, 0)
        return jnp.where(straight_down, 0.5 * jnp.pi, theta[b]), jnp.where(straight_down, 0.0, phi[b])

    def one(point):
        theta0, phi0 = pointing(point)

        def miss(offset):
            target = jnp.clip(point + offset, 0.0, sc.side_m)
            act = PhysicalAction(jnp.float32(0), jnp.float32(0), theta0, phi0, target[0], target[1])
            _, _, _, _, info = env.step_physical(state, act, params)
            step_s = info["fly_time_s"] + info["ma_time_s"] + info["read_time_s"]
            onward_s = jnp.where(has_next, jnp.hypot(*(next_xy - target)) / sc.speed_m_s, 0.0)
            return info["served"], step_s + onward_s

        served, cost = jax.vmap(miss)(misses)
        return served, jnp.max(cost), theta0, phi0

    return jax.vmap(one)(points)


def robust_actions(
    env: DataCollectionEnv,
    params: EnvParams,
    actions: np.ndarray,
    radius_m: float,
    search_m: float = SEARCH_M,
    spacing_m: float = GRID_M,
) -> np.ndarray:
    """Physical actions [T, 6] with exact targets (as :func:`~mauav.env.plan.plan_to_actions` gives), each
    hover point moved so that a miss of up to ``radius_m`` [m] reads the same BDs at least cost.

    The pointing columns are re-aimed at the BD the plan pointed at (straight down stays so).
    Steps follow one another: each is refined from the state the refined steps before it reach.
    """
    actions = np.array(actions, dtype=np.float32)
    if radius_m <= 0 or len(actions) == 0 or not np.isfinite(actions[:, 4:6]).all():
        return actions
    offsets = jnp.asarray(_offsets(search_m, spacing_m))
    misses = jnp.asarray(_misses(radius_m))
    _, state = env.reset_env(jax.random.PRNGKey(0), params)
    for i, act in enumerate(actions):
        phys = PhysicalAction(*(jnp.float32(v) for v in act))
        _, _, _, _, info = env.jit_step_physical(state, phys, params)
        served = np.asarray(info["served"], bool)
        if served.any():
            here = jnp.asarray(act[4:6])
            _, theta, phi, _ = env.link_state(state, here, params)
            if not env.antenna.pointing_dims or act[2] >= 0.5 * np.pi - 1e-6:
                aim = -1  # no pointing, or straight down
            else:
                gap = np.abs(np.asarray(theta) - act[2]) + np.abs(np.asarray(phi) - act[3])
                aim = int(np.flatnonzero(served)[np.argmin(gap[served])])
            has_next = i + 1 < len(actions)
            next_xy = jnp.asarray(actions[i + 1, 4:6] if has_next else act[4:6])
            points = here + offsets
            sets, cost, theta0, phi0 = _candidates(
                env, state, points, jnp.int32(aim), misses, next_xy, has_next, params
            )
            keeps = np.all(np.asarray(sets) == served[None, None], axis=(1, 2))
            inside = np.all(
                (np.asarray(points) >= 0) & (np.asarray(points) <= params.config.scenario.side_m), 1
            )
            ok = keeps & inside
            if ok.any():
                best = int(np.flatnonzero(ok)[np.argmin(np.asarray(cost)[ok])])
                # the MA re-aimed at the BD the plan aimed at (straight down, or no pointing, stays)
                pointing = (theta0[best], phi0[best]) if aim >= 0 else (act[2], act[3])
                moved = move_to(state.uav_xy_m, points[best], *pointing, params.config)
                actions[i] = [
                    moved.a_f, moved.a_r, moved.theta_init, moved.phi_init, moved.target_x_m, moved.target_y_m
                ]  # fmt: skip
        phys = PhysicalAction(*(jnp.float32(v) for v in actions[i]))
        _, state, _, terminated, _ = env.jit_step_physical(state, phys, params)
        if bool(terminated):
            return actions[: i + 1]
    return actions
