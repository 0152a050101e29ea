"""Run the README's Stable-Baselines3 block as written, and keep its time and mission as a results file.

    python benchmarks/sb3_quickstart.py [--results benchmarks/results/sb3_quickstart.json]

Needs ``pip install torch==2.13.0 && pip install -e ".[bench]"``. The block is taken from README.md (the
Python block that imports stable_baselines3), run in a fresh process, and its printed line is parsed.
"""

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_block() -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    return next(b for b in blocks if "stable_baselines3" in b)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "sb3_quickstart.json"))
    args = parser.parse_args()
    from mauav.provenance import write_results_file

    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", readme_block()], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        sys.exit(f"the README's block failed:\n{done.stderr[-3000:]}")
    line = done.stdout.strip().splitlines()[-1]
    inner = re.search(r"\((\d+) s\)$", line)
    write_results_file(
        args.results,
        "python benchmarks/sb3_quickstart.py  (the README's Stable-Baselines3 block)",
        printed=line,
        training_and_evaluation_s=float(inner.group(1)) if inner else None,
        process_wall_s=wall,
    )
    path = Path(args.results)
    print(f"{line}\nprocess {wall:.1f} s -> {path}")


if __name__ == "__main__":
    main()
