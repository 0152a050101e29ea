"""A model-based planner: hover points that cover every BD, a short open tour, refinement.

1. **Candidates**: a grid of spacing r/2 over the square, every BD position,
   and for each pair of BDs closer than 2r the two points where their
   radius-0.98 r circles cross (r: the antenna's coverage radius from the link
   budget, used only to place candidates).
2. **Cover**: who is readable from where is decided by the physics (C4 and C5,
   MA pointed at the BD or the omni FPA) on the candidate x BD matrix; a
   greedy set cover, then redundant points removed.
3. **Tour**: an open tour from the start over the hover points (PyVRP, or the
   built-in 2-opt/Or-opt; see ``tour.py``).
4. **Refinement** (close-enough TSP): each hover point in turn moves towards
   the straight line between its neighbours as far as every BD it is the
   first to read stays readable; points that end up reading nothing are
   dropped; the tour is re-optimised; repeated while it improves.
5. **MA angles**: at each hover point the initial pointing is the BD that
   gives the least turning time under the configured serving order.

The output is a plan in ``mauav simulate``'s format; its metrics always come
from the environment.
"""

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.env import DataCollectionEnv, Layout
from mauav.env.plan import plan_to_actions
from mauav.physics.backscatter import meets_sensitivity
from mauav.physics.channel import mean_path_loss_db
from mauav.physics.geometry import azimuth_rad, distance_3d_m, elevation_rad, horizontal_distance_m
from mauav.physics.link import antenna_gain_dbi, coverage_radius_m
from mauav.physics.turn_order import serve
from mauav.planners.tour import open_tour, path_length


@dataclasses.dataclass(frozen=True)
class PlannerOptions:
    """Planner settings."""

    time_limit_s: float = 1.0
    """Time given to the tour solver per call [s]."""
    solver: str = "auto"
    """'auto' (PyVRP if installed), 'pyvrp' or 'local' (built-in 2-opt/Or-opt)."""
    refine_passes: int = 6
    """Refinement passes at most (each: move points, drop empty ones, re-tour)."""
    seed: int = 0


@dataclasses.dataclass(frozen=True)
class PlanResult:
    """Hover points in visiting order, the MA's initial angles there, and the plan steps."""

    hover_xy_m: np.ndarray  # [H, 2]
    theta_init: np.ndarray  # [H]
    phi_init: np.ndarray  # [H]
    tour_length_m: float
    planning_time_s: float

    def steps(self) -> list[dict[str, float]]:
        """The plan in ``mauav simulate``'s format (target hover points with MA angles)."""
        return [
            {"x_m": float(x), "y_m": float(y), "theta_init": float(t), "phi_init": float(p)}
            for (x, y), t, p in zip(self.hover_xy_m, self.theta_init, self.phi_init, strict=True)
        ]


@jax.jit
def _readable_rows(points: jax.Array, bd_xy: jax.Array, gain_dbi: jax.Array, config: Config) -> jax.Array:
    h = config.scenario.altitude_m
    d = horizontal_distance_m(points[:, None, :], bd_xy[None])
    loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain_dbi, config.radio)
    return meets_sensitivity(loss, config.radio)


def readable_matrix(points: np.ndarray, bd_xy: np.ndarray, config: Config, antenna: str) -> np.ndarray:
    """[P, K] bool: BD k meets C4 and C5 from hover point p (physics, not a radius)."""
    points = np.asarray(points, dtype=np.float32).reshape(-1, 2)
    gain = jnp.float32(antenna_gain_dbi(config, antenna))
    bd = jnp.asarray(bd_xy, jnp.float32)
    out = []
    for i in range(0, len(points), 4096):
        block = points[i : i + 4096]
        size = 64 if len(block) <= 64 else 4096  # two padded shapes: no recompilation per call
        padded = np.zeros((size, 2), np.float32)
        padded[: len(block)] = block
        out.append(np.asarray(_readable_rows(jnp.asarray(padded), bd, gain, config))[: len(block)])
    return np.concatenate(out) if out else np.zeros((0, len(bd_xy)), bool)


