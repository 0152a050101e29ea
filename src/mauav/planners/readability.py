"""Who can be read from where, and at what rate: C4, C5 and eqs. (9)-(10) on a point x BD matrix (physics, not a radius)."""

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.physics.antennas import AntennaModel, get_antenna
from mauav.physics.backscatter import data_rate_bps, meets_sensitivity
from mauav.physics.channel import mean_path_loss_db
from mauav.physics.geometry import distance_3d_m, elevation_rad, horizontal_distance_m


@jax.jit
def _link_rows(points: jax.Array, bd_xy: jax.Array, gain_dbi: jax.Array, config: Config, xi_db: jax.Array):
    h = config.scenario.altitude_m
    d = horizontal_distance_m(points[:, None, :], bd_xy[None])
    loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain_dbi, config.radio)
    return meets_sensitivity(loss, config.radio, xi_db), data_rate_bps(loss, config.radio, xi_db)


def link_matrix(
    points: np.ndarray,
    bd_xy: np.ndarray,
    config: Config,
    antenna: str | AntennaModel,
    xi_db: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """([P, K] bool: BD k meets C4 and C5 from point p, [P, K] rate R_k [bit/s] from there).

    ``xi_db`` [K]: each BD's own xi (NaN or None: the radio's; a layout's ``xi_db``).
    """
    points = np.asarray(points, dtype=np.float32).reshape(-1, 2)
    gain = jnp.float32(get_antenna(antenna).gain_dbi(config))
    bd = jnp.asarray(bd_xy, jnp.float32)
    xi = jnp.full(len(bd_xy), jnp.nan, jnp.float32) if xi_db is None else jnp.asarray(xi_db, jnp.float32)
    oks, rates = [], []
    for i in range(0, len(points), 4096):
        block = points[i : i + 4096]
        size = 64 if len(block) <= 64 else 4096  # two padded shapes: no recompilation per call
        padded = np.zeros((size, 2), np.float32)
        padded[: len(block)] = block
        ok, rate = _link_rows(jnp.asarray(padded), bd, gain, config, xi)
        oks.append(np.asarray(ok)[: len(block)])
        rates.append(np.asarray(rate, np.float64)[: len(block)])
    if not oks:
        return np.zeros((0, len(bd_xy)), bool), np.zeros((0, len(bd_xy)))
    return np.concatenate(oks), np.concatenate(rates)


def readable_matrix(
    points: np.ndarray,
    bd_xy: np.ndarray,
    config: Config,
    antenna: str | AntennaModel,
    xi_db: np.ndarray | None = None,
) -> np.ndarray:
    """[P, K] bool: BD k meets C4 and C5 from hover point p (physics, not a radius)."""
    return link_matrix(points, bd_xy, config, antenna, xi_db)[0]
