"""``mauav reproduce`` and ``mauav figures``."""

import click

from mauav.cli.common import (
    POSITIVE_INT,
    Config,
    NonEmptyPath,
    UserError,
    config_options,
    friendly_errors,
    interruptible,
    out_option,
    quiet_option,
    setup_option,
)
from mauav.experiments.paper import ALL_EXPERIMENTS


@click.command("reproduce")
@config_options()
@click.argument("experiments", nargs=-1, type=click.Choice(ALL_EXPERIMENTS))
@click.option(
    "--quick", "budget", flag_value="quick", help="Small budgets, 2 seeds (under 15 minutes on 2 cores)."
)
@click.option(
    "--full",
    "budget",
    flag_value="full",
    help="Our largest budget: SAC 250k and AC 5M steps, 5 seeds (the paper trained about 3M and 10M).",
)
@click.option("--default-budget", "budget", flag_value="default", default=True, hidden=True)
@click.option("--tiny", "budget", flag_value="tiny", hidden=True, help="Smoke-test budget.")
@click.option("--seeds", type=POSITIVE_INT, default=None, help="Seeds per point (overrides the budget's).")
@setup_option("guided")
@click.option("--engine", type=click.Choice(["local", "ray"]), default="local", show_default=True)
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
    budget: str,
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
@click.option(
    "--from", "source", required=True, type=NonEmptyPath(file_okay=False), help="A reproduction's --out."
)
@friendly_errors
def figures_command(source: str) -> None:
    """Redraw every figure and REPORT.md from saved data (never trains)."""
    from mauav.reports.figures import draw_all

    click.echo(f"report -> {draw_all(source)}")
