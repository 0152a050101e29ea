"""Where a sweep's time went: its jobs' wall times by method (the last table of REPORT.md).

Each job counts once, however many experiments share it. A job's time is
``job_wall_s``, the whole job (training or planning, evaluation, lower bound)
as ``runs.jobs.run_job`` measured it; results written before mauav 0.5.1
lack it and count their training time (``wall_s``) or planning time
(``planning_time_s``) instead, and the table says how many did.
"""

from pathlib import Path
from typing import Any

from mauav.runs.jobs import Job, load_result


def job_seconds(result: dict[str, Any]) -> tuple[float, bool]:
    """A job's wall time [s] and whether it is the whole job's (False: training or planning only)."""
    if "job_wall_s" in result:
        return float(result["job_wall_s"]), True
    return float(result.get("wall_s", result.get("planning_time_s", 0.0))), False


def time_rows(manifest: dict[str, Any], root: Path) -> dict[str, dict[str, Any]]:
    """By method label: ``{"seconds": [per job], "partial": jobs timed in part only}`` over the
    finished unique jobs, in the order the manifest first lists each method."""
    rows: dict[str, dict[str, Any]] = {}
    seen: set[str] = set()
    for points in manifest.get("experiments", {}).values():
        for jobs in points.values():
            for job_dict in jobs:
                job = Job(**job_dict)
                if job.key() in seen:
                    continue
                seen.add(job.key())
                result = load_result(root, job)
                if result is None:
                    continue
                seconds, whole = job_seconds(result)
                row = rows.setdefault(job.method.label, {"seconds": [], "partial": 0})
                row["seconds"].append(seconds)
                row["partial"] += not whole
    return rows


def time_table(manifest: dict[str, Any], root: Path) -> tuple[str, dict[str, Any]]:
    """The Markdown table of :func:`time_rows` with each method's share, and its data; ("", {}) when
    no job has finished."""
    rows = time_rows(manifest, root)
    total = sum(sum(r["seconds"]) for r in rows.values())
    if not rows or total <= 0:
        return "", {}
    lines = [
        "| method | jobs | job time, all jobs | per job: mean (min-max) | share |",
        "|---|---|---|---|---|",
    ]
    for label, row in sorted(rows.items(), key=lambda kv: -sum(kv[1]["seconds"])):
        s = row["seconds"]
        lines.append(
            f"| {label} | {len(s)} | {sum(s):.0f} s | {sum(s) / len(s):.0f} s ({min(s):.0f}-{max(s):.0f}) | "
            f"{sum(s) / total:.0%} |"
        )
    partial = sum(r["partial"] for r in rows.values())
    text = "\n".join(lines) + f"\n\nAll jobs: {total:.0f} s of job time ({total / 3600:.2f} core-hours)."
    if partial:
        text += (
            f" {partial} job(s) were written before whole jobs were timed: their time is the training's "
            "or the planning's alone."
        )
    if "wall_s" in manifest:
        text += (
            f" The last `mauav reproduce` call took {manifest['wall_s']:.0f} s of wall time "
            "(jobs an earlier call finished are not in it)."
        )
    methods = {label: {"jobs": len(r["seconds"]), **r} for label, r in rows.items()}
    return text, {"methods": methods, "total_s": total}
