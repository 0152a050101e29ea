"""``mauav train`` and ``mauav evaluate``."""

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from mauav.agents.registry import get_algorithm
from mauav.cli.common import (
    INT32_POSITIVE,
    Config,
    NonEmptyPath,
    UserError,
    algorithm_option,
    antenna_option,
    checked_paths,
    config_options,
    echo_json,
    format_summary,
    friendly_errors,
    hyperparameter_help,
    json_option,
    layout_options,
    out_option,
    quiet_option,
    resolve_layout,
    seed_options,
    trajectory_report,
)
from mauav.config import ConfigError
from mauav.fileio import read_document, write_json_atomic
from mauav.interrupts import deferred_interrupts

if TYPE_CHECKING:
    from mauav.runs.spec import RunSpec


@click.command("train", epilog=hyperparameter_help())
@checked_paths(inputs={"config_file": "--config", "layout_file": "--layout"}, output_dirs={"out": "--out"})
@config_options(agents=True, setup_default="paper")
@algorithm_option
@antenna_option
@click.option(
    "--steps",
    type=INT32_POSITIVE,
    default=None,
    help="Environment steps per seed (default: the algorithm's total_steps).",
)
@seed_options("trained together (vmapped)")
@layout_options
@click.option("--random-layouts", is_flag=True, help="A fresh layout every episode.")
@out_option("runs/train", "Run directory (metrics, checkpoint, layout).")
@click.option("--resume", is_flag=True, help="Continue the run in --out from its last checkpoint.")
@click.option(
    "--log-interval", type=INT32_POSITIVE, default=5000, show_default=True, help="Env steps per metrics row."
)
@quiet_option
@click.pass_context
@friendly_errors
def train_command(
    ctx: click.Context, config: Config, agent_values: dict[str, dict], out: str, **options: Any
) -> None:
    """Train a learning algorithm (SAC or AC) with one antenna model (MA or FPA).

    With --resume, the options given must match the saved run (a larger --steps extends it).
    """
    with deferred_interrupts(
        "Ctrl-C: stopping after the current log window and saving a checkpoint "
        "(press Ctrl-C again to quit at once, keeping the last checkpoint)",
        "stopped at once; the last checkpoint is kept: rerun with --resume",
    ):
        summary = _train(ctx, config, agent_values, out=out, **options)
    for row in summary["final"]:
        mt = row["mean_mission_time_s"]
        click.echo(
            f"seed {row['seed']}: return {row['mean_return']:.1f}, mission time "
            f"{mt:.2f} s, all read {row['all_read_fraction']:.0%} (last window, stochastic policy)"
            if mt is not None
            else f"seed {row['seed']}: no finished episode in the last window"
        )
    click.echo(f"{summary['env_steps']} env steps per seed in {summary['wall_s']:.1f} s -> {out}")


def _train(
    ctx: click.Context,
    config: Config,
    agent_values: dict[str, dict],
    algo: str,
    antenna: str,
    steps: int | None,
    seeds: int,
    seed_base: int,
    layout_file: str | None,
    layout_seed: int | None,
    random_layouts: bool,
    out: str,
    resume: bool,
    log_interval: int,
    quiet: bool,
    setup: str,
) -> dict:
    """Build (or resume) the run of ``mauav train``'s options, each documented on its click option."""
    layout = None
    if resume:
        spec = _resumed_spec(ctx, Path(out), config, agent_values, steps)
    else:
        from mauav.runs.spec import RunSpec

        values = agent_values.get(algo, {})
        # what the user set (--set, --config), not what the learning setup set: a setup's own
        # total_steps is a default that --steps replaces
        given = {"total_steps": True} if _user_set(ctx, algo, "total_steps") else {}
        agent = _agent_config(algo, values, steps, given)  # (before JAX loads)
        if random_layouts and (layout_file is not None or layout_seed is not None):
            raise UserError(
                "--random-layouts draws a fresh layout every episode: drop --layout / --layout-seed "
                "(or --random-layouts)"
            )
        if not random_layouts:
            layout = resolve_layout(config, layout_file, layout_seed, default_seed=0)
        spec = RunSpec(
            algo=algo,
            antenna=antenna,
            agent=get_algorithm(algo).config_dict(agent),
            scenario=config.to_dict(),
            layout_seed=None if (random_layouts or layout_file) else (layout_seed or 0),
            random_layouts=random_layouts,
            seeds=seeds,
            seed_base=seed_base,
            log_interval_steps=log_interval,
            setup=setup,
        )
    from mauav.runs.spec import check_spec, run_warnings
    from mauav.runs.training import Interrupted, train_run

    check_spec(spec)  # (train_run checks it too) so that a refused spec prints no warning first
    for warning in run_warnings(spec):
        click.echo(f"warning: {warning}", err=True)
    try:
        return train_run(spec, out, resume=resume, progress=not quiet, layout=layout)
    except Interrupted as stop:
        raise click.ClickException(f"interrupted; {stop.message}") from None


