"""The clairvoyant reference under uncertainty: the planner told each Monte Carlo world's true BD positions.

Not a method a UAV can fly (it would need to know the draw); it shows the price of not knowing
(docs/environment.md "Missions under uncertainty"). For each world drawn by
``env.uncertainty.draw_worlds`` (the same key gives the same worlds as the open- and closed-loop
Monte Carlo) the planner (``plan_mission``, a work bound: the same plan under any load) plans the
true positions with the paper's mean channel, and the plan is flown in that world closed loop
(``env.closed_loop``): with position error alone nothing fails and this is the plan's own mission; a
random channel is not known in advance even here, so a read it fails is repaired as the closed loop
repairs it. It probes on its way only then (``env.uncertainty.probe_steps`` of the channel alone): with
true positions and the mean channel no read comes before its plan point.
"""

import dataclasses
import time
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.env import Layout, make_env
from mauav.env.closed_loop import closed_loop_plan
from mauav.env.uncertainty import (
    DrawResults,
    draw_worlds,
    monte_carlo_closed_loop_worlds,
    probe_steps,
    step_limit,
)
from mauav.physics.antennas import AntennaModel, get_antenna
from mauav.physics.link import readable_radii_m
from mauav.planners.base import PlannerOptions
from mauav.planners.planner import plan_mission


def nominal_config(config: Config) -> Config:
    """``config`` without its uncertainty options: the world a planner plans for."""
    return config.with_overrides(
        {"scenario.position_error_m": 0.0, "radio.los_state": "mean", "radio.shadowing_db": 0.0}
    )


def clairvoyant_draws(
    config: Config,
    layout: Layout,
    antenna: "str | AntennaModel",
    key: jax.Array,
    draws: int,
    options: PlannerOptions | None = None,
    steps: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> tuple[DrawResults, np.ndarray]:
    """The clairvoyant planner's mission in each of ``draws`` worlds around ``layout``, and its planning
    time per draw [s]. ``config`` carries the uncertainty options; ``progress(n)`` is called after each."""
    antenna = get_antenna(antenna)
    options = options or PlannerOptions()
    steps = step_limit(config, steps)
    worlds, channel = draw_worlds(config, layout, key, draws, steps)
    plain = nominal_config(config)
    xi_db = None if layout.xi_db is None else np.asarray(layout.xi_db, np.float64)
    radii, _ = readable_radii_m(plain, antenna, xi_db, config.scenario.num_bds)
    env, params = make_env(config, antenna, layout)
    probes = probe_steps(config.with_overrides({"scenario.position_error_m": 0.0}))
    rows, seconds = [], []
    for d in range(draws):
        truth = jax.tree.map(lambda leaf, d=d: leaf[d], worlds)
        true_layout = dataclasses.replace(
            layout, bd_xy_m=np.asarray(truth.bd_xy_m, np.float32)
        )  # the planner is told where the BDs really are
        started = time.perf_counter()
        plan = plan_mission(plain, true_layout, antenna, options)
        seconds.append(time.perf_counter() - started)
        flight = closed_loop_plan(plan.actions, plan.trajectory.served)
        world = params.replace(layout=jax.tree.map(jnp.asarray, true_layout))
        one = jax.tree.map(lambda leaf: leaf[None], truth)
        draw = None if channel is None else channel[d : d + 1]
        rows.append(monte_carlo_closed_loop_worlds(env, world, flight, radii, one, draw, steps, probes))
        if progress is not None:
            progress(d + 1)
    results = DrawResults(
        np.concatenate([r.mission_time_s for r in rows]),
        np.concatenate([r.read for r in rows]),
        np.concatenate([r.steps for r in rows]),
        np.concatenate([r.repairs for r in rows]),
    )
    return results, np.asarray(seconds)
