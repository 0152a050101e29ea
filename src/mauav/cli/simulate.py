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


def format_monte_carlo(stats: dict, config: Config) -> str:
    """The Monte Carlo lines of ``simulate --draws`` (open loop: the plan flown as it is in every world)."""
    sc, radio = config.scenario, config.radio
    world = (
        f"position error {sc.position_error_m:g} m ({sc.position_error_model}), LoS state {radio.los_state}, "
        f"shadowing {radio.shadowing_db:g} dB"
    )
    lines = [f"Open loop in {stats['draws']} Monte Carlo worlds ({world}):"]
    lines.append(f"  every BD read    {stats['complete_share']:10.1%} of the draws")
    if stats["mission_time_s_mean"] is not None:
        lines.append(
            f"  mission time     {stats['mission_time_s_mean']:10.2f} s mean, "
            f"{stats['mission_time_s_p95']:.2f} s 95th percentile (draws that read every BD)"
        )
    lines.append(f"  BDs left unread  {stats['unread_mean']:10.2f} per draw on average")
    return "\n".join(lines)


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
@click.option(
    "--draws",
    type=click.IntRange(1, 1_000_000),
    default=None,
    help="Also fly the plan open loop in this many Monte Carlo worlds of the uncertainty options "
    "(--set scenario.position_error_m=S, radio.los_state=drawn, radio.shadowing_db=D) and report the "
    "share that read every BD and their mission time.",
)
@click.option(
    "--draw-seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="Seed of the draws."
)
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
    as_json: bool,
) -> None:
    """Evaluate a plan (actions or hover points) under the package's physics."""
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
    save_trajectory(save_trajectory_file, traj, summary, antenna, f"plan + {env.antenna.label}", config)
    uncertainty = None
    if draws is not None:
        from mauav.env.uncertainty import check_draws, monte_carlo_plan, summarise_draws, uncertain

        check_draws(draws, config.scenario.num_bds, int(config.mdp.max_steps))
        if not uncertain(config):
            click.echo("warning: no uncertainty option is set: every draw is the nominal mission", err=True)
        results = monte_carlo_plan(env, params, actions, jax.random.PRNGKey(draw_seed), draws)
        uncertainty = summarise_draws(results)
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
