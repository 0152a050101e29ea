"""The main job's results file: ``mauav run`` from an empty folder, timed, its table kept.

    python benchmarks/main_job.py [--out runs/bench-main-job]

runs the README's main job (``mauav run``, defaults) in a fresh process with an empty output folder
and an empty compilation cache, on a machine that should be otherwise idle, and writes
``benchmarks/results/main_job.json``: the job's ``results.json`` (every method's mission, the lower
bounds, the machine it ran on), its wall time and the peak resident memory of its largest process
(the job runs its training and planning jobs in worker processes; ``ru_maxrss`` of the children is
the largest of them). The README's main-job line and docs/reproducing.md's main-job table quote it.
"""

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/bench-main-job", help="the job's folder (emptied first)")
    parser.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "main_job.json"))
    parser.add_argument(
        "--markdown",
        action="store_true",
        help="print the results file's table (docs/reproducing.md) and stop",
    )
    args = parser.parse_args()
    if args.markdown:
        from mauav.experiments.main_job import results_table

        print(results_table(json.loads(Path(args.results).read_text())["main_job"]))
        return
    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    cache = tempfile.mkdtemp(prefix="mauav-cache-")
    env = {**os.environ, "MAUAV_COMPILATION_CACHE": cache}
    command = [sys.executable, "-m", "mauav.cli.main", "run", "--out", str(out)]
    t0 = time.perf_counter()
    try:
        done = subprocess.run(command, env=env, capture_output=True, text=True)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        sys.exit(f"mauav run failed ({done.returncode}):\n{done.stderr[-3000:]}")
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss  # KiB on Linux
    results = json.loads((out / "results.json").read_text())
    from mauav.provenance import write_results_file

    path = Path(args.results)
    write_results_file(
        path,
        "mauav run  (via python benchmarks/main_job.py, an empty cache and output folder)",
        wall_s=wall,
        peak_rss_gib=peak_kib / 2**20,
        main_job=results,
    )
    minutes, seconds = divmod(round(wall), 60)
    print(f"mauav run: {minutes} min {seconds} s, peak {peak_kib / 2**20:.1f} GiB -> {path}")
    for name, m in results["methods"].items():
        read = "all read" if m["all_read"] else f"{m['bds_read']}/{m['num_bds']} read"
        print(f"  {name:34s} {m['mission_time_s']:8.2f} s  {read}")


if __name__ == "__main__":
    main()
