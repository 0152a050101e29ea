"""Movable-antenna reorientation time and energy (paper Sec. II-D, eqs. (13)-(14)).

One turn from (theta_prev, phi_prev) to (theta_k, phi_k) takes::

    t_MA = max(|dtheta| / v_theta, |dphi| / v_phi)            [s]
    E_MA = (P_base + zeta |dtheta| + kappa |dphi|) t_MA        [J]

|dphi| is taken as printed (up to 2 pi) unless ``ma.azimuth_wrap`` (docs/physics.md reading 6).
"""

import jax.numpy as jnp
from jax.typing import ArrayLike

from mauav.config import MAParams

TWO_PI = 2.0 * jnp.pi


def turn_angles_rad(
    theta_from: ArrayLike, phi_from: ArrayLike, theta_to: ArrayLike, phi_to: ArrayLike, ma: MAParams
) -> tuple[jnp.ndarray, jnp.ndarray]:
    """(|dtheta|, |dphi|) [rad] of one turn; |dphi| <= pi when ``ma.azimuth_wrap``.

    An undefined azimuth (NaN: a BD directly below, or a pointing straight down)
    costs no azimuth change (docs/physics.md reading 6).
    """
    phi_from, phi_to = jnp.asarray(phi_from), jnp.asarray(phi_to)
    d_theta = jnp.abs(jnp.asarray(theta_to) - jnp.asarray(theta_from))
    undefined = jnp.isnan(phi_to) | jnp.isnan(phi_from)
    # the NaN is replaced before abs, not after: a NaN slope (0 x sign(NaN)) would reach the defined azimuth
    d_phi = jnp.abs(jnp.where(undefined, 0.0, phi_to - phi_from))
    if ma.azimuth_wrap:
        d_phi = jnp.minimum(d_phi, TWO_PI - d_phi)
    return d_theta, d_phi


def reorientation_time_s(d_theta: ArrayLike, d_phi: ArrayLike, ma: MAParams) -> jnp.ndarray:
    """t_MA = max(|dtheta| / v_theta, |dphi| / v_phi) [s]."""
    return jnp.maximum(jnp.asarray(d_theta) / ma.elev_speed_rad_s, jnp.asarray(d_phi) / ma.azim_speed_rad_s)


def reorientation_energy_j(d_theta: ArrayLike, d_phi: ArrayLike, ma: MAParams) -> jnp.ndarray:
    """E = (P_base + zeta |dtheta| + kappa |dphi|) t_MA [J]; zero for no turn."""
    power_w = ma.base_power_w + ma.zeta_w_per_rad * d_theta + ma.kappa_w_per_rad * d_phi
    return power_w * reorientation_time_s(d_theta, d_phi, ma)
