"""What a training result depends on: the same short SAC run under XLA's instruction-set caps and core counts.

    python benchmarks/cpu_dependence.py [--steps 6000] [--results benchmarks/results/cpu_dependence.json]

Runs ``mauav train`` (SAC + MA, the paper's layout, a short run) in fresh processes: twice with
XLA's defaults, with ``--xla_cpu_max_isa=AVX`` and ``=SSE4_2`` (XLA compiles for fewer vector
extensions, as on an older CPU), and pinned to one core (``taskset -c 0``), each with an empty
compilation cache, and compares the last log window's metrics. On the machine of the results file
the two default runs and the one-core run agree to the last bit and each capped instruction set gives
another run: what moves a training between machines is the code XLA generates for the CPU, not the
thread count or the load. Nothing here is a target; it is the measurement behind docs/reproducing.md
"What the numbers depend on".
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CASES = {
    "default": ([], ""),
    "default, again": ([], ""),
    "max ISA AVX": ([], "--xla_cpu_max_isa=AVX"),
    "max ISA SSE4_2": ([], "--xla_cpu_max_isa=SSE4_2"),
    "one core (taskset -c 0)": (["taskset", "-c", "0"], ""),
}


def run(prefix: list[str], xla_flags: str, steps: int) -> dict:
    out = Path(tempfile.mkdtemp(prefix="mauav-cpu-"))
    cache = tempfile.mkdtemp(prefix="mauav-cache-")
    env = {**os.environ, "XLA_FLAGS": xla_flags, "MAUAV_COMPILATION_CACHE": cache}
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    command = [*prefix, sys.executable, "-m", "mauav.cli.main", "train", "--steps", str(steps)]
    command += ["--log-interval", str(steps // 3), "--set", "sac.learning_starts=500"]
    command += ["--set", "sac.batch_size=64", "--quiet", "--out", str(out / "run")]
    try:
        done = subprocess.run(command, env=env, capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"{' '.join(command)} failed:\n{done.stderr[-2000:]}")
        last = (out / "run" / "metrics.jsonl").read_text().splitlines()[-1]
        return json.loads(last)
    finally:
        shutil.rmtree(out, ignore_errors=True)
        shutil.rmtree(cache, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--results", default=None, help="write the comparison here (JSON)")
    args = parser.parse_args()
    from mauav.provenance import write_results_file

    keys = ("mean_return", "mean_mission_time_s", "critic_loss", "alpha")
    rows = {}
    for name, (prefix, flags) in CASES.items():
        if prefix and shutil.which(prefix[0]) is None:
            continue
        metrics = run(prefix, flags, args.steps)
        rows[name] = {"xla_flags": flags, "prefix": prefix, **{k: metrics[k] for k in keys}}
        print(f"{name:26s} " + "  ".join(f"{k} {metrics[k]!r}" for k in keys), flush=True)
    base = rows["default"]
    for name, row in rows.items():
        row["same_as_default"] = all(row[k] == base[k] for k in keys)
        print(f"{name:26s} {'identical to the default run' if row['same_as_default'] else 'DIFFERS'}")
    if args.results:
        command = "python benchmarks/cpu_dependence.py " + " ".join(sys.argv[1:])
        write_results_file(args.results, command, steps=args.steps, runs=rows)


if __name__ == "__main__":
    main()
