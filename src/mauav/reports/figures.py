"""``mauav figures``: the paper's figures and the headline table from a reproduction's data.

Only reads ``manifest.json`` and the jobs' ``result.json`` files; never trains.
Methods that failed to read every BD are drawn hollow and named in the table;
jobs that failed or have not run are listed, never dropped silently.
"""

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mauav.agents.registry import get_algorithm
from mauav.config import ConfigError
from mauav.fileio import read_document, write_json_atomic, write_text_atomic
from mauav.provenance import describe_environment
from mauav.reports.ablation import ablation_table
from mauav.reports.plots import plot_trajectories, save_figure
from mauav.reports.stats import summarize
from mauav.reports.timing import time_table
from mauav.runs.jobs import Job, best_evaluation, load_result, missing_jobs, partial_note

PAPER_FIG5 = {
    "SAC + MA": {"distance_m": 365.01, "mission_time_s": 49.00},
    "AC + MA": {"distance_m": 447.89, "mission_time_s": 63.69},
}
"""The paper's Fig. 5 numbers (its own layout, its own labels): the one copy every report quotes."""
STYLE = {
    "SAC + MA": ("tab:blue", "o"),
    "SAC + FPA": ("tab:cyan", "s"),
    "AC + MA": ("tab:red", "^"),
    "AC + FPA": ("tab:orange", "v"),
    "planner + MA": ("k", "D"),
    "planner + FPA": ("0.5", "P"),
}


def method_name(job: Job) -> str:
    """The key of a method in :data:`STYLE` (its colour and marker): algorithm or planner and antenna,
    whatever the setup. What a figure or table shows is :func:`shown_name`."""
    from mauav.physics.antennas import get_antenna

    kind = job.method.label.split(" + ")[0] if job.kind == "plan" else get_algorithm(job.algo).label
    return f"{kind} + {get_antenna(job.antenna).label}"


def shown_name(points: dict[str, dict[str, tuple[Job, Any]]], name: str) -> str:
    """The label a figure or table shows for the method ``name``: it names the setup that produced it
    ("SAC + MA (planner-guided)")."""
    for methods in points.values():
        if name in methods:
            return methods[name][0].method.label
    return name


def _point_stats(result: dict[str, Any] | None) -> dict[str, Any]:
    """Mission time and energy over the seeds that read every BD."""
    if result is None:
        return {"status": "missing"}
    evals = result.get("evaluations", [])
    ok = [e for e in evals if e["all_read"]]
    out: dict[str, Any] = {
        "status": "ok" if len(ok) == len(evals) else ("partial" if ok else "failed"),
        "finished": len(ok),
        "seeds": len(evals),
    }
    if ok:
        out["mission_time_s"] = summarize([e["mission_time_s"] for e in ok])
        out["energy_j"] = summarize([e["total_energy_j"] for e in ok])
        out["distance_m"] = summarize([e["distance_m"] for e in ok])
    return out


def _note(points: dict[str, dict[str, tuple[Job, Any]]]) -> str | None:
    """A figure's line on the jobs of its loaded ``points`` that have no result (None: it is whole)."""
    missing = [
        job.label() for methods in points.values() for job, result in methods.values() if result is None
    ]
    return partial_note(list(dict.fromkeys(missing)))


def _load(manifest: dict[str, Any], root: Path, experiment: str) -> dict[str, dict[str, tuple[Job, Any]]]:
    points = {}
    for point, jobs in manifest["experiments"].get(experiment, {}).items():
        points[point] = {}
        for job_dict in jobs:
            job = Job(**job_dict)
            points[point][method_name(job)] = (job, load_result(root, job))
    return points


_UNRECORDED = "a machine not recorded"


def _environment_note(manifest: dict[str, Any], root: Path) -> str:
    """Where the finished jobs ran (each result records its machine; results older than that are counted
    as not recorded), so that two reports can be compared knowing what differed."""
    machines: dict[str, int] = {}
    for experiment in manifest["experiments"]:
        for jobs in _load(manifest, root, experiment).values():
            for _, result in jobs.values():
                if result is not None:
                    env = result.get("environment")
                    where = describe_environment(env) if isinstance(env, dict) else _UNRECORDED
                    machines[where] = machines.get(where, 0) + 1
    if not machines:
        return ""
    if list(machines) == [_UNRECORDED]:
        return "\nWhere the jobs ran is not recorded (results written before mauav recorded it).\n"
    if len(machines) == 1:
        return f"\nComputed on {next(iter(machines))}.\n"
    listed = "; ".join(f"{where} ({n} jobs)" for where, n in machines.items())
    return f"\nComputed on {len(machines)} machines: {listed}.\n"


