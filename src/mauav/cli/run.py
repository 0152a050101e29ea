"""``mauav run``: the main job (train, evaluate, plan, compare, report)."""

from pathlib import Path

import click

from mauav.cli.common import Config, UserError, config_options, friendly_errors
from mauav.experiments.main_job import results_table, run_main_job


@click.command("run")
@config_options
@click.option("--layout-seed", type=int, default=0, show_default=True, help="The fixed layout's seed.")
@click.option("--sac-steps", type=int, default=None, help="SAC env steps per seed (default 250,000).")
@click.option(
    "--seeds", type=int, default=1, show_default=True, help="SAC seeds (vmapped); the best is reported."
)
@click.option("--out", type=click.Path(file_okay=False), default="runs/main", show_default=True)
@click.option("--quiet", is_flag=True, help="No progress bars.")
@friendly_errors
def run_command(
    config: Config, layout_seed: int, sac_steps: int | None, seeds: int, out: str, quiet: bool
) -> None:
    """Train SAC (MA and FPA), run the planner and baselines on one layout, and report them side by side.

    Rerunning with the same --out resumes an interrupted run.
    """
    if seeds < 1 or (sac_steps is not None and sac_steps < 1):
        raise UserError("--seeds and --sac-steps must be >= 1")
    echo = (lambda *_: None) if quiet else click.echo
    try:
        results = run_main_job(out, config, layout_seed, sac_steps, seeds, progress=not quiet, echo=echo)
    except KeyboardInterrupt:
        raise UserError(
            f"interrupted; rerun the same command to resume from the checkpoints in {out}"
        ) from None
    click.echo(results_table(results))
    click.echo(f"report -> {Path(out) / 'REPORT.md'}")
