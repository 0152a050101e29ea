"""The model-based planner: a close-enough tour that minimises the mission time itself.

The mission time is T_fly + T_MA + T_BC (eq. (15)): flying dominates, so the
plan is first a shortest close-enough tour (a close-enough travelling
salesman path): BD k can be read from any point of the disc of radius r
around it, r the largest horizontal distance at which C4 and C5 hold
(docs/planner.md "Method"). Then

1. **Tour search** (``search.py``): an order of the BDs and, for each, the
   visit point in its disc, placed exactly for that order (``placement.py``), the
   order improved by windowed Or-opt / 2-opt and re-sequencing until the time
   limit. Consecutive visits may share a point: one hover point then serves
   several BDs.
2. **Hover points**: the visit points in order; at each, the physics (C4 and
   C5, ``readability.py``) says which unread BDs are read there, as in the
   environment; a visit whose BD is already read is dropped (the path only
   gets shorter).
3. **Choice by mission time** (``mission.py``): the shortest tours found are
   ranked by their mission time (turning and reading included); the best
   three are refined by moving hover points while the mission time falls,
   and the quickest is kept, its reads checked in the environment.
4. **MA angles**: at each hover point the initial pointing is the BD that
   gives the least turning time under the configured serving order.

With ``scenario.return_to_start`` the tour is closed (it ends back at the
start, and every length and mission time counts the flight home); a layout
whose BDs have their own xi gives each BD its own radius.

Configurations whose readable region is not a disc (a non-monotone LoS
model), and missions that would need more hover points than ``mdp.max_steps``,
use the cover planner (``cover.py``), which needs no radius and has the fewest
hover points. The output is a plan in
``mauav simulate``'s format; its metrics always come from the environment.
"""

import math
import time
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.env import DataCollectionEnv, Layout, make_env
from mauav.env.flight import fly_hover_points
from mauav.env.plan import plan_to_actions
from mauav.physics.antennas import DEFAULT_ANTENNA, AntennaModel, get_antenna
from mauav.physics.link import readable_radii_m
from mauav.planners.base import (
    MARGIN_M,
    PlannerOptions,
    PlannerUnavailable,
    PlanResult,
    flown_plan,
)
from mauav.planners.cover import cover_hover_points
from mauav.planners.mission import MissionModel
from mauav.planners.readability import readable_matrix
from mauav.planners.search import EXHAUSTIVE_MAX, TourSearch
from mauav.planners.tour import path_length

METHODS = ("cetsp", "cover")
"""The methods of :func:`plan_mission` (``PlannerOptions.method``)."""

_MARGIN_M = MARGIN_M


@partial(jax.jit, static_argnames=("env",))
def _fly_padded(env: DataCollectionEnv, params, hovers: jax.Array, used: jax.Array):
    _, state = env.reset_env(jax.random.PRNGKey(0), params)
    flight = fly_hover_points(env, params, state, hovers, used)
    return flight.final.read, flight.flown, flight.pointing_rad


def _flight(env: DataCollectionEnv, params, hover: np.ndarray):
    """([K] read at the end, [H] flown, [H, 2] the MA's start) of ``hover`` [H, 2] in the env's one flight
    (``env.flight``), padded to K points (a plan has at most K), so one compiled program serves every H."""
    h = len(hover)
    padded = np.zeros((max(env.num_bds, h), 2), np.float32)
    padded[:h] = hover
    used = np.arange(len(padded)) < h
    read, flown, pointing = _fly_padded(env, params, jnp.asarray(padded), jnp.asarray(used))
    return np.asarray(read), np.asarray(flown)[:h], np.asarray(pointing, np.float64)[:h]


