"""The generalist: the network with its env, flying one episode (see ``docs/generalist.md``).

Action (each step, closed loop):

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
mission time T is maximising the return. Decoding (``decoding.py``) and the
offset's gradient estimator (``gradients.py``) are named objects.
"""

from typing import Any

import jax
import jax.numpy as jnp

from mauav.env.core import DataCollectionEnv, EnvParams, move_to
from mauav.env.flight import pointing_at
from mauav.generalist.config import MA_POINTINGS
from mauav.generalist.decoding import GREEDY, Decoding
from mauav.generalist.features import dynamic_features, hover_point, static_features
from mauav.generalist.gradients import OffsetGradient, ScoreGradient
from mauav.generalist.instances import Instance, Rollout, start_state
from mauav.generalist.network import (
    CONTEXT_FEATURES,
    DYNAMIC_FEATURES,
    STATIC_FEATURES,
    Encoded,
    NetConfig,
    PointerNet,
)
from mauav.generalist.symmetries import symmetric, unsymmetric
from mauav.physics.geometry import pointing_angles_rad
from mauav.physics.start_pointing import least_turning_start

SCORE = ScoreGradient()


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
        decoding: Decoding = GREEDY,
        first: jax.Array | int = -1,
        gradient: OffsetGradient = SCORE,
    ) -> Rollout:
        """One episode of at most K steps in the env (see the module docstring).

        ``first`` >= 0 forces the first step's BD (POMO's multi-start, Kwon et al. 2020): the pointer's
        choice there is not the policy's, so its log-probability is left out (the offset's stays).
        ``decoding`` (``decoding.py``) picks each step's BD and offset. With a pathwise ``gradient``
        (``gradients.py``) the offset is reparameterised (z = mu + sigma eps, not detached) and left out of
        the log-probability, so the mission time carries its gradient through the hover points (the network's
        inputs are detached from the state always; steps after the end are cut from the gradient); a mixed
        one keeps its ``score_share`` of the offset's log-probability (``training.train_step``).
        """
        pathwise, score_share = gradient.pathwise, (gradient.score_share if gradient.pathwise else 0.0)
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
            j = decoding.choose(logits, k_choice)
            forced = (t == 0) & (first >= 0)
            j = jnp.where(forced, first, j)
            mu, log_std = self.net.apply(variables, glimpse, enc.emb[j], hidden[j], method=PointerNet.offset)
            z = decoding.offset(mu, log_std, k_z)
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


def _gaussian_log_prob(z: jax.Array, mean: jax.Array, log_std: jax.Array) -> jax.Array:
    return jnp.sum(-0.5 * ((z - mean) / jnp.exp(log_std)) ** 2 - log_std - 0.5 * jnp.log(2.0 * jnp.pi))
