"""``mauav plan``: the classical planner and the lower bound for one layout."""

import click
import jax

from mauav.cli.common import Config, config_options, echo_json, friendly_errors
from mauav.cli.simulate import format_summary, layout_options, resolve_layout
from mauav.env import DataCollectionEnv
from mauav.fileio import write_json_atomic
from mauav.planners import PlannerOptions, lower_bound, plan_actions, plan_mission
from mauav.policy import PlanPolicy


@click.command("plan")
@config_options
@layout_options
@click.option("--antenna", type=click.Choice(["ma", "fpa"]), default="ma", show_default=True)
@click.option(
    "--time-limit", type=float, default=1.0, show_default=True, help="Tour solver time per call [s]."
)
@click.option("--solver", type=click.Choice(["auto", "pyvrp", "local"]), default="auto", show_default=True)
@click.option(
    "--save-plan", type=click.Path(dir_okay=False), default=None, help="Write the plan (simulate's format)."
)
@click.option("--json", "as_json", is_flag=True)
@friendly_errors
def plan_command(
    config: Config,
    layout_file: str | None,
    layout_seed: int | None,
    antenna: str,
    time_limit: float,
    solver: str,
    save_plan: str | None,
    as_json: bool,
) -> None:
    """Plan hover points and a tour; report the mission, the lower bound and the gap."""
    if time_limit <= 0:
        raise ValueError(f"--time-limit = {time_limit} is invalid: allowed is a number > 0")
    layout = resolve_layout(config, layout_file, layout_seed)
    plan = plan_mission(config, layout, antenna, PlannerOptions(time_limit_s=time_limit, solver=solver))
    env = DataCollectionEnv(config.scenario.num_bds, antenna)
    params = env.make_params(config, layout=layout)
    policy = PlanPolicy(f"planner-{antenna}", plan_actions(config, layout, antenna, plan))
    _, summary = policy.rollout(env, params, jax.random.PRNGKey(0))
    bound = lower_bound(config, layout, antenna)
    if save_plan:
        write_json_atomic(save_plan, {"antenna": antenna, "steps": plan.steps()})
    report = {
        "summary": summary.to_dict(),
        "lower_bound_s": bound.mission_time_s,
        "lower_bound_parts_s": {"fly": bound.fly_time_s, "read": bound.read_time_s, "ma": bound.ma_time_s},
        "gap": bound.gap(summary.mission_time_s),
        "planning_time_s": plan.planning_time_s,
    }
    if as_json:
        echo_json(report)
        return
    click.echo(
        format_summary(summary, f"Planner ({antenna.upper()}), planned in {plan.planning_time_s:.2f} s")
    )
    click.echo(
        f"  lower bound       {bound.mission_time_s:10.2f} s  (fly {bound.fly_time_s:.2f}, "
        f"read {bound.read_time_s:.4f}, MA {bound.ma_time_s:.2f})"
    )
    click.echo(f"  gap to the bound  {report['gap']:10.1%}")
    if save_plan:
        click.echo(f"plan -> {save_plan}")
