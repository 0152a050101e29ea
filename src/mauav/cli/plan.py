"""``mauav plan``: the classical planner and the lower bound for one layout."""

import click

from mauav.cli.common import (
    Config,
    NonEmptyPath,
    Seconds,
    UserError,
    antenna_option,
    check_output_file,
    config_options,
    echo_json,
    format_summary,
    friendly_errors,
    json_option,
    layout_options,
    resolve_layout,
    save_trajectory,
    save_trajectory_option,
)
from mauav.fileio import write_json_atomic


@click.command("plan")
@config_options()
@layout_options
@antenna_option
@click.option(
    "--time-limit",
    type=Seconds(0, 86400, low_open=True),
    default=None,
    help="Planner search time [s] (default 1 + 0.1 K, at most 30; compiling comes before it). More time, better plans.",
)
@click.option(
    "--bound-time",
    type=Seconds(0, 86400),
    default=2.0,
    show_default=True,
    help="Lower-bound branch-and-bound time [s].",
)
@click.option(
    "--method",
    type=click.Choice(["cetsp", "cover", "policy"]),
    default="cetsp",
    show_default=True,
    help="cetsp: close-enough tour for the mission time; cover: the first planner (fewest hover points); "
    "policy: the pretrained generalist network (no search, docs/generalist.md).",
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
    "flown in the env falls (batched on the device, no order search; about 0.1 s at K = 20, K <= 50 advised).",
)
@click.option(
    "--refine",
    "refine_s",
    type=Seconds(0, 3600),
    default=0.0,
    show_default=True,
    help="policy: then move its hover points, in its order, while the mission time falls, for this long "
    "[s] (the planner's refinement, no order search; about 0.5 s brings the MA within 1-2% of the planner).",
)
@click.option(
    "--weights",
    type=NonEmptyPath(dir_okay=False),
    multiple=True,
    help="policy: a weights file of mauav train-generalist; repeat it for an ensemble, whose networks' "
    "candidates all enter best of N (default: the shipped weights; the MA's are two networks).",
)
@click.option(
    "--solver",
    type=click.Choice(["auto", "pyvrp", "local"]),
    default="auto",
    show_default=True,
    help="Open-tour solver inside the planner.",
)
@click.option(
    "--save-plan", type=NonEmptyPath(dir_okay=False), default=None, help="Write the plan (simulate's format)."
)
@save_trajectory_option
@json_option
@friendly_errors
def plan_command(
    config: Config,
    layout_file: str | None,
    layout_seed: int | None,
    antenna: str,
    time_limit: float | None,
    bound_time: float,
    method: str,
    solver: str,
    samples: int,
    place: bool,
    nudge: bool,
    refine_s: float,
    weights: tuple[str, ...],
    save_plan: str | None,
    save_trajectory_file: str | None,
    as_json: bool,
) -> None:
    """Plan hover points and a tour; report the mission, the lower bound and the gap."""
    import jax

    from mauav.env import make_env
    from mauav.planners import PlannerOptions, lower_bound, plan_actions, plan_mission
    from mauav.policy import PlanPolicy

    if method == "policy" and (time_limit is not None or solver != "auto"):
        raise UserError("--time-limit and --solver are the planner's: the policy has no search")
    if method != "policy" and (weights or refine_s > 0 or nudge):
        raise UserError("--weights, --nudge and --refine are for --method policy")
    check_output_file(save_plan, [layout_file])
    check_output_file(save_trajectory_file, [layout_file, save_plan])
    layout = resolve_layout(config, layout_file, layout_seed)
    env, params = make_env(config, antenna, layout)
    if method == "policy":
        from mauav.runs.generalist_plan import plan_with_policy, weights_files

        files = weights_files(antenna, weights or None)  # none given: the shipped ones
        networks = len(files)
        plan = plan_with_policy(
            config, layout, antenna, samples, place, files, refine_s=refine_s, nudge=nudge
        )
        how = "greedy" if samples == 0 else f"best of {8 * samples * networks}"
        how += f", {networks} networks" if networks > 1 else ""
        post = (
            (", placed" if place else "")
            + (", nudged" if nudge else "")
            + (f", refined {refine_s:g} s" if refine_s > 0 else "")
        )
        label = f"generalist policy + {env.antenna.label} ({how}{post})"
    else:
        options = PlannerOptions(time_limit_s=time_limit, solver=solver, method=method)
        plan = plan_mission(config, layout, antenna, options)
        label = f"planner + {env.antenna.label}"
    policy = PlanPolicy(label, plan_actions(config, layout, antenna, plan))
    traj, summary = policy.rollout(env, params, jax.random.PRNGKey(0))
    bound = lower_bound(config, layout, antenna, time_limit_s=bound_time, upper_m=summary.distance_m)
    if save_plan:
        write_json_atomic(save_plan, {"antenna": antenna, "steps": plan.steps()})
    report = {
        "summary": summary.to_dict(),
        "lower_bound_s": bound.mission_time_s,
        "lower_bound_parts_s": {"fly": bound.fly_time_s, "read": bound.read_time_s, "ma": bound.ma_time_s},
        "gap": bound.gap(summary.mission_time_s) if summary.all_read else None,
        "finished": summary.all_read,
        "bound_proved_shortest_tour": bound.proved_optimal,
        "planning_time_s": plan.planning_time_s,
        "method": plan.method,
    }
    save_trajectory(
        save_trajectory_file, traj, summary, antenna, label, config, lower_bound_s=bound.mission_time_s
    )
    if as_json:
        echo_json(report)
        return
    click.echo(format_summary(summary, f"{label}, planned in {plan.planning_time_s:.2f} s"))
    click.echo(
        f"  lower bound       {bound.mission_time_s:10.2f} s  (fly {bound.fly_time_s:.2f}, "
        f"read {bound.read_time_s:.4f}, MA {bound.ma_time_s:.2f})"
    )
    proved = " (the shortest close-enough tour, proved)" if bound.proved_optimal else ""
    click.echo(f"  bound's tour      {bound.distance_m:10.1f} m{proved}")
    if summary.all_read:
        click.echo(f"  gap to the bound  {report['gap']:10.1%}")
    else:
        click.echo("  gap to the bound         n/a (the mission did not finish)")
    if save_plan:
        click.echo(f"plan -> {save_plan}")
    if save_trajectory_file:
        click.echo(f"trajectory -> {save_trajectory_file}")
