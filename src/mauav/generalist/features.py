"""What the network sees of a layout and of the UAV's state, and where its offset puts the hover point."""

import jax
import jax.numpy as jnp

from mauav.generalist.instances import Instance
from mauav.units import BITS_PER_MBIT


def static_features(inst: Instance, bd_xy: jax.Array) -> jax.Array:
    """[K, 4] features of BDs at ``bd_xy`` (in the symmetry's frame)."""
    side = inst.side_m
    return jnp.concatenate(
        [bd_xy / side, (inst.radius_m / side)[:, None], (inst.data_bits / BITS_PER_MBIT)[:, None]], axis=1
    )


def dynamic_features(inst: Instance, bd_xy: jax.Array, uav: jax.Array, read: jax.Array) -> jax.Array:
    """[K, 5] features of each BD seen from the UAV at ``uav`` (both in the symmetry's frame)."""
    side = inst.side_m
    delta = bd_xy - uav
    d = jnp.sqrt(jnp.sum(delta * delta, axis=-1))
    beyond = jnp.clip((d - inst.radius_m) / inst.radius_m, -1.0, 10.0)
    return jnp.concatenate([delta / side, (d / side)[:, None], beyond[:, None], read[:, None]], axis=1)


def hover_point(
    centre: jax.Array, uav: jax.Array, radius: jax.Array, z: jax.Array, share: float
) -> jax.Array:
    """q = c + s r w(z) in the frame (e1 from the BD towards the UAV, e2 = e1 turned by +90 degrees)."""
    delta = uav - centre
    norm = jnp.sqrt(jnp.sum(delta * delta))
    e1 = jnp.where(norm > 1e-6, delta / jnp.maximum(norm, 1e-6), jnp.array([1.0, 0.0]))
    e2 = jnp.stack([-e1[1], e1[0]])
    length = jnp.sqrt(jnp.sum(z * z))
    w = z * jnp.tanh(length) / jnp.maximum(length, 1e-6)
    return centre + share * radius * (w[0] * e1 + w[1] * e2)
