"""``mauav train-generalist``: train the one policy for every layout (docs/generalist.md)."""

from pathlib import Path

import click

from mauav.cli.common import (
    GENERALIST_SECTION,
    Config,
    InputFile,
    NonEmptyPath,
    antenna_option,
    checked_paths,
    config_options,
    friendly_errors,
    quiet_option,
    seed_options,
    source_fields,
)
from mauav.interrupts import deferred_interrupts

CONFIG_PATH = "mauav.generalist.config:GeneralistConfig"


def _help() -> str:
    lines = ["\b", "Hyperparameters (--set generalist.FIELD=VALUE, or a [generalist] table in --config):"]
    for name, default, doc in source_fields(CONFIG_PATH):
        lines.append(f"    generalist.{name} = {default}: {doc}")
    return "\n".join(lines)


@click.command("train-generalist", epilog=_help())
@checked_paths(
    inputs={"config_file": "--config", "init_weights": "--init-weights"}, output_dirs={"out": "--out"}
)
@antenna_option
@config_options(generalist=True)
@seed_options("trained one after another")
@click.option(
    "--out",
    type=NonEmptyPath(file_okay=False),
    default=None,
    help="Run directory (default runs/generalist-ANTENNA; one seed-N folder per seed).",
)
@click.option("--resume", is_flag=True, help="Continue the runs in --out from their checkpoints.")
@click.option(
    "--init-weights",
    type=InputFile(),
    default=None,
    help="Fine-tune: start from this weights file (same antenna and network sizes; fresh optimizer).",
)
@quiet_option
@friendly_errors
def train_generalist_command(
    antenna: str,
    config: Config,
    agent_values: dict[str, dict],
    seeds: int,
    seed_base: int,
    out: str | None,
    resume: bool,
    init_weights: str | None,
    quiet: bool,
) -> None:
    """Train the generalist policy on random layouts (K 10-50, L 100-300 m), with no planner data.

    K and L are drawn per layout (generalist.k_min ... side_max_m); the rest of the scenario (radio,
    UAV, MA) comes from --preset, --config and --set as in every command. With --resume, the
    hyperparameters and scenario must match the saved run (a larger generalist.iterations extends it).
    """
    from mauav.generalist.config import GeneralistConfig  # light: a bad value answers before JAX loads
    from mauav.hyperparameters import parse_hyperparameters

    gcfg = parse_hyperparameters(GeneralistConfig, GENERALIST_SECTION, agent_values[GENERALIST_SECTION])
    from mauav.runs.generalist import GeneralistRun
    from mauav.runs.training import Interrupted

    root = Path(out or f"runs/generalist-{antenna}")
    try:
        with deferred_interrupts(
            "Ctrl-C: stopping after the current step and saving a checkpoint "
            "(press Ctrl-C again to quit at once, keeping the last checkpoint)",
            "stopped at once; the last checkpoint is kept: rerun with --resume",
        ):
            for seed in range(seed_base, seed_base + seeds):
                folder = root / f"seed-{seed}"
                run = GeneralistRun(folder, antenna, gcfg, seed, config, init_weights)  # bad files: one line
                state = run.train(resume=resume, progress=not quiet)
                click.echo(
                    f"seed {seed}: {int(state.iteration)} of {gcfg.iterations} steps -> {folder / 'weights.msgpack'}"
                )
    except Interrupted as stop:
        raise click.ClickException(f"interrupted; {stop.message}") from None
