"""``mauav plan``: any registered planning method on one layout (with the lower bound) or on many."""

import os
import sys
from pathlib import Path

import click

from mauav.cli.common import (
    Config,
    InputFile,
    Metres,
    NonEmptyPath,
    RegistryChoice,
    Seconds,
    UserError,
    antenna_option,
    checked_paths,
    config_options,
    echo_json,
    format_summary,
    friendly_errors,
    json_option,
    layout_options,
    quiet_option,
    resolve_layout,
    save_trajectory,
    save_trajectory_option,
)
from mauav.cli.monte_carlo import draw_seed_option, draws_option, format_monte_carlo, monte_carlo_methods
from mauav.fileio import write_json_atomic
from mauav.planning import get_method, method_names

# CLI option -> the field of a method's options it sets (a method that lacks the field refuses the option)
_OPTION_FIELDS = {
    "time_limit": ("--time-limit", "time_limit_s"),
    "max_rounds": ("--max-rounds", "max_rounds"),
    "solver": ("--solver", "solver"),
    "samples": ("--samples", "samples"),
    "place": ("--place/--no-place", "place"),
    "nudge": ("--nudge", "nudge"),
    "refine_s": ("--refine", "refine_s"),
    "weights": ("--weights", "weights"),
    "margin": ("--margin", "margin_m"),
}


def _method_help() -> str:
    from mauav.planning import METHODS

    return "; ".join(f"{m.name}: {m.description}" for m in METHODS.values())


def _parse_seed_range(text: str | None) -> range | None:
    if text is None:
        return None
    start, sep, stop = text.partition(":")
    try:
        first, last = int(start), int(stop)
    except ValueError:
        raise UserError(f"--layout-seeds {text!r} is invalid: allowed is START:STOP (integers)") from None
    if not sep or not 0 <= first < last <= 2**31:
        raise UserError(f"--layout-seeds {text!r} is invalid: allowed is START:STOP with 0 <= START < STOP")
    return range(first, last)


