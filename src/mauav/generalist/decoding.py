"""Decoding strategies, chosen by name (after rl4co's ``utils/decoding.py``): how a rollout picks its BD and
its hover offset at each step.

- :data:`GREEDY`: the pointer's argmax and the offset's mean (one deterministic rollout);
- :data:`SAMPLING`: a BD drawn from the pointer's softmax and an offset from its Gaussian.

Multi-start (POMO) is greedy decoding with the first step's BD forced
(``Generalist.fly(first=j)``): :func:`decode_batch` adds one such rollout per
BD under each symmetry with ``starts``. In a batch of candidates each rollout's
strategy is data (:func:`mixed`), so greedy and sampled candidates share one
compiled rollout.
"""

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp

from mauav.env.core import EnvParams
from mauav.exported import cached_jit
from mauav.generalist.instances import Instance, Rollout
from mauav.generalist.symmetries import SYMMETRIES


@dataclasses.dataclass(frozen=True)
class Decoding:
    """One decoding strategy (a static, hashable choice: one compiled rollout per strategy)."""

    name: str
    sample: "bool | jax.Array"
    """True: draw the BD and the offset; False: the argmax and the mean. A traced [] bool (:func:`mixed`)
    lets one compiled rollout serve both, so a batch of greedy and sampled candidates is one program."""

    def choose(self, logits: jax.Array, key: jax.Array) -> jax.Array:
        """The BD to serve: [] int from the pointer's ``logits`` [K]."""
        if isinstance(self.sample, bool):
            return jax.random.categorical(key, logits) if self.sample else jnp.argmax(logits)
        return jnp.where(self.sample, jax.random.categorical(key, logits), jnp.argmax(logits))

    def offset(self, mean: jax.Array, log_std: jax.Array, key: jax.Array) -> jax.Array:
        """The hover offset z [2] from its Gaussian (mean [2], log standard deviation [2])."""
        if isinstance(self.sample, bool):
            return mean + jnp.exp(log_std) * jax.random.normal(key, (2,)) if self.sample else mean
        return jnp.where(self.sample, mean + jnp.exp(log_std) * jax.random.normal(key, (2,)), mean)


GREEDY = Decoding("greedy", sample=False)
SAMPLING = Decoding("sampling", sample=True)
DECODINGS = {d.name: d for d in (GREEDY, SAMPLING)}
"""The strategies by name."""


def mixed(sample: jax.Array) -> Decoding:
    """Greedy or sampling per rollout, as ``sample`` [] bool says (inside a vmap over rollouts)."""
    return Decoding("mixed", sample)


def get_decoding(name: "str | Decoding") -> Decoding:
    """The strategy ``name`` (``"greedy"`` or ``"sampling"``)."""
    if isinstance(name, Decoding):
        return name
    if name not in DECODINGS:
        raise ValueError(f"decoding = {name!r} is invalid: allowed is {', '.join(DECODINGS)}")
    return DECODINGS[name]


@cached_jit(static_argnames=("model", "samples", "starts"))
def decode_batch(
    model: "Generalist",  # noqa: F821  (model.py imports this module)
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
            # the candidates of one symmetry: greedy, samples - 1 sampled, and with ``starts`` one greedy from
            # each BD, all in one vmapped rollout (one program to compile, whatever the mix)
            keys, sample, first = [key[None]], [jnp.zeros(1, bool)], [jnp.full(1, -1)]
            if samples > 1:
                keys.append(jax.random.split(key, samples - 1))
                sample.append(jnp.ones(samples - 1, bool))
                first.append(jnp.full(samples - 1, -1))
            if starts and samples:
                keys.append(jnp.repeat(key[None], k, axis=0))
                sample.append(jnp.zeros(k, bool))
                first.append(firsts)
            return jax.vmap(lambda kk, s, f: model.fly(variables, inst, sym, enc, kk, params, mixed(s), f))(
                jnp.concatenate(keys), jnp.concatenate(sample), jnp.concatenate(first)
            )

        cands = jax.vmap(under)(syms, encoded, jax.random.split(key, syms.shape[0]))
        cands = jax.tree.map(lambda x: x.reshape((-1, *x.shape[2:])), cands)  # [8 N, ...]
        greedy = jax.tree.map(lambda x: x[0], cands)
        score = jnp.where(cands.all_read, cands.mission_time_s, jnp.inf)
        best = jax.tree.map(lambda x: x[jnp.argmin(score)], cands)
        return greedy, best

    return jax.vmap(per_layout)(insts, jax.random.split(key, insts.real.shape[0]))
