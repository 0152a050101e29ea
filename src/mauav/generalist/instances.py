"""Layouts as the generalist sees them: padded instances, random training instances, and flown episodes.

A layout of K BDs is padded to a multiple of ``PAD`` BDs (:func:`padded_size`:
a few compiled shapes serve every K); padding is marked not ``real``, counts
as read from the start and is never chosen.
"""

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.env.core import initial_state
from mauav.env.layout import Layout, generate_layout
from mauav.exported import returnable
from mauav.generalist.sizes import PAD
from mauav.units import BITS_PER_MBIT


def padded_size(k: int, bucket: int = PAD) -> int:
    """The padded K of a layout of ``k`` BDs: the next multiple of ``bucket``."""
    return -(-int(k) // bucket) * bucket


class Instance(NamedTuple):
    """One layout as the generalist sees it, padded to a fixed K."""

    bd_xy_m: jax.Array  # [K, 2] BD positions [m] (padding: anywhere in the square)
    data_bits: jax.Array  # [K] S_k [bit]
    radius_m: jax.Array  # [K] readable radius r_k [m]
    real: jax.Array  # [K] bool: a BD, not padding
    start_xy_m: jax.Array  # [2] where the UAV starts [m]
    side_m: jax.Array  # [] L [m]
    xi_db: jax.Array  # [K] each BD's xi [dB], NaN: the radio's


@returnable  # an output of the policy's programs kept on disk (``mauav.exported``)
class Rollout(NamedTuple):
    """One flown episode (steps after the last read are padding: choice -1, hover NaN)."""

    mission_time_s: jax.Array  # []
    all_read: jax.Array  # [] bool
    log_prob: jax.Array  # [] sum of the log-probabilities of the choices made
    choice: jax.Array  # [T] BD chosen at each step, -1 after the end
    hover_xy_m: jax.Array  # [T, 2] hover point [m]
    pointing_rad: jax.Array  # [T, 2] the MA's initial (theta, phi) [rad]
    read_order: jax.Array  # [K] rank of each BD in the order of reading (the chosen BD first in its step);
    # padding and BDs never read rank last


def inst_layout(inst: "Instance") -> Layout:
    """The env's layout of an instance (its padding included)."""
    return Layout(bd_xy_m=inst.bd_xy_m, data_bits=inst.data_bits, xi_db=inst.xi_db)


def start_state(inst: "Instance"):
    """The env's state before the first step of an instance: at its start, its padding already read."""
    return initial_state(inst.start_xy_m, ~inst.real, inst_layout(inst))


def instance_from_layout(
    layout: Layout, radius_m: np.ndarray, config: Config, pad_to: int | None = None
) -> Instance:
    """A layout of K BDs as an :class:`Instance` padded to ``pad_to`` (>= K) BDs (device arrays)."""
    return jax.tree.map(jnp.asarray, host_instance(layout, radius_m, config, pad_to))


def host_instance(
    layout: Layout, radius_m: np.ndarray, config: Config, pad_to: int | None = None
) -> Instance:
    """:func:`instance_from_layout` as host (NumPy) arrays: the inputs of a batch stacked on the host and
    passed to a compiled program (a device array per field would run a small program each)."""
    k = layout.num_bds
    pad = k if pad_to is None else int(pad_to)
    if pad < k:
        raise ValueError(f"pad_to = {pad} is less than the layout's {k} BDs")
    sc = config.scenario
    xy = np.zeros((pad, 2), np.float32)
    xy[:k] = np.asarray(layout.bd_xy_m)
    xy[k:] = 0.5 * sc.side_m
    bits = np.full(pad, BITS_PER_MBIT, np.float32)
    bits[:k] = np.asarray(layout.data_bits)
    radius = np.full(pad, float(np.nanmin(radius_m)), np.float32)
    radius[:k] = radius_m
    xi = np.full(pad, np.nan, np.float32)
    if layout.xi_db is not None:
        xi[:k] = np.asarray(layout.xi_db)
    real = np.arange(pad) < k
    start = np.array([sc.start_x_m, sc.start_y_m], np.float32)
    return Instance(xy, bits, radius, real, start, np.float32(sc.side_m), xi)


def random_instances(
    key: jax.Array,
    count: int,
    k_pad: int,
    k_low: int,
    k_high: int,
    radius_m: float,
    gcfg: "GeneralistConfig",  # noqa: F821  (duck-typed: side_min_m, side_max_m)
    config: Config,
) -> Instance:
    """``count`` random training instances: K ~ U{k_low..k_high} (padded to k_pad), L ~ U[side_min, side_max],
    the start at a random corner; BDs and volumes as the paper draws them (:func:`generate_layout`)."""

    def one(key):
        k_layout, k_count, k_side, k_corner = jax.random.split(key, 4)
        side = jax.random.uniform(k_side, (), minval=gcfg.side_min_m, maxval=gcfg.side_max_m)
        scenario = dataclasses.replace(config.scenario, num_bds=k_pad, side_m=1.0)
        unit = generate_layout(k_layout, scenario)  # positions in the unit square
        n = jax.random.randint(k_count, (), k_low, k_high + 1)
        real = jnp.arange(k_pad) < n
        corner = jax.random.randint(k_corner, (), 0, 4)
        start = jnp.stack([corner % 2, corner // 2]).astype(jnp.float32) * side
        return Instance(
            unit.bd_xy_m * side,
            unit.data_bits,
            jnp.full(k_pad, radius_m, jnp.float32),
            real,
            start,
            side,
            jnp.full(k_pad, jnp.nan, jnp.float32),
        )

    return jax.vmap(one)(jax.random.split(key, count))