@click.command("plan")
@checked_paths(
    inputs={
        "config_file": "--config",
        "layout_file": "--layout",
        "layout_dir": "--layout-dir",
        "weights": "--weights",
    },
    outputs={"out_file": "--out", "save_plan": "--save-plan", "save_trajectory_file": "--save-trajectory"},
)
@config_options()
@layout_options
@click.option(
    "--layout-seeds",
    default=None,
    metavar="START:STOP",
    help="Plan many layouts: those drawn from seeds START..STOP-1 (K and L from --set scenario.num_bds, "
    "scenario.side_m); rows to --out.",
)
@click.option(
    "--layout-dir",
    type=click.Path(exists=True, file_okay=False),
    default=None,
    help="Plan many layouts: every *.json layout file of this folder; rows to --out.",
)
@antenna_option
@click.option(
    "--method",
    type=RegistryChoice(method_names),
    default="cetsp",
    show_default=True,
    help="Planning method (registered): " + _method_help() + ".",
)
@click.option(
    "--margin",
    type=Metres(0.0, 1e4),
    default=None,
    help="Search: keep every visit this far [m] inside its BD's readable radius (default 0.002): a plan "
    "robust to a position error of about that size (mauav simulate --draws measures it).",
)
@click.option(
    "--max-rounds",
    type=click.IntRange(1, 10**6),
    default=None,
    help="Search: rounds of the order search (a bound by work: the same plan under any load; default 30, "
    "3000 / K above K = 100, unless --time-limit is given).",
)
@click.option(
    "--time-limit",
    type=Seconds(0, 86400, low_open=True),
    default=None,
    help="Search: wall time [s] of search and refinement instead (with --max-rounds: whichever ends first). "
    "More time, better plans, but plans that depend on the machine's load.",
)
@click.option(
    "--bound-time",
    type=Seconds(0, 86400),
    default=None,
    help="Lower-bound branch-and-bound time [s] (default 2 for a search, 0 for the policy: its closed-form "
    "bounds only, which cost nothing).",
)
@click.option(
    "--samples",
    type=click.IntRange(0, 4096),
    default=16,
    show_default=True,
    help="policy: candidates per symmetry of the square in best of N (0: greedy only).",
)
@click.option(
    "--place/--no-place",
    default=True,
    show_default=True,
    help="policy: move the hover points to the shortest path through the BDs' discs in the policy's order.",
)
@click.option(
    "--nudge/--no-nudge",
    default=False,
    show_default=True,
    help="policy: then move each hover point in turn to the best of 8 nearby points while the mission "
    "flown in the env falls (batched on the device, no order search; K <= 50 advised).",
)
@click.option(
    "--refine",
    "refine_s",
    type=Seconds(0, 3600),
    default=0.0,
    show_default=True,
    help="policy: then move its hover points, in its order, while the mission time falls, for this long "
    "[s] (the planner's refinement, no order search).",
)
@click.option(
    "--weights",
    type=InputFile(),
    multiple=True,
    help="policy: a weights file of mauav train-generalist; repeat it for an ensemble, whose networks' "
    "candidates all enter best of N (default: the shipped weights; the MA's are two networks).",
)
@click.option(
    "--solver",
    type=click.Choice(["auto", "pyvrp", "local"]),
    default="auto",
    show_default=True,
    help="Search: open-tour solver inside the planner.",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 1024),
    default=None,
    help="Many layouts, search methods: processes, one per core (default: the cores).",
)
@click.option(
    "--out",
    "out_file",
    type=NonEmptyPath(dir_okay=False),
    default=None,
    help="Many layouts: the rows (JSON Lines, one per layout); a summary goes beside it (.summary.json).",
)
@click.option(
    "--save-plan", type=NonEmptyPath(dir_okay=False), default=None, help="Write the plan (simulate's format)."
)
@save_trajectory_option
@draws_option
@draw_seed_option
@click.option(
    "--clairvoyant",
    is_flag=True,
    help="With --draws: also plan each draw's true positions with the close-enough planner (the reference "
    "no UAV can fly; about a second or more per draw).",
)
@quiet_option
@json_option
@friendly_errors
def plan_command(
    config: Config,
    layout_file: str | None,
    layout_seed: int | None,
    layout_seeds: str | None,
    layout_dir: str | None,
    antenna: str,
    method: str,
    margin: float | None,
    max_rounds: int | None,
    time_limit: float | None,
    bound_time: float | None,
    samples: int,
    place: bool,
    nudge: bool,
    refine_s: float,
    weights: tuple[str, ...],
    solver: str,
    workers: int | None,
    out_file: str | None,
    save_plan: str | None,
    save_trajectory_file: str | None,
    draws: int | None,
    draw_seed: int,
    clairvoyant: bool,
    quiet: bool,
    as_json: bool,
) -> None:
    """Plan hover points and a tour with a registered method; report the mission, the lower bound and the gap.

    Many layouts at once with --layout-seeds or --layout-dir (one row per layout to --out).
    """
    ctx = click.get_current_context()
    talk = not (quiet or as_json) and sys.stderr.isatty()  # progress lines for a person at a terminal
    chosen = get_method(method)
    given = {
        param: value
        for param, value in {
            "time_limit": time_limit,
            "max_rounds": max_rounds,
            "solver": solver,
            "samples": samples,
            "place": place,
            "nudge": nudge,
            "refine_s": refine_s,
            "weights": tuple(weights) or None,
            "margin": margin,
        }.items()
        if ctx.get_parameter_source(param) is click.core.ParameterSource.COMMANDLINE
    }
    values = {_OPTION_FIELDS[p][1]: v for p, v in given.items()}
    chosen.check_option_names(
        list(values), spell=lambda f: next(o for o, name in _OPTION_FIELDS.values() if name == f)
    )
    seeds = _parse_seed_range(layout_seeds)
    many = seeds is not None or layout_dir is not None
    if clairvoyant and draws is None:
        raise UserError("--clairvoyant needs --draws N")
    if many and draws is not None:
        raise UserError("--draws is for one layout (give --layout or --layout-seed)")
    if many:
        if layout_file is not None or layout_seed is not None or (seeds is not None and layout_dir):
            raise UserError("give one of --layout, --layout-seed, --layout-seeds, --layout-dir")
        if out_file is None:
            raise UserError("--layout-seeds and --layout-dir write rows: give --out FILE.jsonl")
        if save_plan or save_trajectory_file or bound_time is not None:
            raise UserError("--save-plan, --save-trajectory and --bound-time are for one layout")
        _plan_many(config, antenna, chosen, values, seeds, layout_dir, workers, Path(out_file), as_json,
                   talk)  # fmt: skip
        return
    if out_file is not None or workers is not None:
        raise UserError("--out and --workers are for many layouts (--layout-seeds or --layout-dir)")
    draw = (draws, draw_seed, clairvoyant, max_rounds)
    _plan_one(config, antenna, chosen, values, layout_file, layout_seed, bound_time, save_plan,
              save_trajectory_file, as_json, talk, draw)  # fmt: skip


