"""Open-loop plans under position error and a random channel: how often they read every BD.

    python benchmarks/uncertainty.py [--layouts 3] [--draws 1000] [--results benchmarks/results/uncertainty.json]

K = 20, L = 200 m, the MA with position errors sigma = 1, 2, 5 m and the FPA with 0.5, 1, 2 m
(Gaussian per axis), each without and with 4 dB shadowing and the LoS state drawn
(docs/physics.md reading 17). Methods, on the same draws of each layout (benchmark layout seeds,
which no method was tuned on):

- open loop: the planner's plan for the nominal layout, flown as it is;
- robust open loop: the planner with every visit kept 2.45 sigma inside its readable radius
  (``PlannerOptions(margin_m=...)``, ``mauav plan --margin``), flown as it is (a Gaussian error of
  sigma per axis stays within 2.45 sigma with probability 0.95).

Per cell: the share of draws that read every BD, the mean mission time of those [s] and the BDs left
unread per draw. The closed-loop methods (re-planning, the policy) and the clairvoyant planner are
not measured here yet.
"""

import argparse
import sys

import jax
import numpy as np

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.config import preset
from mauav.env import make_env
from mauav.env.layout import layout_from_seed
from mauav.env.uncertainty import monte_carlo_plan, summarise_draws
from mauav.generalist.seeds import layout_seeds
from mauav.planners import PlannerOptions, plan_mission

SIGMAS = {"ma": (1.0, 2.0, 5.0), "fpa": (0.5, 1.0, 2.0)}
SHADOWING = {
    "mean channel": {},
    "4 dB shadowing, drawn LoS": {"radio.shadowing_db": 4.0, "radio.los_state": "drawn"},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=3)
    parser.add_argument("--draws", type=int, default=1000)
    parser.add_argument("--results", default=None)
    args = parser.parse_args()
    base = preset("paper")
    seeds = layout_seeds("benchmark", args.layouts)
    rows = []
    for antenna, sigmas in SIGMAS.items():
        for seed in seeds:
            layout = layout_from_seed(seed, base.scenario)
            nominal = plan_mission(base, layout, antenna)
            robust = {
                s: plan_mission(base, layout, antenna, PlannerOptions(margin_m=2.45 * s)) for s in sigmas
            }
            for sigma in sigmas:
                for channel, extra in SHADOWING.items():
                    config = base.with_overrides({"scenario.position_error_m": sigma, **extra})
                    env, params = make_env(config, antenna, layout)
                    key = jax.random.PRNGKey(seed)
                    for method, plan in (("open loop", nominal), ("robust open loop", robust[sigma])):
                        stats = summarise_draws(monte_carlo_plan(env, params, plan.actions, key, args.draws))
                        rows.append(
                            {
                                "antenna": antenna,
                                "layout_seed": seed,
                                "sigma_m": sigma,
                                "channel": channel,
                                "method": method,
                                "nominal_mission_s": plan.summary.mission_time_s,
                                **{k: v for k, v in stats.items() if k != "unread_share_per_bd"},
                            }
                        )
            print(f"{antenna} layout {seed}: planned and flown", flush=True)
    cells = {}
    for row in rows:
        cells.setdefault((row["antenna"], row["sigma_m"], row["channel"], row["method"]), []).append(row)
    summary = []
    print(
        "\n| antenna | sigma [m] | channel | method | every BD read | mission of those [s] | nominal mission [s] | unread per draw |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for (antenna, sigma, channel, method), group in cells.items():
        share = float(np.mean([r["complete_share"] for r in group]))
        times = [r["mission_time_s_mean"] for r in group if r["mission_time_s_mean"] is not None]
        mission = float(np.mean(times)) if times else None
        nominal = float(np.mean([r["nominal_mission_s"] for r in group]))
        unread = float(np.mean([r["unread_mean"] for r in group]))
        summary.append(
            {"antenna": antenna, "sigma_m": sigma, "channel": channel, "method": method, "complete_share": share,
             "mission_time_s_mean": mission, "nominal_mission_s": nominal, "unread_mean": unread}
        )  # fmt: skip
        shown = f"{mission:.2f}" if mission is not None else "–"
        print(
            f"| {antenna.upper()} | {sigma:g} | {channel} | {method} | {share:.1%} | {shown} | {nominal:.2f} | {unread:.2f} |"
        )
    if args.results:
        from mauav.provenance import write_results_file

        command = "python benchmarks/uncertainty.py " + " ".join(sys.argv[1:])
        write_results_file(args.results, command, layouts=seeds, draws=args.draws, cells=summary, rows=rows)


if __name__ == "__main__":
    main()