def candidate_points(bd_xy: np.ndarray, radius: float, side: float) -> np.ndarray:
    """Grid, BD positions and pairwise circle crossings, inside the square."""
    step = max(radius / 2.0, side / 200.0)
    g = np.arange(0.0, side + 1e-9, step)
    grid = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    pts = [grid, bd_xy]
    r = 0.98 * radius
    diff = bd_xy[None] - bd_xy[:, None]
    dist = np.linalg.norm(diff, axis=-1)
    i, j = np.nonzero(np.triu((dist < 2 * r) & (dist > 1e-9), 1))
    if len(i):
        mid = 0.5 * (bd_xy[i] + bd_xy[j])
        half = np.sqrt(np.maximum(r * r - (dist[i, j] / 2) ** 2, 0.0))[:, None]
        normal = np.stack([-diff[i, j, 1], diff[i, j, 0]], -1) / dist[i, j][:, None]
        pts += [mid + half * normal, mid - half * normal, mid]
    return np.clip(np.vstack(pts), 0.0, side)


def greedy_cover(readable: np.ndarray, points: np.ndarray, start: np.ndarray) -> list[int]:
    """Greedy set cover (most new BDs; ties: nearest to the start), then redundant points removed."""
    k = readable.shape[1]
    if not readable.any(axis=0).all():
        missing = np.flatnonzero(~readable.any(axis=0))
        raise ValueError(f"BD {int(missing[0])} cannot be read from anywhere in the square with this antenna")
    covered = np.zeros(k, bool)
    chosen: list[int] = []
    near = np.linalg.norm(points - start, axis=1)
    while not covered.all():
        gain = (readable & ~covered).sum(axis=1)
        best = np.flatnonzero(gain == gain.max())
        pick = int(best[np.argmin(near[best])])
        chosen.append(pick)
        covered |= readable[pick]
    for c in sorted(chosen, key=lambda c: readable[c].sum()):
        rest = [x for x in chosen if x != c]
        if rest and readable[rest].any(axis=0).all():
            chosen = rest
    return chosen


def _first_reads(readable_rows: np.ndarray) -> np.ndarray:
    """[H, K] bool: the BDs each hover point is the first (in tour order) to read."""
    seen = np.zeros(readable_rows.shape[1], bool)
    out = np.zeros_like(readable_rows)
    for h, row in enumerate(readable_rows):
        out[h] = row & ~seen
        seen |= row
    return out


def _refine(
    hover: np.ndarray, start: np.ndarray, bd_xy: np.ndarray, config: Config, antenna: str
) -> np.ndarray:
    """One pass: move each hover point towards the segment joining its neighbours (close-enough TSP)."""
    hover = hover.copy()
    fractions = np.linspace(0.0, 1.0, 41)
    # Computed once per pass: each point keeps every BD it was first to read readable, so
    # every BD stays covered whatever the other points do.
    firsts = _first_reads(readable_matrix(hover, bd_xy, config, antenna))
    for h in range(len(hover)):
        prev = start if h == 0 else hover[h - 1]
        first = firsts[h]
        if not first.any():
            continue
        if h + 1 < len(hover):
            nxt = hover[h + 1]
            seg = nxt - prev
            t = np.clip(np.dot(hover[h] - prev, seg) / max(np.dot(seg, seg), 1e-12), 0.0, 1.0)
            goal = prev + t * seg
        else:
            goal = prev  # the last point only has a predecessor
        trials = hover[h] + fractions[:, None] * (goal - hover[h])
        ok = readable_matrix(trials, bd_xy, config, antenna)[:, first].all(axis=1)
        # the farthest trial before the first infeasible one (trial 0 is the current point)
        stop = len(ok) if ok.all() else int(np.argmin(ok))
        hover[h] = trials[max(stop - 1, 0)]
    return hover


def _drop_empty(hover: np.ndarray, bd_xy: np.ndarray, config: Config, antenna: str) -> np.ndarray:
    first = _first_reads(readable_matrix(hover, bd_xy, config, antenna))
    return hover[first.any(axis=1)]


