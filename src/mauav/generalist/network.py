"""The generalist's network: an attention encoder over the BDs and a pointer decoder (flax.linen).

The shape follows the attention model of Kool et al. (ICLR 2019): a
transformer encoder without positional encodings (so permuting the BDs
permutes the embeddings, nothing else) and a decoder whose context attends
over the BDs not yet read (a glimpse) before a single-head pointer scores
them, the scores centred and clipped by C tanh(. / C). Two changes make it a
closed-loop policy of this env (docs/generalist.md):

- each step, where each BD is from the UAV *now* enters as learned additive
  biases of the glimpse's and the pointer's scores (the UAV hovers anywhere
  in a disc, not on a node, so the static embeddings alone do not say how
  far each BD is);
- besides the pointer, a Gaussian head gives the hover point's offset in the
  chosen BD's readable disc, in the frame of the UAV -> BD direction.

All coordinates are divided by the layout's side L; the readable radius
enters as r / L, so the network sees the one physical scale that matters.
"""

from typing import NamedTuple

import flax.linen as nn
import jax
import jax.numpy as jnp

from mauav.generalist.sizes import NetConfig

STATIC_FEATURES = 4
"""Per BD, fixed for the episode: x / L, y / L, r_k / L, S_k [Mbit]."""
DYNAMIC_FEATURES = 5
"""Per BD, each step: (x - x_u) / L, (y - y_u) / L, d / L, (d - r_k) / r_k (clipped), read flag."""
CONTEXT_FEATURES = 3
"""Each step: x_u / L, y_u / L, share of BDs read."""


class EncoderBlock(nn.Module):
    """Self-attention over the real BDs and a feed-forward layer, each residual with LayerNorm."""

    dim: int
    heads: int
    ff_dim: int

    @nn.compact
    def __call__(self, h: jax.Array, real: jax.Array) -> jax.Array:
        mask = (real[None, :] & real[:, None])[None]  # [1, K, K]: padded BDs neither attend nor are attended
        attn = nn.MultiHeadDotProductAttention(num_heads=self.heads, qkv_features=self.dim)(h, h, mask=mask)
        h = nn.LayerNorm()(h + attn)
        ff = nn.Dense(self.dim)(nn.relu(nn.Dense(self.ff_dim)(h)))
        return nn.LayerNorm()(h + ff)


class Encoded(NamedTuple):
    """What the decoder needs of one layout, computed once: the projections of the static embeddings."""

    emb: jax.Array  # [K, d] BD embeddings
    mean: jax.Array  # [d] their mean over the real BDs
    glimpse_keys: jax.Array  # [heads, K, d / heads]
    glimpse_values: jax.Array  # [heads, K, d / heads]
    pointer_keys: jax.Array  # [K, d]


