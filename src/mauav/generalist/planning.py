"""Planning with the generalist policy: shipped weights, one layout or a batch, and the placement post-step.

``plan_with_policy`` plans one layout (any K, any L) with the weights shipped
in the package (or a file): greedy, or best of N (the greedy rollout and
``samples - 1`` sampled ones under each of the 8 symmetries of the square,
every candidate flown in the env and the quickest kept). With ``place`` the
chosen BDs' order is kept and its hover points are moved to the shortest
path through those BDs' discs (the convex placement of
``planners/placement.py``, a cheap exact post-step, no order search); the result
is the quicker of the two in the env. With ``nudge`` each hover point in turn
is moved to the best of 8 nearby points (or dropped) while the whole mission
flown in the vmapped env falls (``_nudged_rollouts``; no order search, bounded
by work, reported as its own row). With ``refine_s`` > 0 the plan's
hover points are then moved, in the same order of reading, while the
mission time falls (the planner's refinement, ``planners.refine_plan``,
for ``refine_s`` seconds per layout): a model-based post-step that costs
far more than the policy (about 0.5 s at K = 20), reported as its own row.
The order search of the planner never runs.

``weights`` may name several files of one antenna (an ensemble; the MA ships
two networks, ``weights.SHIPPED``): every network proposes its own candidates under
every symmetry (a different key each), and per layout the quickest candidate
of all is kept, greedy and best of N alike; the post-steps then start from it.
"""

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.env import DataCollectionEnv, EnvParams, Layout, make_env
from mauav.env.flight import fly_hover_points
from mauav.exported import cached_jit
from mauav.generalist.decoding import decode_batch
from mauav.generalist.instances import Instance, Rollout, host_instance, start_state
from mauav.generalist.model import Generalist
from mauav.generalist.weights import Weights, WeightsArg, get_weights, weights_files
from mauav.physics.antennas import get_antenna
from mauav.physics.link import readable_radii_m
from mauav.planners.base import prepare_flights
from mauav.planners.placement import place_visits
from mauav.planners.planner import PlanResult, refine_plan
from mauav.planners.tour import path_length

DEFAULT_SAMPLES = 16
"""Candidates per symmetry in best of N (8 x 16 = 128 rollouts per layout)."""
PLACE_ITERATIONS = 600
"""Iterations of the convex placement in the post-step."""
PAD = 10
"""Layouts are padded to a multiple of this many BDs (a few compiled shapes)."""
CHUNK = 100
"""A batch of more layouts goes to the device this many at a time (the last chunk padded): every large
batch then shares one compiled shape, and a chunk's arrays stay small (measured in docs/generalist.md
"Speed": 1,000 layouts in one piece took longer per layout than 200)."""


@dataclasses.dataclass(frozen=True)
class Planned:
    """Policy plans of a batch of layouts (one row each), before and after the placement post-step."""

    greedy: list[PlanResult]
    best: list[PlanResult]
    placed: list[PlanResult] | None
    policy_s: float  # wall time of the policy's rollouts (greedy and best of N) for the whole batch [s]
    place_s: float | None  # wall time of the post-step for the whole batch [s]
    refined: list[PlanResult] | None = None  # after the refinement post-step (``refine_s`` > 0)
    refine_s: float | None = None  # its wall time for the whole batch [s]
    nudged: list[PlanResult] | None = None  # after the nudge post-step (``nudge``)
    nudge_s: float | None = None  # its wall time for the whole batch [s]


