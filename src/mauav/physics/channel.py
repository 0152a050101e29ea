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


def drawn_path_loss_db(
    distance_m: ArrayLike,
    elevation: ArrayLike,
    gain_tr_dbi: ArrayLike,
    radio: RadioParams,
    los_draw: ArrayLike,
    shadowing_draw: ArrayLike,
) -> jnp.ndarray:
    """L [dB] of one drawn link (docs/physics.md reading 17): with ``radio.los_state == "drawn"`` the link
    is LoS when ``los_draw`` (a U(0, 1) draw) is below rho_LoS(theta) and NLoS otherwise (eq. (5) with
    the state drawn, not averaged), else the mean loss of :func:`mean_path_loss_db`; plus
    ``radio.shadowing_db`` times ``shadowing_draw`` (a standard normal draw): log-normal shadowing."""
    if radio.los_state == "drawn":
        fspl = free_space_loss_db(distance_m, radio.carrier_freq_hz)
        los = jnp.asarray(los_draw) < los_probability(elevation, radio)
        eta = jnp.where(los, radio.eta_los_db, radio.eta_nlos_db)
        loss = fspl - gain_tr_dbi - radio.gain_bd_dbi + eta
    else:
        loss = mean_path_loss_db(distance_m, elevation, gain_tr_dbi, radio)
    return loss + radio.shadowing_db * jnp.asarray(shadowing_draw)


def power_gain(path_loss_db: ArrayLike) -> jnp.ndarray:
    """|h|^2 = 10^(-Lbar/10) [-] (docs/physics.md reading 2)."""
    return db_to_linear(-jnp.asarray(path_loss_db))
