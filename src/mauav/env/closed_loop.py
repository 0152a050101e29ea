"""A plan flown closed loop: after each hover point the UAV sees which BDs it read, and repairs a failed read.

Open loop, a plan's hover points are flown as planned whatever happens (``env.uncertainty``). In a
world with position error or a random channel (docs/physics.md reading 17) a read the plan expected at
a hover point may fail; the UAV observes that (the BD stays unread) and nothing else of the truth.
:func:`fly_closed_loop` is the rule *plan + repair* (docs/environment.md "Missions under
uncertainty"), one decision per step:

1. the plan's hover points are flown in order; a point whose expected BDs
   are all read already is skipped; a BD the plan expected at a point and that stays unread there is
   *failed*; once the plan is flown, every BD still unread is failed;
2. each failed BD has a *repair disc*: for its n-th attempt (n = 1, 2, ...), the BD's readable disc
   moved away from the hover point P where its read failed, along the line from P through its nominal
   position, until its nearest point to P is n x :func:`approach_step_m` from P (the BD was found to
   be further than its radius from P: along that line the error is past the plan's margin, across it
   the error barely matters at a radius much larger than the error); the attempts after that line
   reaches the nominal position visit a hexagonal spiral of points around it, ``SPIRAL_SPACING``
   readable radii apart (an error larger than the radius), over and over;
3. a repair is flown where it lengthens the rest of the flight least (cheapest insertion): before the
   plan's next hover point, or between two later ones, each at the point of its repair disc that
   lengthens that leg least (:func:`detour_point`); it is flown now when now is cheapest, else the plan
   goes on and the choice is made again at the next decision;
4. on the way to a plan point the UAV *probes*: with ``probes`` > 0 it hovers on the straight leg
   wherever a BD the point expects could be read if its true position were closer than its nominal
   one, at each whole repair step from ``probes`` steps outside its readable disc inwards
   (:func:`probe_point`). A probe lies on the leg, so it costs no flight, and the env charges a hover that
   reads nothing nothing; a BD read there leaves the plan point with nothing to expect, and the UAV turns
   to the next one from where it is: the corner a closer BD lets the clairvoyant cut, found by reads;
5. at every hover point the MA starts where serving what the UAV expects to read there (the unread BDs
   readable at their nominal positions in the mean channel, and a repaired BD; at a probe, the BDs of
   the plan point it leads to) turns least; at a plan point that expects what the plan did, that is the
   plan's own pointing.

The mission ends when every BD is read (or the battery, C6) or after ``steps`` decisions. The rest of
the plan is kept, not searched again: a failed read tells the UAV only about that BD (its region
moves away from where its read failed, attempt by attempt). With no uncertainty no read fails and the
flight is the plan's own, to the last bit.

Everything is one ``lax.scan`` over decisions, jit- and vmap-able (one world per draw).
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mauav.env.core import DataCollectionEnv, EnvParams, EnvState, move_to
from mauav.physics.start_pointing import least_turning_start

APPROACH_SIGMAS = 0.5
"""A repair attempt moves this many position-error sigmas toward the nominal position ..."""
APPROACH_RADIUS_SHARE = 0.02
"""... plus this share of the readable radius (the whole step with a random channel and no position
error). Chosen on 4 layouts of the validation seed range, 300 draws (docs/environment.md "Missions under
uncertainty"): of 0.25, 0.5, 1, 2, 3 sigmas and 0, 2, 5, 15% of the radius, smaller steps were quicker
(the env charges a step no fixed cost, so many short moves toward the BD cost about one long one);
0.5 sigma is within 0.2 s of the best, 0.25 sigma, in half its steps."""
SPIRAL_RINGS = 3
"""Rings of the hexagonal spiral around the nominal position (1 + 3 x 4 x 1.5 = 37 points with its centre)."""
SPIRAL_SPACING = 1.6
"""Spacing of the spiral's points in readable radii (discs of one radius cover a hexagonal lattice of
spacing sqrt(3) = 1.73 radii: 1.6 leaves an overlap for the drawn channel)."""


class ClosedLoopPlan(NamedTuple):
    """A plan as the closed loop flies it: H hover points, the MA's start at each, the BDs expected there."""

    targets_xy_m: jax.Array  # [H, 2] hover points [m]
    pointing_rad: jax.Array  # [H, 2] the MA's initial (theta, phi) at each [rad]
    expect: jax.Array  # [H, K] bool: the BDs the plan reads at each hover point (nominal world)


