"""The 8 symmetries of the square [0, L]^2 (4 rotations, each with or without a reflection), as one function
and its inverse: best of N plans every layout under each (rl4co's ``transforms``, Kwon et al. 2020)."""

import jax
import jax.numpy as jnp

SYMMETRIES = 8
"""The symmetries of the square: 4 rotations, each with or without a reflection."""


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
