"""``mauav simulate``: run a plan through the environment and print the mission breakdown."""

import click

from mauav.cli.common import (
    Config,
    InputFile,
    UserError,
    antenna_option,
    checked_paths,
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
from mauav.cli.monte_carlo import (
    draw_seed_option,
    draw_trajectory_option,
    draws_option,
    format_monte_carlo,
    monte_carlo_methods,
    save_draw,
)


@click.command("simulate")
@checked_paths(
    inputs={"config_file": "--config", "plan_file": "--plan", "layout_file": "--layout"},
    outputs={"save_trajectory_file": "--save-trajectory"},
)
@config_options()
@click.option("--plan", "plan_file", required=True, type=InputFile(), help="Plan JSON file.")
@layout_options
@antenna_option
@save_trajectory_option
@draws_option
@draw_seed_option
@draw_trajectory_option
@json_option
@click.pass_context
@friendly_errors
def simulate_command(
    ctx: click.Context,
    config: Config,
    plan_file: str,
    layout_file: str | None,
    layout_seed: int | None,
    antenna: str,
    save_trajectory_file: str | None,
    draws: int | None,
    draw_seed: int,
    draw_index: int | None,
    as_json: bool,
) -> None:
    """Evaluate a plan (actions or hover points) under the package's physics."""
    if draw_index is not None and (draws is None or save_trajectory_file is None):
        raise UserError("--draw-trajectory needs --draws N and --save-trajectory FILE")
    if draw_index is not None and draw_index >= draws:
        raise UserError(f"--draw-trajectory {draw_index} is invalid: allowed is a draw in [0, {draws - 1}]")
    import jax

    from mauav.env import make_env
    from mauav.env.layout import layout_fingerprint
    from mauav.env.plan import load_plan, plan_to_actions
    from mauav.env.rollout import rollout_actions

    plan = load_plan(plan_file, config.mdp.max_steps)
    planned_for = plan.antenna
    if planned_for is not None and planned_for != antenna:
        if ctx.get_parameter_source("antenna") == click.core.ParameterSource.DEFAULT:
            antenna = planned_for  # the plan says which antenna it was made for
        else:
            raise UserError(
                f"plan file {plan_file!r} was made for the {planned_for!r} antenna but --antenna {antenna} "
                "was given: drop --antenna, or use a plan of that antenna"
            )
    steps = plan.steps
    layout = resolve_layout(config, layout_file, layout_seed)
    if plan.layout is not None and plan.layout != layout_fingerprint(layout):
        raise UserError(
            f"plan file {plan_file!r} was planned for another layout (its BDs differ from this one's): "
            "give the layout it was planned for with --layout or --layout-seed"
        )
    env, params = make_env(config, antenna, layout)
    actions = plan_to_actions(env, params, steps)
    traj, summary = rollout_actions(env, params, actions, jax.random.PRNGKey(0))
    label = f"plan + {env.antenna.label}"
    if draw_index is None:
        save_trajectory(save_trajectory_file, traj, summary, antenna, label, config)
    else:
        save_draw(save_trajectory_file, config, antenna, layout, actions, traj.served, draws, draw_seed,
                  draw_index, label)  # fmt: skip
    uncertainty = None
    if draws is not None:
        uncertainty = monte_carlo_methods(config, antenna, layout, actions, traj.served, draws, draw_seed)
    if as_json:
        echo_json(
            summary.to_dict() if uncertainty is None else {**summary.to_dict(), "monte_carlo": uncertainty}
        )
        return
    click.echo(
        format_summary(
            summary, f"Plan {plan_file} ({env.antenna.label}, {len(steps)} steps)", env.antenna.steerable
        )
    )
    if uncertainty is not None:
        click.echo(format_monte_carlo(uncertainty, config))
