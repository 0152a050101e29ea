"""Wall time of ``mauav plan`` as a user meets it: one layout (first and repeated call), and 1,000 layouts.

Usage: python benchmarks/plan_speed.py [--layouts 1000] [--planner-layouts 1000] [--repeats 3] [--out DIR]

Each figure is a whole command in a fresh process (Python, imports, JAX,
compiling or loading compiled programs, planning, flying, printing), run
one after another on an otherwise idle machine:

1. ``mauav plan --layout-seed 7`` (the planner), with an empty cache (programs and compiled code);
2. ``mauav plan --layout-seed 7 --method policy``, with an empty cache (a first call: its traced programs
   come from those the package ships, ``mauav.generalist.shipped_programs``), with an empty cache and
   the shipped programs off (``MAUAV_SHIPPED_PROGRAMS=off``: it traces them, a baseline), then again (a
   repeated call: the programs and their code come from the cache); steps 1 and 2 alternate
   ``--repeats`` times and each figure is the median;
3. ``mauav plan --method policy --layout-seeds 0:N`` (K = 20, L = 200 m) in one call (the cache holds the
   one-layout programs, not the batch's), and the planner's ``--layout-seeds 0:M`` (one process per
   core) beside it.

It prints each wall time and the issue's targets: a repeated policy call <= 3 s, a first policy call no
slower than the planner's, 1,000 layouts by the policy in one call <= 60 s; and writes them to
``OUT/plan_speed.json``.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(args: list[str], cache: str, shipped: bool = True) -> tuple[float, str]:
    env = dict(os.environ, MAUAV_COMPILATION_CACHE=cache, MAUAV_SHIPPED_PROGRAMS="on" if shipped else "off")
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "mauav.cli.main", *args], env=env, capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed: {done.stderr.strip()[-400:]}")
    return wall, done.stdout


def _machine() -> dict:
    """What the times depend on: the CPU, its cores, and the versions that compiled the programs."""
    from mauav.provenance import compute_environment

    return compute_environment()


def compare_rows(out: Path) -> dict:
    """The policy against the planner on the layouts both planned (``policy.jsonl``, ``planner.jsonl``):
    the mean of the per-layout ratios policy / planner, its worst, and the mean missions [s]."""

    def rows(name: str) -> dict[str, dict]:
        path = out / name
        if not path.is_file():
            return {}
        return {r["layout"]: r for r in map(json.loads, path.read_text().splitlines()) if r.get("all_read")}

    policy, planner = rows("policy.jsonl"), rows("planner.jsonl")
    common = sorted(set(policy) & set(planner))
    if not common:
        return {}
    ratios = [policy[k]["mission_time_s"] / planner[k]["mission_time_s"] for k in common]
    return {
        "layouts": len(common),
        "policy_mean_s": sum(policy[k]["mission_time_s"] for k in common) / len(common),
        "planner_mean_s": sum(planner[k]["mission_time_s"] for k in common) / len(common),
        "ratio_mean": sum(ratios) / len(ratios),
        "ratio_max": max(ratios),
        "ratio_min": min(ratios),
        "policy_method": policy[common[0]]["method"],
        "planner_method": planner[common[0]]["method"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=1000, help="layouts of the policy's batch")
    parser.add_argument(
        "--planner-layouts", type=int, default=1000, help="layouts of the planner's batch (0: skip)"
    )
    parser.add_argument("--repeats", type=int, default=3, help="runs of each one-layout command (the median)")
    parser.add_argument("--out", default="runs/bench-plan-speed")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = tempfile.mkdtemp(prefix="mauav-cache-")
    results: dict[str, float] = {}
    names = ("planner_one_s", "policy_first_traced_s", "policy_first_s", "policy_repeated_s")
    samples: dict[str, list[float]] = {name: [] for name in names}
    check = subprocess.run(
        [sys.executable, "-m", "mauav.generalist.shipped_programs", "--check"], capture_output=True, text=True
    )
    shipped_state = (check.stdout or check.stderr).strip()
    print(shipped_state)
    try:
        policy = ["plan", "--layout-seed", "7", "--method", "policy", "--json"]
        for _ in range(args.repeats):  # side by side: the planner's and the policy's first calls alternate
            for name, command, shipped in (("planner_one_s", ["plan", "--layout-seed", "7", "--json"], True),
                                           ("policy_first_traced_s", policy, False),
                                           ("policy_first_s", policy, True)):  # fmt: skip
                shutil.rmtree(cache)
                os.makedirs(cache)
                wall, first = timed(command, cache, shipped)
                samples[name].append(wall)
            wall, again = timed(policy, cache)
            samples["policy_repeated_s"].append(wall)
            assert json.loads(first)["summary"] == json.loads(again)["summary"], "the cache changed the plan"
        results.update({name: statistics.median(walls) for name, walls in samples.items()})
        many = ["plan", "--method", "policy", "--layout-seeds", f"0:{args.layouts}", "--json"]
        results["policy_batch_s"], text = timed([*many, "--out", str(out / "policy.jsonl")], cache)
        results["policy_batch_layouts"] = args.layouts
        results["policy_batch_all_read"] = json.loads(text)["all_read"]
        if args.planner_layouts:
            batch = ["plan", "--layout-seeds", f"0:{args.planner_layouts}", "--json"]
            results["planner_batch_s"], text = timed([*batch, "--out", str(out / "planner.jsonl")], cache)
            results["planner_batch_layouts"] = args.planner_layouts
            results["planner_batch_all_read"] = json.loads(text)["all_read"]
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    targets = {
        "repeated policy call <= 3 s": results["policy_repeated_s"] <= 3.0,
        "first policy call <= the planner's": results["policy_first_s"] <= results["planner_one_s"],
        f"{args.layouts} layouts by the policy <= 60 s": results["policy_batch_s"] <= 60.0,
    }
    for name, value in results.items():
        print(f"{name:28s} {value:10.2f}" if isinstance(value, float) else f"{name:28s} {value:10d}")
    for name, met in targets.items():
        print(f"target: {name:42s} {'met' if met else 'MISSED'}")
    path = out / "plan_speed.json"
    record = {
        "mauav_version": _machine()["versions"]["mauav"],
        "command": "python benchmarks/plan_speed.py " + " ".join(sys.argv[1:]),
        "results": results,
        "shipped_programs": shipped_state,
        "one_layout_samples_s": samples,
        "policy_vs_planner": compare_rows(out),
        "batch_summaries": {
            name: json.loads((out / f"{name}.summary.json").read_text())
            for name in ("policy", "planner")
            if (out / f"{name}.summary.json").is_file()
        },
        "targets": targets,
        "machine": _machine(),
    }
    path.write_text(json.dumps(record, indent=2) + "\n")
    print(f"-> {path}")


if __name__ == "__main__":
    main()
