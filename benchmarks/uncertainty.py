"""Missions under position error and a random channel: open loop, robust open loop, closed loop, clairvoyant.

    python benchmarks/uncertainty.py [--layouts 20] [--draws 1000] [--steps 300] [--methods open,closed]
        [--clairvoyant-layouts 5] [--clairvoyant-draws 20] [--results benchmarks/results/uncertainty.json]

K = 20, L = 200 m, the MA with position errors sigma = 1, 2, 5 m and the FPA with 0.5, 1, 2 m
(Gaussian per axis), each without and with 4 dB shadowing and the LoS state drawn
(docs/physics.md reading 17). Methods, on the same draws of each layout (benchmark layout seeds,
which no method was tuned on):

- open loop: the planner's plan for the nominal layout, flown as it is;
- robust open loop: the planner with every visit kept 2.45 sigma inside its readable radius
  (``PlannerOptions(margin_m=...)``, ``mauav plan --margin``), flown as it is (a Gaussian error of
  sigma per axis stays within 2.45 sigma with probability 0.95);
- closed loop: plan + repair (``env.closed_loop``) of the planner's plan with visits kept
  ``--closed-margin`` sigma inside the radius (default 1, chosen on training layouts: see
  docs/environment.md), and of the nominal plan (margin 0) for contrast;
- clairvoyant: the planner told each draw's true positions (``planners.clairvoyant``), on the first
  ``--clairvoyant-layouts`` layouts and the first ``--clairvoyant-draws`` draws; both closed loops are
  flown on exactly those draws for their ratios.

Every method flies at most ``--steps`` steps (the step limit, raised from the paper's 50 so that the
closed loop has room to probe and repair: it probes only while more steps are left than it may need,
``closed_loop.PROBE_RESERVE``). ``--methods`` picks the groups: ``open`` (open loop and robust open
loop), ``closed`` (both closed loops and, on the first layouts, the clairvoyant). Per cell: the share of draws that read every BD, the mean mission
time of those [s], the BDs left unread per draw, and for the clairvoyant cells the ratio of the closed
loop's mean mission to the clairvoyant's on the same draws, and the time per closed-loop decision in a
batch of draws.
"""

import argparse
import sys
import time

import jax
import numpy as np

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.config import preset
from mauav.env import make_env
from mauav.env.closed_loop import closed_loop_plan
from mauav.env.layout import layout_from_seed
from mauav.env.uncertainty import monte_carlo_closed_loop, monte_carlo_plan, summarise_draws
from mauav.generalist.seeds import layout_seeds
from mauav.physics.antennas import get_antenna
from mauav.physics.link import readable_radii_m
from mauav.planners import PlannerOptions, plan_mission
from mauav.planners.clairvoyant import clairvoyant_draws

SIGMAS = {"ma": (1.0, 2.0, 5.0), "fpa": (0.5, 1.0, 2.0)}
SHADOWING = {
    "mean channel": {},
    "4 dB shadowing, drawn LoS": {"radio.shadowing_db": 4.0, "radio.los_state": "drawn"},
}
ROBUST_SIGMAS = 2.45