def figure_curves(manifest, root: Path, figdir: Path) -> list[str]:
    points = _load(manifest, root, "curves")
    if not points:
        return []
    fig, ax = plt.subplots(figsize=(6.5, 4))
    notes = []
    for name, (job, result) in next(iter(points.values())).items():
        if job.kind != "learn":
            continue
        if result is None:
            notes.append(f"{job.method.label}: no result")
            continue
        rows = result["metrics"]
        steps = sorted({r["env_steps"] for r in rows})
        mid, lo, hi = [], [], []
        for s in steps:
            vals = [r["mean_return"] for r in rows if r["env_steps"] == s and r["mean_return"] is not None]
            st = summarize(vals) if vals else {"iqm": np.nan, "ci_low": np.nan, "ci_high": np.nan}
            mid.append(st["iqm"])
            lo.append(st["ci_low"])
            hi.append(st["ci_high"])
        colour, _marker = STYLE[name]
        ax.plot(steps, mid, color=colour, label=job.method.label)
        ax.fill_between(steps, lo, hi, color=colour, alpha=0.2)
    ax.set_xscale("log")
    ax.set_xlabel("environment steps (log scale)")
    ax.set_ylabel("mean episode return")
    ax.set_title("Training curves (IQM and 95% bootstrap interval over seeds)", fontsize=9)
    ax.legend(fontsize=8)
    paths = save_figure(fig, figdir / "fig2_training_curves", _note(points))
    return [p.name for p in paths] + notes


def figure_sweep(
    manifest, root: Path, figdir: Path, experiment: str, xlabel: str, stem: str
) -> tuple[list[str], dict]:
    points = _load(manifest, root, experiment)
    if not points:
        return [], {}
    xs = [float(p.split("=")[1]) for p in points]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    table: dict[str, dict] = {}
    for name in STYLE:
        colour, marker = STYLE[name]
        shown = shown_name(points, name)
        for ax, metric in zip(axes, ("mission_time_s", "energy_j"), strict=True):
            x_ok, y, err_lo, err_hi, x_bad = [], [], [], [], []
            for x, point in zip(xs, points.values(), strict=True):
                if name not in point:
                    continue
                st = _point_stats(point[name][1])
                table.setdefault(shown, {})[x] = st
                if metric in st:
                    x_ok.append(x)
                    y.append(st[metric]["iqm"])
                    err_lo.append(st[metric]["iqm"] - st[metric]["ci_low"])
                    err_hi.append(st[metric]["ci_high"] - st[metric]["iqm"])
                    if st["status"] == "partial":
                        x_bad.append(x)
                else:
                    x_bad.append(x)
            if x_ok:
                ax.errorbar(
                    x_ok, y, yerr=[err_lo, err_hi], color=colour, marker=marker, capsize=3, label=shown
                )
            if x_bad:
                # some or all seeds did not read every BD: hollow markers in a band above the panel,
                # one row per method, so they are never read as values
                row = list(STYLE).index(name)
                ax.scatter(
                    x_bad,
                    [1.02 + 0.035 * row] * len(x_bad),
                    transform=ax.get_xaxis_transform(),
                    facecolors="none",
                    edgecolors=colour,
                    marker=marker,
                    s=36,
                    clip_on=False,
                    label=None if x_ok else f"{shown} (no run read all)",
                )
    axes[0].set_ylabel("mission time [s]")
    axes[1].set_ylabel("energy [J]")
    for ax in axes:
        ax.set_xlabel(xlabel)
    axes[0].legend(fontsize=7)
    fig.suptitle(
        "IQM and 95% interval over the seeds that read every BD; hollow markers above a panel: "
        "some or all seeds of that method did not read every BD there",
        fontsize=8,
        y=1.1,
    )
    paths = save_figure(fig, figdir / stem, _note(points))
    return [p.name for p in paths], table


def figure_trajectories(manifest, root: Path, figdir: Path) -> list[str]:
    points = _load(manifest, root, "trajectories")
    if not points:
        return []
    trajs = {}
    side = 200.0
    for job, result in next(iter(points.values())).values():
        side = float(job.scenario["scenario"]["side_m"])
        if result is None:
            continue
        evals = result["evaluations"]
        best = best_evaluation(evals)
        e = evals[best]
        status = "" if e["all_read"] else f", only {e['bds_read']}/{e['num_bds']} read"
        trajs[job.method.label] = result["trajectories"][best] | {
            "label": f"{job.method.label}: {e['distance_m']:.0f} m, {e['mission_time_s']:.1f} s{status}"
        }
    if not trajs:  # no job has finished yet: no figure (the report says which results are missing)
        return []
    paths = plot_trajectories(trajs, side, figdir / "fig5_trajectories", _note(points))
    return [p.name for p in paths]


