"""Flown missions read back from disk, whatever wrote them, for the viewer.

A :class:`Mission` is one method's episode on one layout: its per-step
trajectory (``Trajectory.to_dict()``), the antenna, the square's side and the
antenna's readable radius. :func:`load_missions` reads every source the
package writes:

- a ``mauav run`` directory (``trajectories.json`` + ``results.json``);
- a ``mauav reproduce`` output (``manifest.json`` + ``jobs/``): every method
  on the trajectories experiment's layout (the paper's Fig. 5);
- a training run directory, or its ``evaluation.json`` (every seed);
- a file written by ``mauav simulate --save-trajectory`` or
  ``mauav plan --save-trajectory``.
"""

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from mauav.config import Config, ConfigError, preset
from mauav.fileio import nan_to_none, path_problem, read_document
from mauav.physics.antennas import ANTENNAS, DEFAULT_ANTENNA


@dataclasses.dataclass(frozen=True)
class Mission:
    """One method's flown mission (SI units)."""

    method: str  # display name, e.g. "SAC + MA"
    antenna: str  # a registered antenna's name
    trajectory: dict[str, Any]  # Trajectory.to_dict()
    side_m: float
    readable_radius_m: float | None  # the antenna's coverage radius (None: reads nothing)
    bd_radii_m: list[float | None] | None = None
    """Each BD's own radius where the layout gives BDs their own xi (None: all have the antenna's)."""


class SourceError(ConfigError):
    """A viewer source is missing, corrupt or of an unknown kind (one line)."""


def _read_json(path: Path) -> Any:
    try:
        return read_document(path, "file", SourceError)
    except SourceError as err:
        raise SourceError(str(err).replace("is not valid JSON", "is not readable JSON")) from None


def _config(scenario: dict[str, Any] | None) -> Config:
    if not scenario:
        return preset("paper")
    try:
        return Config.from_dict(scenario)
    except ConfigError as err:
        raise SourceError(f"the saved configuration is invalid: {err}") from None


def _radius(config: Config, antenna: str) -> float | None:
    from mauav.physics.link import coverage_radius_m

    return coverage_radius_m(config, antenna)[0]


def _mission(method: str, antenna: str, trajectory: Any, config: Config, where: str) -> Mission:
    needed = ("positions_m", "served", "bd_xy_m", "fly_time_s", "ma_time_s", "read_time_s", "energy_j")
    if not isinstance(trajectory, dict) or any(k not in trajectory for k in needed):
        raise SourceError(f"{where}: {method!r} has no trajectory (expected the fields {', '.join(needed)})")
    if not isinstance(method, str):
        raise SourceError(f"{where}: method = {method!r} is invalid: allowed is a name (a string)")
    if not isinstance(antenna, str) or antenna not in ANTENNAS:
        raise SourceError(f"{where}: unknown antenna {antenna!r}")
    return Mission(
        method,
        antenna,
        trajectory,
        float(config.scenario.side_m),
        _radius(config, antenna),
        _bd_radii(config, antenna, trajectory),
    )


