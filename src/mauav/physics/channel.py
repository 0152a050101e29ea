"""Probabilistic LoS/NLoS air-to-ground channel (paper Sec. II-B; Al-Hourani et al. 2014).

Mean path loss (docs/physics.md reading 2), in dB::

    Lbar = rho_LoS L_LoS + (1 - rho_LoS) L_NLoS,
    L_X  = 20 log10(4 pi r / lambda) - G_TR_dBi - G_BD_dBi + eta_X.
"""

import jax.numpy as jnp
from jax.typing import ArrayLike

from mauav.config import RadioParams
from mauav.units import db_to_linear, wavelength_m


def los_probability(elevation: ArrayLike, radio: RadioParams) -> jnp.ndarray:
    """rho_LoS [-] of a link at elevation ``elevation`` [rad].

    ``radio.los_model == "al-hourani"`` (default, docs/physics.md reading 1): the standard
    form with the elevation in degrees, ``1 / (1 + a exp(-b (theta_deg - a)))``.
    ``"paper-literal"``: the paper's printed form, ``1 / (1 + a exp(-b (pi/2 - theta - a)))``
    with theta in radians.
    """
    theta = jnp.asarray(elevation)
    if radio.los_model == "al-hourani":
        x = jnp.rad2deg(theta) - radio.los_a
    else:
        x = jnp.pi / 2.0 - theta - radio.los_a
    return 1.0 / (1.0 + radio.los_a * jnp.exp(-radio.los_b * x))


def free_space_loss_db(distance_m: ArrayLike, carrier_freq_hz: ArrayLike) -> jnp.ndarray:
    """Free-space loss 20 log10(4 pi r / lambda) [dB] at 3-D distance r [m]."""
    lam = wavelength_m(carrier_freq_hz)
    return 20.0 * jnp.log10(4.0 * jnp.pi * jnp.asarray(distance_m) / lam)


def mean_path_loss_db(
    distance_m: ArrayLike, elevation: ArrayLike, gain_tr_dbi: ArrayLike, radio: RadioParams
) -> jnp.ndarray:
    """Lbar [dB]: LoS-probability-weighted path loss including antenna gains (eqs. (3)-(7))."""
    fspl = free_space_loss_db(distance_m, radio.carrier_freq_hz)
    rho = los_probability(elevation, radio)
    base = fspl - gain_tr_dbi - radio.gain_bd_dbi
    return base + rho * radio.eta_los_db + (1.0 - rho) * radio.eta_nlos_db


def power_gain(path_loss_db: ArrayLike) -> jnp.ndarray:
    """|h|^2 = 10^(-Lbar/10) [-] (docs/physics.md reading 2)."""
    return db_to_linear(-jnp.asarray(path_loss_db))
