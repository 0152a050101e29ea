"""BD layouts: generated from a key, fixed from a seed, or read from a JSON file.

A layout is K BD positions in the square [0, L]^2 and their data volumes.
Positions are uniform in the square and volumes uniform in
[data_min_mbit, data_max_mbit] (paper Sec. IV).

Layout JSON schema (``mauav`` reads and writes exactly this)::

    {
      "side_m": 200.0,                      # optional; checked against the scenario's L
      "bds": [
        {"x_m": 12.5, "y_m": 80.0, "data_mbit": 0.31},
        {"x_m": 40.0, "y_m": 10.0, "data_mbit": 2.0, "xi_db": -6.0},
        ...                                  # K entries
      ]
    }

Each BD has its own data volume; ``xi_db`` (optional, per BD) is its own
backscatter efficiency xi_k [dB] (docs/physics.md reading 16): it changes the
power reaching the reader (C4) and the rate, so the BD's readable radius and
read time; a BD without it has the radio's xi.
"""

import math
import os
from pathlib import Path

import jax
import numpy as np
from flax import struct

from mauav.config import ConfigError, ScenarioParams
from mauav.exported import cached_jit, returnable
from mauav.fileio import read_document, write_json_atomic
from mauav.units import BITS_PER_MBIT


@returnable  # an output of programs kept on disk (``mauav.exported``)
@struct.dataclass
class Layout:
    """BD positions and data volumes of one episode: device arrays inside programs, NumPy float32 arrays
    once validated (``validate_layout``, ``load_layout``: they enter each program as inputs)."""

    bd_xy_m: jax.Array | np.ndarray  # [K, 2] BD ground positions [m]
    data_bits: jax.Array | np.ndarray  # [K] data volume S_k [bit]
    xi_db: jax.Array | np.ndarray | None = None
    """[K] each BD's own backscatter efficiency xi_k [dB] (NaN: the radio's); None: all the radio's."""

    @property
    def num_bds(self) -> int:
        return int(self.bd_xy_m.shape[-2])


class LayoutError(ConfigError):
    """A layout file or array is invalid (one-line message)."""


def generate_layout(key: jax.Array, scenario: ScenarioParams) -> Layout:
    """Draw a layout: positions ~ U([0, L]^2), S_k ~ U[min, max] Mbit. jit-safe."""
    k_pos, k_data = jax.random.split(key)
    k = scenario.num_bds
    xy = jax.random.uniform(k_pos, (k, 2), minval=0.0, maxval=scenario.side_m)
    mbit = jax.random.uniform(k_data, (k,), minval=scenario.data_min_mbit, maxval=scenario.data_max_mbit)
    return Layout(bd_xy_m=xy, data_bits=mbit * BITS_PER_MBIT)


XI_RANGE_DB = (-100.0, 0.0)
"""A BD's own xi [dB]: a passive tag returns at most what it receives (xi <= 1)."""

MAX_SEED = 2**32 - 1
"""Layout seeds are 32-bit (JAX's PRNG key); larger ones would wrap round to smaller ones."""


def layout_from_seed(seed: int, scenario: ScenarioParams) -> Layout:
    """The fixed layout of integer ``seed`` in [0, 2^32 - 1] (the same on every machine)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= int(seed) <= MAX_SEED:
        raise LayoutError(f"layout seed = {seed!r} is invalid: allowed is an integer in [0, {MAX_SEED}]")
    return _layout_of_seed(np.uint32(seed), scenario)


@cached_jit
def _layout_of_seed(seed: jax.Array, scenario: ScenarioParams) -> Layout:
    """``generate_layout`` of ``PRNGKey(seed)`` as one program (kept between processes; bit for bit the
    layout drawn step by step)."""
    return generate_layout(jax.random.PRNGKey(seed), scenario)


_MAX_BITS = float(np.finfo(np.float32).max)
"""The largest data volume [bit] the simulator's float32 arrays hold."""


def validate_layout(layout: Layout, scenario: ScenarioParams, source: str = "layout") -> Layout:
    """Check shapes, the square and the volumes; return the layout as float32 arrays."""
    xy = np.asarray(layout.bd_xy_m, dtype=np.float64)
    bits = np.asarray(layout.data_bits, dtype=np.float64)
    k = scenario.num_bds
    if xy.shape != (k, 2) or bits.shape != (k,):
        raise LayoutError(
            f"{source}: has {xy.shape[0] if xy.ndim else 0} BDs, the scenario needs num_bds = {k}"
        )
    xi = None if layout.xi_db is None else np.asarray(layout.xi_db, dtype=np.float64)
    if xi is not None:
        if xi.shape != (k,):
            raise LayoutError(f"{source}: xi_db has shape {xi.shape}, the scenario needs ({k},)")
        lo, hi = XI_RANGE_DB
        bad_xi = np.flatnonzero(~np.isnan(xi) & ~((xi >= lo) & (xi <= hi)))
        if bad_xi.size:
            i = int(bad_xi[0])
            raise LayoutError(
                f"{source}: BD {i} has xi_db = {xi[i]:g}; allowed is a number in [{lo:g}, {hi:g}] dB"
            )
    if not (np.isfinite(xy).all() and np.isfinite(bits).all()):
        raise LayoutError(f"{source}: positions and volumes must be finite numbers")
    side = float(scenario.side_m)
    outside = np.flatnonzero((xy < 0).any(axis=1) | (xy > side).any(axis=1))
    if outside.size:
        i = int(outside[0])
        raise LayoutError(
            f"{source}: BD {i} at ({xy[i, 0]:g}, {xy[i, 1]:g}) m is outside the square [0, {side:g}]^2"
        )
    bad = np.flatnonzero((bits <= 0) | (bits > _MAX_BITS))
    if bad.size:
        i = int(bad[0])
        raise LayoutError(
            f"{source}: BD {i} has data volume {bits[i] / BITS_PER_MBIT:g} Mbit; allowed is > 0 and at most "
            f"{_MAX_BITS / BITS_PER_MBIT:.3g} Mbit (float32's range in bits)"
        )
    # host arrays (float32 as the env computes): a device op per array would run a small program each
    return Layout(
        bd_xy_m=np.asarray(xy, np.float32),
        data_bits=np.asarray(bits, np.float32),
        xi_db=None if xi is None else np.asarray(xi, np.float32),
    )


