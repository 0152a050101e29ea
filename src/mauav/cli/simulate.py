"""``mauav simulate``: run a plan through the environment and print the mission breakdown."""

import click
import jax

from mauav.cli.common import Config, UserError, config_options, echo_json, friendly_errors
from mauav.env import DataCollectionEnv, layout_from_seed, load_layout
from mauav.env.plan import load_plan, plan_to_actions
from mauav.env.rollout import MissionSummary, Trajectory, rollout_actions
from mauav.fileio import write_json_atomic


def layout_options(func):
    func = click.option("--layout-seed", type=int, default=None, help="Fixed layout drawn from this seed.")(
        func
    )
    return click.option(
        "--layout",
        "layout_file",
        type=click.Path(dir_okay=False),
        default=None,
        help="Layout JSON file (schema in docs/environment.md).",
    )(func)


def resolve_layout(
    config: Config, layout_file: str | None, layout_seed: int | None, default_seed: int | None = None
):
    """The layout named by --layout or --layout-seed (exactly one, unless a default seed is given)."""
    if layout_file is not None and layout_seed is not None:
        raise UserError("give either --layout or --layout-seed, not both")
    if layout_file is not None:
        return load_layout(layout_file, config.scenario)
    if layout_seed is None:
        if default_seed is None:
            raise UserError("give --layout FILE or --layout-seed N")
        layout_seed = default_seed
    return layout_from_seed(layout_seed, config.scenario)


def format_summary(summary: MissionSummary, title: str) -> str:
    """Human-readable mission breakdown."""
    e = summary.energy_j
    status = "all BDs read" if summary.all_read else f"only {summary.bds_read} of {summary.num_bds} BDs read"
    if summary.truncated:
        status += " (step limit reached)"
    lines = [
        title,
        f"  status            {status}",
        f"  mission time      {summary.mission_time_s:10.2f} s",
        f"    flying          {summary.fly_time_s:10.2f} s",
        f"    MA turning      {summary.ma_time_s:10.3f} s",
        f"    reading         {summary.read_time_s:10.4f} s",
        f"  energy            {summary.total_energy_j:10.1f} J",
        f"    flight          {e['flight']:10.1f} J",
        f"    hover           {e['hover']:10.1f} J",
        f"    communication   {e['comm']:10.3f} J",
        f"    MA              {e['ma']:10.2f} J",
        f"  distance flown    {summary.distance_m:10.2f} m",
        f"  hover points      {summary.hover_points:10d}",
        f"  steps             {summary.steps:10d}",
        f"  return            {summary.episode_return:10.2f}",
    ]
    return "\n".join(lines)


def trajectory_report(traj: Trajectory, summary: MissionSummary) -> dict:
    return {"summary": summary.to_dict(), "trajectory": traj.to_dict()}


@click.command("simulate")
@config_options
@click.option("--plan", "plan_file", required=True, type=click.Path(dir_okay=False), help="Plan JSON file.")
@layout_options
@click.option("--antenna", type=click.Choice(["ma", "fpa"]), default="ma", show_default=True)
@click.option(
    "--save-trajectory",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the per-step trajectory as JSON.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@friendly_errors
def simulate_command(
    config: Config,
    plan_file: str,
    layout_file: str | None,
    layout_seed: int | None,
    antenna: str,
    save_trajectory: str | None,
    as_json: bool,
) -> None:
    """Evaluate a plan (actions or hover points) under the package's physics."""
    steps = load_plan(plan_file)
    layout = resolve_layout(config, layout_file, layout_seed)
    env = DataCollectionEnv(config.scenario.num_bds, antenna)
    params = env.make_params(config, layout=layout)
    actions = plan_to_actions(env, params, steps)
    traj, summary = rollout_actions(env, params, actions, jax.random.PRNGKey(0))
    if save_trajectory:
        write_json_atomic(save_trajectory, trajectory_report(traj, summary))
    if as_json:
        echo_json(summary.to_dict())
    else:
        click.echo(format_summary(summary, f"Plan {plan_file} ({antenna.upper()}, {len(steps)} steps)"))