def headline(manifest, root: Path) -> tuple[str, dict]:
    points = _load(manifest, root, "headline")
    if not points:
        return "", {}
    fig5 = f"layout={manifest['fig5_layout']}"
    rows, data = [], {}
    for name in STYLE:
        per_layout, bounds, failed = [], [], 0
        here = None
        for point, methods in points.items():
            if name not in methods or methods[name][1] is None:
                failed += 1
                continue
            result = methods[name][1]
            evals = result["evaluations"]
            ok = [e for e in evals if e["all_read"]]
            failed += len(evals) - len(ok)
            planner = methods.get(f"planner + {name.split(' + ')[1]}")
            bound = planner[1]["lower_bound_s"] if planner and planner[1] else None
            for e in ok:
                per_layout.append((e["distance_m"], e["mission_time_s"]))
                if bound:
                    bounds.append((e["mission_time_s"] - bound) / bound)
            if point == fig5:
                here = (
                    summarize([e["distance_m"] for e in ok]) if ok else None,
                    summarize([e["mission_time_s"] for e in ok]) if ok else None,
                    len(ok),
                    len(evals),
                )
        dist = summarize([d for d, _ in per_layout]) if per_layout else None
        time = summarize([t for _, t in per_layout]) if per_layout else None
        gap = summarize(bounds) if bounds else None
        shown = shown_name(points, name)
        data[shown] = {
            "fig5": here,
            "held_out_distance_m": dist,
            "held_out_mission_time_s": time,
            "gap_to_bound": gap,
            "runs_not_reading_all": failed,
        }

        def fmt(st, unit=""):
            return "–" if st is None else f"{st['iqm']:.1f}{unit} [{st['ci_low']:.1f}, {st['ci_high']:.1f}]"

        fig5_txt = (
            "no run read every BD"
            if here is None or here[0] is None
            else f"{here[0]['iqm']:.1f} m / {here[1]['iqm']:.2f} s ({here[2]}/{here[3]} seeds read all)"
        )
        paper = PAPER_FIG5.get(name)
        paper_txt = f"{paper['distance_m']} m / {paper['mission_time_s']} s" if paper else "–"
        gap_txt = "–" if gap is None else f"{gap['iqm']:.0%} [{gap['ci_low']:.0%}, {gap['ci_high']:.0%}]"
        rows.append(
            f"| {shown} | {fig5_txt} | {fmt(dist, ' m')} | {fmt(time, ' s')} | {gap_txt} | {failed} | {paper_txt} |"
        )
    table = "\n".join(
        [
            "| method | Fig. 5 layout: distance / mission time (IQM over seeds) | all layouts: distance, IQM [95% CI] "
            "| all layouts: mission time | gap to lower bound | runs not reading all BDs | paper's own SAC/AC (its layout) |",
            "|---|---|---|---|---|---|---|",
            *rows,
        ]
    )
    return table, data


def _sweep_table(title: str, table: dict) -> str:
    if not table:
        return ""
    xs = sorted({x for v in table.values() for x in v})
    lines = [f"| {title} | " + " | ".join(f"{x:g}" for x in xs) + " |", "|---|" + "---|" * len(xs)]
    for name, per_x in table.items():
        cells = []
        for x in xs:
            st = per_x.get(x, {"status": "missing"})
            if "mission_time_s" in st:
                cell = f"{st['mission_time_s']['iqm']:.1f} s / {st['energy_j']['iqm']:.0f} J"
                if st["status"] == "partial":
                    cell += f" ({st['finished']}/{st['seeds']} read all)"
            else:
                cell = {"missing": "not run", "failed": "did not read all BDs"}.get(
                    st["status"], st["status"]
                )
            cells.append(cell)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def setup_statement(setup: str | None) -> str:
    """The report's first line: which learning setup produced its learned results, and what that
    means for comparing them."""
    from mauav.runs.setups import SETUPS

    if setup is None:
        return "**Learning setup: not recorded** (a reproduction written before mauav 0.2.0)."
    if setup not in SETUPS:
        return f"**Learning setup: `{setup}`** (unknown to this version)."
    described = f"**Learning setup: `{setup}` ({SETUPS[setup].label})**: {SETUPS[setup].description}."
    if setup == "paper":
        return described + " No learner gets help from the planner: SAC and AC are compared as equals."
    return (
        described + " Only SAC learns from the planner's mission (prior data and behaviour cloning toward "
        "it); AC gets no teacher, so SAC against AC here is not a comparison of the algorithms, and "
        "SAC's quality is largely the teacher's. Compare algorithms in the `paper` setup."
    )


