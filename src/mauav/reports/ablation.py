"""The ablation's table: what each part of the ``guided`` setup contributes (docs/agents.md "Ablation").

Reads a reproduction's ``ablation`` experiment (``experiments/paper.py``): SAC in
each learning setup of :data:`~mauav.experiments.paper.ABLATION_SETUPS`, the
planner, and the teacher (the planner's robust mission that the ``guided``
learners copy, flown as it is; recorded by each teacher-guided job).
"""

from pathlib import Path
from typing import Any

import numpy as np

from mauav.physics.antennas import get_antenna
from mauav.reports.stats import iqm
from mauav.runs.jobs import Job, load_result


def _cell(missions: list[float], runs: int) -> str:
    """One layout's cell: the IQM of the ``missions`` of the runs that read every BD, out of ``runs``."""
    if runs == 0:
        return "not run"
    if not missions:
        return f"none read all (0/{runs})"
    text = f"{iqm(missions):.2f} s" if len(missions) > 1 else f"{missions[0]:.2f} s"
    return text if len(missions) == runs else f"{text} ({len(missions)}/{runs} read all)"


def ablation_rows(manifest: dict[str, Any], root: Path) -> dict[str, dict[str, Any]]:
    """By antenna, the rows of the table: ``{antenna: {label: {"runs": {layout: [evaluations]}, "wall_s": [...],
    "vs_planner": [ratios]}}}``."""
    points = manifest["experiments"].get("ablation", {})
    planner: dict[tuple[str, int], float] = {}
    learned: dict[str, dict[str, dict[str, Any]]] = {}
    for jobs in points.values():
        for job_dict in jobs:
            job = Job(**job_dict)
            result = load_result(root, job)
            if job.kind == "plan":
                if result is not None:
                    planner[(job.antenna, job.layout_seed)] = result["evaluations"][0]["mission_time_s"]
                continue
            rows = learned.setdefault(job.antenna, {})
            antenna_label = get_antenna(job.antenna).label
            if job.setup == "guided" and result is not None and "teacher" in result:
                teacher = rows.setdefault(
                    f"the teacher alone: the planner's robust mission + {antenna_label} (no learning)",
                    {"runs": {}, "wall_s": []},
                )
                teacher["runs"][job.layout_seed] = [result["teacher"]]
            row = rows.setdefault(job.method.label, {"runs": {}, "wall_s": []})
            row["runs"][job.layout_seed] = [] if result is None else result["evaluations"]
            if result is not None:
                row["wall_s"].append(result["wall_s"])
    out = {}
    for antenna, rows in learned.items():
        out[antenna] = {}
        for label, row in rows.items():
            ratios = [
                e["mission_time_s"] / planner[(antenna, layout)]
                for layout, evals in row["runs"].items()
                for e in evals
                if e["all_read"] and (antenna, layout) in planner
            ]
            out[antenna][label] = row | {"vs_planner": ratios}
        out[antenna]["planner + " + get_antenna(antenna).label] = {
            "runs": {
                layout: [{"mission_time_s": t, "all_read": True}]
                for (a, layout), t in planner.items()
                if a == antenna
            },
            "wall_s": [],
            "vs_planner": [1.0 for a, _ in planner if a == antenna],
        }
    return out


def ablation_table(manifest: dict[str, Any], root: Path) -> tuple[str, dict[str, Any]]:
    """The ablation's Markdown tables (one per antenna) and their data; ("", {}) without an ablation."""
    rows = ablation_rows(manifest, root)
    if not rows:
        return "", {}
    layouts = sorted(
        {layout for by_label in rows.values() for r in by_label.values() for layout in r["runs"]}
    )
    sections, data = [], {}
    for antenna, by_label in rows.items():
        head = (
            "| learner | "
            + " | ".join(f"layout {s}: mission (IQM over seeds)" for s in layouts)
            + " | mean / planner (runs that read all) | runs reading every BD | wall per job (all seeds) |"
        )
        lines = [head, "|---|" + "---|" * (len(layouts) + 3)]
        for label, row in by_label.items():
            cells, finished, runs = [], 0, 0
            for layout in layouts:
                evals = row["runs"].get(layout, [])
                ok = [e["mission_time_s"] for e in evals if e["all_read"]]
                finished, runs = finished + len(ok), runs + len(evals)
                cells.append(_cell(ok, len(evals)))
            ratio = f"{np.mean(row['vs_planner']):.3f}" if row["vs_planner"] else "–"
            wall = f"{np.mean(row['wall_s']):.0f} s" if row["wall_s"] else "–"
            lines.append(f"| {label} | " + " | ".join(cells) + f" | {ratio} | {finished}/{runs} | {wall} |")
            data[label] = {
                "antenna": antenna,
                "missions_s": {str(k): [e["mission_time_s"] for e in v] for k, v in row["runs"].items()},
                "all_read": {str(k): [bool(e["all_read"]) for e in v] for k, v in row["runs"].items()},
                "vs_planner_mean": float(np.mean(row["vs_planner"])) if row["vs_planner"] else None,
                "wall_s": row["wall_s"],
            }
        sections.append(f"### {get_antenna(antenna).label}\n\n" + "\n".join(lines))
    return "\n\n".join(sections), data