def _bd_radii(config: Config, antenna: str, trajectory: dict[str, Any]) -> list[float | None] | None:
    """Per-BD radii when the trajectory's BDs have their own xi (a layout with ``xi_db``)."""
    xi = trajectory.get("xi_db")
    if xi is None:
        return None
    try:
        xi = np.asarray(xi, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise SourceError("trajectory field 'xi_db' must be a list of numbers (or NaN)") from None
    if not np.isfinite(xi).any():
        return None
    from mauav.physics.link import bd_radii_m

    radii, _ = bd_radii_m(config, antenna, xi, len(xi))
    return nan_to_none(radii)


def _from_main_job(root: Path) -> list[Mission]:
    trajectories = _read_json(root / "trajectories.json")
    results = _read_json(root / "results.json") if (root / "results.json").is_file() else {}
    config = _config(results.get("config"))
    methods = results.get("methods", {})
    missions = []
    for name, trajectory in trajectories.items():
        antenna = methods.get(name, {}).get("antenna")
        if antenna is None:
            raise SourceError(
                f"{str(root)!r}: results.json does not say {name!r}'s antenna (rerun mauav run)"
            )
        missions.append(_mission(name, antenna, trajectory, config, str(root)))
    return missions


def _from_reproduction(root: Path) -> list[Mission]:
    from mauav.runs.jobs import Job, best_evaluation, load_result

    manifest = _read_json(root / "manifest.json")
    experiments = manifest.get("experiments", {})
    name = next((n for n in ("trajectories", "curves") if n in experiments), next(iter(experiments), None))
    if name is None or not experiments[name]:
        raise SourceError(f"{str(root)!r}: the manifest lists no experiment")
    point = next(iter(experiments[name].values()))
    missions = []
    for job_dict in point:
        job = Job(**job_dict)
        result = load_result(root, job)
        if result is None or not result.get("trajectories"):
            continue  # not run (yet), or failed: nothing to show
        best = best_evaluation(result["evaluations"])
        config = _config(job.scenario)
        missions.append(
            _mission(job.method.label, job.antenna, result["trajectories"][best], config, str(root))
        )
    if not missions:
        raise SourceError(f"{str(root)!r}: no finished job of the {name!r} experiment yet")
    return missions


def _from_training_run(root: Path) -> list[Mission]:
    path = root / "evaluation.json"
    if not path.is_file():
        raise SourceError(
            f"{str(root)!r} is a training run without evaluation.json: run `mauav evaluate --run {root}` first"
        )
    report = _read_json(path)
    run = _read_json(root / "run.json") if (root / "run.json").is_file() else {}
    antenna = run.get("antenna", DEFAULT_ANTENNA)
    config = _config(run.get("scenario"))
    missions = []
    for seed, entry in report.items():
        if not isinstance(entry, dict):
            raise SourceError(f"{str(path)!r}: entry {seed!r} is not a mission")
        method = entry.get("method") or f"{_run_label(run, antenna)}, {seed}"
        missions.append(
            _mission(method, entry.get("antenna", antenna), entry.get("trajectory"), config, str(path))
        )
    return missions


def _run_label(run: dict[str, Any], antenna: str) -> str:
    """A training run's label from its run.json (the same rule as its evaluation's)."""
    from mauav.runs.spec import learned_label, uses_teacher

    try:
        return learned_label(run.get("algo", ""), antenna, run.get("setup"), uses_teacher(run.get("agent")))
    except (ConfigError, KeyError, TypeError, AttributeError):
        return "learned policy"


def _from_file(path: Path) -> list[Mission]:
    data = _read_json(path)
    if isinstance(data, dict) and "trajectory" in data:
        antenna = data.get("antenna", DEFAULT_ANTENNA)
        config = _config(data.get("config"))
        return [_mission(data.get("method") or path.stem, antenna, data["trajectory"], config, str(path))]
    if path.name == "evaluation.json":
        return _from_training_run(path.parent)
    if path.name in ("trajectories.json", "results.json"):
        return _from_main_job(path.parent)
    if path.name == "manifest.json":
        return _from_reproduction(path.parent)
    raise SourceError(
        f"{str(path)!r} is not a mission file (expected `mauav simulate/plan --save-trajectory` output)"
    )


def source_notes(source: str | Path) -> list[str]:
    """Warnings a page of ``source`` must show: for a reproduction, the jobs that have no result yet."""
    from mauav.runs.jobs import missing_jobs, partial_note

    path = Path(source)
    root = path.parent if path.name == "manifest.json" else path
    if not (root / "manifest.json").is_file():
        return []
    note = partial_note(missing_jobs(_read_json(root / "manifest.json"), root))
    return [note] if note else []


def load_missions(source: str | Path) -> list[Mission]:
    """Every mission in ``source`` (see the module docstring); a bad source is one :class:`SourceError`."""
    path = Path(source)
    if not path.is_dir() and (problem := path_problem(path)) is not None:
        raise SourceError(f"{str(path)!r} {problem}")
    if path.is_file():
        missions = _from_file(path)
    elif (path / "trajectories.json").is_file():
        missions = _from_main_job(path)
    elif (path / "manifest.json").is_file():
        missions = _from_reproduction(path)
    elif (path / "run.json").is_file() or (path / "evaluation.json").is_file():
        missions = _from_training_run(path)
    else:
        raise SourceError(
            f"{str(path)!r} is not a mauav run, reproduction or training-run directory "
            "(no trajectories.json, manifest.json or run.json)"
        )
    if not missions:
        raise SourceError(f"{str(path)!r} holds no mission")
    return missions
