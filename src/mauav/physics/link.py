"""Link-budget analysis: what a configuration implies for each antenna.

The coverage radius is the largest horizontal distance at which constraints
C4 (reader sensitivity) and C5 (BD sensitivity) both hold with the antenna
pointed at the BD. It is found on a 1 cm grid and refined inside the last
grid cell, so it is accurate to about 1e-5 m.
"""

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.exported import cached_jit
from mauav.physics.antennas import AntennaModel, get_antenna
from mauav.physics.backscatter import (
    backscatter_efficiency_db,
    bd_received_power_dbm,
    data_rate_bps,
    reader_received_power_dbm,
    snr_db,
)
from mauav.physics.channel import mean_path_loss_db
from mauav.physics.geometry import distance_3d_m, elevation_rad
from mauav.physics.propulsion import hover_power_w, propulsion_power_w

RATE_DISTANCES_M = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0)
"""Horizontal distances [m] at which the report gives the rate."""

_SEARCH_LIMIT_M = 5000.0
_GRID_STEP_M = 0.01


@dataclasses.dataclass(frozen=True)
class LinkBudget:
    """The link budget of one antenna under one configuration (SI units unless named)."""

    antenna: str
    gain_dbi: float
    xi_db: float
    coverage_radius_m: float | None
    """Largest horizontal distance where C4 and C5 hold; None if nothing is readable at all."""
    binding_constraint: str
    """'C4' or 'C5': the one that fails first beyond the radius (or already at 0 m)."""
    contiguous: bool
    """True when every distance below the radius is readable too."""
    reader_power_at_0m_dbm: float
    bd_power_at_0m_dbm: float
    snr_at_0m_db: float
    c4_margin_at_0m_db: float
    c5_margin_at_0m_db: float
    rates_bps: dict[float, float]
    readable: dict[float, bool]
    hover_power_w: float
    cruise_power_w: float
    cruise_speed_m_s: float

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["rates_bps"] = {f"{d:g}": r for d, r in self.rates_bps.items()}
        out["readable"] = {f"{d:g}": r for d, r in self.readable.items()}
        return out


@cached_jit(static_argnames=("config", "xi_db"))
def _link_on_grid(
    d: jax.Array, gain_dbi: jax.Array, config: Config, xi_db: float | None
) -> tuple[jax.Array, jax.Array, jax.Array]:
    h = config.scenario.altitude_m
    loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain_dbi, config.radio)
    c4 = reader_received_power_dbm(loss, config.radio, xi_db) - config.radio.reader_sensitivity_dbm
    c5 = bd_received_power_dbm(loss, config.radio) - config.radio.bd_sensitivity_dbm
    return c4, c5, data_rate_bps(loss, config.radio, xi_db)