class ClosedLoopFlight(NamedTuple):
    """The end of one closed-loop mission, and each decision's action and outcome."""

    final: EnvState
    steps: jax.Array  # decisions flown
    repairs: jax.Array  # of which repair hover points
    actions: jax.Array  # [steps, 6] the physical action of each decision (a_f, a_r, theta, phi, x, y)
    flown: jax.Array  # [steps] bool: the decision was flown (the mission was not over)
    missed: jax.Array  # [steps, K] bool: a read expected there (by the plan or a repair) that failed


DECISION_BLOCK = 16
"""Decisions are flown in blocks of this many, and none after the block in which the mission ends."""
PLAN_PAD = 4
"""A closed-loop plan's points are padded to a multiple of this many (``closed_loop_plan``)."""


def closed_loop_plan(actions: np.ndarray, served: np.ndarray) -> ClosedLoopPlan:
    """A plan's physical actions [H, 6] (exact targets) and the BDs its nominal flight read at each [H, K]."""
    acts = np.asarray(actions, np.float32).reshape(-1, 6)
    served = np.asarray(served, bool)
    if served.shape[0] != acts.shape[0]:
        raise ValueError(f"{acts.shape[0]} actions but {served.shape[0]} rows of served BDs")
    # padded to a multiple of PLAN_PAD points: plans of a few shapes, a few compiled flights (a decision's
    # work grows with the points, so not to K); a padded point expects nothing, so it is never flown
    pad = -acts.shape[0] % PLAN_PAD
    acts = np.pad(acts, ((0, pad), (0, 0)))
    served = np.pad(served, ((0, pad), (0, 0)))
    return ClosedLoopPlan(jnp.asarray(acts[:, 4:6]), jnp.asarray(acts[:, 2:4]), jnp.asarray(served))


def approach_step_m(sigma_m: float, radius_m: np.ndarray) -> np.ndarray:
    """How far [m] each repair attempt moves toward the BD's nominal position: sigma / 2 + 2% of its
    readable radius ``radius_m`` [K] (sigma: ``scenario.position_error_m``, known to the UAV; the
    error's draw is not)."""
    return APPROACH_SIGMAS * float(sigma_m) + APPROACH_RADIUS_SHARE * np.asarray(radius_m, np.float64)


def spiral_offsets(rings: int = SPIRAL_RINGS) -> np.ndarray:
    """Points of a unit hexagonal lattice within ``rings`` rings of the origin, nearest first (origin first)."""
    pts = []
    for i in range(-2 * rings, 2 * rings + 1):
        for j in range(-2 * rings, 2 * rings + 1):
            xy = (i + 0.5 * j, j * np.sqrt(3.0) / 2.0)
            if np.hypot(*xy) <= rings + 1e-9:
                pts.append(xy)
    pts = np.asarray(pts, np.float64)
    order = np.lexsort((np.arctan2(pts[:, 1], pts[:, 0]), np.round(np.hypot(pts[:, 0], pts[:, 1]), 9)))
    return pts[order].astype(np.float32)