def layout_to_json(layout: Layout, side_m: float) -> dict:
    """The JSON document of ``layout`` (schema in the module docstring)."""
    xy = np.asarray(layout.bd_xy_m, dtype=np.float64)
    mbit = np.asarray(layout.data_bits, dtype=np.float64) / BITS_PER_MBIT
    bds = [
        {"x_m": float(x), "y_m": float(y), "data_mbit": float(m)} for (x, y), m in zip(xy, mbit, strict=True)
    ]
    if layout.xi_db is not None:
        for bd, xi in zip(bds, np.asarray(layout.xi_db, dtype=np.float64), strict=True):
            if not np.isnan(xi):
                bd["xi_db"] = float(xi)
    return {"side_m": float(side_m), "bds": bds}


def layout_fingerprint(layout: Layout) -> str:
    """A short hash of the BDs (positions, data volumes, per-BD xi), recorded in a plan file so that a
    plan is flown only on the layout it was planned for. Taken over float32 values, so a layout from a
    seed and the same layout read back from its file agree."""
    import hashlib

    k = layout.num_bds
    xi = np.full(k, np.nan) if layout.xi_db is None else np.asarray(layout.xi_db, np.float64)
    parts = (
        np.asarray(layout.bd_xy_m, np.float32).reshape(k, 2),
        np.asarray(layout.data_bits, np.float32).reshape(k),
        np.where(np.isnan(xi), np.float32(0.0), xi).astype(np.float32),
        np.isnan(xi),
    )
    digest = hashlib.sha256(b"".join(np.ascontiguousarray(p).tobytes() for p in parts))
    return digest.hexdigest()[:16]


def save_layout(layout: Layout, path: str | os.PathLike[str], side_m: float) -> None:
    """Write ``layout`` as JSON, atomically."""
    write_json_atomic(path, layout_to_json(layout, side_m))


def load_layout(path: str | os.PathLike[str], scenario: ScenarioParams) -> Layout:
    """Read and validate a layout file; any problem is one :class:`LayoutError` line."""
    source = f"layout file {str(Path(path))!r}"
    doc = read_document(path, "layout file", LayoutError)
    if not isinstance(doc, dict) or not isinstance(doc.get("bds"), list):
        raise LayoutError(f"{source}: missing field 'bds' (a list of {{x_m, y_m, data_mbit}})")
    unknown = sorted(set(doc) - set(LAYOUT_FIELDS))
    if unknown:
        raise LayoutError(f"{source}: unknown field {unknown[0]!r} (allowed: {', '.join(LAYOUT_FIELDS)})")
    side = doc.get("side_m")
    if side is not None and (not _is_number(side) or not 0 < float(side) < math.inf):
        raise LayoutError(f"{source}: side_m = {side!r} is invalid: allowed is a finite number > 0")
    if side is not None and not math.isclose(float(side), float(scenario.side_m)):
        raise LayoutError(f"{source}: side_m = {side} but the scenario has side_m = {scenario.side_m}")
    rows = []
    for i, bd in enumerate(doc["bds"]):
        missing = [f for f in ("x_m", "y_m", "data_mbit") if not isinstance(bd, dict) or f not in bd]
        if missing:
            raise LayoutError(f"{source}: BD {i} is missing field {missing[0]!r}")
        unknown = sorted(set(bd) - set(BD_FIELDS))
        if unknown:
            raise LayoutError(
                f"{source}: BD {i} has unknown field {unknown[0]!r} (allowed: {', '.join(BD_FIELDS)})"
            )
        for name in BD_FIELDS:
            if name in bd and not _is_number(bd[name]):
                raise LayoutError(
                    f"{source}: BD {i} has {name} = {_short(bd[name])}: allowed is a finite number"
                )
        rows.append([float(bd[f]) if f in bd else math.nan for f in BD_FIELDS])
    arr = np.asarray(rows, dtype=np.float64).reshape(-1, len(BD_FIELDS))
    xi = arr[:, 3] if np.isfinite(arr[:, 3]).any() else None
    layout = Layout(bd_xy_m=arr[:, :2], data_bits=arr[:, 2] * BITS_PER_MBIT, xi_db=xi)
    return validate_layout(layout, scenario, source)


BD_FIELDS = ("x_m", "y_m", "data_mbit", "xi_db")
"""The fields of one BD in a layout file (``xi_db`` optional)."""
LAYOUT_FIELDS = ("side_m", "bds")
"""The top-level fields of a layout file (``side_m`` optional); any other is refused (a typo such as
``side`` would otherwise be silently ignored)."""


def _is_number(value: object) -> bool:
    """A finite JSON number (not a bool; an integer beyond float's range is not finite)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
