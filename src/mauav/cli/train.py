"""``mauav train`` and ``mauav evaluate``."""

import json
from pathlib import Path

import click

from mauav.agents.runner import RunSpec, agent_config_dict, evaluate_run, train_run
from mauav.agents.train import make_agent_config
from mauav.cli.common import Config, UserError, config_options, echo_json, friendly_errors
from mauav.cli.simulate import format_summary, layout_options, resolve_layout, trajectory_report
from mauav.config import ConfigError
from mauav.fileio import read_document, write_json_atomic


def build_agent_config(algo: str, path: str | None, steps: int | None, overrides: tuple[str, ...]):
    """Agent hyperparameters: defaults, then an [agent] table of a TOML file, then --agent-set."""
    values: dict = {}
    if path is not None:
        doc = read_document(path, "agent config file", ConfigError, "toml")
        values.update(doc.get(algo, doc.get("agent", {})))
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep:
            raise ConfigError(f"--agent-set {item!r} is invalid: expected field=value")
        values[key.strip()] = json.loads(value) if value.strip()[:1] in "[0123456789-.tfn" else value
    if steps is not None:
        values["total_steps"] = steps
    return make_agent_config(algo, values)


@click.command("train")
@config_options
@click.option("--algo", type=click.Choice(["sac", "ac"]), default="sac", show_default=True)
@click.option("--antenna", type=click.Choice(["ma", "fpa"]), default="ma", show_default=True)
@click.option(
    "--steps", type=int, default=None, help="Environment steps per seed (default: the algorithm's)."
)
@click.option("--seeds", type=int, default=1, show_default=True, help="Seeds trained together (vmapped).")
@click.option("--seed-base", type=int, default=0, show_default=True, help="First seed.")
@layout_options
@click.option("--random-layouts", is_flag=True, help="A fresh layout every episode.")
@click.option(
    "--agent-config",
    type=click.Path(dir_okay=False),
    default=None,
    help="TOML file with a [sac] or [ac] table of hyperparameters (default: such tables in --config).",
)
@click.option("--agent-set", multiple=True, metavar="FIELD=VALUE", help="Override one hyperparameter.")
@click.option("--out", type=click.Path(file_okay=False), default="runs/train", show_default=True)
@click.option("--resume", is_flag=True, help="Continue the run in --out from its last checkpoint.")
@click.option("--log-interval", type=int, default=5000, show_default=True, help="Env steps per metrics row.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@friendly_errors
def train_command(
    config: Config,
    algo: str,
    antenna: str,
    steps: int | None,
    seeds: int,
    seed_base: int,
    layout_file: str | None,
    layout_seed: int | None,
    random_layouts: bool,
    agent_config: str | None,
    agent_set: tuple[str, ...],
    out: str,
    resume: bool,
    log_interval: int,
    quiet: bool,
) -> None:
    """Train SAC or AC on the MA or FPA environment."""
    layout = None
    if not resume:
        if seeds < 1:
            raise UserError(f"--seeds = {seeds} is invalid: allowed is an integer >= 1")
        # hyperparameters from --agent-config, or else from [sac]/[ac] tables of --config
        agent_file = agent_config or click.get_current_context().params.get("config_file")
        agent = build_agent_config(algo, agent_file, steps, agent_set)
        if not random_layouts:
            layout = resolve_layout(config, layout_file, layout_seed, default_seed=0)
        spec = RunSpec(
            algo=algo,
            antenna=antenna,
            agent=agent_config_dict(agent),
            scenario=config.to_dict(),
            layout_seed=None if (random_layouts or layout_file) else (layout_seed or 0),
            random_layouts=random_layouts,
            seeds=seeds,
            seed_base=seed_base,
            log_interval_steps=log_interval,
        )
    else:
        spec = None
    try:
        summary = train_run(spec, out, resume=resume, progress=not quiet, layout=layout)  # type: ignore[arg-type]
    except KeyboardInterrupt:
        raise UserError(f"interrupted; the last checkpoint in {out} is intact: rerun with --resume") from None
    for row in summary["final"]:
        mt = row["mean_mission_time_s"]
        click.echo(
            f"seed {row['seed']}: return {row['mean_return']:.1f}, mission time "
            f"{mt:.2f} s, all read {row['all_read_fraction']:.0%} (last window, stochastic policy)"
            if mt is not None
            else f"seed {row['seed']}: no finished episode in the last window"
        )
    click.echo(f"{summary['env_steps']} env steps per seed in {summary['wall_s']:.1f} s -> {out}")


@click.command("evaluate")
@click.option("--run", "run_dir", required=True, type=click.Path(file_okay=False), help="Run directory.")
@layout_options
@click.option("--json", "as_json", is_flag=True)
@friendly_errors
def evaluate_command(run_dir: str, layout_file: str | None, layout_seed: int | None, as_json: bool) -> None:
    """Deterministic evaluation of a trained run (each seed); trajectories saved for plotting."""
    from mauav.agents.runner import load_spec

    spec = load_spec(Path(run_dir))
    layout = None
    if layout_file is not None or layout_seed is not None:
        layout = resolve_layout(spec.config(), layout_file, layout_seed)
    results = evaluate_run(run_dir, layout)
    report = {f"seed{spec.seed_base + i}": trajectory_report(t, s) for i, (t, s) in enumerate(results)}
    write_json_atomic(Path(run_dir) / "evaluation.json", report)
    if as_json:
        echo_json({k: v["summary"] for k, v in report.items()})
        return
    for i, (_, summary) in enumerate(results):
        click.echo(
            format_summary(
                summary, f"{spec.algo.upper()} + {spec.antenna.upper()}, seed {spec.seed_base + i}"
            )
        )
    click.echo(f"trajectories -> {Path(run_dir) / 'evaluation.json'}")
