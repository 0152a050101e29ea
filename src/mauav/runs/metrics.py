"""A training run's metrics files (``metrics.jsonl``, ``metrics.csv``: one row per seed and log
window) and the divergence check on them."""

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import jax
import numpy as np

from mauav.agents.train import Trainer
from mauav.config import ConfigError
from mauav.fileio import write_text_atomic
from mauav.runs.spec import RunSpec


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def metrics_rows(
    metrics: Any, first_window: int, trainer: Trainer, spec: RunSpec, wall_s: float
) -> list[dict]:
    """Rows (one per seed and window) from stacked metrics of shape [seeds, windows, ...].

    Non-finite values are written as null (JSON has no NaN).
    """
    m = jax.tree.map(np.asarray, metrics)
    rows = []
    names = spec.algorithm.metric_names
    for s in range(m.episodes.shape[0]):
        for w in range(m.episodes.shape[1]):
            n = float(m.episodes[s, w])
            full = float(m.all_read[s, w])
            row = {
                "seed": spec.seed_base + s,
                "window": first_window + w,
                "env_steps": trainer.window_end_steps(first_window + w),
                "episodes": int(n),
                "mean_return": float(m.return_sum[s, w]) / n if n else None,
                "mean_mission_time_s": float(m.mission_time_sum[s, w]) / n if n else None,
                "mean_distance_m": float(m.distance_sum[s, w]) / n if n else None,
                "all_read_fraction": full / n if n else None,
                "mean_mission_time_all_read_s": float(m.all_read_time_sum[s, w]) / full if full else None,
                **{name: float(m.learner[s, w, i]) for i, name in enumerate(names)},
                "wall_s": round(wall_s, 3),
            }
            rows.append({k: _finite_or_none(v) if isinstance(v, float) else v for k, v in row.items()})
    return rows


class TrainingDiverged(ConfigError):
    """The learner's losses turned non-finite or beyond :data:`LOSS_BOUND` (one line naming where)."""


LOSS_BOUND = 1e10
"""The largest magnitude a learner metric (loss, temperature) may reach before the run is stopped as
diverged. The env's returns are of order 10^2-10^4, so a critic's squared error beyond 10^10 is a
divergence, not learning; float32 overflows only at 3e38, long after the run stopped meaning anything."""


def check_finite(metrics: Any, first_window: int, trainer: Trainer, spec: RunSpec) -> None:
    """Raise :class:`TrainingDiverged` at the first window whose learner metrics are not finite or
    exceed :data:`LOSS_BOUND` in magnitude."""
    learner = np.asarray(metrics.learner, dtype=np.float64)  # [seeds, windows, n]
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(learner) | (np.abs(learner) > LOSS_BOUND)
    if not bad.any():
        return
    seed, window, metric = (int(v[0]) for v in np.nonzero(bad))
    w = first_window + window
    value = learner[seed, window, metric]
    what = "is not finite" if not np.isfinite(value) else f"reached {value:.3g}, beyond {LOSS_BOUND:g}"
    raise TrainingDiverged(
        f"training diverged: {spec.algorithm.metric_names[metric]} of seed {spec.seed_base + seed} {what} "
        f"in log window {w} (by {trainer.window_end_steps(w)} env steps); lower the learning "
        "rates or check the hyperparameters (the metrics up to there are kept)"
    )


def write_metrics(out: Path, rows: list[dict]) -> None:
    write_text_atomic(out / "metrics.jsonl", "".join(json.dumps(r, allow_nan=False) + "\n" for r in rows))
    if rows:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        write_text_atomic(out / "metrics.csv", buf.getvalue())


def read_metrics(out: Path) -> list[dict]:
    path = out / "metrics.jsonl"
    if not path.is_file():
        return []
    try:
        return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{str(path)!r} is corrupt: {err}") from None


def read_metrics_csv(path: Path) -> list[dict]:
    """The rows of a metrics CSV file (a shipped network's training log), each value an int where it is
    written as one, else a float (an empty cell: None)."""

    def value(text: str) -> int | float | None:
        if text == "":
            return None
        try:
            return int(text)
        except ValueError:
            return float(text)

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{str(path)!r} does not exist")
    try:
        with open(path, newline="") as handle:
            return [{k: value(v) for k, v in row.items()} for row in csv.DictReader(handle)]
    except (ValueError, UnicodeDecodeError, csv.Error) as err:
        raise ConfigError(f"{str(path)!r} is corrupt: {err}") from None