PROBE_STEPS = 10
"""How many repair steps (:func:`approach_step_m`) outside a BD's readable disc its probes start (and at
most how many inside). Chosen on 3 layouts of the validation seed range, 300 draws (docs/study.md
"Probes on the way"): with the mean channel 5 and 10 gave the same missions (a Gaussian error of sigma
per axis is within 2.5 sigma, 5 steps of sigma / 2, with probability 0.99); with 4 dB shadowing and a
drawn LoS state, 10 was 2 s quicker than 5 (a drawn channel reads from much further than the mean)."""
PROBE_RESERVE = 3
"""A probe is flown only while more decisions are left than this many for each BD still unread (its plan
point and repairs) and a whole repair spiral besides (``spiral_offsets``): probes never take the steps a
repair needs, and with the paper's 50 steps a 20-BD mission makes none."""


def probe_point(
    here: jax.Array,
    target: jax.Array,
    centres: jax.Array,
    radius: jax.Array,
    step: jax.Array,
    mask,
    levels: int,
) -> tuple[jax.Array, jax.Array]:
    """The next probe on the leg ``here`` -> ``target`` [2] toward the BDs of ``mask`` [K] (nominal
    ``centres`` [K, 2], readable ``radius`` [K] and repair ``step`` [K] [m]), and whether there is one.

    A BD's *gap* at a point is how far outside its nominal readable disc the point lies, in its steps;
    probes sit where the least gap of ``mask`` along the leg first falls to a whole number of steps, from
    ``levels`` down to the last above the gap at ``target`` (a plan point is on the disc, gap 0, or
    inside it by the plan's margin) and at most ``levels`` inside, each below the gap at ``here``, each
    found exactly (where the leg meets that circle). None when the leg gets no closer before ``target``."""

    def gaps(points):  # [..., 2] -> least gap [steps] of mask at each point
        d = jnp.hypot(*jnp.moveaxis(points[..., None, :] - centres, -1, 0))
        return jnp.min(jnp.where(mask, (d - radius) / step, jnp.inf), -1)

    level = jnp.minimum(jnp.ceil(gaps(here) - 0.01) - 1.0, float(levels))  # the next whole gap below here's
    # where the leg first meets each BD's circle of that gap: the smaller root t of |d + t v| = R
    leg = target - here
    d = here - centres  # [K, 2]
    reach = radius + level * step  # [K] [m]
    a = jnp.maximum(jnp.sum(leg * leg), 1e-12)
    b = jnp.sum(d * leg, -1)
    c = jnp.sum(d * d, -1) - reach**2
    disc = b * b - a * c
    t = (-b - jnp.sqrt(jnp.maximum(disc, 0.0))) / a
    meets = mask & (disc >= 0.0) & (reach > 0.0) & (t > 0.0) & (t < 1.0 - 1e-3)
    at = jnp.min(jnp.where(meets, t, jnp.inf))
    floor = jnp.maximum(gaps(target) + 0.5, -float(levels))  # down to the plan point, at most levels inside
    useful = jnp.any(meets) & (level >= floor)
    at = jnp.where(useful, at, 0.0)
    return here + at * leg, useful


DETOUR_STAGES = 4
"""Rounds of the search for a leg's cheapest point on an arc (``detour_point``): 8 angles each over the
arc, each next round around the best of the last."""
DETOUR_SPREAD = 0.25
"""How far [rad] a repair point may lie around its repair disc from the line through the failed point and
the nominal position. Along that line the read succeeds when the error there is within the step; at an
angle a from it the error across the line enters as well, a times over (sigma a: a quarter sigma here),
while the leg's saving is mostly had within a few metres of the line (radii are many sigmas)."""