def _initial_angles(env: DataCollectionEnv, params, hover: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each hover point, the starting pointing (at one of its BDs) with the least turning time."""
    if not env.antenna.steerable:
        return np.zeros(len(hover)), np.zeros(len(hover))
    _, flown, pointing = _flight(env, params, np.asarray(hover))
    pointing = np.where(flown[:, None], pointing, 0.0)  # a point that reads nothing: any start
    return pointing[:, 0], pointing[:, 1]


def _verified_hover_points(
    env: DataCollectionEnv, params, model: MissionModel, order: np.ndarray, visits: np.ndarray
) -> np.ndarray:
    """Hover points of a visit sequence, checked in the environment.

    A BD that the model counts as read on the way but that the environment
    does not read (a distance within float32 rounding of the radius) keeps
    its own visit: the sequence is rebuilt with it until every BD is read.
    """
    keep_own = np.zeros(model.k, bool)
    readable, _ = model.links(visits)
    own_visit = np.eye(model.k, dtype=bool)[order]  # [K, K]: visit i is BD order[i]'s own
    for _ in range(model.k + 1):
        # a BD that keeps its own visit counts as readable only there
        kept, _ = model.walk(order, visits, readable & ~keep_own[None] | own_visit & keep_own[None])
        hover = visits[kept]
        read, _, _ = _flight(env, params, hover)  # reads depend on where, not on the path: skips change none
        if read.all():
            return hover
        missed = ~read
        if keep_own[missed].all():
            return hover
        keep_own |= missed
    return hover


def plan_mission(
    config: Config,
    layout: Layout,
    antenna: str | AntennaModel = DEFAULT_ANTENNA,
    options: PlannerOptions | None = None,
) -> PlanResult:
    """Plan hover points, tour and MA angles for ``layout`` (see the module docstring)."""
    options = options or PlannerOptions()
    if options.method not in METHODS:
        raise ValueError(f"method = {options.method!r} is invalid: allowed is one of {', '.join(METHODS)}")
    started = time.perf_counter()
    sc = config.scenario
    bd_xy = np.asarray(layout.bd_xy_m, dtype=np.float64)
    start = np.array([sc.start_x_m, sc.start_y_m], dtype=np.float64)
    antenna = get_antenna(antenna)
    xi_db = None if layout.xi_db is None else np.asarray(layout.xi_db, np.float64)
    radii, contiguous = readable_radii_m(config, antenna, xi_db, sc.num_bds)
    radius = float(radii.min())
    by_work = options.bounded_by_work
    env, params = make_env(config, antenna, layout)

    def cover() -> np.ndarray:
        cover_s = 1.0 if by_work else min(float(options.time_limit_s), 1.0)
        return cover_hover_points(
            config,
            layout,
            antenna,
            radius,
            cover_s,
            options.solver,
            options.seed,
            options.cover_passes,
            by_work=by_work,
        )

    margin = max(float(options.margin_m), _MARGIN_M)
    if not margin < radius:
        raise ValueError(
            f"margin_m = {options.margin_m} is invalid: allowed is less than the smallest radius {radius:.3f} m"
        )
    method = options.method if contiguous else "cover"
    if method == "cover":
        hover = cover()
    else:
        search = TourSearch(
            bd_xy,
            start,
            radii - margin,
            float(sc.side_m),
            options.window,
            seed=options.seed,
            tour_solver=options.solver,
            closed=bool(sc.return_to_start),
        )
        model = MissionModel(config, bd_xy, np.asarray(layout.data_bits), start, antenna, xi_db)
        search.warm_up()
        model.mission_time(np.arange(sc.num_bds), bd_xy)
        search_start = time.perf_counter()  # the time limit is search time; compiling came before
        tours = search.run(
            options.search_stop(sc.num_bds),
            keep=options.keep if sc.num_bds > EXHAUSTIVE_MAX else 10**6,
            exact_nodes=options.exact_nodes,
        )
        # the shortest tours, refined for the mission time (in the time left, if timed), best first
        ranked = sorted(tours, key=lambda t: model.mission_time(t.order, t.visits_xy_m))
        refine_until = math.inf if by_work else search_start + float(options.time_limit_s)
        candidates = []
        for n, tour in enumerate(ranked[:3]):
            share = (refine_until - time.perf_counter()) / max(3 - n, 1)
            visits = model.refine(
                tour.order,
                tour.visits_xy_m,
                radii - margin,
                time.perf_counter() + share,
                options.refine_passes,
            )
            candidates.append((model.mission_time(tour.order, visits), tour.order, visits))
        _, order, visits = min(candidates, key=lambda c: c[0])
        hover = _verified_hover_points(env, params, model, order, visits)
        if len(hover) > config.mdp.max_steps:
            # more hover points than the episode allows: the cover plan has the fewest
            method = "cover"
            hover = cover()
    if len(hover) > config.mdp.max_steps:
        raise PlannerUnavailable(
            f"cannot plan within mdp.max_steps = {config.mdp.max_steps}: the fewest hover points found is "
            f"{len(hover)} (raise mdp.max_steps)"
        )
    theta, phi = _initial_angles(env, params, hover)
    length = path_length(start, hover, np.arange(len(hover)), bool(sc.return_to_start))
    plan = PlanResult(hover, theta, phi, length, time.perf_counter() - started, method)
    return flown_plan(config, layout, antenna, plan)


def refine_plan(
    config: Config,
    layout: Layout,
    antenna: str | AntennaModel,
    plan: PlanResult,
    time_limit_s: float = math.inf,
    margin_m: float = _MARGIN_M,
    max_passes: int | None = None,
) -> PlanResult:
    """``plan``'s hover points moved while the mission time falls, its order of reading kept.

    The plan is flown in the env (once: a flown plan is not flown again);
    each BD's visit point is the hover point that read it, in the order they
    were read. :meth:`MissionModel.refine` (step 3 of the module docstring)
    moves the visits for ``time_limit_s`` [s] of search (compiling comes
    before it), or ``max_passes`` passes over the hover points (a bound by
    work, not the clock); the result is checked in the env and kept only
    when it reads every BD in less time. No order search: a post-step for
    plans from elsewhere (the generalist policy's, ``generalist/planning.py``).
    """
    started = time.perf_counter()
    antenna = get_antenna(antenna)
    if plan.summary is None:
        plan = flown_plan(config, layout, antenna, plan)
    env, params = make_env(config, antenna, layout)
    sc = config.scenario
    traj, before = plan.trajectory, plan.summary
    if not before.all_read:
        return plan
    served = np.asarray(traj.served)[: len(plan.hover_xy_m)]  # [H, K]: the BDs read at each hover point
    first = np.argmax(served, axis=0)
    order = np.argsort(first, kind="stable")
    visits = np.asarray(plan.hover_xy_m, np.float64)[first[order]]
    xi_db = None if layout.xi_db is None else np.asarray(layout.xi_db, np.float64)
    radii, _ = readable_radii_m(config, antenna, xi_db, sc.num_bds)
    start = np.array([sc.start_x_m, sc.start_y_m], dtype=np.float64)
    model = MissionModel(
        config, np.asarray(layout.bd_xy_m, np.float64), np.asarray(layout.data_bits), start, antenna, xi_db
    )
    margin = max(float(margin_m), _MARGIN_M)
    model.mission_time(order, visits)  # compiles the turning times before the clock starts
    visits = model.refine(order, visits, radii - margin, time.perf_counter() + time_limit_s, max_passes)
    hover = _verified_hover_points(env, params, model, order, visits)
    if len(hover) > config.mdp.max_steps:
        return plan
    theta, phi = _initial_angles(env, params, hover)
    length = path_length(start, hover, np.arange(len(hover)), bool(sc.return_to_start))
    seconds = plan.planning_time_s + time.perf_counter() - started
    refined = flown_plan(config, layout, antenna, PlanResult(hover, theta, phi, length, seconds, plan.method))
    if not (refined.summary.all_read and refined.summary.mission_time_s < before.mission_time_s):
        return plan
    return refined


def nearest_neighbour_plan(
    config: Config, layout: Layout, antenna: str | AntennaModel = DEFAULT_ANTENNA
) -> PlanResult:
    """Baseline: fly straight over the nearest unread BD, read what is readable there, repeat."""
    t0 = time.perf_counter()
    sc = config.scenario
    bd_xy = np.asarray(layout.bd_xy_m, dtype=np.float64)
    pos = np.array([sc.start_x_m, sc.start_y_m], dtype=np.float64)
    start = pos.copy()
    read = np.zeros(len(bd_xy), bool)
    hover = []
    while not read.all():
        left = np.flatnonzero(~read)
        k = left[np.argmin(np.linalg.norm(bd_xy[left] - pos, axis=1))]
        pos = bd_xy[k]
        hover.append(pos)
        read |= readable_matrix(pos[None], bd_xy, config, antenna, layout.xi_db)[0]
        read[k] = True
    hover = np.asarray(hover)
    env, params = make_env(config, antenna, layout)
    theta, phi = _initial_angles(env, params, hover)
    length = path_length(start, hover, np.arange(len(hover)), bool(sc.return_to_start))
    plan = PlanResult(hover, theta, phi, length, time.perf_counter() - t0, "nearest")
    return flown_plan(config, layout, antenna, plan)


def plan_actions(config: Config, layout: Layout, antenna: str | AntennaModel, plan: PlanResult) -> np.ndarray:
    """The plan as physical actions [H, 6] for ``rollout_actions`` / ``PlanPolicy`` (a flown plan's own)."""
    if plan.actions is not None:
        return plan.actions
    env, params = make_env(config, antenna, layout)
    return plan_to_actions(env, params, plan.steps())