def padded_size(k: int) -> int:
    return -(-k // PAD) * PAD


def _model(weights: Weights, config: Config, k_pad: int) -> tuple[Generalist, EnvParams]:
    padded = config.with_overrides({"scenario.num_bds": k_pad})
    env, params = make_env(padded, weights.antenna)
    return Generalist(weights.net, env, weights.radius_share), params


def _radii(config: Config, antenna: str, layout: Layout) -> np.ndarray:
    xi = None if layout.xi_db is None else np.asarray(layout.xi_db, np.float64)
    radii, contiguous = readable_radii_m(config, antenna, xi, layout.num_bds)
    if not contiguous:
        raise ValueError(
            f"the policy needs a readable disc around each BD; the {get_antenna(antenna).label} has none here"
        )
    return radii


def _plan_result(rollout: Rollout, b: int, start: np.ndarray, config: Config, seconds: float) -> PlanResult:
    chosen = np.asarray(rollout.choice[b]) >= 0
    hover = np.asarray(rollout.hover_xy_m[b], np.float64)[chosen]
    pointing = np.asarray(rollout.pointing_rad[b], np.float64)[chosen]
    length = path_length(start, hover, np.arange(len(hover)), bool(config.scenario.return_to_start))
    return PlanResult(hover, pointing[:, 0], pointing[:, 1], length, seconds, "policy")


def _timed(fn, warm_up: bool):
    """(``fn()``, its wall time [s]); with ``warm_up`` ``fn`` runs once before, so compiling is not timed."""
    if warm_up:
        fn()
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _by_chunks(call, batch: Instance, *rollouts: Rollout):
    """``call(chunk, index, *rollout_chunks)`` over the batch in chunks of ``CHUNK`` layouts (the last
    padded with copies of the batch's last layout), the outputs joined on the host; a batch of at most
    ``CHUNK`` layouts is one call as it is."""
    n = batch.real.shape[0]
    if n <= CHUNK:
        return jax.block_until_ready(call(batch, 0, *rollouts))

    def take(tree, index):
        return jax.tree.map(lambda x: np.asarray(x)[index], tree)

    outs = []
    for c, lo in enumerate(range(0, n, CHUNK)):
        index = np.minimum(np.arange(lo, lo + CHUNK), n - 1)
        out = call(take(batch, index), c, *(take(r, index) for r in rollouts))
        outs.append(take(out, slice(0, min(CHUNK, n - lo))))
    return jax.tree.map(lambda *x: np.concatenate(x), *outs)


def _quicker(after: Rollout, before: Rollout) -> Rollout:
    """Per layout, ``after`` where it reads every BD in less time than ``before``, else ``before``."""
    after, before = jax.tree.map(np.asarray, (after, before))  # on the host: no small programs to load
    better = after.all_read & (after.mission_time_s < before.mission_time_s)
    return jax.tree.map(
        lambda a, b: np.where(np.reshape(better, (-1,) + (1,) * (a.ndim - 1)), a, b), after, before
    )


def plan_layouts(
    config: Config,
    layouts: list[Layout],
    antenna: str,
    samples: int = DEFAULT_SAMPLES,
    place: bool = False,
    weights: WeightsArg = None,
    seed: int = 0,
    warm_up: bool = False,
    refine_s: float = 0.0,
    refine_passes: int | None = None,
    starts: bool = False,
    nudge: bool = False,
) -> Planned:
    """Plan every layout of ``layouts`` (all of one K) in one batch; see the module docstring.

    ``samples`` = 0 plans greedily only (best is greedy; with several networks, the quicker of their greedy
    rollouts per layout). With ``warm_up`` each part runs once
    before it is timed, so the times exclude compiling (a benchmark's setting). ``refine_s`` [s]
    > 0 refines each layout's final plan (nudged, else placed, else best) for that long, or for
    ``refine_passes`` passes over its hover points if they end sooner (a bound by work: the same plans
    under any load).
    ``starts`` adds, under each symmetry, a greedy rollout from each BD as the first served (POMO's
    multi-start inference) to best of N's candidates. ``nudge`` then moves the final plan's hover points
    one at a time while the mission flown in the env falls (``_nudged_rollouts``, on the device, batched),
    before any refinement.
    """
    if not refine_s >= 0:
        raise ValueError(f"refine_s = {refine_s} is invalid: allowed is a number of seconds >= 0")
    members = [get_weights(antenna, f) for f in weights_files(antenna, weights)]
    k = layouts[0].num_bds
    if any(layout.num_bds != k for layout in layouts):
        raise ValueError("plan_layouts: every layout of one batch must have the same K")
    k_pad = padded_size(k)
    built = [_model(w, config, k_pad) for w in members]
    models = [m for m, _ in built]
    model, params = built[0]  # the post-steps use the first network's model: its env and radius share
    key = jax.random.PRNGKey(seed)
    # the programs compile (in the background) while the readable radii are computed: their inputs'
    # shapes do not depend on the radii
    one = host_instance(layouts[0], np.ones(k, np.float32), config, k_pad)
    shapes = jax.tree.map(
        lambda x: jax.ShapeDtypeStruct((len(layouts), *np.shape(x)), np.asarray(x).dtype), one
    )
    _compile_ahead(models[0], members[0].variables, shapes, key, params, samples, starts, place)
    # and the flight of the final plans (``planner.PolicyPlanner`` flies them): a policy plan has at most
    # one hover point per BD, so K steps is its likely longest
    prepare_flights(config, layouts, antenna, k)
    insts = [host_instance(layout, _radii(config, antenna, layout), config, k_pad) for layout in layouts]
    batch = jax.tree.map(lambda *x: np.stack([np.asarray(v) for v in x]), *insts)

    def policy():
        greedy = best = None
        for i, (m, w) in enumerate(zip(models, members, strict=True)):
            member_key = jax.random.fold_in(key, i) if i else key

            def decoded(chunk, c, m=m, w=w, member_key=member_key):
                chunk_key = jax.random.fold_in(member_key, c) if c else member_key
                g, b = decode_batch(m, w.variables, chunk, chunk_key, params, samples, starts)
                if model.env.antenna.steerable:
                    g = _repointed(model, chunk, g, params)
                    b = g if samples == 0 else _repointed(model, chunk, b, params)  # greedy only: the same
                return g, b

            g, b = _by_chunks(decoded, batch)
            greedy = g if greedy is None else _quicker(g, greedy)
            best = b if best is None else _quicker(b, best)
        return jax.block_until_ready((greedy, best))

    def post(best):
        return _by_chunks(lambda chunk, c, ro: _placed_rollouts(model, chunk, ro, params), batch, best)

    (greedy, best), policy_s = _timed(policy, warm_up)
    start = np.array([config.scenario.start_x_m, config.scenario.start_y_m])
    share = policy_s / len(layouts)
    greedy_plans = [_plan_result(greedy, b, start, config, share) for b in range(len(layouts))]
    best_plans = [_plan_result(best, b, start, config, share) for b in range(len(layouts))]
    final = best  # the plan each post-step starts from: the latest kept
    placed, place_s = None, None
    if place:
        after, place_s = _timed(lambda: post(best), warm_up)
        final = _quicker(after, best)
        placed = [
            _plan_result(final, b, start, config, share + place_s / len(layouts)) for b in range(len(layouts))
        ]
    nudged, nudge_s = None, None
    if nudge:
        after, nudge_s = _timed(
            lambda: _by_chunks(lambda chunk, c, ro: _nudged_rollouts(model, chunk, ro, params), batch, final),
            warm_up,
        )
        kept = _quicker(after, final)
        before_s = share + (place_s or 0.0) / len(layouts)
        nudged = [
            _plan_result(kept, b, start, config, before_s + nudge_s / len(layouts))
            for b in range(len(layouts))
        ]
    refined, refined_s = None, None
    if refine_s > 0:
        last = nudged or placed or best_plans
        if warm_up:
            refine_plan(config, layouts[0], antenna, last[0], refine_s, max_passes=refine_passes)
        t0 = time.perf_counter()
        refined = [
            refine_plan(config, lay, antenna, p, refine_s, max_passes=refine_passes)
            for lay, p in zip(layouts, last, strict=True)
        ]
        refined_s = time.perf_counter() - t0
    return Planned(greedy_plans, best_plans, placed, policy_s, place_s, refined, refined_s, nudged, nudge_s)


def _compile_ahead(
    model: Generalist,
    variables,
    batch: Instance,
    key,
    params: EnvParams,
    samples: int,
    starts: bool,
    place: bool,
) -> None:
    """Compile the programs of a batch (``batch``: its shapes, ``jax.ShapeDtypeStruct`` leaves) side by side
    (``CachedJit.prepare``, background threads): the decoding
    and, beside it, the re-pointing and the placement, whose inputs are the decoding's outputs (their
    shapes come from its traced program). Every network of an ensemble runs the same decoding program."""
    n = batch.real.shape[0]
    chunk = (
        batch
        if n <= CHUNK
        else jax.tree.map(lambda x: jax.ShapeDtypeStruct((CHUNK, *x.shape[1:]), x.dtype), batch)
    )
    greedy, best = decode_batch.out_shapes(model, variables, chunk, key, params, samples, starts)
    decode_batch.prepare(model, variables, chunk, key, params, samples, starts)
    if model.env.antenna.steerable:
        _repointed.prepare(model, chunk, greedy, params)
    if place:
        _placed_rollouts.prepare(model, chunk, best, params)


def plan_with_policy(
    config: Config,
    layout: Layout,
    antenna: str,
    samples: int = DEFAULT_SAMPLES,
    place: bool = False,
    weights: WeightsArg = None,
    seed: int = 0,
    refine_s: float = 0.0,
    nudge: bool = False,
) -> PlanResult:
    """The policy's plan of one layout (best of N, or greedy with ``samples`` = 0; ``place``: the placement
    post-step; ``nudge``: then the nudge post-step; ``refine_s`` > 0: then the refinement post-step for
    that many seconds)."""
    planned = plan_layouts(
        config, [layout], antenna, samples, place, weights, seed, refine_s=refine_s, nudge=nudge
    )
    plan = (planned.refined or planned.nudged or planned.placed or planned.best)[0]
    if len(plan.hover_xy_m) > config.mdp.max_steps:
        raise ValueError(
            f"the policy's plan has {len(plan.hover_xy_m)} hover points, more than mdp.max_steps = "
            f"{config.mdp.max_steps} (raise mdp.max_steps)"
        )
    return plan


# ---------------------------------------------------------------- the MA's pointing
@cached_jit(static_argnames=("model",))
def _repointed(model: Generalist, insts: Instance, rollout: Rollout, params: EnvParams) -> Rollout:
    """``rollout``'s hover points flown again with the MA starting, at each, pointed at the BD read there
    that gives the least turning time (the planner's rule, ``env.flight``), not at the chosen BD (each of
    the policy's hover points reads its chosen BD, so none is skipped)."""

    def one(inst: Instance, ro: Rollout) -> Rollout:
        used = ro.choice >= 0
        hovers = jnp.where(used[:, None], ro.hover_xy_m, 0.0)
        flight = fly_hover_points(model.env, params, start_state(inst), hovers, used)
        return ro._replace(
            mission_time_s=flight.final.mission_time_s,
            all_read=jnp.all(flight.final.read),
            pointing_rad=jnp.where(used[:, None], flight.pointing_rad, jnp.nan),
        )

    return jax.vmap(one)(insts, rollout)


# ---------------------------------------------------------------- the placement post-step
@cached_jit(static_argnames=("model",))
def _placed_rollouts(model: Generalist, insts: Instance, best: Rollout, params: EnvParams) -> Rollout:
    """Every BD of ``best`` in its order of reading, the visit points placed on the shortest path through
    their discs, flown in the env (``env.flight``: a visit whose BD is already read is skipped, so
    consecutive visits the placement puts together are one hover point; the MA starts at each with the
    least turning)."""
    share = model.radius_share

    def one(inst: Instance, order: jax.Array) -> Rollout:
        used = inst.real[order]  # padding ranks last
        centres = inst.bd_xy_m[order]
        radius = jnp.where(used, share * inst.radius_m[order], 0.0)
        q, _ = place_visits(
            centres[None],
            inst.start_xy_m,
            radius[None],
            inst.side_m,
            jnp.sum(used)[None],
            iters=PLACE_ITERATIONS,
        )
        q = q[0]
        flight = fly_hover_points(model.env, params, start_state(inst), q, used, own=order)
        went = flight.flown
        return Rollout(
            flight.final.mission_time_s,
            jnp.all(flight.final.read),
            jnp.zeros(()),
            jnp.where(went, order, -1),
            jnp.where(went[:, None], q, jnp.nan),
            jnp.where(went[:, None], flight.pointing_rad, jnp.nan),
            order,
        )

    return jax.vmap(one)(insts, best.read_order)


# ---------------------------------------------------------------- the nudge post-step
NUDGE_SCALES = (0.25, 0.1, 0.05, 0.025)
"""Step sizes of the nudge post-step's rounds, in readable radii (one round over every hover point each)."""
NUDGE_DIRECTIONS = 8
"""Candidate moves of one hover point per round (unit directions, evenly spaced)."""


@cached_jit(static_argnames=("model",))
def _nudged_rollouts(model: Generalist, insts: Instance, plan: Rollout, params: EnvParams) -> Rollout:
    """``plan``'s hover points, in its order, each moved in turn to the best of ``NUDGE_DIRECTIONS`` nearby
    points, or dropped, when that shortens the whole mission flown in the env (every BD still read);
    rounds of ``NUDGE_SCALES`` readable radii. A coordinate search over hover points, no order search: every
    candidate is the whole plan flown again (``env.flight``), so the result is exact."""
    env: DataCollectionEnv = model.env
    angles = 2.0 * jnp.pi * jnp.arange(NUDGE_DIRECTIONS) / NUDGE_DIRECTIONS
    directions = jnp.stack([jnp.cos(angles), jnp.sin(angles)], axis=1)  # [M, 2]

    def mission(inst, hovers, used):
        final = fly_hover_points(env, params, start_state(inst), hovers, used).final
        return jnp.where(jnp.all(final.read), final.mission_time_s, jnp.inf)

    def one(inst: Instance, ro: Rollout) -> Rollout:
        used = ro.choice >= 0
        hovers = jnp.where(used[:, None], ro.hover_xy_m, 0.0)
        radius = jnp.sum(jnp.where(inst.real, inst.radius_m, 0.0)) / jnp.maximum(jnp.sum(inst.real), 1)
        best = mission(inst, hovers, used)

        def round_at(carry, scale):  # one round over every hover point, steps of ``scale`` radii
            def at(carry, i):
                hovers, used, best = carry
                moved = jnp.clip(hovers[i] + scale * radius * directions, 0.0, inst.side_m)  # [M, 2]
                plans = jnp.repeat(hovers[None], NUDGE_DIRECTIONS + 1, axis=0).at[:-1, i].set(moved)
                uses = jnp.repeat(used[None], NUDGE_DIRECTIONS + 1, axis=0).at[-1, i].set(False)  # or drop it
                score = jax.vmap(lambda h, u: mission(inst, h, u))(plans, uses)
                m = jnp.argmin(score)
                better = used[i] & (score[m] < best - 1e-4)
                return (
                    jnp.where(better, plans[m], hovers),
                    jnp.where(better, uses[m], used),
                    jnp.where(better, score[m], best),
                ), None

            return jax.lax.scan(at, carry, jnp.arange(used.shape[0]))[0], None

        # the rounds as a scan, not a Python loop: one copy of the round to compile, not one per step size
        (hovers, used, best), _ = jax.lax.scan(
            round_at, (hovers, used, best), jnp.asarray(NUDGE_SCALES, jnp.float32)
        )
        final, went, pointing = fly_hover_points(env, params, start_state(inst), hovers, used)
        return ro._replace(
            mission_time_s=final.mission_time_s,
            all_read=jnp.all(final.read),
            choice=jnp.where(went, ro.choice, -1),
            hover_xy_m=jnp.where(went[:, None], hovers, jnp.nan),
            pointing_rad=jnp.where(went[:, None], pointing, jnp.nan),
        )

    return jax.vmap(one)(insts, plan)
