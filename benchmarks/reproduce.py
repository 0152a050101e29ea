"""The reproduction's results file: ``mauav reproduce`` (the default budget), timed, its tables kept.

    python benchmarks/reproduce.py [--setup guided] [--out runs/reproduce]
    python benchmarks/reproduce.py --ablation [--out runs/ablation]
    python benchmarks/reproduce.py --quick [--setup guided] [--out runs/reproduce-quick]
    python benchmarks/reproduce.py --record runs/reproduce --time-file runs/reproduce.time [--setup guided]

The first form runs ``mauav reproduce --setup SETUP --out OUT --quiet`` (every experiment but the
ablation, the default budget) in a fresh process under ``/usr/bin/time -v``, the second ``mauav
reproduce ablation --out OUT --quiet`` (the ablation alone; it spans the setups); the third records a
run of either made before (with ``--ablation`` for the ablation's), whose ``/usr/bin/time -v`` output
is ``--time-file``. ``--quick`` adds ``--quick`` (the small budget) to either. Each writes
``benchmarks/results/reproduce_<setup>.json`` (``reproduce_ablation.json`` for the ablation, ``_quick``
before ``.json`` with ``--quick``): the run's ``summary.json`` (the numbers of every table of
its REPORT.md), the manifest's budget and failed jobs, each job's wall time by method, and the run's wall
time and peak memory (the largest process's resident set: the jobs run in worker processes). A
finished job is skipped on rerun, so run it on an empty folder for the whole time; docs/reproducing.md
quotes the file.
"""

import argparse
import json
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def parse_time_file(text: str) -> tuple[float, float]:
    """(wall [s], peak resident memory [GiB]) from ``/usr/bin/time -v`` output."""
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
    peak = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    if not wall or not peak:
        raise SystemExit("the time file has no wall time or peak memory: is it /usr/bin/time -v output?")
    seconds = 0.0
    for part in wall.group(1).split(":"):
        seconds = 60 * seconds + float(part)
    return seconds, int(peak.group(1)) / 2**20


def job_times(out: Path) -> dict[str, dict]:
    """Per method: its jobs, their summed and mean wall time [s], the shortest and longest."""
    walls: dict[str, list[float]] = defaultdict(list)
    for result in sorted(out.glob("jobs/*/result.json")):
        doc = json.loads(result.read_text())
        job = json.loads((result.parent / "job.json").read_text())
        learner = (job.get("algo") or "").upper() if job.get("kind") == "learn" else "planner"
        label = f"{learner} + {str(job.get('antenna', '?')).upper()}"
        wall = doc.get("job_wall_s")
        if isinstance(wall, int | float):
            walls[label].append(float(wall))
    total = sum(sum(w) for w in walls.values()) or 1.0
    return {
        label: {
            "jobs": len(w),
            "total_s": sum(w),
            "mean_s": sum(w) / len(w),
            "min_s": min(w),
            "max_s": max(w),
            "share": sum(w) / total,
        }
        for label, w in sorted(walls.items(), key=lambda kv: -sum(kv[1]))
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setup", default="guided")
    parser.add_argument("--ablation", action="store_true", help="the ablation alone (--setup does not apply)")
    parser.add_argument("--quick", action="store_true", help="the small budget (mauav reproduce --quick)")
    parser.add_argument("--out", default=None, help="the run's folder (default runs/reproduce[-quick])")
    parser.add_argument("--record", default=None, help="record this finished run's folder instead")
    parser.add_argument("--time-file", default=None, help="its /usr/bin/time -v output (with --record)")
    parser.add_argument("--results", default=None, help="default benchmarks/results/reproduce_<setup>.json")
    args = parser.parse_args()
    args.out = args.out or ("runs/reproduce-quick" if args.quick else "runs/reproduce")
    what = "ablation" if args.ablation else f"--setup {args.setup}"
    budget = " --quick" if args.quick else ""
    command = f"mauav reproduce {what}{budget} --out {args.record or args.out} --quiet"
    if args.record:
        if not args.time_file:
            raise SystemExit("--record needs --time-file (the run's /usr/bin/time -v output)")
        out = Path(args.record)
        wall, peak = parse_time_file(Path(args.time_file).read_text())
    else:
        out = Path(args.out)
        done = subprocess.run(
            ["/usr/bin/time", "-v", sys.executable, "-m", "mauav.cli.main", *command.split()[1:]],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            sys.exit(f"mauav reproduce failed ({done.returncode}):\n{done.stderr[-3000:]}")
        wall, peak = parse_time_file(done.stderr)
    manifest = json.loads((out / "manifest.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    from mauav.provenance import write_results_file

    name = ("ablation" if args.ablation else args.setup) + ("_quick" if args.quick else "")
    path = Path(args.results or ROOT / "benchmarks" / "results" / f"reproduce_{name}.json")
    write_results_file(
        path,
        command + "  (via python benchmarks/reproduce.py, under /usr/bin/time -v)",
        wall_s=wall,
        peak_rss_gib=peak,
        budget=manifest.get("budget"),
        setup=manifest.get("setup"),
        failed_jobs=manifest.get("failures") or [],
        job_times=job_times(out),
        summary=summary,
    )
    minutes, seconds = divmod(round(wall), 60)
    print(f"{command}: {minutes} min {seconds} s, peak {peak:.1f} GiB -> {path}")


if __name__ == "__main__":
    main()
