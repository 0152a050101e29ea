"""The planner under a work bound against the time limit it replaced: mission time and wall time per layout.

Usage: python benchmarks/stopping.py [--sizes 20,50,100] [--rounds 10,30,60] [--layouts 4] [--results FILE]

For each K (L = 200 m) and layout seed 0..N-1, ``plan_mission`` with the time
limit 1 + 0.1 K s (at most 30 s; the default before 0.11.0) and with each
round count (``PlannerOptions(max_rounds=R)``), after one call that compiles;
prints the mission time [s] from the env and the call's wall time [s], then the Markdown table of
docs/planner.md "Stopping criteria"; ``--results FILE`` also writes them as a results file (JSON, with
the command and the machine).
"""

import argparse
import sys
import time

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.config import Config
from mauav.env.layout import layout_from_seed
from mauav.planners import PlannerOptions, plan_mission


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="20,50,100")
    parser.add_argument("--rounds", default="10,30,60")
    parser.add_argument("--layouts", type=int, default=4)
    parser.add_argument("--results", default=None, help="write the rows here too (JSON)")
    args = parser.parse_args()
    rounds = [int(r) for r in args.rounds.split(",")]
    table: list[dict] = []
    for k in (int(s) for s in args.sizes.split(",")):
        config = Config().with_overrides({"scenario.num_bds": k})
        plan_mission(config, layout_from_seed(100, config.scenario), "ma", PlannerOptions(max_rounds=1))
        for seed in range(args.layouts):
            layout = layout_from_seed(seed, config.scenario)
            runs = [("time", PlannerOptions(time_limit_s=min(1 + 0.1 * k, 30)))]
            runs += [(f"R{r}", PlannerOptions(max_rounds=r)) for r in rounds]
            row = [f"K={k} seed={seed}"]
            record: dict = {"num_bds": k, "layout_seed": seed, "runs": {}}
            for name, options in runs:
                t0 = time.perf_counter()
                plan = plan_mission(config, layout, "ma", options)
                wall = time.perf_counter() - t0
                record["runs"][name] = {"mission_time_s": plan.summary.mission_time_s, "wall_s": wall}
                row.append(f"{name}: {plan.summary.mission_time_s:.3f} ({wall:.1f}s)")
            table.append(record)
            print(" | ".join(row), flush=True)
    names = ["time", *(f"R{r}" for r in rounds)]
    heads = ["time limit 1 + 0.1 K s", *(f"{r} rounds" for r in rounds)]
    print("\n| K | seed | " + " | ".join(heads) + " |\n|" + "---|" * (2 + len(heads)))
    for record in table:
        cells = [
            f"{record['runs'][n]['mission_time_s']:.3f} ({record['runs'][n]['wall_s']:.1f} s)" for n in names
        ]
        print(f"| {record['num_bds']} | {record['layout_seed']} | " + " | ".join(cells) + " |")
    if args.results:
        from mauav.provenance import write_results_file

        write_results_file(
            args.results, "python benchmarks/stopping.py " + " ".join(sys.argv[1:]), rows=table
        )


if __name__ == "__main__":
    main()
