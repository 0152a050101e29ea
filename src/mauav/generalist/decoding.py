"""Decoding strategies, chosen by name (after rl4co's ``utils/decoding.py``): how a rollout picks its BD and
its hover offset at each step.

- :data:`GREEDY`: the pointer's argmax and the offset's mean (one deterministic rollout);
- :data:`SAMPLING`: a BD drawn from the pointer's softmax and an offset from its Gaussian.

Multi-start (POMO) is greedy decoding with the first step's BD forced
(``Generalist.fly(first=j)``): ``decoding.decode_batch`` adds one such rollout per
BD under each symmetry with ``starts``.
"""

import dataclasses
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp

from mauav.env.core import EnvParams
from mauav.generalist.instances import Instance, Rollout
from mauav.generalist.symmetries import SYMMETRIES


@dataclasses.dataclass(frozen=True)
class Decoding:
    """One decoding strategy (a static, hashable choice: one compiled rollout per strategy)."""

    name: str
    sample: bool
    """True: draw the BD and the offset; False: the argmax and the mean."""

    def choose(self, logits: jax.Array, key: jax.Array) -> jax.Array:
        """The BD to serve: [] int from the pointer's ``logits`` [K]."""
        return jax.random.categorical(key, logits) if self.sample else jnp.argmax(logits)

    def offset(self, mean: jax.Array, log_std: jax.Array, key: jax.Array) -> jax.Array:
        """The hover offset z [2] from its Gaussian (mean [2], log standard deviation [2])."""
        return mean + jnp.exp(log_std) * jax.random.normal(key, (2,)) if self.sample else mean


GREEDY = Decoding("greedy", sample=False)
SAMPLING = Decoding("sampling", sample=True)
DECODINGS = {d.name: d for d in (GREEDY, SAMPLING)}
"""The strategies by name."""


def get_decoding(name: "str | Decoding") -> Decoding:
    """The strategy ``name`` (``"greedy"`` or ``"sampling"``)."""
    if isinstance(name, Decoding):
        return name
    if name not in DECODINGS:
        raise ValueError(f"decoding = {name!r} is invalid: allowed is {', '.join(DECODINGS)}")
    return DECODINGS[name]


@partial(jax.jit, static_argnames=("model", "samples", "starts"))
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
            greedy = model.fly(variables, inst, sym, enc, key, params, GREEDY)
            parts = [jax.tree.map(lambda x: x[None], greedy)]
            if samples > 1:
                keys = jax.random.split(key, samples - 1)
                parts.append(jax.vmap(lambda k: model.fly(variables, inst, sym, enc, k, params, SAMPLING))(keys))
            if starts and samples:
                parts.append(
                    jax.vmap(lambda f: model.fly(variables, inst, sym, enc, key, params, GREEDY, f))(firsts)
                )
            return jax.tree.map(lambda *x: jnp.concatenate(x), *parts)

        cands = jax.vmap(under)(syms, encoded, jax.random.split(key, syms.shape[0]))
        cands = jax.tree.map(lambda x: x.reshape((-1, *x.shape[2:])), cands)  # [8 N, ...]
        greedy = jax.tree.map(lambda x: x[0], cands)
        score = jnp.where(cands.all_read, cands.mission_time_s, jnp.inf)
        best = jax.tree.map(lambda x: x[jnp.argmin(score)], cands)
        return greedy, best

    return jax.vmap(per_layout)(insts, jax.random.split(key, insts.real.shape[0]))
