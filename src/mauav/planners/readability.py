"""Who can be read from where: C4 and C5 on a hover point x BD matrix (physics, not a radius)."""

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.physics.backscatter import meets_sensitivity
from mauav.physics.channel import mean_path_loss_db
from mauav.physics.geometry import distance_3d_m, elevation_rad, horizontal_distance_m
from mauav.physics.link import antenna_gain_dbi


@jax.jit
def _readable_rows(points: jax.Array, bd_xy: jax.Array, gain_dbi: jax.Array, config: Config) -> jax.Array:
    h = config.scenario.altitude_m
    d = horizontal_distance_m(points[:, None, :], bd_xy[None])
    loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain_dbi, config.radio)
    return meets_sensitivity(loss, config.radio)


def readable_matrix(points: np.ndarray, bd_xy: np.ndarray, config: Config, antenna: str) -> np.ndarray:
    """[P, K] bool: BD k meets C4 and C5 from hover point p (physics, not a radius)."""
    points = np.asarray(points, dtype=np.float32).reshape(-1, 2)
    gain = jnp.float32(antenna_gain_dbi(config, antenna))
    bd = jnp.asarray(bd_xy, jnp.float32)
    out = []
    for i in range(0, len(points), 4096):
        block = points[i : i + 4096]
        size = 64 if len(block) <= 64 else 4096  # two padded shapes: no recompilation per call
        padded = np.zeros((size, 2), np.float32)
        padded[: len(block)] = block
        out.append(np.asarray(_readable_rows(jnp.asarray(padded), bd, gain, config))[: len(block)])
    return np.concatenate(out) if out else np.zeros((0, len(bd_xy)), bool)
