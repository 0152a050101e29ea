"""Physical constants and the one place where dB and linear values convert.

Every conversion between logarithmic and linear power quantities in the
package goes through these helpers, so a reader can check the conventions
once: ``dB = 10 log10(linear)`` for power ratios, ``dBm`` is dB relative to
1 mW.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax.typing import ArrayLike

SPEED_OF_LIGHT_M_S = 3.0e8
"""Speed of light [m/s], rounded as in the paper's setting (docs/physics.md, Table I)."""

BITS_PER_MBIT = 1.0e6
"""Bits in one megabit (data volumes S_k are given in Mbit, Table I)."""


def db_to_linear(x_db: ArrayLike) -> jnp.ndarray:
    """Power ratio [dB] -> linear ratio [-]: ``10^(x/10)``."""
    return jnp.power(10.0, jnp.asarray(x_db) / 10.0)


def linear_to_db(x: ArrayLike) -> jnp.ndarray:
    """Linear power ratio [-] -> [dB]: ``10 log10(x)``."""
    return 10.0 * jnp.log10(jnp.asarray(x))


def dbm_to_watt(p_dbm: ArrayLike) -> jnp.ndarray:
    """Power [dBm] -> [W]: ``10^((p - 30)/10)``."""
    return jnp.power(10.0, (jnp.asarray(p_dbm) - 30.0) / 10.0)


def watt_to_dbm(p_w: ArrayLike) -> jnp.ndarray:
    """Power [W] -> [dBm]: ``10 log10(p) + 30``."""
    return 10.0 * jnp.log10(jnp.asarray(p_w)) + 30.0


def wavelength_m(f_c_hz: ArrayLike) -> jnp.ndarray:
    """Carrier wavelength [m]: ``lambda = c / f_c``."""
    return SPEED_OF_LIGHT_M_S / jnp.asarray(f_c_hz)
