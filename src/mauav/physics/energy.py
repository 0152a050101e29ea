"""Mission energy from its parts (paper Sec. II-E, constraint C6; docs/physics.md reading 13)::

E = P_f(v_u) T_f + P_f(0) (T_BC + T_MA) + P_BC T_BC + sum_turns E_MA.
"""

from typing import NamedTuple

import jax.numpy as jnp
from jax.typing import ArrayLike

from mauav.config import Config
from mauav.physics.propulsion import hover_power_w, propulsion_power_w


class MissionEnergy(NamedTuple):
    """Energy by part [J], in the order of :data:`mauav.physics.parts.ENERGY_PARTS`."""

    flight_j: jnp.ndarray
    hover_j: jnp.ndarray
    comm_j: jnp.ndarray
    ma_j: jnp.ndarray


def mission_energy(
    fly_time_s: ArrayLike,
    read_time_s: ArrayLike,
    ma_time_s: ArrayLike,
    ma_turn_energy_j: ArrayLike,
    config: Config,
) -> MissionEnergy:
    """Energy of flying ``fly_time_s`` at v_u and hovering while reading and turning [J]."""
    flight = propulsion_power_w(config.scenario.speed_m_s, config.rotor) * fly_time_s
    hover = hover_power_w(config.rotor) * (jnp.asarray(read_time_s) + ma_time_s)
    comm = config.radio.reader_power_w * jnp.asarray(read_time_s)
    return MissionEnergy(
        jnp.asarray(flight), jnp.asarray(hover), jnp.asarray(comm), jnp.asarray(ma_turn_energy_j)
    )
