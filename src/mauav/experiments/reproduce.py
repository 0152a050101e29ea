"""``mauav reproduce``: build the experiments' jobs, run the missing ones, draw the report."""

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mauav import __version__
from mauav.config import Config, ConfigError
from mauav.experiments.paper import EXPERIMENTS, FIG5_LAYOUT, budget_for, experiment_jobs
from mauav.fileio import directory_lock, write_json_atomic
from mauav.provenance import compute_environment
from mauav.reports.figures import draw_all
from mauav.runs.jobs import pending_jobs, run_with_progress
from mauav.runs.setups import DEFAULT_SETUP


def reproduce(
    out_dir: str | Path,
    experiments: list[str],
    budget_name: str = "quick",
    seeds: int | None = None,
    engine: str = "local",
    address: str | None = None,
    base: Config | None = None,
    echo: Callable[[str], Any] = print,
    progress: bool = True,
    setup: str = DEFAULT_SETUP,
) -> dict[str, Any]:
    """Run the experiments into ``out_dir`` (skipping finished jobs) and write REPORT.md.

    The output directory is locked meanwhile, and each job's directory while it runs.
    """
    with directory_lock(out_dir, "reproduction"):
        return _reproduce(
            Path(out_dir), experiments, budget_name, seeds, engine, address, base, echo, progress, setup
        )


def _reproduce(
    root, experiments, budget_name, seeds, engine, address, base, echo, progress, setup
) -> dict[str, Any]:
    names = list(experiments) or list(EXPERIMENTS)  # experiment_jobs refuses an unknown name below
    if engine not in ("local", "ray"):
        raise ConfigError(f"--engine {engine!r} is invalid: allowed is local or ray")
    budget = budget_for(budget_name, seeds)
    grouped = {name: experiment_jobs(name, budget, base, setup) for name in names}
    all_jobs = [job for points in grouped.values() for jobs in points.values() for job in jobs]
    manifest = {
        "mauav_version": __version__,
        "environment": compute_environment(),
        "budget": dataclasses.asdict(budget),
        "setup": setup,
        "fig5_layout": FIG5_LAYOUT,
        "experiments": {
            n: {p: [dataclasses.asdict(j) for j in jobs] for p, jobs in pts.items()}
            for n, pts in grouped.items()
        },
        "failures": [],
    }
    root.mkdir(parents=True, exist_ok=True)
    write_json_atomic(root / "manifest.json", manifest)
    todo = pending_jobs(all_jobs, root)
    unique = len({j.key() for j in all_jobs})
    echo(
        f"{len(names)} experiment(s), {unique} unique jobs, {unique - len(todo)} already done, "
        f"{len(todo)} to run on the {engine} engine"
    )
    failures = []

    def failed(job, outcome):
        failures.append({"label": job.label(), "key": job.key(), "error": outcome["error"]})
        echo(f"job failed: {job.label()}: {outcome['error']}")

    t0 = time.perf_counter()
    run_with_progress(todo, root, "reproduce", progress, engine, address, on_failure=failed)
    manifest["failures"] = failures
    manifest["wall_s"] = time.perf_counter() - t0
    write_json_atomic(root / "manifest.json", manifest)
    report = draw_all(root)
    return {
        "report": str(report),
        "jobs": unique,
        "ran": len(todo),
        "failures": failures,
        "wall_s": manifest["wall_s"],
    }
