"""Missions under uncertainty: Monte Carlo worlds around a nominal layout, and an open-loop plan flown in each.

A plan is made for the layout's nominal BD positions and the paper's mean channel. A *world* is one
Monte Carlo draw of what is really there (docs/physics.md reading 17):

- each BD's true position: the nominal one plus an error drawn once per mission (kept in the area),
  ``scenario.position_error_m`` (sigma per axis, ``position_error_model = "gaussian"``, or the radius
  of a disc drawn uniformly, ``"disc"``);
- the channel: per BD and step, the LoS state drawn with the LoS probability
  (``radio.los_state = "drawn"``) instead of its average, and/or log-normal shadowing of
  ``radio.shadowing_db`` dB.

A read happens when C4 and C5 hold for the drawn link at the true position; the UAV learns nothing
else. :func:`monte_carlo_plan` flies one plan's physical actions (exact hover points and MA
pointing, as planned) open loop in every world at once (vmapped), :func:`monte_carlo_closed_loop` the
same plan closed loop (``env.closed_loop``: plan + repair) in the same worlds, and
:func:`summarise_draws` gives the share of draws that read every BD, the mean and 95th percentile
mission time of those, and the BDs left unread.
With no error and no shadowing every world is the nominal one, and every draw flies the nominal
mission to the last bit.
"""

import dataclasses
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config, ConfigError
from mauav.env.closed_loop import PROBE_STEPS, ClosedLoopPlan, approach_step_m, fly_closed_loop
from mauav.env.core import DataCollectionEnv, EnvParams, PhysicalAction
from mauav.env.layout import Layout
from mauav.env.rollout import _physical_episode

MAX_DRAWS = 1_000_000
"""The most Monte Carlo draws of one call (each holds a layout and, with a random channel, 2 x T x K draws)."""


def uncertain(config: Config) -> bool:
    """Whether ``config`` asks for any uncertainty (position error, a drawn LoS state or shadowing)."""
    return (
        config.scenario.position_error_m > 0
        or config.radio.los_state == "drawn"
        or config.radio.shadowing_db > 0
    )


