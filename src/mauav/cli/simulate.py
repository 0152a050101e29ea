"""``mauav simulate``: run a plan through the environment and print the mission breakdown."""

import click

from mauav.cli.common import (
    Config,
    antenna_option,
    check_output_file,
    config_options,
    echo_json,
    format_summary,
    friendly_errors,
    json_option,
    layout_options,
    resolve_layout,
    trajectory_report,
)
from mauav.fileio import write_json_atomic


@click.command("simulate")
@config_options()
@click.option("--plan", "plan_file", required=True, type=click.Path(dir_okay=False), help="Plan JSON file.")
@layout_options
@antenna_option
@click.option(
    "--save-trajectory",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the per-step trajectory as JSON (mauav view reads it).",
)
@json_option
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
    import jax

    from mauav.env import make_env
    from mauav.env.plan import load_plan, plan_to_actions
    from mauav.env.rollout import rollout_actions

    check_output_file(save_trajectory)
    steps = load_plan(plan_file)
    layout = resolve_layout(config, layout_file, layout_seed)
    env, params = make_env(config, antenna, layout)
    actions = plan_to_actions(env, params, steps)
    traj, summary = rollout_actions(env, params, actions, jax.random.PRNGKey(0))
    if save_trajectory:
        report = trajectory_report(
            traj, summary, antenna=antenna, method=f"plan + {env.antenna.label}", config=config.to_dict()
        )
        write_json_atomic(save_trajectory, report)
    if as_json:
        echo_json(summary.to_dict())
    else:
        click.echo(format_summary(summary, f"Plan {plan_file} ({env.antenna.label}, {len(steps)} steps)"))