def _row(stats: dict) -> dict:
    return {k: v for k, v in stats.items() if k != "unread_share_per_bd"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=20)
    parser.add_argument("--draws", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--methods", default="open,closed", help="open, closed or both (comma separated)")
    parser.add_argument(
        "--probes", type=int, default=None, help="closed loop's probe steps (default: the package's)"
    )
    parser.add_argument("--closed-margin", type=float, default=1.0, help="closed loop's margin in sigmas")
    parser.add_argument("--clairvoyant-layouts", type=int, default=5)
    parser.add_argument("--clairvoyant-draws", type=int, default=20)
    parser.add_argument("--seed-set", default="benchmark", help="layout seed set (benchmark, train, ...)")
    parser.add_argument("--antennas", default="ma,fpa")
    parser.add_argument(
        "--sigmas", default=None, help="position errors [m], comma separated (default: each antenna's 3)"
    )
    parser.add_argument(
        "--channels", default="mean,shadowing", help="mean, shadowing or both (comma separated)"
    )
    parser.add_argument("--results", default=None)
    args = parser.parse_args()
    picked = args.channels.split(",")
    if not picked or not set(picked) <= {"mean", "shadowing"}:
        raise SystemExit(f"--channels {args.channels!r} is invalid: allowed are mean and shadowing")
    channels = {
        name: extra
        for (name, extra), key in zip(SHADOWING.items(), ("mean", "shadowing"), strict=True)
        if key in picked
    }
    groups = set(args.methods.split(","))
    if not groups or not groups <= {"open", "closed"}:
        raise SystemExit(
            f"--methods {args.methods!r} is invalid: allowed are open and closed, comma separated"
        )
    base = preset("paper").with_overrides({"mdp.max_steps": args.steps})
    seeds = layout_seeds(args.seed_set, args.layouts)
    rows, ratios = [], []
    for antenna in args.antennas.split(","):
        first_call = True
        sigmas = SIGMAS[antenna] if args.sigmas is None else tuple(float(x) for x in args.sigmas.split(","))
        radii, _ = readable_radii_m(base, get_antenna(antenna), None, base.scenario.num_bds)
        for n, seed in enumerate(seeds):
            started = time.perf_counter()
            layout = layout_from_seed(seed, base.scenario)
            margin = lambda m: PlannerOptions(margin_m=max(m, 2e-3))  # noqa: E731
            nominal = plan_mission(base, layout, antenna)
            robust = (
                {s: plan_mission(base, layout, antenna, margin(ROBUST_SIGMAS * s)) for s in sigmas}
                if "open" in groups
                else {}
            )
            closed = (
                {s: plan_mission(base, layout, antenna, margin(args.closed_margin * s)) for s in sigmas}
                if "closed" in groups
                else {}
            )
            for sigma in sigmas:
                for channel, extra in channels.items():
                    config = base.with_overrides({"scenario.position_error_m": sigma, **extra})
                    env, params = make_env(config, antenna, layout)
                    key = jax.random.PRNGKey(seed)
                    cell = {"antenna": antenna, "layout_seed": seed, "sigma_m": sigma, "channel": channel}

                    def fly_closed(plan, draws, env=env, params=params, key=key, radii=radii):
                        flight = closed_loop_plan(plan.actions, plan.trajectory.served)
                        return monte_carlo_closed_loop(
                            env, params, flight, radii, key, draws, args.steps, args.probes
                        )

                    opened = (("open loop", nominal), ("robust open loop", robust[sigma])) if robust else ()
                    for method, plan in opened:
                        results = monte_carlo_plan(env, params, plan.actions, key, args.draws, args.steps)
                        rows.append({**cell, "method": method, "nominal_mission_s": plan.summary.mission_time_s,
                                     **_row(summarise_draws(results))})  # fmt: skip
                    loops = (
                        (
                            ("closed loop (nominal plan)", nominal),
                            (f"closed loop ({args.closed_margin:g} sigma margin)", closed[sigma]),
                        )
                        if closed
                        else ()
                    )
                    for method, plan in loops:
                        t0 = time.perf_counter()  # the first cell's call compiles: its time is left out
                        results = fly_closed(plan, args.draws)
                        per_decision_ms = 1e3 * (time.perf_counter() - t0) / (args.draws * args.steps)
                        timed = {} if first_call else {"decision_ms_in_batch": per_decision_ms}
                        first_call = False
                        rows.append({**cell, "method": method, "nominal_mission_s": plan.summary.mission_time_s,
                                     **timed,
                                     **_row(summarise_draws(results))})  # fmt: skip
                    if n < args.clairvoyant_layouts and closed:
                        told, seconds = clairvoyant_draws(
                            config, layout, antenna, key, args.clairvoyant_draws, None, args.steps
                        )
                        for method, plan in loops:
                            mine = fly_closed(plan, args.clairvoyant_draws)
                            both = told.read.all(axis=1) & mine.read.all(axis=1)
                            ratios.append({**cell, "method": method, "draws": int(both.sum()),
                                           "clairvoyant_s": float(told.mission_time_s[both].mean()),
                                           "closed_loop_s": float(mine.mission_time_s[both].mean()),
                                           "clairvoyant_complete_share": float(told.read.all(axis=1).mean()),
                                           "closed_loop_complete_share": float(mine.read.all(axis=1).mean()),
                                           "replan_s_mean": float(np.mean(seconds))})  # fmt: skip
            print(f"{antenna} layout {seed}: {time.perf_counter() - started:.0f} s", flush=True)
    summary = _summarise(rows)
    clairvoyant = _summarise_ratios(ratios)
    if args.results:
        from mauav.provenance import write_results_file

        command = "python benchmarks/uncertainty.py " + " ".join(sys.argv[1:])
        write_results_file(
            args.results,
            command,
            layouts=seeds,
            draws=args.draws,
            steps=args.steps,
            methods=sorted(groups),
            probes=args.probes,
            cells=summary,
            clairvoyant=clairvoyant,
            rows=rows,
            clairvoyant_rows=ratios,
        )


def _summarise(rows: list[dict]) -> list[dict]:
    cells: dict = {}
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
        worst = float(np.min([r["complete_share"] for r in group]))
        timed = [r["decision_ms_in_batch"] for r in group if "decision_ms_in_batch" in r]
        summary.append(
            {"antenna": antenna, "sigma_m": sigma, "channel": channel, "method": method, "complete_share": share,
             "worst_layout_complete_share": worst, "mission_time_s_mean": mission, "nominal_mission_s": nominal,
             "unread_mean": unread, "layouts": len(group),
             "layouts_with_a_complete_draw": len(times),
             **({"decision_ms_in_batch": float(np.mean(timed))} if timed else {})}
        )  # fmt: skip
        shown = f"{mission:.2f}" if mission is not None else "–"
        print(
            f"| {antenna.upper()} | {sigma:g} | {channel} | {method} | {share:.1%} | {shown} | {nominal:.2f} | {unread:.2f} |"
        )
    return summary


def _summarise_ratios(ratios: list[dict]) -> list[dict]:
    cells: dict = {}
    for row in ratios:
        cells.setdefault((row["antenna"], row["sigma_m"], row["channel"], row["method"]), []).append(row)
    out = []
    print(
        "\n| antenna | sigma [m] | channel | method | closed loop / clairvoyant | closed loop complete | clairvoyant complete | re-plan [s] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for (antenna, sigma, channel, method), group in cells.items():
        ratio = float(np.sum([r["closed_loop_s"] * r["draws"] for r in group])
                      / np.sum([r["clairvoyant_s"] * r["draws"] for r in group]))  # fmt: skip
        worst = float(np.max([r["closed_loop_s"] / r["clairvoyant_s"] for r in group]))
        mine = float(np.mean([r["closed_loop_complete_share"] for r in group]))
        told = float(np.mean([r["clairvoyant_complete_share"] for r in group]))
        replan = float(np.mean([r["replan_s_mean"] for r in group]))
        out.append({"antenna": antenna, "sigma_m": sigma, "channel": channel, "method": method, "ratio": ratio,
                    "worst_layout_ratio": worst, "closed_loop_complete_share": mine,
                    "clairvoyant_complete_share": told, "replan_s_mean": replan,
                    "layouts": len(group)})  # fmt: skip
        print(
            f"| {antenna.upper()} | {sigma:g} | {channel} | {method} | {ratio:.3f} (worst layout {worst:.3f}) | {mine:.1%} | {told:.1%} | {replan:.2f} |"
        )
    return out


if __name__ == "__main__":
    main()
