"""The generalist policy: one network that plans any layout, trained by REINFORCE on random layouts.

Action (each step, closed loop, docs/generalist.md):

1. a pointer chooses which unread BD j to serve next (padded and read BDs are
   masked out);
2. a Gaussian z in R^2 places the hover point in BD j's readable disc:
   q = c_j + s r_j w(z), w(z) = z tanh(|z|) / |z| (inside the unit disc), in
   the frame whose first axis points from the BD to the UAV; s = ``radius_share``
   keeps q strictly inside the disc, so the step reads BD j (and every other
   unread BD readable there, as the env decides);
3. the MA starts pointed at BD j (it is served first, with no turn), or with
   ``ma_pointing = "least-turning"`` at the BD read there whose start turns
   least (the rule every plan flies, ``physics.start_pointing``).

The step itself is the package's env (``DataCollectionEnv.step_physical``):
the mission time that the policy learns and is measured on is the env's.
With every BD read, the paper's return is r_bs K + r_f - T, so minimising the
mission time T is maximising the return.

Training (Kwon et al., POMO, NeurIPS 2020; Kool et al. 2019): for each of B
random layouts, N rollouts are sampled; the shared baseline is their mean
mission time, and the loss is mean((T - b) / b * log pi) (the division makes
the step size the same for every L). Layouts draw K uniformly from
[k_min, k_max] (padded to a multiple of ``k_bucket``: a few compiled shapes),
L from [side_min_m, side_max_m], and the start from the square's four corners
(so the eight symmetries used at inference all start where training did).
No planner output is used anywhere. With ``multistart`` (POMO's multi-start)
each layout's rollouts instead serve a different BD first, one per padded
slot, and the forced first choice's log-probability is left out.

Inference: ``greedy`` (argmax pointer, mean offset) and best of N (greedy and
samples under each of the 8 symmetries of the square; every candidate flown
in the env, the quickest that reads every BD kept).
"""

import dataclasses
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from mauav.config import Config, ConfigError
from mauav.env.core import DataCollectionEnv, EnvParams, initial_state, move_to
from mauav.env.flight import pointing_at
from mauav.env.layout import Layout, generate_layout
from mauav.generalist.network import (
    CONTEXT_FEATURES,
    DYNAMIC_FEATURES,
    STATIC_FEATURES,
    Encoded,
    NetConfig,
    PointerNet,
)
from mauav.physics.geometry import pointing_angles_rad
from mauav.physics.start_pointing import least_turning_start
from mauav.units import BITS_PER_MBIT

SYMMETRIES = 8
"""The symmetries of the square: 4 rotations, each with or without a reflection."""
MA_POINTINGS = ("chosen", "least-turning")
"""The MA's start at each hover point of a rollout (``GeneralistConfig.ma_pointing``)."""
OFFSET_GRADIENTS = ("score", "pathwise", "mixed")
"""How training differentiates the hover offset (``GeneralistConfig.offset_gradient``)."""