def detour_point(
    a: jax.Array, b: jax.Array, centre: jax.Array, radius: jax.Array, facing: jax.Array, spread: float
) -> jax.Array:
    """The point x of the arc of the disc (``centre``, ``radius``) [m] within ``spread`` [rad] of the
    direction ``facing`` (from the centre) that makes the leg a -> x -> b shortest [..., 2] (arrays
    broadcast over leading axes): where the segment ab enters the disc through that arc, the point where
    it enters (no detour); else the arc's point found by ``DETOUR_STAGES`` rounds of 8 angles."""
    ab = b - a
    ab2 = jnp.maximum(jnp.sum(ab * ab, -1), 1e-12)
    ac = centre - a
    t_mid = jnp.sum(ac * ab, -1) / ab2
    # where the line a + t ab meets the circle first: t_mid - sqrt(r^2 - d^2) / |ab|, at least 0
    d2 = jnp.sum(ac * ac, -1) - t_mid**2 * ab2
    t_in = jnp.clip(t_mid - jnp.sqrt(jnp.maximum(radius**2 - d2, 0.0) / ab2), 0.0, 1.0)
    entry = a + t_in[..., None] * ab
    off = entry - centre
    middle = jnp.arctan2(facing[..., 1], facing[..., 0])
    turn = jnp.abs(jnp.mod(jnp.arctan2(off[..., 1], off[..., 0]) - middle + jnp.pi, 2 * jnp.pi) - jnp.pi)
    enters = (
        (jnp.hypot(off[..., 0], off[..., 1]) <= radius * (1 + 1e-6)) & (radius**2 > d2) & (turn <= spread)
    )
    radius = jnp.broadcast_to(radius, middle.shape)

    def leg(phi):  # [..., n] angles -> leg lengths
        x = centre[..., None, :] + radius[..., None, None] * jnp.stack([jnp.cos(phi), jnp.sin(phi)], -1)
        d1 = jnp.hypot(*jnp.moveaxis(x - a[..., None, :], -1, 0))
        d2 = jnp.hypot(*jnp.moveaxis(x - b[..., None, :], -1, 0))
        return d1 + d2

    angle, half = middle, spread
    grid = jnp.linspace(-1.0, 1.0, 8)
    for _ in range(DETOUR_STAGES):
        phi = jnp.clip(angle[..., None] + half * grid, middle[..., None] - spread, middle[..., None] + spread)
        angle = jnp.take_along_axis(phi, jnp.argmin(leg(phi), -1)[..., None], -1)[..., 0]
        half = half / 3.5
    on_arc = centre + radius[..., None] * jnp.stack([jnp.cos(angle), jnp.sin(angle)], -1)
    return jnp.where(enters[..., None], entry, on_arc)


