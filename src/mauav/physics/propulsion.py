"""Rotary-wing propulsion power (paper eqs. (11)-(12); Zeng, Xu & Zhang 2019)::

P_f(v) = P0 (1 + 3 v^2 / v_tip^2)
       + P1 (sqrt(1 + v^4 / (4 v0^4)) - v^2 / (2 v0^2))^(1/2)
       + Xi rho s A v^3 / 2,
P0 = (mu / 8) rho s A omega^3 R^3   (s included by default, docs/physics.md reading 5),
P1 = (1 + iota) W^(3/2) / sqrt(2 rho A).
"""

import jax.numpy as jnp
from jax.typing import ArrayLike

from mauav.config import RotorParams


def blade_profile_power_w(rotor: RotorParams) -> jnp.ndarray:
    """P0 [W]: blade profile power in hover (about 14.7 W with s, 118.2 W without)."""
    p0 = rotor.profile_drag / 8.0 * rotor.air_density_kg_m3 * rotor.disc_area_m2
    p0 = p0 * (rotor.blade_angular_velocity_rad_s * rotor.radius_m) ** 3
    if rotor.p0_includes_solidity:
        p0 = p0 * rotor.solidity
    return jnp.asarray(p0)


def induced_power_w(rotor: RotorParams) -> jnp.ndarray:
    """P1 [W]: induced power in hover (about 41.6 W)."""
    return jnp.asarray(
        (1.0 + rotor.induced_power_factor)
        * rotor.weight_n**1.5
        / jnp.sqrt(2.0 * rotor.air_density_kg_m3 * rotor.disc_area_m2)
    )


def propulsion_power_w(speed_m_s: ArrayLike, rotor: RotorParams) -> jnp.ndarray:
    """P_f(v) [W] at horizontal speed v [m/s] (eq. (11))."""
    v = jnp.asarray(speed_m_s, dtype=jnp.float32)
    v2 = v * v
    v0_2 = rotor.induced_velocity_m_s**2
    profile = blade_profile_power_w(rotor) * (1.0 + 3.0 * v2 / rotor.tip_speed_m_s**2)
    induced = induced_power_w(rotor) * jnp.sqrt(
        jnp.sqrt(1.0 + v2 * v2 / (4.0 * v0_2 * v0_2)) - v2 / (2.0 * v0_2)
    )
    parasite = (
        0.5
        * rotor.fuselage_drag_ratio
        * rotor.air_density_kg_m3
        * rotor.solidity
        * rotor.disc_area_m2
        * v
        * v2
    )
    return profile + induced + parasite


def hover_power_w(rotor: RotorParams) -> jnp.ndarray:
    """P_f(0) = P0 + P1 [W] (about 56.3 W by default, 159.7 W with the literal P0)."""
    return blade_profile_power_w(rotor) + induced_power_w(rotor)
