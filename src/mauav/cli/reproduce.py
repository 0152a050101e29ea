"""``mauav reproduce`` and ``mauav figures``."""

import click

from mauav.cli.common import (
    POSITIVE_INT,
    Config,
    NonEmptyPath,
    UserError,
    checked_paths,
    config_options,
    friendly_errors,
    interruptible,
    out_option,
    quiet_option,
    setup_option,
)
from mauav.experiments.paper import ALL_EXPERIMENTS


@click.command("reproduce")
@checked_paths(inputs={"config_file": "--config"}, output_dirs={"out": "--out"})
@config_options()
@click.argument("experiments", nargs=-1, type=click.Choice(ALL_EXPERIMENTS))
@click.option(
    "--quick", is_flag=True, help="Small budgets: SAC 40k and AC 1M steps, 2 seeds, 2 held-out layouts."
)
@click.option(
    "--full",
    is_flag=True,
    help="Our largest budget: SAC 250k and AC 5M steps, 5 seeds (the paper trained about 3M and 10M).",
)
@click.option("--tiny", is_flag=True, hidden=True, help="Smoke-test budget.")
@click.option("--seeds", type=POSITIVE_INT, default=None, help="Seeds per point (overrides the budget's).")
@setup_option("guided")
@click.option(
    "--engine",
    type=click.Choice(["local", "ray"]),
    default="local",
    show_default=True,
    help="Where jobs run: local (one process per core of this machine) or ray (a Ray cluster's workers; "
    "a local Ray instance without --ray-address).",
)
@click.option(
    "--ray-address", default=None, help="Address of a running Ray cluster (default: a local instance)."
)
@out_option("runs/reproduce", "Output directory (jobs/, figures/, REPORT.md).")
@quiet_option
@friendly_errors
@interruptible("rerun the same command to resume (finished jobs in {out} are kept)")
def reproduce_command(
    config: Config,
    experiments: tuple[str, ...],
    quick: bool,
    full: bool,
    tiny: bool,
    seeds: int | None,
    setup: str,
    engine: str,
    ray_address: str | None,
    out: str,
    quiet: bool,
) -> None:
    """Run the paper's experiments (all but the ablation by default) as independent jobs and write REPORT.md.

    ``ablation`` (only when named) trains SAC in each part of the guided setup; --setup does not apply to it.

    Finished jobs are skipped on rerun; a failed job is reported and does not stop the others.
    """
    given = [flag for flag, on in (("--quick", quick), ("--full", full), ("--tiny", tiny)) if on]
    if len(given) > 1:
        raise UserError(f"give one budget, not {' and '.join(given)}")
    budget = given[0].removeprefix("--") if given else "default"
    from mauav.experiments.reproduce import reproduce

    echo = (lambda *_: None) if quiet else click.echo
    try:
        result = reproduce(
            out, list(experiments), budget, seeds, engine, ray_address, config, echo, not quiet, setup
        )
    except RuntimeError as err:
        raise UserError(str(err)) from None
    click.echo(
        f"{result['ran']} job(s) run in {result['wall_s']:.0f} s, {len(result['failures'])} failed; "
        f"report -> {result['report']}"
    )


@click.command("figures")
@checked_paths(inputs={"source": "--from"})
@click.option(
    "--from", "source", required=True, type=NonEmptyPath(file_okay=False), help="A reproduction's --out."
)
@friendly_errors
def figures_command(source: str) -> None:
    """Redraw every figure and REPORT.md from saved data (never trains)."""
    from mauav.reports.figures import draw_all

    click.echo(f"report -> {draw_all(source)}")
