"""Interquartile mean with a percentile-bootstrap 95% interval (the rliable recommendation)."""

import numpy as np


def iqm(values: np.ndarray) -> float:
    """Mean of the middle 50% (the interquartile mean); the plain mean below 4 values."""
    x = np.sort(np.asarray(values, dtype=np.float64).ravel())
    n = len(x)
    if n == 0:
        return float("nan")
    if n < 4:
        return float(x.mean())
    lo, hi = int(np.floor(0.25 * n)), int(np.ceil(0.75 * n))
    return float(x[lo:hi].mean())


def bootstrap_interval(
    values: np.ndarray, reps: int = 2000, level: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap interval of the IQM over ``values``."""
    x = np.asarray(values, dtype=np.float64).ravel()
    if len(x) == 0:
        return float("nan"), float("nan")
    if len(x) == 1:
        return float(x[0]), float(x[0])
    rng = np.random.default_rng(seed)
    stats = np.array([iqm(rng.choice(x, size=len(x), replace=True)) for _ in range(reps)])
    alpha = (1.0 - level) / 2.0
    return float(np.quantile(stats, alpha)), float(np.quantile(stats, 1.0 - alpha))


def summarize(values) -> dict[str, float]:
    lo, hi = bootstrap_interval(values)
    return {"iqm": iqm(values), "ci_low": lo, "ci_high": hi, "n": len(np.asarray(values).ravel())}