@dataclasses.dataclass(frozen=True)
class GeneralistConfig:
    """Hyperparameters of the generalist (``mauav train-generalist --set generalist.NAME=V``)."""

    iterations: int = 20_000
    """Gradient steps."""
    layouts_per_batch: int = 32
    """B: random layouts per gradient step."""
    samples: int = 16
    """N: rollouts sampled per layout; their mean is the shared baseline."""
    multistart: bool = False
    """POMO's multi-start (Kwon et al. 2020): each layout's rollouts instead start from distinct first BDs,
    one per padded slot (padded K rollouts; a padding slot's rollout chooses its first BD freely)."""
    learning_rate: float = 2e-4
    """Adam step size."""
    max_grad_norm: float = 1.0
    """Gradients are clipped to this global norm."""
    k_min: int = 10
    """Fewest BDs of a training layout."""
    k_max: int = 50
    """Most BDs of a training layout."""
    k_bucket: int = 10
    """Layouts are padded to a multiple of this many BDs (one compiled shape per multiple)."""
    side_min_m: float = 100.0
    """Smallest training square side L [m]."""
    side_max_m: float = 300.0
    """Largest training square side L [m]."""
    radius_share: float = 0.99
    """s: the hover point lies within s r_j of BD j (r_j its readable radius)."""
    offset_gradient: str = "score"
    """How the hover offset z learns: ``score`` (REINFORCE, its Gaussian log-probability in the loss) or
    ``pathwise`` (z = mu + sigma eps, the env's mission time differentiated through the hover points, the
    MA's turning through :func:`turning_slope`; the pointer stays REINFORCE) or ``mixed`` (both:
    ``score_share`` of the score estimate, which sees the reads a move gains or loses and the MA's turning,
    and the rest pathwise). The state enters the network detached either way."""
    score_share: float = 0.5
    """With ``mixed``: the weight of the score estimate of the offset's gradient (the pathwise one gets 1 - it);
    both estimate the same gradient, so the sum keeps its scale."""
    turning_slope: bool = True
    """With ``pathwise`` or ``mixed`` and the MA: add the slope of the MA's turning (:func:`turning_slope`) to the mission
    time's gradient (false: the flight's and reading's slope alone, as the MA's second shipped network was
    fine-tuned)."""
    ma_pointing: str = "chosen"
    """Where the MA starts at each hover point in training: ``chosen`` (at the chosen BD, served first with
    no turn) or ``least-turning`` (at the BD read there whose start gives the least turning time: the rule
    every plan flies; each step then tries each BD as the start)."""
    eval_every: int = 100
    """Gradient steps between greedy evaluations on the fixed validation layouts."""
    eval_layouts: int = 64
    """Validation layouts (K = 20, L = 200 m, start at the origin; drawn from a seed no test uses)."""
    checkpoint_every_s: float = 120.0
    """Wall time [s] between checkpoints."""
    embed_dim: int = 128
    """d: width of the BD embeddings."""
    heads: int = 8
    """Attention heads of the encoder and the glimpse."""
    layers: int = 3
    """Encoder layers."""
    ff_dim: int = 512
    """Hidden width of each encoder layer's feed-forward part."""

    def net(self) -> NetConfig:
        return NetConfig(embed_dim=self.embed_dim, heads=self.heads, layers=self.layers, ff_dim=self.ff_dim)

    def validate(self) -> "GeneralistConfig":
        ints = (
            "iterations",
            "layouts_per_batch",
            "samples",
            "k_min",
            "k_max",
            "k_bucket",
            "eval_every",
            "eval_layouts",
            "embed_dim",
            "heads",
            "layers",
            "ff_dim",
        )
        for name in ints:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"generalist.{name} = {value!r} is invalid: allowed is an integer >= 1")
        if self.samples < 2:
            raise ConfigError(
                f"generalist.samples = {self.samples} is invalid: the shared baseline needs >= 2"
            )
        for name in ("multistart", "turning_slope"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(
                    f"generalist.{name} = {getattr(self, name)!r} is invalid: allowed is true or false"
                )
        if not (isinstance(self.score_share, float) and 0.0 < self.score_share < 1.0):
            raise ConfigError(
                f"generalist.score_share = {self.score_share!r} is invalid: allowed is a number in (0, 1)"
            )
        if self.offset_gradient not in OFFSET_GRADIENTS:
            raise ConfigError(
                f"generalist.offset_gradient = {self.offset_gradient!r} is invalid: allowed is one of "
                + ", ".join(OFFSET_GRADIENTS)
            )
        if self.score_share != GeneralistConfig.score_share and self.offset_gradient != "mixed":
            raise ConfigError(
                f"generalist.score_share = {self.score_share!r} has no effect with offset_gradient = "
                f"{self.offset_gradient!r}: set generalist.offset_gradient=mixed"
            )
        if self.ma_pointing not in MA_POINTINGS:
            raise ConfigError(
                f"generalist.ma_pointing = {self.ma_pointing!r} is invalid: allowed is one of "
                + ", ".join(MA_POINTINGS)
            )
        if self.k_min > self.k_max:
            raise ConfigError(
                f"generalist.k_min = {self.k_min} is invalid: allowed is <= k_max = {self.k_max}"
            )
        if self.embed_dim % self.heads:
            raise ConfigError(
                f"generalist.embed_dim = {self.embed_dim} is invalid: allowed is a multiple of heads = {self.heads}"
            )
        for name in ("learning_rate", "max_grad_norm", "side_min_m", "side_max_m", "checkpoint_every_s"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not np.isfinite(value)
                or value <= 0
            ):
                raise ConfigError(f"generalist.{name} = {value!r} is invalid: allowed is a number > 0")
        if self.side_min_m > self.side_max_m:
            raise ConfigError(
                f"generalist.side_min_m = {self.side_min_m} is invalid: allowed is <= side_max_m = {self.side_max_m}"
            )
        if not 0.0 < self.radius_share < 1.0:
            raise ConfigError(
                f"generalist.radius_share = {self.radius_share} is invalid: allowed is in (0, 1)"
            )
        return self


class Instance(NamedTuple):
    """One layout as the generalist sees it, padded to a fixed K."""

    bd_xy_m: jax.Array  # [K, 2] BD positions [m] (padding: anywhere in the square)
    data_bits: jax.Array  # [K] S_k [bit]
    radius_m: jax.Array  # [K] readable radius r_k [m]
    real: jax.Array  # [K] bool: a BD, not padding
    start_xy_m: jax.Array  # [2] where the UAV starts [m]
    side_m: jax.Array  # [] L [m]
    xi_db: jax.Array  # [K] each BD's xi [dB], NaN: the radio's


class Rollout(NamedTuple):
    """One flown episode (steps after the last read are padding: choice -1, hover NaN)."""

    mission_time_s: jax.Array  # []
    all_read: jax.Array  # [] bool
    log_prob: jax.Array  # [] sum of the log-probabilities of the choices made
    choice: jax.Array  # [T] BD chosen at each step, -1 after the end
    hover_xy_m: jax.Array  # [T, 2] hover point [m]
    pointing_rad: jax.Array  # [T, 2] the MA's initial (theta, phi) [rad]
    read_order: jax.Array  # [K] rank of each BD in the order of reading (the chosen BD first in its step);
    # padding and BDs never read rank last


def inst_layout(inst: "Instance") -> Layout:
    """The env's layout of an instance (its padding included)."""
    return Layout(bd_xy_m=inst.bd_xy_m, data_bits=inst.data_bits, xi_db=inst.xi_db)


def start_state(inst: "Instance"):
    """The env's state before the first step of an instance: at its start, its padding already read."""
    return initial_state(inst.start_xy_m, ~inst.real, inst_layout(inst))


# ---------------------------------------------------------------- symmetries of the square
def symmetric(sym: jax.Array, xy: jax.Array, side: jax.Array) -> jax.Array:
    """Point(s) ``xy`` [..., 2] under symmetry ``sym`` in 0..7 of [0, L]^2 (bit 2: swap x, y; bits 0, 1: flip)."""
    swapped = jnp.where(sym >= 4, xy[..., ::-1], xy)
    flip = jnp.stack([sym % 2 == 1, (sym // 2) % 2 == 1])
    return jnp.where(flip, side - swapped, swapped)


def unsymmetric(sym: jax.Array, xy: jax.Array, side: jax.Array) -> jax.Array:
    """The inverse of :func:`symmetric`."""
    flip = jnp.stack([sym % 2 == 1, (sym // 2) % 2 == 1])
    unflipped = jnp.where(flip, side - xy, xy)
    return jnp.where(sym >= 4, unflipped[..., ::-1], unflipped)


# ---------------------------------------------------------------- features
def static_features(inst: Instance, bd_xy: jax.Array) -> jax.Array:
    """[K, 4] features of BDs at ``bd_xy`` (in the symmetry's frame)."""
    side = inst.side_m
    return jnp.concatenate(
        [bd_xy / side, (inst.radius_m / side)[:, None], (inst.data_bits / BITS_PER_MBIT)[:, None]], axis=1
    )


def dynamic_features(inst: Instance, bd_xy: jax.Array, uav: jax.Array, read: jax.Array) -> jax.Array:
    """[K, 5] features of each BD seen from the UAV at ``uav`` (both in the symmetry's frame)."""
    side = inst.side_m
    delta = bd_xy - uav
    d = jnp.sqrt(jnp.sum(delta * delta, axis=-1))
    beyond = jnp.clip((d - inst.radius_m) / inst.radius_m, -1.0, 10.0)
    return jnp.concatenate([delta / side, (d / side)[:, None], beyond[:, None], read[:, None]], axis=1)


def hover_point(
    centre: jax.Array, uav: jax.Array, radius: jax.Array, z: jax.Array, share: float
) -> jax.Array:
    """q = c + s r w(z) in the frame (e1 from the BD towards the UAV, e2 = e1 turned by +90 degrees)."""
    delta = uav - centre
    norm = jnp.sqrt(jnp.sum(delta * delta))
    e1 = jnp.where(norm > 1e-6, delta / jnp.maximum(norm, 1e-6), jnp.array([1.0, 0.0]))
    e2 = jnp.stack([-e1[1], e1[0]])
    length = jnp.sqrt(jnp.sum(z * z))
    w = z * jnp.tanh(length) / jnp.maximum(length, 1e-6)
    return centre + share * radius * (w[0] * e1 + w[1] * e2)


def _gaussian_log_prob(z: jax.Array, mean: jax.Array, log_std: jax.Array) -> jax.Array:
    return jnp.sum(-0.5 * ((z - mean) / jnp.exp(log_std)) ** 2 - log_std - 0.5 * jnp.log(2.0 * jnp.pi))


# ---------------------------------------------------------------- one episode
class Generalist:
    """The network with its env: encode, fly one episode, train, plan (see the module docstring)."""

    def __init__(
        self,
        net: NetConfig,
        env: DataCollectionEnv,
        radius_share: float = 0.99,
        ma_pointing: str = "chosen",
        turning_slope: bool = True,
    ) -> None:
        if ma_pointing not in MA_POINTINGS:
            raise ValueError(f"ma_pointing = {ma_pointing!r} is invalid: allowed is one of {MA_POINTINGS}")
        self.net_config = net
        self.net = PointerNet(net)
        self.env = env
        self.radius_share = float(radius_share)
        self.ma_pointing = ma_pointing
        self.turning_slope = bool(turning_slope)

    def _identity(self) -> tuple:
        return (self.net_config, self.env, self.radius_share, self.ma_pointing, self.turning_slope)

    def __eq__(self, other: object) -> bool:  # equal models share compiled functions (a static jit argument)
        return isinstance(other, Generalist) and self._identity() == other._identity()

    def __hash__(self) -> int:
        return hash(self._identity())

    def init(self, key: jax.Array) -> Any:
        k = 4
        return self.net.init(
            key,
            jnp.zeros((k, STATIC_FEATURES)),
            jnp.ones(k, bool),
            jnp.zeros(CONTEXT_FEATURES),
            jnp.zeros((k, DYNAMIC_FEATURES)),
        )

    def encode(self, variables: Any, inst: Instance, sym: jax.Array) -> tuple[jax.Array, Encoded]:
        """(BD positions in the symmetry's frame [K, 2], the :class:`Encoded` layout)."""
        bd = symmetric(sym, inst.bd_xy_m, inst.side_m)
        return bd, self.net.apply(variables, static_features(inst, bd), inst.real, method=PointerNet.encode)

    def fly(
        self,
        variables: Any,
        inst: Instance,
        sym: jax.Array,
        encoded: tuple[jax.Array, Encoded],
        key: jax.Array,
        params: EnvParams,
        greedy: bool,
        first: jax.Array | int = -1,
        pathwise: bool = False,
        score_share: float = 0.0,
    ) -> Rollout:
        """One episode of at most K steps in the env (see the module docstring).

        ``first`` >= 0 forces the first step's BD (POMO's multi-start, Kwon et al. 2020): the pointer's
        choice there is not the policy's, so its log-probability is left out (the offset's stays).
        With ``pathwise`` the offset is reparameterised (z = mu + sigma eps, not detached) and left out of
        the log-probability, so the mission time carries its gradient through the hover points (the network's
        inputs are detached from the state always; steps after the end are cut from the gradient);
        ``score_share`` > 0 keeps that share of the offset's log-probability (``mixed``, :func:`train_step`).
        """
        bd_frame, enc = encoded
        k = inst.real.shape[0]
        state = start_state(inst)
        start_token = self.net.apply(variables, method=PointerNet.start)
        n_real = jnp.maximum(jnp.sum(inst.real), 1)
        altitude = params.config.scenario.altitude_m

        def step(carry, inputs):
            key_t, t = inputs
            state, last, done, log_prob, read_key, turning = carry
            if pathwise:  # after the end, no gradient may reach the env (0 times an infinite slope is NaN)
                state = jax.tree.map(lambda x: jnp.where(done, jax.lax.stop_gradient(x), x), state)
            uav = symmetric(sym, state.uav_xy_m, inst.side_m)
            avail = ~state.read
            avail = avail | ~jnp.any(avail)  # after the end (masked out): keep the softmaxes finite
            seen = jax.lax.stop_gradient(uav)  # the policy's input: detached from the offsets before it
            context = jnp.concatenate([seen / inst.side_m, (jnp.sum(state.read & inst.real) / n_real)[None]])
            dynamic = dynamic_features(inst, bd_frame, seen, state.read.astype(jnp.float32))
            logits, glimpse, hidden = self.net.apply(
                variables, enc, last, context, dynamic, avail, method=PointerNet.decode
            )
            k_choice, k_z = jax.random.split(key_t)
            j = jnp.argmax(logits) if greedy else jax.random.categorical(k_choice, logits)
            forced = (t == 0) & (first >= 0)
            j = jnp.where(forced, first, j)
            mu, log_std = self.net.apply(variables, glimpse, enc.emb[j], hidden[j], method=PointerNet.offset)
            z = mu if greedy else mu + jnp.exp(log_std) * jax.random.normal(k_z, (2,))
            pointer_log_prob = jnp.where(forced, 0.0, jax.nn.log_softmax(logits)[j])
            if pathwise:
                z = jnp.where(done, jax.lax.stop_gradient(z), z)
                step_log_prob = pointer_log_prob
                if score_share:
                    z_seen = jax.lax.stop_gradient(z)
                    step_log_prob = step_log_prob + score_share * _gaussian_log_prob(z_seen, mu, log_std)
            else:
                z = jax.lax.stop_gradient(z)
                step_log_prob = pointer_log_prob + _gaussian_log_prob(z, mu, log_std)
            hover_frame = hover_point(bd_frame[j], uav, inst.radius_m[j], z, self.radius_share)
            hover = jnp.clip(unsymmetric(sym, hover_frame, inst.side_m), 0.0, inst.side_m)
            if self.env.antenna.steerable and self.ma_pointing == "least-turning":
                served = self.env.link_state(state, hover, params)[0]
                start = least_turning_start(hover, served, inst.bd_xy_m, params.config, self.env.antenna)
                theta, phi = jax.lax.stop_gradient(start)  # its search over starts has no slope
            else:
                theta, phi = pointing_at(hover, inst.bd_xy_m[j], altitude)
            act = move_to(state.uav_xy_m, hover, theta, phi, params.config)
            _, new_state, _, _, info = self.env.step_physical(state, act, params)
            new_state = jax.tree.map(lambda old, new: jnp.where(done, old, new), state, new_state)
            if pathwise and self.turning_slope and self.env.antenna.steerable:  # the env's turning: no slope
                turning = turning + jnp.where(
                    done, 0.0, turning_slope(self.env, hover, inst, info, theta, phi, params)
                )
            log_prob = log_prob + jnp.where(done, 0.0, step_log_prob)
            record = (
                jnp.where(done, -1, j),
                jnp.where(done, jnp.nan, hover),
                jnp.where(done, jnp.nan, jnp.stack([theta, phi])),
            )
            # the order of reading: by step, the chosen BD before the others read there
            now = new_state.read & ~state.read
            read_key = jnp.where(now, 2 * t + (jnp.arange(k) != j), read_key)
            done = done | jnp.all(new_state.read)
            return (new_state, jnp.where(done, last, enc.emb[j]), done, log_prob, read_key, turning), record

        keys = jax.random.split(key, k)
        init = (
            state,
            start_token,
            jnp.all(state.read),
            jnp.zeros((), jnp.float32),
            jnp.full(k, 4 * k, jnp.int32),
            jnp.zeros((), jnp.float32),
        )
        (final, _, _, log_prob, read_key, turning), (choice, hover, pointing) = jax.lax.scan(
            step, init, (keys, jnp.arange(k, dtype=jnp.int32))
        )
        order = jnp.argsort(read_key, stable=True)
        mission = final.mission_time_s + turning  # turning is 0 in value: only its slope is added
        return Rollout(mission, jnp.all(final.read), log_prob, choice, hover, pointing, order)


def turning_slope(
    env: DataCollectionEnv,
    hover: jax.Array,
    inst: Instance,
    info: dict,
    theta0: jax.Array,
    phi0: jax.Array,
    params: EnvParams,
) -> jax.Array:
    """Zero in value, with the slope of the MA's turning time at ``hover`` [2]: the turns of the order the env
    served (``info["sequence"]``, held fixed) from (theta0, phi0), recomputed along that order
    (``AntennaModel.sequence_time_s``), minus themselves detached. Added to the env's mission time, it gives
    the pathwise gradient the turning that the env's serving loop cannot differentiate."""
    theta, phi = pointing_angles_rad(hover, inst.bd_xy_m, params.config.scenario.altitude_m)
    sequence = jax.lax.stop_gradient(info["sequence"])
    t = env.antenna.sequence_time_s(theta, phi, sequence, theta0, phi0, params.config)
    return t - jax.lax.stop_gradient(t)


# ---------------------------------------------------------------- instances
def instance_from_layout(
    layout: Layout, radius_m: np.ndarray, config: Config, pad_to: int | None = None
) -> Instance:
    """A layout of K BDs as an :class:`Instance` padded to ``pad_to`` (>= K) BDs."""
    k = layout.num_bds
    pad = k if pad_to is None else int(pad_to)
    if pad < k:
        raise ValueError(f"pad_to = {pad} is less than the layout's {k} BDs")
    sc = config.scenario
    xy = np.zeros((pad, 2), np.float32)
    xy[:k] = np.asarray(layout.bd_xy_m)
    xy[k:] = 0.5 * sc.side_m
    bits = np.full(pad, BITS_PER_MBIT, np.float32)
    bits[:k] = np.asarray(layout.data_bits)
    radius = np.full(pad, float(np.nanmin(radius_m)), np.float32)
    radius[:k] = radius_m
    xi = np.full(pad, np.nan, np.float32)
    if layout.xi_db is not None:
        xi[:k] = np.asarray(layout.xi_db)
    real = np.arange(pad) < k
    start = np.array([sc.start_x_m, sc.start_y_m], np.float32)
    return Instance(
        jnp.asarray(xy),
        jnp.asarray(bits),
        jnp.asarray(radius),
        jnp.asarray(real),
        jnp.asarray(start),
        jnp.float32(sc.side_m),
        jnp.asarray(xi),
    )


def random_instances(
    key: jax.Array,
    count: int,
    k_pad: int,
    k_low: int,
    k_high: int,
    radius_m: float,
    gcfg: GeneralistConfig,
    config: Config,
) -> Instance:
    """``count`` random training instances: K ~ U{k_low..k_high} (padded to k_pad), L ~ U[side_min, side_max],
    the start at a random corner; BDs and volumes as the paper draws them (:func:`generate_layout`)."""

    def one(key):
        k_layout, k_count, k_side, k_corner = jax.random.split(key, 4)
        side = jax.random.uniform(k_side, (), minval=gcfg.side_min_m, maxval=gcfg.side_max_m)
        scenario = dataclasses.replace(config.scenario, num_bds=k_pad, side_m=1.0)
        unit = generate_layout(k_layout, scenario)  # positions in the unit square
        n = jax.random.randint(k_count, (), k_low, k_high + 1)
        real = jnp.arange(k_pad) < n
        corner = jax.random.randint(k_corner, (), 0, 4)
        start = jnp.stack([corner % 2, corner // 2]).astype(jnp.float32) * side
        return Instance(
            unit.bd_xy_m * side,
            unit.data_bits,
            jnp.full(k_pad, radius_m, jnp.float32),
            real,
            start,
            side,
            jnp.full(k_pad, jnp.nan, jnp.float32),
        )

    return jax.vmap(one)(jax.random.split(key, count))


# ---------------------------------------------------------------- training
class TrainState(NamedTuple):
    variables: Any
    opt_state: Any
    iteration: jax.Array  # [] int32


def make_optimizer(learning_rate: float, max_grad_norm: float) -> optax.GradientTransformation:
    """Adam on gradients clipped to a global norm."""
    return optax.chain(optax.clip_by_global_norm(max_grad_norm), optax.adam(learning_rate))


@partial(
    jax.jit,
    static_argnames=(
        "model",
        "samples",
        "learning_rate",
        "max_grad_norm",
        "multistart",
        "pathwise",
        "score_share",
    ),
)
def train_step(
    model: Generalist,
    learning_rate: float,
    max_grad_norm: float,
    state: TrainState,
    insts: Instance,
    key: jax.Array,
    params: EnvParams,
    samples: int,
    multistart: bool = False,
    pathwise: bool = False,
    score_share: float = 0.0,
) -> tuple[TrainState, dict[str, jax.Array]]:
    """One REINFORCE step with the shared baseline over ``samples`` rollouts of each layout (with
    ``multistart``: over one rollout from each padded slot's BD as the first served). With ``pathwise``
    the offsets learn from the mission time's own gradient: loss + mean(T / b), b held fixed (the same
    scale as the REINFORCE term: both estimate the gradient of E[T] / b); with ``score_share`` = a > 0
    (``mixed``) the offset's score term is weighted a and the pathwise one 1 - a."""
    count = insts.real.shape[0]
    sym = jnp.zeros((), jnp.int32)

    def loss(variables):
        def per_layout(inst, key):
            encoded = model.encode(variables, inst, sym)
            if multistart:
                k = inst.real.shape[0]
                firsts = jnp.where(inst.real, jnp.arange(k), -1)
                return jax.vmap(
                    lambda kk, f: model.fly(
                        variables, inst, sym, encoded, kk, params, False, f, pathwise, score_share
                    )
                )(jax.random.split(key, k), firsts)
            keys = jax.random.split(key, samples)
            return jax.vmap(
                lambda k: model.fly(
                    variables, inst, sym, encoded, k, params, False, -1, pathwise, score_share
                )
            )(keys)

        out = jax.vmap(per_layout)(insts, jax.random.split(key, count))
        cost = out.mission_time_s  # [B, N]
        baseline = jax.lax.stop_gradient(jnp.mean(cost, axis=1, keepdims=True))
        advantage = jax.lax.stop_gradient((cost - baseline) / baseline)
        value = jnp.mean(advantage * out.log_prob)
        if pathwise:
            value = value + (1.0 - score_share) * jnp.mean(cost / baseline)
        return value, out

    (value, out), grads = jax.value_and_grad(loss, has_aux=True)(state.variables)
    updates, opt_state = make_optimizer(learning_rate, max_grad_norm).update(
        grads, state.opt_state, state.variables
    )
    variables = optax.apply_updates(state.variables, updates)
    metrics = {
        "loss": value,
        "mission_time_s": jnp.mean(out.mission_time_s),
        "best_of_samples_s": jnp.mean(jnp.min(out.mission_time_s, axis=1)),
        "all_read_fraction": jnp.mean(out.all_read),
        "grad_norm": optax.tree.norm(grads),
    }
    return TrainState(variables, opt_state, state.iteration + 1), metrics


# ---------------------------------------------------------------- planning
@partial(jax.jit, static_argnames=("model", "samples", "starts"))
def plan_batch(
    model: Generalist,
    variables: Any,
    insts: Instance,
    key: jax.Array,
    params: EnvParams,
    samples: int,
    starts: bool = False,
) -> tuple[Rollout, Rollout]:
    """(greedy rollouts [B], best-of-N rollouts [B]) of a batch of instances.

    ``samples`` = 0: greedy only (the second is the greedy one again). Otherwise the candidates
    are the greedy rollout and ``samples`` - 1 sampled ones under each of the 8 symmetries; with
    ``starts`` also, under each symmetry, one greedy rollout from each real BD as the first served
    (POMO's multi-start inference: K more candidates per symmetry).
    """

    def per_layout(inst, key):
        syms = jnp.arange(SYMMETRIES if samples else 1)
        encoded = jax.vmap(lambda s: model.encode(variables, inst, s))(syms)
        k = inst.real.shape[0]
        firsts = jnp.where(inst.real, jnp.arange(k), -1)  # padding: a free greedy rollout (a duplicate)

        def under(sym, enc, key):
            greedy = model.fly(variables, inst, sym, enc, key, params, True)
            parts = [jax.tree.map(lambda x: x[None], greedy)]
            if samples > 1:
                keys = jax.random.split(key, samples - 1)
                parts.append(jax.vmap(lambda k: model.fly(variables, inst, sym, enc, k, params, False))(keys))
            if starts and samples:
                parts.append(
                    jax.vmap(lambda f: model.fly(variables, inst, sym, enc, key, params, True, f))(firsts)
                )
            return jax.tree.map(lambda *x: jnp.concatenate(x), *parts)

        cands = jax.vmap(under)(syms, encoded, jax.random.split(key, syms.shape[0]))
        cands = jax.tree.map(lambda x: x.reshape((-1, *x.shape[2:])), cands)  # [8 N, ...]
        greedy = jax.tree.map(lambda x: x[0], cands)
        score = jnp.where(cands.all_read, cands.mission_time_s, jnp.inf)
        best = jax.tree.map(lambda x: x[jnp.argmin(score)], cands)
        return greedy, best

    return jax.vmap(per_layout)(insts, jax.random.split(key, insts.real.shape[0]))
