"""The test suite's wall time, as the README's test command runs it: a results file for the README.

    python benchmarks/suite_time.py [--results benchmarks/results/suite_time.json]

runs ``python -m pytest -q`` (the options of ``pyproject.toml``: three workers, the ``slow`` checks left
out) in a fresh process and records its wall time, the counts pytest printed and the machine. Run it
with nothing else on the machine: the time is the machine's, not a target of the code.
"""

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "suite_time.json"))
    args = parser.parse_args()
    from mauav.provenance import write_results_file

    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pytest", "-q"], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    tail = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""
    counts = {
        word: int(n) for n, word in re.findall(r"(\d+) (passed|failed|skipped|errors?|deselected)", tail)
    }
    write_results_file(
        args.results,
        "python -m pytest -q  (via python benchmarks/suite_time.py)",
        wall_s=wall,
        exit_code=done.returncode,
        counts=counts,
        summary_line=tail,
    )
    path = Path(args.results)
    minutes, seconds = divmod(round(wall), 60)
    print(f"{tail}\n{minutes} min {seconds} s -> {path}")
    sys.exit(done.returncode)


if __name__ == "__main__":
    main()
