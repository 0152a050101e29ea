"""``mauav run``: the main job (train, evaluate, plan, compare, report)."""

from pathlib import Path

import click

from mauav.cli.common import (
    POSITIVE_INT,
    Config,
    checked_paths,
    config_options,
    friendly_errors,
    interruptible,
    out_option,
    quiet_option,
)


@click.command("run")
@checked_paths(inputs={"config_file": "--config"}, output_dirs={"out": "--out"})
@config_options()
@click.option("--layout-seed", type=int, default=0, show_default=True, help="The fixed layout's seed.")
@click.option(
    "--sac-steps",
    type=POSITIVE_INT,
    default=None,
    help="SAC env steps per seed, both setups (default: guided 100,000, paper 250,000).",
)
@click.option(
    "--seeds",
    type=POSITIVE_INT,
    default=1,
    show_default=True,
    help="SAC seeds (vmapped); the best is reported.",
)
@out_option("runs/main", "Run directory (results.json, REPORT.md, jobs/).")
@quiet_option
@friendly_errors
@interruptible("rerun the same command to resume from the checkpoints in {out}")
def run_command(
    config: Config, layout_seed: int, sac_steps: int | None, seeds: int, out: str, quiet: bool
) -> None:
    """Train SAC (MA and FPA; guided and paper setups), run the planner, the generalist policy and baselines on one layout,
    and report them side by side.

    Rerunning with the same --out resumes an interrupted run.
    """
    from mauav.experiments.main_job import results_table, run_main_job

    echo = (lambda *_: None) if quiet else click.echo
    try:
        results = run_main_job(out, config, layout_seed, sac_steps, seeds, progress=not quiet, echo=echo)
    except RuntimeError as err:
        raise click.ClickException(str(err)) from None
    click.echo(results_table(results))
    click.echo(f"report -> {Path(out) / 'REPORT.md'}")
