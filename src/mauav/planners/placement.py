"""Close-enough paths for a fixed visiting order: exact disc placement and its dual certificate.

Given an order of BDs (disc centres p_1..p_m, one radius r) and the start s,
the shortest open path s -> q_1 -> ... -> q_m with every q_i in the disc
|q_i - p_i| <= r (and in the square [0, L]^2) is a convex problem (a
second-order cone programme). :func:`place_visits` solves it with the
primal-dual hybrid gradient method (Chambolle and Pock 2011) on

    min_q  sum_i |z_i|  with  z_i = q_i - q_{i-1}  (q_0 = s),  q_i in D_i,

whose steps are a projection of the duals y_i onto the unit disc and of the
q_i onto their discs (then onto the square, which contains every centre, so
the clipped point stays in its disc). Each iteration is a few vectorised
operations over a whole batch of orders; a few hundred iterations reach the
optimum to about 1e-5 relative on the paper's scenario (measured with
:func:`dual_lower_bound`, whose value meets the path length).

:func:`dual_lower_bound` turns the duals into a *certified* lower bound on
that order's optimum (Lagrangian duality, docs/planner.md "Lower bound"): for
any y_1..y_m with |y_i| <= 1,

    min_q sum_i |q_i - q_{i-1}|  >=  -y_1 . s + sum_i [ (y_i - y_{i+1}) . p_i - r |y_i - y_{i+1}| ]

(y_{m+1} = 0), since |z| >= y . z and the minimum of c . q over a disc is
c . p - r |c|. The bound leaves the square out (a relaxation), so it holds
with or without it, and it is evaluated in float64.

Sequences of different lengths share one array shape: positions at and after
``length`` are ignored (their duals are held at zero).
"""

import jax
import jax.numpy as jnp
import numpy as np

_TAU = 5.0
"""Primal step [m]; the dual step is 0.24 / _TAU, so tau sigma |D|^2 <= 0.96 < 1 (|D|^2 <= 4)."""


@jax.jit
def place_visits(
    centres: jax.Array,
    start: jax.Array,
    radius: jax.Array,
    side: jax.Array,
    length: jax.Array,
    q0: jax.Array | None = None,
    y0: jax.Array | None = None,
    iters: int | jax.Array = 300,
) -> tuple[jax.Array, jax.Array]:
    """Visit points q [B, m, 2] [m] and duals y [B, m, 2] of the shortest close-enough paths.

    centres: [B, m, 2] disc centres in visiting order [m]; start: [B, 2] or
    [2] [m]; radius: [B, m] disc radii or a scalar [m] (a radius of zero pins
    a point); side: the square's side L [m] (``inf`` for no square);
    length: [B] used positions; q0, y0: warm starts (default: the centres
    and zero); iters: iterations (traced: zero compiles without working).
    """
    b, m, _ = centres.shape
    used = (jnp.arange(m)[None, :] < length[:, None])[..., None]
    first = jnp.broadcast_to(start, (b, 2))[:, None, :].astype(centres.dtype)
    radius = jnp.broadcast_to(radius, (b, m))[..., None]
    sigma = 0.24 / _TAU
    q = centres if q0 is None else q0
    y = jnp.zeros_like(centres) if y0 is None else y0

    def project(q):
        d = q - centres
        n = jnp.linalg.norm(d, axis=-1, keepdims=True)
        return jnp.clip(centres + d * jnp.minimum(1.0, radius / jnp.maximum(n, 1e-12)), 0.0, side)

    def step(_, carry):
        q, q_bar, y = carry
        z = q_bar - jnp.concatenate([first, q_bar[:, :-1]], axis=1)
        y = y + sigma * z
        y = jnp.where(used, y / jnp.maximum(jnp.linalg.norm(y, axis=-1, keepdims=True), 1.0), 0.0)
        y_next = jnp.concatenate([y[:, 1:], jnp.zeros_like(y[:, :1])], axis=1)
        q_new = project(q - _TAU * (y - y_next))
        return q_new, 2.0 * q_new - q, y

    q, _, y = jax.lax.fori_loop(0, iters, step, (project(q), project(q), y))
    return q, y


CHUNKS = (1, 16, 256)
"""Batch shapes of :func:`place_batches`: one compilation each per sequence length."""


