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
    save_trajectory,
    save_trajectory_option,
)


@click.command("simulate")
@config_options()
@click.option("--plan", "plan_file", required=True, type=click.Path(dir_okay=False), help="Plan JSON file.")
@layout_options
@antenna_option
@save_trajectory_option
@json_option
@friendly_errors
def simulate_command(
    config: Config,
    plan_file: str,
    layout_file: str | None,
    layout_seed: int | None,
    antenna: str,
    save_trajectory_file: str | None,
    as_json: bool,
) -> None:
    """Evaluate a plan (actions or hover points) under the package's physics."""
    import jax

    from mauav.env import make_env
    from mauav.env.plan import load_plan, plan_to_actions
    from mauav.env.rollout import rollout_actions

    check_output_file(save_trajectory_file)
    steps = load_plan(plan_file)
    layout = resolve_layout(config, layout_file, layout_seed)
    env, params = make_env(config, antenna, layout)
    actions = plan_to_actions(env, params, steps)
    traj, summary = rollout_actions(env, params, actions, jax.random.PRNGKey(0))
    save_trajectory(save_trajectory_file, traj, summary, antenna, f"plan + {env.antenna.label}", config)
    if as_json:
        echo_json(summary.to_dict())
    else:
        click.echo(format_summary(summary, f"Plan {plan_file} ({env.antenna.label}, {len(steps)} steps)"))
