"""``mauav run``: the main job on the paper's scenario, every method side by side.

On one fixed layout it trains SAC with the MA and with the FPA, in the
default (guided) setup and in the paper's (``setups.py``), evaluates them
deterministically, runs the planner (MA and FPA), the nearest-neighbour
baseline, the lower bound and the shipped generalist policy (MA and FPA;
``generalist/planner.py``), and writes ``results.json``, ``REPORT.md`` and a
trajectory figure into the run directory. It is a small experiment: the same
:class:`~mauav.runs.jobs.Job` s as ``mauav reproduce``, under ``jobs/<key>/``,
on the local engine (one single-threaded process pinned to each core, in the
table's order); running the same command again resumes whatever was
interrupted and skips what is done.
"""

from pathlib import Path
from typing import Any

from mauav import __version__
from mauav.agents.registry import get_algorithm
from mauav.config import Config
from mauav.fileio import directory_lock, write_json_atomic, write_text_atomic
from mauav.physics.antennas import ANTENNAS, DEFAULT_ANTENNA
from mauav.physics.parts import ENERGY_LABELS, ENERGY_PARTS
from mauav.provenance import compute_environment, describe_environment
from mauav.reports.figures import PAPER_FIG5
from mauav.reports.missions import load_missions
from mauav.reports.plots import plot_trajectories
from mauav.runs.jobs import Job, best_evaluation, job_dir, load_result, pending_jobs, run_with_progress
from mauav.runs.setups import DEFAULT_SETUP, SETUP_PAPER, apply_setup, get_setup


def main_jobs(
    config: Config, layout_seed: int = 0, sac_steps: int | None = None, seeds: int = 1
) -> list[Job]:
    """SAC in the default (guided) and the paper setup, the planner and the generalist policy with every
    registered antenna, and the nearest-neighbour baseline (MA).

    The guided jobs come first, labelled "SAC + MA (planner-guided)"; the paper's "SAC + MA (paper setup)".
    ``sac_steps`` sets both setups' steps (default: each setup's own).
    """
    sac = get_algorithm("sac")
    jobs = []
    for name in (DEFAULT_SETUP, SETUP_PAPER):
        setup_config, agents = apply_setup(get_setup(name), config, (sac.name,))
        values = dict(agents[sac.name])
        if sac_steps is not None:
            values["total_steps"] = sac_steps
        agent = sac.config_dict(sac.make_config(values))
        scenario = setup_config.to_dict()
        jobs += [
            Job("learn", antenna, scenario, layout_seed, algo="sac", agent=agent, seeds=seeds, setup=name)
            for antenna in ANTENNAS
        ]
    scenario = config.to_dict()
    jobs += [Job("plan", antenna, scenario, layout_seed) for antenna in ANTENNAS]
    jobs.append(Job("plan", DEFAULT_ANTENNA, scenario, layout_seed, planner="nearest"))
    jobs += [
        Job("plan", antenna, scenario, layout_seed, planner="policy")
        for antenna in ANTENNAS
        if policy_unavailable(antenna) is None
    ]
    return jobs


def policy_unavailable(antenna: str) -> str | None:
    """Why the generalist policy cannot serve ``antenna`` in the main job (None: it can)."""
    from mauav.planning import get_method

    method = get_method("policy")
    return method.planner.unavailable(antenna, method.make_options())


def run_main_job(
    out_dir: str | Path,
    config: Config,
    layout_seed: int = 0,
    sac_steps: int | None = None,
    seeds: int = 1,
    progress: bool = True,
    echo=print,
) -> dict[str, Any]:
    """Run (or resume) the main job into ``out_dir``; returns the results (the directory is locked meanwhile)."""
    with directory_lock(out_dir, "main job"):
        return _run_main_job(Path(out_dir), config, layout_seed, sac_steps, seeds, progress, echo)


def _run_jobs(out: Path, jobs: list[Job], progress: bool, echo) -> None:
    """Run the jobs without a result, one per core; failures are raised together once every job has run
    (the finished ones are kept for the next run)."""
    todo = pending_jobs(jobs, out)
    for job in jobs:
        echo(f"{'reusing' if job not in todo else 'queued'} {job.method.label} -> {job_dir(out, job)}")
    failed = []

    def failure(job: Job, outcome: dict[str, Any]) -> None:
        failed.append(
            f"{job.method.label} failed: {outcome['error']} (see {job_dir(out, job) / 'error.txt'})"
        )

    run_with_progress(todo, out, "main job", progress, on_failure=failure)
    if failed:
        raise RuntimeError("; ".join(failed))