class PointerNet(nn.Module):
    """``encode`` once per layout, ``decode`` and ``offset`` once per step (see the module docstring).

    The per-step information about each BD (where it is from the UAV now) enters as learned
    additive biases of the glimpse's and the pointer's attention scores, so the keys and values
    are projected once per layout, as in Kool et al.: a step costs O(K d), not O(K d^2).
    """

    cfg: NetConfig

    def setup(self) -> None:
        c = self.cfg
        d, h = c.embed_dim, c.heads
        self.embed = nn.Dense(d)
        self.blocks = [EncoderBlock(d, h, c.ff_dim) for _ in range(c.layers)]
        self.glimpse_kv = nn.Dense(2 * d, use_bias=False)
        self.context = nn.Dense(d)
        self.glimpse_out = nn.Dense(d)
        small = nn.initializers.variance_scaling(
            0.1, "fan_in", "normal"
        )  # scores start O(1), as in Kool et al.
        self.pointer_q = nn.Dense(d, use_bias=False, kernel_init=small)
        self.pointer_k = nn.Dense(d, use_bias=False, kernel_init=small)
        self.dynamic_in = nn.Dense(c.dynamic_hidden)
        self.dynamic_bias = nn.Dense(
            h + 1, kernel_init=small
        )  # one score bias per glimpse head and one for the pointer
        self.start_token = self.param("start_token", nn.initializers.normal(1.0), (d,))
        self.offset_hidden = nn.Dense(d)
        # the offset starts near (1, 0): the side of the disc that faces the UAV
        self.offset_out = nn.Dense(
            2,
            kernel_init=nn.initializers.normal(0.01),
            bias_init=lambda key, shape, dtype=jnp.float32: jnp.array([1.0, 0.0], dtype),
        )
        self.log_std = self.param("log_std", nn.initializers.constant(c.init_log_std), (2,))

    def encode(self, static: jax.Array, real: jax.Array) -> Encoded:
        """The :class:`Encoded` layout of BDs with ``static`` [K, 4] features; ``real`` [K] masks padding."""
        c = self.cfg
        h = self.embed(static)
        for block in self.blocks:
            h = block(h, real)
        mean = jnp.sum(jnp.where(real[:, None], h, 0.0), axis=0) / jnp.maximum(jnp.sum(real), 1)
        k = h.shape[0]
        keys, values = jnp.split(self.glimpse_kv(h), 2, axis=-1)
        heads = lambda x: x.reshape(k, c.heads, -1).transpose(1, 0, 2)  # noqa: E731
        return Encoded(h, mean, heads(keys), heads(values), self.pointer_k(h))

    def decode(
        self, enc: Encoded, last: jax.Array, context: jax.Array, dynamic: jax.Array, avail: jax.Array
    ) -> tuple[jax.Array, jax.Array, jax.Array]:
        """(pointer logits [K], -inf where not ``avail``; the glimpse [d]; per-BD dynamic hidden [K, h]).

        ``last``: embedding [d] of the BD chosen last (the start token before the first);
        ``context`` [3] and ``dynamic`` [K, 5]: the features named at the top of this module.
        """
        c = self.cfg
        d, heads = c.embed_dim, c.heads
        hidden = nn.relu(self.dynamic_in(dynamic))  # [K, h]
        bias = self.dynamic_bias(hidden)  # [K, heads + 1]
        q = self.context(jnp.concatenate([enc.mean, last, context])).reshape(heads, -1)  # [heads, d / heads]
        score = (
            jnp.einsum("hd,hkd->hk", q, enc.glimpse_keys) / jnp.sqrt(jnp.float32(d // heads))
            + bias[:, :heads].T
        )
        weights = jax.nn.softmax(jnp.where(avail[None, :], score, -jnp.inf), axis=-1)
        g = self.glimpse_out(jnp.einsum("hk,hkd->hd", weights, enc.glimpse_values).reshape(d))
        compat = enc.pointer_keys @ self.pointer_q(g) / jnp.sqrt(jnp.float32(d)) + bias[:, heads]
        # centred over the candidates before the clip: a shift of every score changes no probability, and
        # must not drift them all into tanh's flat ends (where the gradient vanishes)
        centre = jnp.sum(jnp.where(avail, compat, 0.0)) / jnp.maximum(jnp.sum(avail), 1)
        compat = compat - centre
        logits = jnp.where(avail, c.logit_clip * jnp.tanh(compat / c.logit_clip), -jnp.inf)
        return logits, g, hidden

    def offset(
        self, glimpse: jax.Array, emb_j: jax.Array, hidden_j: jax.Array
    ) -> tuple[jax.Array, jax.Array]:
        """(mean [2], log std [2]) of the hover point's offset for the chosen BD."""
        x = nn.relu(self.offset_hidden(jnp.concatenate([glimpse, emb_j, hidden_j])))
        return self.offset_out(x), self.log_std

    def __call__(self, static, real, context, dynamic):  # for init only: touches every parameter
        enc = self.encode(static, real)
        logits, g, hidden = self.decode(enc, self.start_token, context, dynamic, real)
        return logits, self.offset(g, enc.emb[0], hidden[0])

    def start(self) -> jax.Array:
        """The embedding that stands for 'no BD chosen yet' [d]."""
        return self.start_token
