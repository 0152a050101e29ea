"""The plan guide: the planner's mission continued from any state, as an expert for behaviour cloning.

A teacher built from a plan (:func:`plan_guide_data` records what the plan's own
rollout read where; :func:`make_plan_guide` turns it into ``guide(obs) ->
action``). It reads observations through the environment's named fields, never
by index, so it holds in every observation mode.
"""

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav.env.core import DataCollectionEnv, EnvParams, PhysicalAction, move_to

RECOVER_WITHIN_M = 1.5
"""A plan guide that finds the UAV this close [m] to a plan point whose BD is unread (missed by a little)
sends it ``RECOVER_STEP_M`` towards that BD, and from this close to there right above the BD."""
RECOVER_STEP_M = 3.0


def plan_guide_data(env: DataCollectionEnv, params: EnvParams, actions: np.ndarray) -> dict[str, list]:
    """A plan's hover points, initial pointing and the BDs each reads in the plan's own rollout.

    The data of :func:`make_plan_guide` (JSON-ready).
    """
    _, state = env.reset_env(jax.random.PRNGKey(0), params)
    guide: dict[str, list] = {"x_m": [], "y_m": [], "theta_init": [], "phi_init": [], "serves": []}
    for act in np.asarray(actions, dtype=np.float32):
        phys = PhysicalAction(*(jnp.float32(v) for v in act))
        _, state, _, terminated, info = env.jit_step_physical(state, phys, params)
        x, y = (float(v) for v in np.asarray(info["hover_xy_m"]))
        for name, value in zip(guide, (x, y, float(act[2]), float(act[3])), strict=False):
            guide[name].append(value)
        guide["serves"].append(np.asarray(info["served"], bool).tolist())
        if bool(terminated):
            break
    return guide


def make_plan_guide(env: DataCollectionEnv, params: EnvParams, guide: dict[str, Any]):
    """``guide(obs [B, obs_dim]) -> (action [B, d], defined [B])``: the plan continued from any state.

    From an observed state the guide's action goes to the first hover point of the
    plan that reads a BD still unread there, with the plan's initial pointing, in
    the agent's action space (so off the plan it heads back to what is left of it);
    after a step that read nothing (with ``mdp.observe_idle``; otherwise: from
    within ``RECOVER_WITHIN_M`` of that point) it goes ``RECOVER_STEP_M`` towards
    the first such BD, and after a second one right above it, pointing straight
    down (the short step keeps the guide nearly continuous for the MA's large
    discs);
    ``defined`` is False where every BD is read. It reads the position, the read
    flags and the idle steps by name (:meth:`DataCollectionEnv.observed_fields`).
    """
    k = env.num_bds
    serves = jnp.asarray(np.asarray(guide["serves"], bool).reshape(-1, k))
    points = jnp.asarray(np.stack([guide["x_m"], guide["y_m"]], axis=-1), jnp.float32)
    theta = jnp.asarray(guide["theta_init"], jnp.float32)
    phi = jnp.asarray(guide["phi_init"], jnp.float32)

    bd_xy = jnp.asarray(params.layout.bd_xy_m, jnp.float32)

    def one(obs):
        seen = env.observed_fields(obs, params)
        here, unread = seen.uav_xy_m, ~seen.read
        todo = jnp.any(serves & unread[None], axis=-1)  # [H]
        i = jnp.argmax(todo)  # the first plan point with work left
        # reached but a BD of it still unread (missed by a little): first RECOVER_STEP_M towards
        # that BD, and from there right above it
        missed = bd_xy[jnp.argmax(serves[i] & unread)]
        towards = missed - points[i]
        gap = jnp.hypot(towards[0], towards[1])
        step = points[i] + towards * jnp.minimum(1.0, RECOVER_STEP_M / jnp.maximum(gap, 1e-6))
        if seen.idle_steps is not None:  # the steps since the last read say how far the recovery has got
            at_point, at_step = seen.idle_steps == 1, seen.idle_steps >= 2
        else:  # only the position can tell
            at_point = jnp.hypot(*(points[i] - here)) < RECOVER_WITHIN_M
            at_step = jnp.hypot(*(step - here)) < RECOVER_WITHIN_M
        target = jnp.where(at_step, missed, jnp.where(at_point, step, points[i]))
        act = move_to(
            here,
            target,
            jnp.where(at_step, 0.5 * jnp.pi, theta[i]),  # straight down above the BD
            jnp.where(at_step, 0.0, phi[i]),
            params.config,
        )
        return env.from_physical(act, params), jnp.any(todo)

    return jax.vmap(one)
