"""The layout seed ranges the generalist is trained, selected and measured on, defined once.

Each range is a block of ``layout_from_seed`` seeds that no other use draws from: training draws its
layouts from JAX keys (``fold_in(seed, step)``), never from these; its validation layouts (the
greedy mission in ``metrics``) are the first ``eval_layouts`` of ``validation``; the benchmark's
cells (``benchmarks/generalist.py``) are the first ``n`` of ``benchmark``, and choosing among
weights files (its ``--select``) uses ``selection``, so a network is never chosen on the layouts it
is then measured on.
"""

from mauav.config import ConfigError

SEED_RANGES: dict[str, tuple[int, int]] = {
    "validation": (900_000, 1_000_000),
    "benchmark": (2_000_000, 3_000_000),
    "selection": (3_000_000, 4_000_000),
}
"""Name -> [first, stop) of each range; the ranges are disjoint."""


def layout_seeds(name: str, n: int) -> list[int]:
    """The first ``n`` layout seeds of range ``name`` (one :class:`ConfigError` line beyond its end)."""
    if name not in SEED_RANGES:
        raise ConfigError(f"seed range = {name!r} is invalid: allowed is one of {', '.join(SEED_RANGES)}")
    first, stop = SEED_RANGES[name]
    if not 0 <= n <= stop - first:
        raise ConfigError(f"{n} layouts of the {name} seed range is invalid: it holds {stop - first}")
    return list(range(first, first + n))
