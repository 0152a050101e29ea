"""Planner speed and quality against the nearest-neighbour baseline and the lower bound.

Usage: python benchmarks/planner.py [--layouts 20] [--sizes 20,50,200]

For each K (L scaled to keep the paper's density, L = 200 sqrt(K / 20)), the
mean over ``--layouts`` layouts of the planning time and the mission time of
the planner, of nearest neighbour and of the bound, for the MA and the FPA.
Every mission time comes from the environment.
"""

import argparse
import math
import time

import numpy as np

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.config import preset
from mauav.env import DataCollectionEnv, layout_from_seed
from mauav.env.rollout import rollout_actions
from mauav.planners import lower_bound, nearest_neighbour_plan, plan_actions, plan_mission
from mauav.planners.tour import pyvrp_available


def run(k: int, antenna: str, layouts: int) -> dict[str, float]:
    side = 200.0 * math.sqrt(k / 20.0)
    config = preset("paper").with_overrides(
        {"scenario.num_bds": k, "scenario.side_m": side, "mdp.max_steps": max(50, 3 * k)}
    )
    env = DataCollectionEnv(k, antenna)
    warm = layout_from_seed(10_000, config.scenario)
    plan_mission(config, warm, antenna)  # compile once, outside the timing
    out: dict[str, list[float]] = {key: [] for key in ("t_plan", "plan", "nn", "bound", "dist", "all")}
    for seed in range(layouts):
        layout = layout_from_seed(seed, config.scenario)
        params = env.make_params(config, layout=layout)
        t0 = time.perf_counter()
        plan = plan_mission(config, layout, antenna)
        out["t_plan"].append(time.perf_counter() - t0)
        _, s = rollout_actions(env, params, plan_actions(config, layout, antenna, plan))
        _, n = rollout_actions(
            env,
            params,
            plan_actions(config, layout, antenna, nearest_neighbour_plan(config, layout, antenna)),
        )
        out["plan"].append(s.mission_time_s)
        out["dist"].append(s.distance_m)
        out["all"].append(float(s.all_read and n.all_read))
        out["nn"].append(n.mission_time_s)
        out["bound"].append(lower_bound(config, layout, antenna).mission_time_s)
    return {key: float(np.mean(v)) for key, v in out.items()} | {"side": side}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=20)
    parser.add_argument("--sizes", default="20,50,200")
    args = parser.parse_args()
    print(f"PyVRP installed: {pyvrp_available()}; {args.layouts} layouts per row; means")
    print(
        f"{'K':>4} {'L [m]':>6} {'ant':>4} {'plan time':>10} {'planner':>9} {'tour':>8} {'NN':>8} {'bound':>8} {'gap':>6} {'all read':>8}"
    )
    for k in (int(x) for x in args.sizes.split(",")):
        for antenna in ("ma", "fpa"):
            r = run(k, antenna, args.layouts)
            gap = (r["plan"] - r["bound"]) / r["bound"]
            print(
                f"{k:4d} {r['side']:6.0f} {antenna:>4} {r['t_plan']:9.2f}s {r['plan']:8.2f}s {r['dist']:7.1f}m "
                f"{r['nn']:7.2f}s {r['bound']:7.2f}s {gap:6.1%} {r['all']:8.0%}"
            )


if __name__ == "__main__":
    main()