def fly_closed_loop(
    env: DataCollectionEnv,
    params: EnvParams,
    plan: ClosedLoopPlan,
    nominal_xy_m: jax.Array,
    radius_m: jax.Array,
    approach_step_m: jax.Array,
    steps: int,
    probes: int = 0,
) -> ClosedLoopFlight:
    """Fly ``plan`` closed loop for at most ``steps`` decisions (see the module docstring).

    ``params.layout`` is the true world; ``nominal_xy_m`` [K, 2] the positions the UAV knows,
    ``radius_m`` [K] their readable radii (nominal channel), which space the repair spiral, and
    ``approach_step_m`` [K] how far each repair attempt moves toward the nominal position
    (:func:`approach_step_m`); ``probes``: how many repair steps outside its readable disc a BD's probes
    start (0: none; :func:`probe_point`, ``PROBE_STEPS``).
    """
    cfg = params.config
    sc = cfg.scenario
    offsets = jnp.asarray(spiral_offsets()[1:])  # the centre is the last approach point
    n_spiral = offsets.shape[0]
    num_points = plan.targets_xy_m.shape[0]
    nominal = jnp.asarray(nominal_xy_m, jnp.float32)
    radius = jnp.asarray(radius_m, jnp.float32)
    spacing = SPIRAL_SPACING * radius
    step_m = jnp.maximum(jnp.asarray(approach_step_m, jnp.float32), 1e-3)
    _, state = env.reset_env(jax.random.PRNGKey(0), params)
    k = nominal.shape[0]
    later = jnp.arange(num_points)[None, :] > jnp.arange(num_points)[:, None]  # [H, H]: h' after h

    def dist(a, b):  # over the last axis
        d = a - b
        return jnp.hypot(d[..., 0], d[..., 1])

    def repair_discs(fail_xy, attempts):
        """Where each BD's next repair attempt may hover: the centre [K, 2] and radius [K] of its repair
        disc (radius 0: a spiral point) and the direction [K, 2] its arc of repair points faces."""
        gap = dist(fail_xy, nominal)
        toward = (nominal - fail_xy) / jnp.maximum(gap, 1e-6)[:, None]
        reach = (attempts + 1) * step_m  # the disc's nearest point to the failed point: this far from it
        n_approach = jnp.ceil(gap / step_m).astype(jnp.int32)
        approaching = attempts < n_approach
        centre = fail_xy + (radius + jnp.minimum(reach, gap))[:, None] * toward
        ring = offsets[jnp.mod(attempts - n_approach, n_spiral)]
        spiral = nominal + spacing[:, None] * ring
        return (
            jnp.where(approaching[:, None], centre, spiral),
            jnp.where(approaching, radius, 0.0),
            -toward,  # the arc faces the failed point
        )

    def decide(carry):
        state, nxt, failed, fail_xy, attempts = carry[:5]
        here = state.uav_xy_m
        unread = ~state.read
        ahead = (jnp.arange(num_points) >= nxt) & jnp.any(plan.expect & unread[None], axis=1)
        has_plan = jnp.any(ahead)
        h = jnp.argmax(ahead)
        pending = (failed | ~has_plan) & unread
        centre, disc_radius, facing = repair_discs(fail_xy, attempts)  # [K, 2], [K], [K, 2]
        # a repair goes where it lengthens the rest of the flight least: now (before the next plan
        # point) or between two later ones (cheapest insertion), each leg at its own cheapest point of
        # the repair disc; it is flown when "now" is cheapest
        first = jnp.where(has_plan, plan.targets_xy_m[h], here)
        q_now = jnp.clip(
            detour_point(here[None], first[None], centre, disc_radius, facing, DETOUR_SPREAD), 0.0, sc.side_m
        )  # [K, 2]
        now = jnp.where(
            has_plan, dist(here, q_now) + dist(q_now, first) - dist(here, first), dist(here, q_now)
        )
        follows = later & ahead[None, :]
        succ = jnp.argmax(follows, axis=1)
        has_succ = jnp.any(follows, axis=1)
        a_xy = plan.targets_xy_m  # [H, 2]
        b_xy = jnp.where(has_succ[:, None], plan.targets_xy_m[succ], a_xy)
        q = jnp.clip(
            detour_point(
                a_xy[:, None], b_xy[:, None], centre[None], disc_radius[None], facing[None], DETOUR_SPREAD
            ),
            0.0,
            sc.side_m,
        )  # [H, K, 2]
        d_aq = dist(a_xy[:, None], q)  # [H, K]
        insert = d_aq + jnp.where(has_succ[:, None], dist(q, b_xy[:, None]) - dist(a_xy, b_xy)[:, None], 0.0)
        best_later = jnp.min(jnp.where(ahead[:, None], insert, jnp.inf), axis=0)  # [K]
        due = pending & (now <= best_later + 1e-3)
        repair = jnp.any(due)
        j = jnp.argmin(jnp.where(due, now, jnp.inf))
        toward = plan.expect[h] & unread  # what the next plan point expects
        if probes:
            probe_xy, probe = probe_point(here, first, nominal, radius, step_m, toward, probes)
            # never the decisions the rest may need: PROBE_RESERVE for each BD still unread, and a spiral
            left = steps - state.time
            reserve = PROBE_RESERVE * jnp.sum(unread) + n_spiral + 1
            probe = probe & ~repair & has_plan & (left > reserve)
        else:
            probe_xy, probe = first, jnp.zeros((), bool)
        target = jnp.where(repair, q_now[j], jnp.where(probe, probe_xy, plan.targets_xy_m[h]))
        if env.antenna.steerable:
            # the MA starts where serving what the UAV expects to read there turns least (the planner's
            # rule, env.flight): the unread BDs readable there at their nominal positions and the mean
            # channel, and the repaired BD; at a plan point that expects just what the plan did, the
            # plan's own pointing (the same rule, computed in planning)
            known = state.replace(layout=state.layout.replace(bd_xy_m=nominal))
            expected = env.link_state(known, target, params.replace(channel_draws=None))[0]
            expected = expected | (repair & (jnp.arange(k) == j)) | (probe & toward)
            start = jnp.stack(least_turning_start(target, expected, nominal, cfg, env.antenna))
            as_planned = ~repair & ~probe & jnp.all(expected == plan.expect[h])
            pointing = jnp.where(as_planned, plan.pointing_rad[h], start)
        else:
            pointing = jnp.where(repair, jnp.zeros(2, jnp.float32), plan.pointing_rad[h])
        return repair, probe, h, j, target, pointing

    def over(state):  # the mission has ended: every BD read, the battery (C6) or the step limit
        return jnp.all(state.read) | state.battery_empty | (state.time >= steps)

    def step(carry, _):
        state, nxt, failed, fail_xy, attempts = carry
        done = over(state)
        repair, probe, h, j, target, pointing = decide(carry)
        act = move_to(state.uav_xy_m, target, pointing[0], pointing[1], cfg)
        _, new_state, _, _, _ = env.step_physical(state, act, params)
        aside = repair | probe  # not the plan point itself: nothing it expects has failed yet
        missed = jnp.where(aside, jnp.zeros(k, bool), plan.expect[h] & ~new_state.read)
        new_failed = failed | missed
        new_fail_xy = jnp.where((missed & ~failed)[:, None], target[None], fail_xy)
        tried = repair & ~new_state.read[j]
        new_attempts = attempts.at[j].add(tried.astype(jnp.int32))
        failed_here = missed | (jnp.arange(k) == j) & tried
        new = (
            new_state,
            jnp.where(aside, nxt, h + 1),
            new_failed,
            new_fail_xy,
            new_attempts,
        )
        row = jnp.stack([act.a_f, act.a_r, act.theta_init, act.phi_init, act.target_x_m, act.target_y_m])
        out = (row.astype(jnp.float32), ~done, repair & ~done, failed_here & ~done)
        return jax.tree.map(lambda old, upd: jnp.where(done, old, upd), carry, new), out

    start = (
        state,
        jnp.int32(0),
        jnp.zeros(k, bool),
        nominal,  # a BD no hover point expected is repaired from its nominal position directly
        jnp.zeros(k, jnp.int32),
    )
    # the decisions in blocks, and no block once the mission is over (in a batch of draws: once every
    # draw's is): the same flight as one scan of ``steps`` decisions, without the idle tail
    blocks = -(-steps // DECISION_BLOCK)
    shapes = jax.eval_shape(lambda c: step(c, None)[1], start)
    buffers = jax.tree.map(lambda x: jnp.zeros((blocks * DECISION_BLOCK, *x.shape), x.dtype), shapes)

    def block(loop):
        b, carry, outs = loop
        carry, out = jax.lax.scan(step, carry, None, length=DECISION_BLOCK)
        at = b * DECISION_BLOCK
        outs = jax.tree.map(lambda buf, o: jax.lax.dynamic_update_slice_in_dim(buf, o, at, 0), outs, out)
        return b + 1, carry, outs

    _, end, outs = jax.lax.while_loop(
        lambda loop: (loop[0] < blocks) & ~over(loop[1][0]), block, (jnp.int32(0), start, buffers)
    )
    actions, flown, repaired, missed = jax.tree.map(lambda x: x[:steps], outs)
    count = lambda flags: jnp.sum(flags.astype(jnp.int32))  # noqa: E731
    return ClosedLoopFlight(end[0], count(flown), count(repaired), actions, flown, missed)