def draw_all(root: str | Path) -> Path:
    """Draw every figure and write ``REPORT.md`` from the data in ``root``."""
    root = Path(root)
    manifest_path = root / "manifest.json"
    if not manifest_path.is_file():
        raise FileNotFoundError(f"{str(root)!r} holds no reproduction (no manifest.json)")
    manifest = read_document(manifest_path, "reproduction manifest", ConfigError)
    for key in ("mauav_version", "budget", "experiments"):
        if not isinstance(manifest, dict) or key not in manifest:
            raise ConfigError(f"{str(manifest_path)!r} is corrupt: no {key!r} (rerun mauav reproduce)")
    figdir = root / "figures"
    figdir.mkdir(exist_ok=True)
    paper_experiments = [e for e in manifest["experiments"] if e != "ablation"]
    statement = (
        setup_statement(manifest.get("setup"))
        if paper_experiments
        else "**The ablation only**: each learner's label names the learning setup it trained in."
    )
    sections = [
        f"# Reproduction report\n\n{statement}\n\n"
        f"mauav {manifest['mauav_version']}, budget `{manifest['budget']['name']}` "
        f"({', '.join(f'{a.upper()} {n} steps' for a, n in manifest['budget']['steps'].items())}, "
        f"{manifest['budget']['seeds']} seeds per point, {manifest['budget']['held_out_layouts']} held-out "
        "layouts). Learned policies are evaluated deterministically on the layout they trained on. "
        "Statistics: interquartile mean (IQM) with 95% percentile-bootstrap intervals over seeds "
        "(and layouts for the held-out columns).\n" + _environment_note(manifest, root)
    ]
    missing = missing_jobs(manifest, root)
    note = partial_note(missing)
    if note:
        sections.append(f"**{note}.** Figures and tables below show only the finished jobs.\n")
    summary: dict[str, Any] = {"missing_jobs": missing}
    curves = figure_curves(manifest, root, figdir)
    if curves:
        sections.append(f"## Fig. 2: training curves\n\n![curves](figures/{curves[0]})\n")
    for exp, label, stem, title in (
        ("vs-k", "number of BDs K (L = 200 m)", "fig3_vs_num_bds", "K"),
        ("vs-l", "area side L [m] (K = 20)", "fig4_vs_side", "L [m]"),
    ):
        names, table = figure_sweep(manifest, root, figdir, exp, label, stem)
        if names:
            summary[exp] = table
            sections.append(
                f"## {'Fig. 3' if exp == 'vs-k' else 'Fig. 4'}: mission time and energy against "
                f"{label}\n\n![{exp}](figures/{names[0]})\n\nIQM mission time / energy:\n\n"
                f"{_sweep_table(title, table)}\n"
            )
    traj = figure_trajectories(manifest, root, figdir)
    if traj:
        sections.append(f"## Fig. 5: trajectories (K = 20, L = 200)\n\n![trajectories](figures/{traj[0]})\n")
    table, data = headline(manifest, root)
    if table:
        summary["headline"] = data
        sections.append(f"## Headline table\n\n{table}\n")
    table, data = ablation_table(manifest, root)
    if table:
        summary["ablation"] = data
        sections.append(
            "## Ablation: what each part of the guided setup contributes\n\n"
            "SAC with the same budget in each setup, on the Fig. 5 layout and two held-out layouts. "
            "*paper setup*: the paper's MDP, no help. *guided MDP, no teacher*: guided's MDP (target "
            "actions, idle count) and SAC settings, no planner. *cloning the planner, no RL loss*: the actor "
            "learns only to copy the planner's robust plan from the states it visits. *planner's mission "
            "as prior data, no cloning*: that mission is half of every batch (RLPD). *planner-guided*: "
            "both, the default. *the teacher alone*: the robust mission itself, flown.\n\n" + table + "\n"
        )
    table, data = time_table(manifest, root)
    if table:
        summary["time"] = data
        sections.append(
            "## Where the time went\n\nEach job's wall time (one core), summed by method; a job shared by "
            "several experiments counts once.\n\n" + table + "\n"
        )
    failures = manifest.get("failures", [])
    if failures:
        sections.append(
            "## Failed jobs\n\n" + "\n".join(f"- {f['label']}: {f['error']}" for f in failures) + "\n"
        )
    write_json_atomic(root / "summary.json", summary)
    report = root / "REPORT.md"
    write_text_atomic(report, "\n".join(sections))
    return report