def _plan_one(config, antenna, chosen, values, layout_file, layout_seed, bound_time, save_plan,
              save_trajectory_file, as_json, talk, draw) -> None:  # fmt: skip
    from mauav.jax_setup import use_compilation_cache

    use_compilation_cache()
    from mauav.planners import lower_bound

    layout = resolve_layout(config, layout_file, layout_seed)
    options = chosen.make_options(values)
    planner = chosen.planner
    reason = planner.unavailable(antenna, options)
    if reason:
        raise UserError(reason)
    if talk:  # progress for a person; a script's stderr keeps errors alone
        what = (
            "compiling the policy's programs (cached for the next call), then planning"
            if chosen.batched
            else ("compiling, then searching the order and refining the hover points")
        )
        click.echo(f"{planner.label(antenna, options)}: {what} ...", err=True)
    plan = planner.plan(config, layout, antenna, options)
    traj, summary = plan.trajectory, plan.summary
    if bound_time is None:
        bound_time = 0.0 if chosen.batched else 2.0
    if talk and bound_time > 0:
        click.echo(f"lower bound: branch-and-bound for up to {bound_time:g} s ...", err=True)
    bound = lower_bound(config, layout, antenna, time_limit_s=bound_time, upper_m=summary.distance_m)
    if save_plan:
        write_json_atomic(save_plan, plan.to_file(antenna, layout))
    report = {
        "summary": summary.to_dict(),
        "lower_bound_s": bound.mission_time_s,
        "lower_bound_parts_s": {"fly": bound.fly_time_s, "read": bound.read_time_s, "ma": bound.ma_time_s},
        "gap": bound.gap(summary.mission_time_s) if summary.all_read else None,
        "finished": summary.all_read,
        "bound_proved_shortest_tour": bound.proved_optimal,
        "planning_time_s": plan.planning_time_s,
        "method": plan.method,
        "label": plan.label,
    }
    save_trajectory(
        save_trajectory_file, traj, summary, antenna, plan.label, config, lower_bound_s=bound.mission_time_s
    )
    draws, draw_seed, clairvoyant, max_rounds = draw
    if draws is not None:
        told = None
        if clairvoyant:
            from mauav.planners.base import PlannerOptions
            from mauav.planners.clairvoyant import clairvoyant_draws

            if talk:
                click.echo(f"clairvoyant planner: planning {draws} draw(s) ...", err=True)
            told = lambda key, n: clairvoyant_draws(  # noqa: E731
                config, layout, antenna, key, n, PlannerOptions(max_rounds=max_rounds)
            )
        report["monte_carlo"] = monte_carlo_methods(
            config, antenna, layout, plan.actions, traj.served, draws, draw_seed, told
        )
    if as_json:
        echo_json(report)
        return
    from mauav.physics.antennas import get_antenna

    steerable = get_antenna(antenna).steerable
    click.echo(format_summary(summary, f"{plan.label}, planned in {plan.planning_time_s:.2f} s", steerable))
    turning = f", MA {bound.ma_time_s:.2f}" if steerable else ""
    click.echo(
        f"  lower bound       {bound.mission_time_s:10.2f} s  (fly {bound.fly_time_s:.2f}, "
        f"read {bound.read_time_s:.4f}{turning})"
    )
    proved = " (the shortest close-enough tour, proved)" if bound.proved_optimal else ""
    click.echo(f"  bound's tour      {bound.distance_m:10.1f} m{proved}")
    if summary.all_read:
        click.echo(f"  gap to the bound  {report['gap']:10.1%}")
    else:
        click.echo("  gap to the bound         n/a (the mission did not finish)")
    if "monte_carlo" in report:
        click.echo(format_monte_carlo(report["monte_carlo"], config))
    if save_plan:
        click.echo(f"plan -> {save_plan}")
    if save_trajectory_file:
        click.echo(f"trajectory -> {save_trajectory_file}")


def _plan_many(config, antenna, chosen, values, seeds, layout_dir, workers, out: Path, as_json, talk) -> None:
    if seeds is not None:
        sources = [(f"seed:{s}", s) for s in seeds]
    else:
        files = sorted(Path(layout_dir).glob("*.json"))
        if not files:
            raise UserError(f"--layout-dir {layout_dir!r} has no *.json layout files")
        sources = [(str(f), str(f)) for f in files]
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    workers = min(workers, len(sources))
    from mauav.jax_setup import use_compilation_cache

    use_compilation_cache()
    from mauav.runs.batch_plan import plan_batch_rows, summarise, write_summary

    options = chosen.make_options(values)
    reason = chosen.planner.unavailable(antenna, options)
    if reason:
        raise UserError(reason)
    label = chosen.planner.label(antenna, options)
    if talk:
        how = "in one batch per K" if chosen.batched else f"on {workers} process(es)"
        click.echo(f"planning {len(sources)} layouts with {label} {how} ...", err=True)
    import time

    started = time.perf_counter()
    count = [0]

    def on_row(row):
        count[0] += 1
        if talk and not chosen.batched and (count[0] % 10 == 0 or count[0] == len(sources)):
            click.echo(f"  {count[0]} planned", err=True)

    rows = plan_batch_rows(config, sources, antenna, chosen.name, options, out, workers, on_row)
    summary = summarise(rows) | {"wall_s": time.perf_counter() - started, "antenna": antenna}
    summary_path = out.with_name(out.stem + ".summary.json")
    write_summary(summary_path, summary, {"rows": str(out)})
    if as_json:
        echo_json(summary)
        return
    mean = summary["mission_time_s_mean"]
    click.echo(f"{label}: {summary['layouts']} layouts, every BD read on {summary['all_read']}")
    if mean is not None:
        click.echo(f"  mission time of those: mean {mean:.2f} s, worst {summary['mission_time_s_max']:.2f} s")
    click.echo(f"  wall time {summary['wall_s']:.1f} s; rows -> {out}; summary -> {summary_path}")
