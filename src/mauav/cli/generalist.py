"""``mauav train-generalist``: train the one policy for every layout (docs/generalist.md)."""

from pathlib import Path

import click

from mauav.cli.common import (
    POSITIVE_INT,
    NonEmptyPath,
    UserError,
    antenna_option,
    friendly_errors,
    quiet_option,
    source_fields,
)
from mauav.interrupts import deferred_interrupts

SECTION = "generalist"
CONFIG_PATH = "mauav.generalist.config:GeneralistConfig"


def _help() -> str:
    lines = ["\b", "Hyperparameters (--set generalist.FIELD=VALUE):"]
    for name, default, doc in source_fields(CONFIG_PATH):
        lines.append(f"    generalist.{name} = {default}: {doc}")
    return "\n".join(lines)


def generalist_config(values: dict):
    """The :class:`GeneralistConfig` of ``--set generalist.*`` values (each validated)."""
    import dataclasses

    from mauav.config import ConfigError, coerce_field
    from mauav.generalist.config import GeneralistConfig

    names = {f.name for f in dataclasses.fields(GeneralistConfig)}
    parsed = {}
    for name, value in values.items():
        if name not in names:
            raise ConfigError(f"unknown key 'generalist.{name}' (see mauav train-generalist --help)")
        parsed[name] = coerce_field(GeneralistConfig, name, value, f"generalist.{name}")
    return GeneralistConfig(**parsed).validate()


@click.command("train-generalist", epilog=_help())
@antenna_option
@click.option(
    "--preset",
    "preset_name",
    type=str,
    default=None,
    help="Named parameter set of the radio and UAV (default: paper).",
)
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="SECTION.FIELD=VALUE",
    help="A hyperparameter (generalist.iterations=2000) or a radio / UAV field (radio.noise_dbm=-100); "
    "K and L are drawn per layout (repeatable).",
)
@click.option(
    "--seeds", type=POSITIVE_INT, default=1, show_default=True, help="Seeds, trained one after another."
)
@click.option("--seed-base", type=int, default=0, show_default=True, help="First seed.")
@click.option(
    "--out",
    type=NonEmptyPath(file_okay=False),
    default=None,
    help="Run directory (default runs/generalist-ANTENNA; one seed-N folder per seed).",
)
@click.option("--resume", is_flag=True, help="Continue the runs in --out from their checkpoints.")
@click.option(
    "--init-weights",
    type=click.Path(exists=True, dir_okay=False),
    default=None,
    help="Fine-tune: start from this weights file (same antenna and network sizes; fresh optimizer).",
)
@quiet_option
@friendly_errors
def train_generalist_command(
    antenna: str,
    preset_name: str | None,
    overrides: tuple[str, ...],
    seeds: int,
    seed_base: int,
    out: str | None,
    resume: bool,
    init_weights: str | None,
    quiet: bool,
) -> None:
    """Train the generalist policy on random layouts (K 10-50, L 100-300 m), with no planner data."""
    from mauav.config import ConfigError
    from mauav.runs.generalist import GeneralistRun
    from mauav.scenario_file import load_scenario

    values, scenario = {}, []
    for item in overrides:
        key, sep, value = item.partition("=")
        section, _, name = key.strip().partition(".")
        if not sep:
            raise UserError(f"--set {item!r} is invalid: allowed is SECTION.FIELD=VALUE")
        if section == SECTION:
            values[name.strip()] = value
        elif key.strip() in ("scenario.num_bds", "scenario.side_m"):
            raise UserError(
                f"--set {item!r}: the generalist draws K and L per layout; set generalist.k_min, k_max, "
                "side_min_m or side_max_m instead"
            )
        else:
            scenario.append(item)
    try:
        gcfg = generalist_config(values)
        config, _ = load_scenario(None, tuple(scenario), preset_name)
    except ConfigError as err:
        raise UserError(str(err)) from None
    root = Path(out or f"runs/generalist-{antenna}")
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