@jax.jit
def _start_costs(xy: jax.Array, mask: jax.Array, bd: jax.Array, config: Config):
    """Turning time of serving ``mask`` from ``xy`` when starting pointed at each BD."""
    d = horizontal_distance_m(xy, bd)
    theta = elevation_rad(d, config.scenario.altitude_m)
    phi = azimuth_rad(xy, bd)
    t = jax.vmap(lambda t0, p0: serve(theta, phi, mask, t0, p0, config.ma)[1])(theta, phi)
    return theta, phi, jnp.where(mask, t, jnp.inf)


def _initial_angles(env: DataCollectionEnv, params, hover: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each hover point, the starting pointing (at one of its BDs) with the least turning time."""
    if env.antenna == "fpa":
        return np.zeros(len(hover)), np.zeros(len(hover))
    cfg = params.config
    bd = params.layout.bd_xy_m
    read = np.zeros(env.num_bds, bool)
    readable = readable_matrix(hover, np.asarray(bd), cfg, env.antenna)
    thetas, phis = [], []
    for h, xy in enumerate(hover):
        mask = readable[h] & ~read
        theta, phi, t = (
            np.asarray(x) for x in _start_costs(jnp.asarray(xy, jnp.float32), jnp.asarray(mask), bd, cfg)
        )
        best = int(np.argmin(t)) if mask.any() else None
        thetas.append(float(theta[best]) if best is not None else 0.0)
        phis.append(float(phi[best]) if best is not None else 0.0)
        read |= mask
    return np.asarray(thetas), np.asarray(phis)


def plan_mission(
    config: Config, layout: Layout, antenna: str = "ma", options: PlannerOptions | None = None
) -> PlanResult:
    """Plan hover points, tour and MA angles for ``layout`` (see the module docstring)."""
    options = options or PlannerOptions()
    t0 = time.perf_counter()
    sc = config.scenario
    bd_xy = np.asarray(layout.bd_xy_m, dtype=np.float64)
    start = np.array([sc.start_x_m, sc.start_y_m], dtype=np.float64)
    radius, _, _ = coverage_radius_m(config, antenna)
    if radius is None:
        raise ValueError(
            f"the {antenna.upper()} can read no BD at all under this configuration (see mauav link-budget)"
        )
    points = candidate_points(bd_xy, radius, float(sc.side_m))
    readable = readable_matrix(points, bd_xy, config, antenna)
    chosen = points[greedy_cover(readable, points, start)]

    def tour(hover, first=False):
        # refinement re-tours small sets with the fast local search; PyVRP gets the first
        # tour (and larger sets) with the full time limit
        solver = options.solver
        if not first and solver == "auto" and len(hover) <= 60:
            solver = "local"
        order = open_tour(start, hover, options.time_limit_s, solver, options.seed)
        return hover[order]

    hover = tour(chosen, first=True)
    best_len = path_length(start, hover, np.arange(len(hover)))
    for _ in range(options.refine_passes):
        moved = _drop_empty(_refine(hover, start, bd_xy, config, antenna), bd_xy, config, antenna)
        moved = tour(moved)
        length = path_length(start, moved, np.arange(len(moved)))
        if length >= best_len - 1e-3:
            break
        hover, best_len = moved, length

    env = DataCollectionEnv(sc.num_bds, antenna)
    params = env.make_params(config, layout=layout)
    theta, phi = _initial_angles(env, params, hover)
    return PlanResult(hover, theta, phi, best_len, time.perf_counter() - t0)


def nearest_neighbour_plan(config: Config, layout: Layout, antenna: str = "ma") -> PlanResult:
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
        read |= readable_matrix(pos[None], bd_xy, config, antenna)[0]
        read[k] = True
    hover = np.asarray(hover)
    env = DataCollectionEnv(sc.num_bds, antenna)
    params = env.make_params(config, layout=layout)
    theta, phi = _initial_angles(env, params, hover)
    length = path_length(start, hover, np.arange(len(hover)))
    return PlanResult(hover, theta, phi, length, time.perf_counter() - t0)


def plan_actions(config: Config, layout: Layout, antenna: str, plan: PlanResult) -> np.ndarray:
    """The plan as physical actions [H, 4] for ``rollout_actions`` / ``PlanPolicy``."""
    env = DataCollectionEnv(config.scenario.num_bds, antenna)
    params = env.make_params(config, layout=layout)
    return plan_to_actions(env, params, plan.steps())