def link_on_grid(
    horizontal_m: np.ndarray, gain_dbi: float, config: Config, xi_db: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(C4 margin [dB], C5 margin [dB], rate R_k [bit/s], eq. (7)) at horizontal distances [m] under the
    mean channel: one compiled program (kept between processes, ``mauav.exported``), not a few dozen small
    ones."""
    d = np.asarray(horizontal_m, dtype=np.float32)  # host arrays: no small device programs
    c4, c5, rate = _link_on_grid(d, np.float32(gain_dbi), config, None if xi_db is None else float(xi_db))
    return np.asarray(c4), np.asarray(c5), np.asarray(rate)


def _margins_db(
    horizontal_m: np.ndarray, gain_dbi: float, config: Config, xi_db: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(C4, C5) margins [dB] at horizontal distances [m] (:func:`link_on_grid`)."""
    c4, c5, _ = link_on_grid(horizontal_m, gain_dbi, config, xi_db)
    return c4, c5


def coverage_radius_m(
    config: Config, antenna: str | AntennaModel, xi_db: float | None = None
) -> tuple[float | None, str, bool]:
    """(radius [m] or None, binding constraint, contiguous) for ``antenna`` (a name or a model).

    ``xi_db``: a BD's own xi [dB] (None or NaN: the radio's, docs/physics.md reading 16). A pure function
    of its arguments, computed once per process for each.
    """
    if xi_db is not None and np.isnan(xi_db):
        xi_db = None
    return _coverage_radius(config, get_antenna(antenna), None if xi_db is None else float(xi_db))


@functools.lru_cache(maxsize=256)
def _coverage_radius(
    config: Config, antenna: AntennaModel, xi_db: float | None
) -> tuple[float | None, str, bool]:
    gain = antenna.gain_dbi(config)
    grid = np.arange(0.0, _SEARCH_LIMIT_M + _GRID_STEP_M, _GRID_STEP_M)
    c4, c5 = _margins_db(grid, gain, config, xi_db)
    ok = (c4 >= 0) & (c5 >= 0)
    if not ok.any():
        return None, "C4" if c4[0] < 0 else "C5", True
    last = int(np.flatnonzero(ok)[-1])
    contiguous = bool(ok[: last + 1].all())
    if last == len(grid) - 1:
        return float(grid[-1]), "none within the search limit", contiguous
    fine = np.linspace(grid[last], grid[last + 1], 1001)
    f4, f5 = _margins_db(fine, gain, config, xi_db)
    fine_ok = (f4 >= 0) & (f5 >= 0)
    idx = int(np.flatnonzero(fine_ok)[-1]) if fine_ok.any() else 0
    beyond = min(idx + 1, len(fine) - 1)
    binding = "C4" if f4[beyond] < 0 else "C5"
    return float(fine[idx]), binding, contiguous


def xi_groups(xi_db: np.ndarray | None, num_bds: int) -> list[tuple[float | None, np.ndarray]]:
    """The BDs grouped by their own xi [dB]: (xi, or None for the radio's; [K] bool mask) per group.

    NaN in ``xi_db`` (or ``xi_db`` None) means the radio's xi (docs/physics.md reading 16).
    """
    xi = np.full(num_bds, np.nan) if xi_db is None else np.asarray(xi_db, np.float64)
    keys = np.where(np.isnan(xi), np.inf, xi)  # NaN: the radio's xi, one group
    return [(None if np.isinf(v) else float(v), keys == v) for v in np.unique(keys)]


def bd_radii_m(
    config: Config, antenna: str | AntennaModel, xi_db: np.ndarray | None, num_bds: int
) -> tuple[np.ndarray, bool]:
    """([K] coverage radius [m] of each BD, NaN where it is never readable; all contiguous).

    BDs with the same xi share one radius (one search per distinct value);
    ``xi_db`` None: every BD has the radio's radius.
    """
    radii = np.full(num_bds, np.nan)
    contiguous = True
    for xi, group in xi_groups(xi_db, num_bds):
        radius, _, cont = coverage_radius_m(config, antenna, xi)
        contiguous &= cont
        radii[group] = np.nan if radius is None else radius
    return radii, contiguous


def readable_radii_m(
    config: Config, antenna: str | AntennaModel, xi_db: np.ndarray | None, num_bds: int
) -> tuple[np.ndarray, bool]:
    """:func:`bd_radii_m`, refusing (one-line ValueError) a configuration where some BD is never readable."""
    radii, contiguous = bd_radii_m(config, antenna, xi_db, num_bds)
    label = get_antenna(antenna).label
    if np.isnan(radii).all():
        raise ValueError(
            f"the {label} can read no BD at all under this configuration (see mauav link-budget)"
        )
    if np.isnan(radii).any():
        i = int(np.flatnonzero(np.isnan(radii))[0])
        raise ValueError(
            f"the {label} cannot read BD {i} (its xi_db = {xi_db[i]:g} dB) from anywhere under "
            "this configuration (see mauav link-budget --layout)"
        )
    return radii, contiguous


def link_budget(config: Config, antenna: str | AntennaModel) -> LinkBudget:
    """The link budget of ``antenna`` (a registered name or a model) under ``config``."""
    model = get_antenna(antenna)
    gain = model.gain_dbi(config)
    radius, binding, contiguous = coverage_radius_m(config, model)
    d = jnp.asarray(RATE_DISTANCES_M, dtype=jnp.float32)
    h = config.scenario.altitude_m
    loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain, config.radio)
    rates = np.asarray(data_rate_bps(loss, config.radio))
    c4, c5 = _margins_db(np.asarray(RATE_DISTANCES_M), gain, config)
    ok = (c4 >= 0) & (c5 >= 0)
    return LinkBudget(
        antenna=model.name,
        gain_dbi=float(gain),
        xi_db=float(backscatter_efficiency_db(config.radio)),
        coverage_radius_m=radius,
        binding_constraint=binding,
        contiguous=contiguous,
        reader_power_at_0m_dbm=float(reader_received_power_dbm(loss[0], config.radio)),
        bd_power_at_0m_dbm=float(bd_received_power_dbm(loss[0], config.radio)),
        snr_at_0m_db=float(snr_db(loss[0], config.radio)),
        c4_margin_at_0m_db=float(c4[0]),
        c5_margin_at_0m_db=float(c5[0]),
        rates_bps={dist: float(r) for dist, r in zip(RATE_DISTANCES_M, rates, strict=True)},
        readable={dist: bool(o) for dist, o in zip(RATE_DISTANCES_M, ok, strict=True)},
        hover_power_w=float(hover_power_w(config.rotor)),
        cruise_power_w=float(propulsion_power_w(config.scenario.speed_m_s, config.rotor)),
        cruise_speed_m_s=float(config.scenario.speed_m_s),
    )
