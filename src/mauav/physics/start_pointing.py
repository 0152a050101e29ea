"""The MA's initial pointing at a hover point: the start with the least turning time.

At a hover point the antenna serves every readable BD in the configured order
(``physics.turn_order``, docs/physics.md reading 6) from its initial pointing
(theta_init, phi_init) of action (17). Starting pointed at one of those BDs
serves it with no turn; which one to start at changes the turning time of
eq. (13). The planners and the generalist policy start at the BD that gives
the least turning time: :func:`least_turning_start`.
"""

from functools import partial

import jax
import jax.numpy as jnp

from mauav.config import Config
from mauav.physics.antennas import AntennaModel
from mauav.physics.geometry import pointing_angles_rad


@partial(jax.jit, static_argnames="antenna")
def start_turn_times(xy: jax.Array, mask: jax.Array, bd: jax.Array, config: Config, antenna: AntennaModel):
    """(theta [K], phi [K] of each BD from ``xy`` [rad], [K] turning time [s] of serving ``mask``
    when starting pointed at each BD, inf for BDs outside ``mask``), by the antenna's model.

    ``phi`` is NaN for a BD directly below (no azimuth; starting there points straight down).
    """
    theta, phi = pointing_angles_rad(xy, bd, config.scenario.altitude_m)
    t = jax.vmap(lambda t0, p0: antenna.reorient(theta, phi, mask, t0, p0, config)[1])(theta, phi)
    return theta, phi, jnp.where(mask, t, jnp.inf)


def start_pointing(theta: jax.Array, phi: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The initial (theta, phi) [rad] towards a BD at elevation ``theta`` and pointing azimuth ``phi``
    (NaN for a BD directly below: then straight down, theta = pi / 2, phi = 0)."""
    below = jnp.isnan(phi)
    return jnp.where(below, 0.5 * jnp.pi, theta), jnp.where(below, 0.0, phi)


@partial(jax.jit, static_argnames="antenna")
def least_turning_start(
    xy: jax.Array, mask: jax.Array, bd: jax.Array, config: Config, antenna: AntennaModel
) -> tuple[jax.Array, jax.Array]:
    """The initial (theta, phi) [rad] at ``xy`` [2] pointed at the BD of ``mask`` [K] whose start gives the
    least turning time of serving all of ``mask`` (the first BD when ``mask`` is empty)."""
    theta, phi, t = start_turn_times(xy, mask, bd, config, antenna)
    least = jnp.argmin(t)
    return start_pointing(theta[least], phi[least])