def _run_main_job(out, config, layout_seed, sac_steps, seeds, progress, echo) -> dict[str, Any]:
    jobs = main_jobs(config, layout_seed, sac_steps, seeds)
    for antenna in ANTENNAS:
        reason = policy_unavailable(antenna)
        if reason:
            echo(f"left out: {reason}")
    _run_jobs(out, jobs, progress, echo)
    methods: dict[str, dict[str, Any]] = {}
    trajectories: dict[str, dict] = {}
    bounds: dict[str, dict[str, Any]] = {}
    for job in jobs:
        name = job.method.label
        result = load_result(out, job)
        evaluations = result["evaluations"]
        best = best_evaluation(evaluations)
        summary = evaluations[best]
        methods[name] = summary | {"antenna": job.antenna, "kind": job.kind}
        if job.kind == "learn":
            methods[name] |= {"seed": best, "seeds": [e["mission_time_s"] for e in evaluations]}
        else:
            methods[name]["planning_time_s"] = result["planning_time_s"]
            if job.planner is None:
                bounds[job.antenna] = result["lower_bound"]
        status = (
            ""
            if summary["all_read"]
            else f", did not finish: {summary['bds_read']}/{summary['num_bds']} read"
        )
        trajectories[name] = result["trajectories"][best] | {
            "label": f"{name}: {summary['distance_m']:.0f} m, {summary['mission_time_s']:.1f} s{status}"
        }
    planned = {j.antenna: methods[j.method.label] for j in jobs if j.kind == "plan" and j.planner is None}
    for m in methods.values():
        bound_s = bounds[m["antenna"]]["mission_time_s"]
        m["gap_to_bound"] = (m["mission_time_s"] - bound_s) / bound_s
        m["vs_planner"] = m["mission_time_s"] / planned[m["antenna"]]["mission_time_s"]
    results = {
        "mauav_version": __version__,
        "environment": compute_environment(),  # what the learned rows depend on (docs/reproducing.md)
        "layout_seed": layout_seed,
        "config": config.to_dict(),
        "sac": jobs[0].agent,  # the default (guided) setup's hyperparameters
        "sac_paper": next(j.agent for j in jobs if j.setup == SETUP_PAPER),
        "methods": methods,
        "lower_bound": bounds,
        "paper": PAPER_FIG5,
    }
    write_json_atomic(out / "results.json", results)
    write_json_atomic(out / "trajectories.json", trajectories)
    figure = plot_trajectories(trajectories, float(config.scenario.side_m), out / "trajectories")
    from mauav.reports.viewer import render_html

    write_text_atomic(out / "mission.html", render_html(load_missions(out), "mauav main job: every method"))
    write_text_atomic(out / "REPORT.md", report_markdown(results, [p.name for p in figure]))
    return results


def results_table(results: dict[str, Any]) -> str:
    """The comparison table (Markdown)."""
    head = (
        "| method | all read | mission time [s] | flying [s] | MA [s] | reading [s] | energy [J] | "
        f"{' / '.join(ENERGY_LABELS[p] for p in ENERGY_PARTS)} [J] | distance [m] | hover points | "
        "gap to bound | / planner |"
    )
    lines = [head, "|" + "---|" * 12]
    for name, m in results["methods"].items():
        e = m["energy_j"]
        status = "yes" if m["all_read"] else f"**no** ({m['bds_read']}/{m['num_bds']})"
        gap = f"{m['gap_to_bound']:.1%}" if m["all_read"] else "n/a (did not finish)"
        ratio = f"{m['vs_planner']:.3f}" if m["all_read"] else "–"
        lines.append(
            f"| {name} | {status} | {m['mission_time_s']:.2f} | {m['fly_time_s']:.2f} | {m['ma_time_s']:.2f} | "
            f"{m['read_time_s']:.3f} | {m['total_energy_j']:.0f} | "
            + " / ".join(f"{e[p]:.{d}f}" for p, d in zip(ENERGY_PARTS, (0, 0, 2, 1), strict=True))
            + f" | {m['distance_m']:.1f} | {m['hover_points']} | {gap} | {ratio} |"
        )
    for ant, b in results["lower_bound"].items():
        lines.append(
            f"| lower bound ({ANTENNAS[ant].label}) | – | {b['mission_time_s']:.2f} | {b['fly_time_s']:.2f} | 0 | "
            f"{b['read_time_s']:.3f} | – | – | {b['distance_m']:.1f} | – | – | – |"
        )
    return "\n".join(lines)


def report_markdown(results: dict[str, Any], figures: list[str]) -> str:
    paper = results["paper"]
    return "\n".join(
        [
            "# mauav main job",
            "",
            f"Paper scenario (K = {results['config']['scenario']['num_bds']}, L = {results['config']['scenario']['side_m']:g} m), "
            f"layout seed {results['layout_seed']}, mauav {results['mauav_version']}. "
            "**SAC (planner-guided)** names its hover points and learns from a robust copy of the "
            "planner's mission on this layout (prior data and behaviour cloning toward it): its quality "
            "is largely the teacher's, not a tour SAC found. **SAC (paper setup)** is the paper's MDP and "
            "SAC with no help from the planner. **generalist policy** is the pretrained network shipped "
            "with the package (trained once on random layouts, never on a planner's mission, never on "
            "this layout): best of N (128 rollouts per network; the MA ships two networks) and the "
            "placement post-step, no training here. "
            f"Steps per seed: planner-guided {results['sac']['total_steps']}, paper setup "
            f"{results['sac_paper']['total_steps']}; learned policies evaluated deterministically.",
            "",
            results_table(results),
            "",
            f"The paper's own results (its layout, its SAC without a planner): SAC + MA {paper['SAC + MA']['distance_m']} m / {paper['SAC + MA']['mission_time_s']} s; "
            f"AC + MA {paper['AC + MA']['distance_m']} m / {paper['AC + MA']['mission_time_s']} s.",
            "",
            f"![trajectories]({figures[0]})",
            "",
            "Play the missions back step by step (hover points, MA turns, time and energy by part) in "
            "[mission.html](mission.html), a self-contained page that opens offline.",
            "",
            f"Computed on {describe_environment(results['environment'])}. The planner's rows repeat on any "
            "machine to about 0.01 s; the learned rows are one training each and move between CPUs "
            '(docs/reproducing.md, "What the numbers depend on").',
            "",
        ]
    )