def place_batches(
    centres: np.ndarray,
    starts: np.ndarray,
    radii: np.ndarray,
    side: float,
    lengths: np.ndarray,
    q0: np.ndarray | None = None,
    iters: int = 300,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`place_visits` over a batch of any size [B, m, ...] in fixed-size chunks (NumPy in and out)."""
    b = centres.shape[0]
    chunk = next((c for c in CHUNKS if b <= c), CHUNKS[-1])
    qs, ys = [], []
    for lo in range(0, b, chunk):
        hi = min(lo + chunk, b)
        pad = chunk - (hi - lo)

        def part(a, lo=lo, hi=hi, pad=pad):
            a = a[lo:hi]
            return np.concatenate([a, np.repeat(a[-1:], pad, axis=0)]) if pad else a

        q, y = place_visits(
            jnp.asarray(part(centres), jnp.float32),
            jnp.asarray(part(starts), jnp.float32),
            jnp.asarray(part(radii), jnp.float32),
            jnp.float32(side),
            jnp.asarray(part(lengths), jnp.int32),
            jnp.asarray(part(centres if q0 is None else q0), jnp.float32),
            jnp.zeros((chunk, centres.shape[1], 2), jnp.float32),
            jnp.int32(iters),
        )
        qs.append(np.asarray(q, np.float64)[: hi - lo])
        ys.append(np.asarray(y, np.float64)[: hi - lo])
    return np.concatenate(qs), np.concatenate(ys)


def warm_up(m: int) -> None:
    """Compile :func:`place_batches` for sequences of length ``m`` (zero iterations run)."""
    for chunk in CHUNKS:
        z = np.zeros((chunk, m, 2))
        place_batches(z, np.zeros((chunk, 2)), np.ones((chunk, m)), 1.0, np.ones(chunk, int), z, iters=0)


def path_lengths(start: np.ndarray, q: np.ndarray, length: np.ndarray | None = None) -> np.ndarray:
    """[B] length [m] of each open path start -> q[b, 0] -> ... -> q[b, length[b] - 1]."""
    q = np.asarray(q, dtype=np.float64)
    first = np.broadcast_to(np.asarray(start, np.float64), (q.shape[0], 2))[:, None]
    pts = np.concatenate([first, q], axis=1)
    seg = np.linalg.norm(np.diff(pts, axis=1), axis=-1)
    if length is not None:
        seg = np.where(np.arange(q.shape[1])[None] < np.asarray(length)[:, None], seg, 0.0)
    return seg.sum(axis=1)


def dual_lower_bound(
    start: np.ndarray, centres: np.ndarray, radius: float | np.ndarray, y: np.ndarray, length: np.ndarray
) -> np.ndarray:
    """[B] certified lower bound [m] on each order's shortest close-enough path (float64).

    Valid for any duals ``y`` [B, m, 2]: they are scaled into the unit disc
    first, and positions at and after ``length`` are taken as zero.
    """
    centres = np.asarray(centres, np.float64)
    y = np.asarray(y, np.float64)
    b, m, _ = centres.shape
    used = np.arange(m)[None] < np.asarray(length)[:, None]
    y = np.where(used[..., None], y / np.maximum(np.linalg.norm(y, axis=-1, keepdims=True), 1.0), 0.0)
    radius = np.broadcast_to(np.asarray(radius, np.float64), (b, m))
    start = np.broadcast_to(np.asarray(start, np.float64), (b, 2))

    def value(y):
        c = y - np.concatenate([y[:, 1:], np.zeros((b, 1, 2))], axis=1)
        terms = np.sum(c * centres, -1) - radius * np.linalg.norm(c, axis=-1)
        return -np.sum(y[:, 0] * start, axis=-1) + np.where(used, terms, 0.0).sum(axis=1)

    # every scaling of valid duals is valid: y = 0 gives 0, which helps where the solver's
    # duals are still far off (a start inside a disc, where they barely move)
    return np.max([value(a * y) for a in (1.0, 0.5, 0.0)], axis=0)


def segment_projections(start: np.ndarray, q: np.ndarray, points: np.ndarray):
    """Projections of ``points`` [P, 2] onto each segment of the open polyline start -> q[0] -> ... (q: [m, 2]).

    Returns (t [P, m] position along each segment in [0, 1], closest [P, m, 2]
    points [m], dist [P, m] distances [m]).
    """
    poly = np.vstack([np.asarray(start, np.float64)[None], np.asarray(q, np.float64).reshape(-1, 2)])
    a, ab = poly[:-1], np.diff(poly, axis=0)
    t = np.einsum("sd,psd->ps", ab, points[:, None] - a[None]) / np.maximum(np.sum(ab * ab, 1), 1e-12)
    t = np.clip(t, 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return t, closest, np.linalg.norm(points[:, None] - closest, axis=-1)


def nearest_in_discs(points: np.ndarray, centres: np.ndarray, radii) -> np.ndarray:
    """The point of each disc (``centres`` [..., 2], ``radii`` [...]) nearest ``points`` [..., 2] (broadcast)."""
    off = np.asarray(points, np.float64) - centres
    dist = np.linalg.norm(off, axis=-1, keepdims=True)
    return centres + off * np.minimum(1.0, np.asarray(radii, np.float64)[..., None] / np.maximum(dist, 1e-24))


def segment_distances(start: np.ndarray, q: np.ndarray, points: np.ndarray) -> np.ndarray:
    """[P] distance [m] from each point to the open polyline start -> q[0] -> ... (q: [m, 2])."""
    if len(q) == 0:
        return np.linalg.norm(points - np.asarray(start, np.float64), axis=1)
    return segment_projections(start, q, points)[2].min(axis=1)