def check_draws(draws: int, num_bds: int, max_steps: int, budget_bytes: float = 4e9) -> None:
    """A draw count of at least 1 whose worlds fit in ``budget_bytes``; one :class:`ConfigError` line."""
    if isinstance(draws, bool) or not isinstance(draws, int) or not 1 <= draws <= MAX_DRAWS:
        raise ConfigError(f"draws = {draws!r} is invalid: allowed is an integer in [1, {MAX_DRAWS}]")
    need = draws * num_bds * (4 * 4 + 2 * 4 * max_steps)
    if need > budget_bytes:
        fit = max(1, int(budget_bytes // (num_bds * (16 + 8 * max_steps))))
        raise ConfigError(
            f"draws = {draws} needs about {need / 2**30:.1f} GiB of worlds (K = {num_bds}, "
            f"{max_steps} steps): at most about {fit} fit in one call"
        )


def step_limit(config: Config, steps: int | None = None) -> int:
    """``steps``, or ``mdp.max_steps`` when None: how many steps a Monte Carlo mission may take."""
    return int(config.mdp.max_steps) if steps is None else int(steps)


def draw_worlds(
    config: Config, layout: Layout, key: jax.Array, draws: int, steps: int | None = None
) -> tuple[Layout, jax.Array | None]:
    """``draws`` worlds around ``layout``: a batch of true layouts (positions with their drawn error; data
    and xi as the layout's) and the channel draws [draws, steps, 2, K] (None with the mean channel);
    ``steps`` defaults to ``mdp.max_steps``. The positions depend on ``key`` only, not on ``steps``."""
    steps = step_limit(config, steps)
    check_draws(draws, layout.bd_xy_m.shape[0], steps)
    sc, radio = config.scenario, config.radio
    k_pos, k_channel = jax.random.split(key)
    nominal = jnp.asarray(layout.bd_xy_m, jnp.float32)
    shape = (draws, *nominal.shape)
    if sc.position_error_m > 0 and sc.position_error_model == "gaussian":
        error = sc.position_error_m * jax.random.normal(k_pos, shape, jnp.float32)
    elif sc.position_error_m > 0:  # uniform in a disc
        k_r, k_a = jax.random.split(k_pos)
        radius = sc.position_error_m * jnp.sqrt(jax.random.uniform(k_r, shape[:-1]))
        angle = 2 * jnp.pi * jax.random.uniform(k_a, shape[:-1])
        error = jnp.stack([radius * jnp.cos(angle), radius * jnp.sin(angle)], axis=-1)
    else:
        error = jnp.zeros(shape, jnp.float32)
    batch = jax.tree.map(lambda leaf: jnp.broadcast_to(leaf, (draws, *jnp.shape(leaf))), layout)
    # a BD is known to lie in the area: a drawn position beyond its edge is put on the edge
    truth = jnp.clip(nominal[None] + error, 0.0, sc.side_m)
    worlds = dataclasses.replace(batch, bd_xy_m=truth)
    channel = None
    if radio.los_state == "drawn" or radio.shadowing_db > 0:
        k_u, k_z = jax.random.split(k_channel)
        k = nominal.shape[0]
        u = jax.random.uniform(k_u, (draws, steps, k))
        z = jax.random.normal(k_z, (draws, steps, k))
        channel = jnp.stack([u, z], axis=2)
    return worlds, channel


@partial(jax.jit, static_argnames=("env",))
def _fly_worlds(env: DataCollectionEnv, params: EnvParams, actions: PhysicalAction, worlds, channel):
    def one(layout, draws):  # the episode of rollout_actions, in one world
        world = params.replace(layout=layout, channel_draws=draws)
        _, (final, outs) = _physical_episode(env, world, actions, jax.random.PRNGKey(0))
        return final.mission_time_s, final.read, jnp.sum(outs["active"])

    return jax.vmap(one)(worlds, channel)


@dataclasses.dataclass(frozen=True)
class DrawResults:
    """Per draw: the mission time [s], which BDs were read [draws, K], the steps flown and (closed loop)
    how many of them were repairs."""

    mission_time_s: np.ndarray
    read: np.ndarray
    steps: np.ndarray
    repairs: np.ndarray | None = None


def monte_carlo_plan(
    env: DataCollectionEnv,
    params: EnvParams,
    actions: np.ndarray,
    key: jax.Array,
    draws: int,
    steps: int | None = None,
) -> DrawResults:
    """Fly the physical actions [T, 6] (a plan's, with exact hover points) open loop in ``draws`` worlds
    drawn around ``params.layout`` by ``params.config``'s uncertainty options (:func:`draw_worlds`, with
    ``steps`` steps of channel draws: give the closed loop's to compare both on the same draws)."""
    acts = np.asarray(actions, np.float32).reshape(-1, 6)[: int(params.config.mdp.max_steps)]
    if len(acts) == 0:
        raise ConfigError("a plan needs at least one step")
    phys = PhysicalAction(*(jnp.asarray(acts[:, i]) for i in range(6)))
    worlds, channel = draw_worlds(params.config, params.layout, key, draws, steps)
    times, read, steps = _fly_worlds(env, params, phys, worlds, channel)
    return DrawResults(np.asarray(times, np.float64), np.asarray(read, bool), np.asarray(steps))


@partial(jax.jit, static_argnames=("env", "steps", "probes"))
def _fly_worlds_closed_loop(
    env: DataCollectionEnv,
    params: EnvParams,
    plan: ClosedLoopPlan,
    radius_m,
    step_m,
    worlds,
    channel,
    steps: int,
    probes: int,
):
    nominal = params.layout.bd_xy_m

    def one(layout, draws):
        world = params.replace(layout=layout, channel_draws=draws)
        flight = fly_closed_loop(env, world, plan, nominal, radius_m, step_m, steps, probes)
        return flight.final.mission_time_s, flight.final.read, flight.steps, flight.repairs

    return jax.vmap(one)(worlds, channel)


def monte_carlo_closed_loop(
    env: DataCollectionEnv,
    params: EnvParams,
    plan: ClosedLoopPlan,
    radius_m: np.ndarray,
    key: jax.Array,
    draws: int,
    steps: int | None = None,
    probes: int | None = None,
) -> DrawResults:
    """Fly ``plan`` closed loop (``env.closed_loop``: plan + repair) in ``draws`` worlds drawn as
    :func:`monte_carlo_plan` draws them (the same ``key``, the same true positions), for at most ``steps``
    decisions each (default ``mdp.max_steps``), probing ``probes`` repair steps ahead of each plan point
    (:func:`probe_steps`: the default)."""
    steps = step_limit(params.config, steps)
    worlds, channel = draw_worlds(params.config, params.layout, key, draws, steps)
    return monte_carlo_closed_loop_worlds(env, params, plan, radius_m, worlds, channel, steps, probes)


def monte_carlo_closed_loop_worlds(
    env: DataCollectionEnv,
    params: EnvParams,
    plan: ClosedLoopPlan,
    radius_m: np.ndarray,
    worlds: Layout,
    channel: jax.Array | None,
    steps: int,
    probes: int | None = None,
) -> DrawResults:
    """:func:`monte_carlo_closed_loop` in given worlds (a batch of true layouts and their channel draws
    [draws, steps, 2, K] or None); the UAV knows ``params.layout``'s positions."""
    radius, step_m = _repair_scales(env, params, radius_m)
    times, read, flown, repairs = _fly_worlds_closed_loop(
        env, params, plan, radius, step_m, worlds, channel, int(steps), probe_steps(params.config, probes)
    )
    return DrawResults(
        np.asarray(times, np.float64), np.asarray(read, bool), np.asarray(flown), np.asarray(repairs)
    )


def _repair_scales(env: DataCollectionEnv, params: EnvParams, radius_m) -> tuple[jax.Array, jax.Array]:
    """Each BD's readable radius [K] and repair step [K] (``closed_loop.approach_step_m``) [m]."""
    radius = np.broadcast_to(np.asarray(radius_m, np.float32), (env.num_bds,))
    step_m = approach_step_m(params.config.scenario.position_error_m, radius)
    return jnp.asarray(radius), jnp.asarray(step_m, jnp.float32)


def probe_steps(config: Config, probes: int | None = None) -> int:
    """``probes``, or by default ``closed_loop.PROBE_STEPS`` when ``config`` is uncertain and 0 when it is
    not (no read can fail: the closed loop flies the plan as it is); a count of at least 0."""
    if probes is None:
        return PROBE_STEPS if uncertain(config) else 0
    if isinstance(probes, bool) or not isinstance(probes, int) or probes < 0:
        raise ConfigError(f"probes = {probes!r} is invalid: allowed is an integer >= 0")
    return probes


_fly_one_closed_loop = jax.jit(fly_closed_loop, static_argnames=("env", "steps", "probes"))


@dataclasses.dataclass(frozen=True)
class DrawFlight:
    """One Monte Carlo world's closed-loop mission, step by step (``mauav simulate --draw-trajectory``)."""

    trajectory: Any  # env.rollout.Trajectory, over the true positions
    summary: Any  # env.rollout.MissionSummary
    nominal_xy_m: np.ndarray  # [K, 2] the positions the UAV knew
    failed: list[tuple[int, int]]  # (step, BD), 1-based steps: a read expected there that failed


def closed_loop_draw(
    env: DataCollectionEnv,
    params: EnvParams,
    plan: ClosedLoopPlan,
    radius_m: np.ndarray,
    key: jax.Array,
    draws: int,
    index: int,
    steps: int | None = None,
    probes: int | None = None,
) -> DrawFlight:
    """World ``index`` of :func:`monte_carlo_closed_loop`'s ``draws`` worlds (the same key: the same
    world) flown closed loop once more, step by step."""
    from mauav.env.rollout import rollout_actions

    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < draws:
        raise ConfigError(f"draw index = {index!r} is invalid: allowed is an integer in [0, {draws - 1}]")
    steps = step_limit(params.config, steps)
    worlds, channel = draw_worlds(params.config, params.layout, key, draws, steps)
    truth = jax.tree.map(lambda leaf: leaf[index], worlds)
    world = params.replace(layout=truth, channel_draws=None if channel is None else channel[index])
    radius, step_m = _repair_scales(env, params, radius_m)
    flight = _fly_one_closed_loop(
        env,
        world,
        plan,
        params.layout.bd_xy_m,
        radius,
        step_m,
        steps=steps,
        probes=probe_steps(params.config, probes),
    )
    flown = np.asarray(flight.flown)
    actions = np.asarray(flight.actions)[flown]
    trajectory, summary = rollout_actions(
        env, world.replace(config=_with_steps(params.config, steps)), actions
    )
    missed = np.asarray(flight.missed)[flown]
    failed = [(int(t) + 1, int(b)) for t, b in zip(*np.nonzero(missed), strict=True)]
    return DrawFlight(trajectory, summary, np.asarray(params.layout.bd_xy_m, np.float64), failed)


def _with_steps(config: Config, steps: int) -> Config:
    return config if int(config.mdp.max_steps) >= steps else config.with_overrides({"mdp.max_steps": steps})


def summarise_draws(results: DrawResults) -> dict[str, Any]:
    """The share of draws that read every BD, the mean and 95th percentile mission time [s] of those,
    the mean count of BDs left unread, and each BD's share of draws in which it stayed unread."""
    complete = results.read.all(axis=1)
    times = results.mission_time_s[complete]
    unread = (~results.read).sum(axis=1)
    return {
        "draws": len(complete),
        "complete_share": float(complete.mean()),
        "mission_time_s_mean": float(times.mean()) if times.size else None,
        "mission_time_s_p95": float(np.percentile(times, 95)) if times.size else None,
        "unread_mean": float(unread.mean()),
        "steps_max": int(results.steps.max()),
        "unread_share_per_bd": (~results.read).mean(axis=0).round(6).tolist(),
        **({} if results.repairs is None else {"repairs_mean": float(results.repairs.mean())}),
    }
