"""The Monte Carlo options and report of ``mauav simulate`` and ``mauav plan`` (missions under uncertainty).

``--draws N`` flies the mission in N worlds drawn by the uncertainty options (docs/physics.md reading 17)
open loop and closed loop (plan + repair, ``env.closed_loop``) on the same draws; ``plan --clairvoyant``
adds the planner told each draw's true positions (``planners.clairvoyant``).
"""

from collections.abc import Callable
from typing import Any

import click
import numpy as np

from mauav.config import Config

draws_option = click.option(
    "--draws",
    type=click.IntRange(1, 1_000_000),
    default=None,
    help="Also fly the mission in this many Monte Carlo worlds of the uncertainty options (--set "
    "scenario.position_error_m=S, radio.los_state=drawn, radio.shadowing_db=D), open loop and closed "
    "loop (plan + repair, probing on the way while the steps allow: raise mdp.max_steps, to 300 for K = 20), "
    "and report the share that read every BD and their mission time.",
)
draw_seed_option = click.option(
    "--draw-seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="Seed of the draws."
)


draw_trajectory_option = click.option(
    "--draw-trajectory",
    "draw_index",
    type=click.IntRange(0, 999_999),
    default=None,
    help="With --draws and --save-trajectory: save draw INDEX's closed-loop flight instead of the nominal "
    "one (mauav view shows its true and nominal BD positions and the reads that failed).",
)


def describe_world(config: Config) -> str:
    sc, radio = config.scenario, config.radio
    return (
        f"position error {sc.position_error_m:g} m ({sc.position_error_model}), LoS state {radio.los_state}, "
        f"shadowing {radio.shadowing_db:g} dB"
    )


def format_monte_carlo(methods: dict[str, dict], config: Config) -> str:
    """One block per method: the share of draws that read every BD, their mission time, BDs left unread."""
    first = next(iter(methods.values()))
    lines = [f"In {first['draws']} Monte Carlo worlds ({describe_world(config)}):"]
    for name, stats in methods.items():
        lines.append(f"  {name}")
        lines.append(f"    every BD read    {stats['complete_share']:10.1%} of the draws")
        if stats["mission_time_s_mean"] is not None:
            lines.append(
                f"    mission time     {stats['mission_time_s_mean']:10.2f} s mean, "
                f"{stats['mission_time_s_p95']:.2f} s 95th percentile (draws that read every BD)"
            )
        lines.append(f"    BDs left unread  {stats['unread_mean']:10.2f} per draw on average")
        if "repairs_mean" in stats:
            lines.append(f"    repair steps     {stats['repairs_mean']:10.2f} per draw on average")
        if "planning_time_s_mean" in stats:
            lines.append(f"    planning         {stats['planning_time_s_mean']:10.2f} s per draw")
    return "\n".join(lines)


def monte_carlo_methods(
    config: Config,
    antenna: str,
    layout,
    actions: np.ndarray,
    served: np.ndarray,
    draws: int,
    draw_seed: int,
    clairvoyant: Callable[[Any, int], Any] | None = None,
) -> dict[str, dict]:
    """Open loop and closed loop (and, given ``clairvoyant(key, draws) -> (DrawResults, seconds)``, the
    clairvoyant planner) in the same ``draws`` worlds, each summarised by ``summarise_draws``."""
    from mauav.env.uncertainty import (
        check_draws,
        monte_carlo_closed_loop,
        monte_carlo_plan,
        summarise_draws,
    )

    steps = int(config.mdp.max_steps)
    check_draws(draws, config.scenario.num_bds, steps)
    env, params, key, radii, flight = _closed_loop_inputs(config, antenna, layout, actions, served, draw_seed)
    out = {"open loop": summarise_draws(monte_carlo_plan(env, params, actions, key, draws, steps))}
    closed = monte_carlo_closed_loop(env, params, flight, radii, key, draws, steps)
    out["closed loop (plan + repair)"] = summarise_draws(closed)
    if clairvoyant is not None:
        told, seconds = clairvoyant(key, draws)
        out["clairvoyant planner (told the true positions)"] = {
            **summarise_draws(told),
            "planning_time_s_mean": float(np.mean(seconds)),
        }
    return out


def _closed_loop_inputs(
    config: Config, antenna: str, layout, actions: np.ndarray, served, draw_seed: int, warn: bool = True
):
    import jax

    from mauav.env import make_env
    from mauav.env.closed_loop import closed_loop_plan
    from mauav.env.uncertainty import uncertain
    from mauav.physics.antennas import get_antenna
    from mauav.physics.link import readable_radii_m

    if warn and not uncertain(config):
        click.echo("warning: no uncertainty option is set: every draw is the nominal mission", err=True)
    env, params = make_env(config, antenna, layout)
    key = jax.random.PRNGKey(draw_seed)
    xi_db = None if layout.xi_db is None else np.asarray(layout.xi_db, np.float64)
    radii, _ = readable_radii_m(config, get_antenna(antenna), xi_db, config.scenario.num_bds)
    actions = np.asarray(actions, np.float32).reshape(-1, 6)
    expected = np.zeros((len(actions), env.num_bds), bool)  # a flight that ended early read nothing after
    expected[: len(served)] = np.asarray(served, bool)[: len(actions)]
    return env, params, key, radii, closed_loop_plan(actions, expected)


def save_draw(
    path: str,
    config: Config,
    antenna: str,
    layout,
    actions: np.ndarray,
    served: np.ndarray,
    draws: int,
    draw_seed: int,
    index: int,
    method: str,
) -> None:
    """Write draw ``index``'s closed-loop flight as a mission file, with the nominal BD positions and the
    reads that failed (``mauav view`` draws them)."""
    from mauav.cli.common import trajectory_report
    from mauav.env.uncertainty import closed_loop_draw
    from mauav.fileio import write_json_atomic

    env, params, key, radii, flight = _closed_loop_inputs(
        config, antenna, layout, actions, served, draw_seed, warn=False
    )
    one = closed_loop_draw(env, params, flight, radii, key, draws, index, int(config.mdp.max_steps))
    report = trajectory_report(
        one.trajectory,
        one.summary,
        antenna=antenna,
        method=f"{method}, closed loop, draw {index} of {draws} (seed {draw_seed})",
        config=config.to_dict(),
    )
    report["trajectory"] |= {
        "nominal_bd_xy_m": np.round(one.nominal_xy_m, 6).tolist(),
        "failed_reads": [list(pair) for pair in one.failed],
    }
    write_json_atomic(path, report)
