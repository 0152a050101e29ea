"""``mauav run``: the main job on the paper's scenario, every method side by side.

On one fixed layout it trains SAC with the MA and with the FPA, evaluates
them deterministically, runs the planner (MA and FPA), the nearest-neighbour
baseline and the lower bound, and writes ``results.json``, ``REPORT.md`` and a
trajectory figure into the run directory. Training runs live in
subdirectories with checkpoints: running the same command again resumes
whatever was interrupted and skips what is done.
"""

import dataclasses
from pathlib import Path
from typing import Any

import jax

from mauav import __version__
from mauav.agents.runner import RunSpec, agent_config_dict, evaluate_run, train_or_resume
from mauav.agents.sac import SACConfig
from mauav.config import Config
from mauav.env import DataCollectionEnv, layout_from_seed
from mauav.experiments.plots import plot_trajectories
from mauav.fileio import write_json_atomic, write_text_atomic
from mauav.planners import lower_bound, nearest_neighbour_plan, plan_actions, plan_mission
from mauav.policy import PlanPolicy


def run_main_job(
    out_dir: str | Path,
    config: Config,
    layout_seed: int = 0,
    sac_steps: int | None = None,
    seeds: int = 1,
    progress: bool = True,
    echo=print,
) -> dict[str, Any]:
    """Run (or resume) the main job into ``out_dir``; returns the results."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    layout = layout_from_seed(layout_seed, config.scenario)
    agent = SACConfig() if sac_steps is None else SACConfig(total_steps=sac_steps)
    methods: dict[str, dict[str, Any]] = {}
    trajectories: dict[str, dict] = {}
    for antenna in ("ma", "fpa"):
        spec = RunSpec(
            algo="sac",
            antenna=antenna,
            agent=agent_config_dict(agent),
            scenario=config.to_dict(),
            layout_seed=layout_seed,
            seeds=seeds,
        )
        sub = out / f"sac-{antenna}"
        echo(f"training SAC + {antenna.upper()} ({agent.total_steps} steps, {seeds} seed(s)) -> {sub}")
        train_or_resume(spec, sub, progress)
        results = evaluate_run(sub, layout)
        best = min(
            range(len(results)), key=lambda i: results[i][1].mission_time_s if results[i][1].all_read else 1e9
        )
        traj, summary = results[best]
        name = f"SAC + {antenna.upper()}"
        methods[name] = summary.to_dict() | {"seed": best, "seeds": [r[1].mission_time_s for r in results]}
        trajectories[name] = traj.to_dict() | {
            "label": f"{name}: {summary.distance_m:.0f} m, {summary.mission_time_s:.1f} s"
        }
    for antenna in ("ma", "fpa"):
        env = DataCollectionEnv(config.scenario.num_bds, antenna)
        params = env.make_params(config, layout=layout)
        for label, make in (("planner", plan_mission), ("nearest neighbour", nearest_neighbour_plan)):
            if label == "nearest neighbour" and antenna == "fpa":
                continue
            echo(f"{label} + {antenna.upper()}")
            plan = make(config, layout, antenna)
            policy = PlanPolicy(label, plan_actions(config, layout, antenna, plan))
            traj, summary = policy.rollout(env, params, jax.random.PRNGKey(0))
            name = f"{label} + {antenna.upper()}"
            methods[name] = summary.to_dict() | {"planning_time_s": plan.planning_time_s}
            trajectories[name] = traj.to_dict() | {
                "label": f"{name}: {summary.distance_m:.0f} m, {summary.mission_time_s:.1f} s"
            }
    bounds = {}
    for antenna in ("ma", "fpa"):
        upper = methods[f"planner + {antenna.upper()}"]["distance_m"]
        bound = lower_bound(config, layout, antenna, upper_m=upper)
        bounds[antenna] = dataclasses.asdict(bound) | {"mission_time_s": bound.mission_time_s}
    for name, m in methods.items():
        bound_s = bounds["fpa" if name.endswith("FPA") else "ma"]["mission_time_s"]
        m["gap_to_bound"] = (m["mission_time_s"] - bound_s) / bound_s
    results = {
        "mauav_version": __version__,
        "layout_seed": layout_seed,
        "config": config.to_dict(),
        "sac": agent_config_dict(agent),
        "methods": methods,
        "lower_bound": bounds,
        "paper": {
            "SAC + MA": {"distance_m": 365.01, "mission_time_s": 49.00},
            "AC + MA": {"distance_m": 447.89, "mission_time_s": 63.69},
        },
    }
    write_json_atomic(out / "results.json", results)
    write_json_atomic(out / "trajectories.json", trajectories)
    figure = plot_trajectories(trajectories, float(config.scenario.side_m), out / "trajectories")
    write_text_atomic(out / "REPORT.md", report_markdown(results, [p.name for p in figure]))
    return results


def results_table(results: dict[str, Any]) -> str:
    """The comparison table (Markdown)."""
    head = (
        "| method | all read | mission time [s] | flying [s] | MA [s] | reading [s] | energy [J] | "
        "flight / hover / comm / MA [J] | distance [m] | hover points | gap to bound |"
    )
    lines = [head, "|" + "---|" * 11]
    for name, m in results["methods"].items():
        e = m["energy_j"]
        status = "yes" if m["all_read"] else f"**no** ({m['bds_read']}/{m['num_bds']})"
        gap = f"{m['gap_to_bound']:.1%}" if m["all_read"] else "n/a (did not finish)"
        lines.append(
            f"| {name} | {status} | {m['mission_time_s']:.2f} | {m['fly_time_s']:.2f} | {m['ma_time_s']:.2f} | "
            f"{m['read_time_s']:.3f} | {m['total_energy_j']:.0f} | {e['flight']:.0f} / {e['hover']:.0f} / "
            f"{e['comm']:.2f} / {e['ma']:.1f} | {m['distance_m']:.1f} | {m['hover_points']} | {gap} |"
        )
    for ant, b in results["lower_bound"].items():
        lines.append(
            f"| lower bound ({ant.upper()}) | – | {b['mission_time_s']:.2f} | {b['fly_time_s']:.2f} | 0 | "
            f"{b['read_time_s']:.3f} | – | – | {b['distance_m']:.1f} | – | – |"
        )
    return "\n".join(lines)


def report_markdown(results: dict[str, Any], figures: list[str]) -> str:
    paper = results["paper"]
    return "\n".join(
        [
            "# mauav main job",
            "",
            f"Paper scenario (K = {results['config']['scenario']['num_bds']}, L = {results['config']['scenario']['side_m']:g} m), "
            f"layout seed {results['layout_seed']}, mauav {results['mauav_version']}. SAC: "
            f"{results['sac']['total_steps']} env steps per seed; learned policies evaluated deterministically.",
            "",
            results_table(results),
            "",
            f"Paper (its own layout): SAC + MA {paper['SAC + MA']['distance_m']} m / {paper['SAC + MA']['mission_time_s']} s; "
            f"AC + MA {paper['AC + MA']['distance_m']} m / {paper['AC + MA']['mission_time_s']} s.",
            "",
            f"![trajectories]({figures[0]})",
            "",
        ]
    )
