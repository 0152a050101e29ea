"""UAV-BD geometry (paper Sec. II-A, eqs. (1)-(2) and the distance r_k of eq. (6))."""

import jax.numpy as jnp
from jax.typing import ArrayLike

TWO_PI = 2.0 * jnp.pi

BELOW_M = 1e-3
"""A BD closer than this horizontally [m] is directly below the UAV: its azimuth is undefined
(docs/physics.md reading 6)."""


def horizontal_distance_m(uav_xy_m: ArrayLike, bd_xy_m: ArrayLike) -> jnp.ndarray:
    """d_k [m]: horizontal UAV-BD distance; positions [..., 2] broadcast against each other.

    Its gradient at d = 0 is 0, not NaN (sqrt's slope there is infinite), so a mission time differentiated
    through hover points stays finite when a point coincides with the UAV or a BD."""
    delta = jnp.asarray(bd_xy_m) - jnp.asarray(uav_xy_m)
    squared = jnp.sum(delta * delta, axis=-1)
    positive = squared > 0.0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, squared, 1.0)), 0.0)


def distance_3d_m(horizontal_m: ArrayLike, altitude_m: ArrayLike) -> jnp.ndarray:
    """r_k = sqrt(d_k^2 + H^2) [m] (Sec. II-B)."""
    d = jnp.asarray(horizontal_m)
    return jnp.sqrt(d * d + jnp.asarray(altitude_m) ** 2)


def elevation_rad(horizontal_m: ArrayLike, altitude_m: ArrayLike) -> jnp.ndarray:
    """theta_k = atan(H / d_k) [rad] in (0, pi/2], eq. (1); pi/2 straight below the UAV."""
    return jnp.arctan2(jnp.asarray(altitude_m), jnp.asarray(horizontal_m))


def pointing_azimuth_rad(horizontal_m: ArrayLike, azimuth: ArrayLike) -> jnp.ndarray:
    """The azimuth [rad] the antenna turns to: NaN (undefined, any azimuth will do) for a BD directly below.

    Turning to a BD within ``BELOW_M`` horizontally costs only the elevation
    change, so the arrival point's float32 noise cannot change the turning time.
    """
    return jnp.where(jnp.asarray(horizontal_m) < BELOW_M, jnp.nan, jnp.asarray(azimuth))


def azimuth_rad(uav_xy_m: ArrayLike, bd_xy_m: ArrayLike) -> jnp.ndarray:
    """phi_k = atan2(dy, dx) mod 2 pi [rad] in [0, 2 pi), eq. (2) (docs/physics.md reading 6)."""
    delta = jnp.asarray(bd_xy_m) - jnp.asarray(uav_xy_m)
    phi = jnp.arctan2(delta[..., 1], delta[..., 0])
    return jnp.mod(phi, TWO_PI)


def pointing_angles_rad(uav_xy_m: ArrayLike, bd_xy_m: ArrayLike, altitude_m: ArrayLike):
    """(theta_k, phi_k) [rad]: the elevation (eq. (1)) and the pointing azimuth (NaN directly below) of each BD
    at ``bd_xy_m`` [..., 2] seen from ``uav_xy_m``: where the MA points to serve it."""
    d = horizontal_distance_m(uav_xy_m, bd_xy_m)
    return elevation_rad(d, altitude_m), pointing_azimuth_rad(d, azimuth_rad(uav_xy_m, bd_xy_m))