def _user_set(ctx: click.Context, section: str, field: str) -> bool:
    """Whether the user set ``section.field`` with ``--set`` or in the ``--config`` file (not a setup)."""
    if any(
        item.partition("=")[0].strip() == f"{section}.{field}" for item in ctx.params.get("overrides") or ()
    ):
        return True
    config_file = ctx.params.get("config_file")
    if config_file:  # already read (and checked) by config_options through the same reader
        table = read_document(config_file, "scenario file", ConfigError, "toml").get(section, {})
        return isinstance(table, dict) and field in table
    return False


def _agent_config(algo: str, values: dict, steps: int | None, given: dict | None = None):
    """The algorithm's config from ``values`` with ``--steps`` as its total_steps, validated together
    (``given``: what the user set, default ``values``; a total_steps there beside --steps is refused)."""
    algorithm = get_algorithm(algo)
    if steps is not None and "total_steps" in (values if given is None else given):
        raise UserError(f"give --steps or --set {algo}.total_steps, not both")
    # --steps replaces total_steps before the checks that involve it (a buffer against the run's
    # length), and every other value is still checked as given
    return algorithm.make_config({**values, **({"total_steps": steps} if steps is not None else {})})


_RESUME_OPTIONS = {
    "algo": "algo",
    "antenna": "antenna",
    "seeds": "seeds",
    "seed_base": "seed_base",
    "log_interval": "log_interval_steps",
    "random_layouts": "random_layouts",
    "layout_seed": "layout_seed",
}


def _given(ctx: click.Context, name: str) -> bool:
    source = ctx.get_parameter_source(name)
    return source is not None and source != click.core.ParameterSource.DEFAULT


def _resumed_spec(
    ctx: click.Context, out: Path, config: Config, agent_values: dict, steps: int | None
) -> "RunSpec":
    """The saved run's spec with every option given on this command line applied (to compare or extend)."""
    if not (out / "run.json").is_file():
        raise UserError(f"nothing to resume in {str(out)!r}: no run.json")
    from mauav.runs.spec import load_spec

    saved = load_spec(out)
    changes: dict = {field: ctx.params[name] for name, field in _RESUME_OPTIONS.items() if _given(ctx, name)}
    if _given(ctx, "layout_file"):
        changes["layout_seed"] = None  # a layout file: compared through the saved layout.json
    if any(_given(ctx, n) for n in ("preset_name", "config_file", "overrides", "setup")):
        changes["scenario"] = config.to_dict()
    if _given(ctx, "setup"):
        changes["setup"] = ctx.params["setup"]
    algo = changes.get("algo", saved.algo)
    if algo != saved.algo:
        raise UserError(
            f"--resume: the run in {str(out)!r} differs from what was asked (algo: {saved.algo!r} -> {algo!r}); "
            "start a new run with another --out"
        )
    given = agent_values.get(algo, {})
    agent = _agent_config(algo, {**saved.agent, **given}, steps, given)
    changes["agent"] = get_algorithm(algo).config_dict(agent)
    return dataclasses.replace(saved, **changes)


@click.command("evaluate")
@checked_paths(inputs={"run_dir": "--run", "layout_file": "--layout"})
@click.option(
    "--run", "run_dir", required=True, type=NonEmptyPath(exists=True, file_okay=False), help="Run directory."
)
@layout_options
@json_option
@friendly_errors
def evaluate_command(run_dir: str, layout_file: str | None, layout_seed: int | None, as_json: bool) -> None:
    """Deterministic evaluation of a trained run (each seed); trajectories saved for plotting."""
    from mauav.runs.spec import load_spec
    from mauav.runs.state import checkpoint_progress, progress_note, run_layout
    from mauav.runs.training import evaluate_run

    spec = load_spec(Path(run_dir))
    progress = checkpoint_progress(run_dir)
    note = progress_note(progress)
    layout = None
    if layout_file is not None or layout_seed is not None:
        layout = resolve_layout(spec.config(), layout_file, layout_seed)
    results = evaluate_run(run_dir, layout)
    if layout is None:
        layout = run_layout(Path(run_dir), spec)
    if layout_file is not None:
        where = {"layout": {"file": str(Path(layout_file).resolve())}}
    elif layout_seed is not None:
        where = {"layout": {"seed": layout_seed}}
    else:
        where = {"layout": {"run": "the run's own layout" if not spec.random_layouts else "layout seed 0"}}
    checkpoint = {"checkpoint": {k: progress[k] for k in ("env_steps", "total_steps", "complete")}}
    report = {
        f"seed{spec.seed_base + i}": trajectory_report(
            t,
            s,
            antenna=spec.antenna,
            method=f"{spec.label}, seed {spec.seed_base + i}",
            **where,
            **checkpoint,
        )
        for i, (t, s) in enumerate(results)
    }
    write_json_atomic(Path(run_dir) / "evaluation.json", report)
    if note:
        click.echo(f"warning: {note}", err=True)
    if as_json:
        echo_json({k: v["summary"] for k, v in report.items()})
        return
    from mauav.physics.antennas import get_antenna

    for i, (_, summary) in enumerate(results):
        click.echo(
            format_summary(
                summary, f"{spec.label}, seed {spec.seed_base + i}", get_antenna(spec.antenna).steerable
            )
        )
    click.echo(f"trajectories -> {Path(run_dir) / 'evaluation.json'}")
