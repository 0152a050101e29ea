"""Mission viewer on a large mission: K = 200 BDs, 100+ hover points, in headless Chromium.

Plans the mission (the close-enough planner, 3 s), writes the page, opens it in
headless Chromium and prints the page size, the load time and the time of
one slider step (the page's own ``setStep``, all steps in turn, and playing
back with every step drawn). Needs Debian's ``chromium``.

    python benchmarks/viewer.py [--bds 200] [--results benchmarks/results/viewer.json]
    python benchmarks/viewer.py --screenshot runs/main/mission.html docs/figures/viewer.png [--at "#method=0&step=2"]

The second form saves a screenshot of an existing page (how the README's was made).
"""

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import jax

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from browser import Browser, find_chromium
from mauav.config import preset
from mauav.env import layout_from_seed, make_env
from mauav.env.rollout import rollout_actions
from mauav.physics.link import coverage_radius_m
from mauav.planners import PlannerOptions, plan_actions, plan_mission
from mauav.reports.missions import Mission
from mauav.reports.viewer import render_html


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bds", type=int, default=200)
    parser.add_argument("--screenshot", nargs=2, metavar=("PAGE", "PNG"), help="Screenshot an existing page.")
    parser.add_argument("--at", default="#method=0&step=2", help="The page's deep link for --screenshot.")
    parser.add_argument("--results", help="write the figures to this results file (JSON)")
    args = parser.parse_args()
    executable = find_chromium()
    if executable is None:
        sys.exit("needs chromium (apt-get install -y chromium)")
    if args.screenshot:
        page, png = (Path(p) for p in args.screenshot)
        if not page.is_file():
            sys.exit(f"{str(page)!r} is not a page: run mauav run first")
        with Browser(executable) as browser:
            browser.open(page.resolve(), args.at)
            browser.screenshot(png)
        print(f"screenshot of {page}{args.at} -> {png}")
        return
    k = args.bds
    side = 200.0 * math.sqrt(k / 20.0)
    config = preset("paper").with_overrides(
        {"scenario.num_bds": k, "scenario.side_m": side, "mdp.max_steps": max(50, 3 * k)}
    )
    layout = layout_from_seed(0, config.scenario)
    plan = plan_mission(config, layout, "ma", PlannerOptions(time_limit_s=3.0))
    env, params = make_env(config, "ma", layout)
    traj, summary = rollout_actions(env, params, plan_actions(config, layout, "ma", plan), jax.random.key(0))
    mission = Mission("planner + MA", "ma", traj.to_dict(), side, coverage_radius_m(config, "ma")[0])
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "large.html"
        page.write_text(render_html([mission], f"K = {k}"))
        with Browser(executable) as browser:
            t0 = time.perf_counter()
            browser.open(page)
            load_s = time.perf_counter() - t0
            steps = summary.steps
            per_step_ms = browser.evaluate(
                f"(() => {{ const t = performance.now(); for (let s = 0; s <= {steps}; s++) "
                f"window.mauavViewer.setStep(s); return (performance.now() - t) / {steps + 1}; }})()"
            )
            frame_ms = browser.send(
                "Runtime.evaluate",
                {
                    "expression": (
                        f"new Promise(done => {{ let s = 0; const t = performance.now(); (function next() {{ "
                        f"window.mauavViewer.setStep(s++); if (s <= {steps}) requestAnimationFrame(next); "
                        f"else done((performance.now() - t) / {steps + 1}); }})(); }})"
                    ),
                    "awaitPromise": True,
                    "returnByValue": True,
                },
            )["result"]["value"]
        size_kb = page.stat().st_size / 1024
    print(f"K = {k}, L = {side:.0f} m: {summary.steps} steps, {summary.hover_points} hover points")
    print(f"page {size_kb:.0f} KiB, opened in {load_s:.2f} s (headless Chromium, this machine)")
    print(
        f"one slider step (setStep): {per_step_ms:.2f} ms; played back one step per frame: {frame_ms:.1f} ms/frame"
    )
    if args.results:
        from mauav.provenance import write_results_file

        write_results_file(
            args.results,
            "python benchmarks/viewer.py " + " ".join(sys.argv[1:]),
            bds=k,
            side_m=side,
            steps=int(summary.steps),
            hover_points=int(summary.hover_points),
            page_kib=size_kb,
            load_s=load_s,
            step_ms=per_step_ms,
            frame_ms=frame_ms,
        )
        print(f"-> {args.results}")


if __name__ == "__main__":
    main()
