"""The generalist policy against the planner on layouts it never saw, cell by cell.

Usage:
    python benchmarks/generalist.py [--layouts 100] [--cells default|main|SPEC] [--antennas ma,fpa]
        [--samples 16] [--weights-dir DIR] [--out runs/bench-generalist] [--workers 2]
        [--refine-s 0.5] [--starts] [--nudge] [--planner-only] [--speed] [--curves STEM] [--json FILE]
        [--sac-layouts N] [--sac-budget default] [--select DIR]

A cell is (K, L, antenna). Its layouts are the first of the ``benchmark`` seed range (``mauav.generalist.seeds``)
drawn with that K and L (training draws its layouts from other keys; its
validation layouts are the ``validation`` range). On each layout:

- the planner (the registered ``cetsp`` method with the time limit 1 + 0.1 K s,
  at most 30 s, that was ``mauav plan``'s default until 0.11.0: the committed
  ``benchmarks/data/generalist_planner.csv`` holds its results), flown in the env; its results are cached in
  ``OUT/planner.csv`` (one row per antenna, K, L and seed), so a rerun adds
  layouts and cells without planning again; planner jobs run in a process
  pool, one single-threaded process per core (``--workers``), so each gets
  the core its time limit assumes;
- the policy (shipped weights unless ``--weights-dir``), all layouts of a cell
  in one batch: greedy; best of N (greedy and N - 1 samples under each of
  the 8 symmetries of the square); best of N with the placement post-step;
  and that plan refined (``--refine-s`` seconds per layout of the planner's
  hover-point refinement, order of reading kept; 0 leaves the row out).
  Each plan is flown again by the package's evaluation (``PlanPolicy``), so its
  mission time is the env's.

With ``--sac-layouts N``, the main cell (K = 20, L = 200 m) also gets the
per-layout learners on its first N layouts: SAC in the ``guided`` setup (it
learns from the planner's mission on that layout) and in the ``paper`` setup
(no teacher), each a job of ``mauav reproduce``'s kind (``--sac-budget``: steps
and seeds vmapped; the best seed kept, as every report does), cached in
``OUT/sac``. Their rows compare with the planner and the policy on the same N
layouts, and their time per mission is the whole job's wall time (training
and evaluation).

``--select DIR`` chooses among weights files (the checkpoints of a
fine-tuning, say) without touching the benchmark's layouts: each
``DIR/*.msgpack`` plans 32 layouts of each of four cells drawn from
the ``selection`` seed range (neither the benchmark's nor the
training's validation's), greedy and best of N; the table gives each file's
mean missions and the geometric mean, over the cells, of its best-of-N mean
over the first file's.

The table gives, per cell and row, the mean mission time / the planner's
(ratio of means) with the worst layout's ratio, the share of layouts with
every BD read, and the wall time per mission (policy: the batch's time / its
layouts, compiling excluded; planner: the median planning time, the first plan of each worker compiling).
"""

import argparse
import csv
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

DEFAULT_CELLS = [
    (20, 200.0), (10, 100.0), (10, 300.0), (30, 100.0), (30, 300.0), (50, 100.0), (50, 300.0),
    (100, 200.0), (200, 200.0),
]  # fmt: skip
SELECT_CELLS = [(20, 200.0), (50, 100.0), (30, 300.0), (10, 100.0)]
SELECT_LAYOUTS = 32
FIELDS = ("antenna", "k", "side_m", "seed", "mission_time_s", "all_read", "planning_time_s", "distance_m")


def _config(k: int, side: float):
    from mauav.config import preset

    return preset("paper").with_overrides(
        {"scenario.num_bds": k, "scenario.side_m": side, "mdp.max_steps": max(50, k)}
    )


def _pin(counter, cores) -> None:
    with counter.get_lock():
        index = counter.value
        counter.value += 1
    os.sched_setaffinity(0, {cores[index % len(cores)]})


def weights_of(antenna: str, folder: Path | None, networks: int | None) -> list[Path]:
    """The weights files of ``antenna``: the shipped names (``SHIPPED``) in ``folder`` (default: the package's),
    the first ``networks`` of them (default: every one there)."""
    from mauav.generalist.weights import SHIPPED, shipped_weights_paths

    files = shipped_weights_paths(antenna) if folder is None else [folder / n for n in SHIPPED[antenna]]
    files = [f for f in files if f.is_file()] or files[:1]  # a missing main file: get_weights says so
    return files[:networks] if networks else files


def planner_time_limit_s(k: int) -> float:
    """The planner's search time [s] in this benchmark: 1 + 0.1 K, at most 30 (the cached rows' setting)."""
    return min(1.0 + 0.1 * k, 30.0)


def plan_one(task: tuple[str, int, float, int]) -> dict:
    """The planner on one layout, flown in the env (runs in a pool worker)."""
    from mauav.env import layout_from_seed
    from mauav.planning import get_method

    antenna, k, side, seed = task
    config = _config(k, side)
    layout = layout_from_seed(seed, config.scenario)
    method = get_method("cetsp")
    options = method.make_options({"time_limit_s": planner_time_limit_s(k)})
    plan = method.planner.plan(config, layout, antenna, options)
    summary = plan.summary
    return {
        "antenna": antenna, "k": k, "side_m": side, "seed": seed, "mission_time_s": summary.mission_time_s,
        "all_read": summary.all_read, "planning_time_s": plan.planning_time_s, "distance_m": summary.distance_m,
    }  # fmt: skip


def read_cache(path: Path) -> dict[tuple, dict]:
    if not path.is_file():
        return {}
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    out = {}
    for r in rows:
        row = {
            "antenna": r["antenna"], "k": int(r["k"]), "side_m": float(r["side_m"]), "seed": int(r["seed"]),
            "mission_time_s": float(r["mission_time_s"]), "all_read": r["all_read"] == "True",
            "planning_time_s": float(r["planning_time_s"]), "distance_m": float(r["distance_m"]),
        }  # fmt: skip
        out[(row["antenna"], row["k"], row["side_m"], row["seed"])] = row
    return out


def write_cache(path: Path, cache: dict[tuple, dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=FIELDS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(sorted(cache.values(), key=lambda r: (r["antenna"], r["k"], r["side_m"], r["seed"])))
    os.replace(tmp, path)


def plan_missing(tasks: list[tuple], cache_path: Path, workers: int) -> dict[tuple, dict]:
    import multiprocessing

    cache = read_cache(cache_path)
    todo = [t for t in tasks if t not in cache]
    if not todo:
        return cache
    print(
        f"planner: {len(todo)} layouts to plan ({len(tasks) - len(todo)} cached), {workers} workers",
        flush=True,
    )
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
    cores = sorted(os.sched_getaffinity(0))
    ctx = multiprocessing.get_context("spawn")
    counter = ctx.Value("i", 0)
    t0 = time.perf_counter()
    # fresh workers every 20 plans each: a long-lived process that plans hundreds of layouts ran out of
    # memory maps for compiled code (LLVM "Cannot allocate memory" after 90 plans at K = 20)
    done = 0
    for lo in range(0, len(todo), 20 * workers):
        chunk = todo[lo : lo + 20 * workers]
        with ProcessPoolExecutor(
            workers, mp_context=ctx, initializer=_pin, initargs=(counter, cores)
        ) as pool:
            for row in pool.map(plan_one, chunk):
                cache[(row["antenna"], row["k"], row["side_m"], row["seed"])] = row
                done += 1
                if done % 10 == 0 or done == len(todo):
                    write_cache(cache_path, cache)
                    print(f"  {done}/{len(todo)} planned ({time.perf_counter() - t0:.0f} s)", flush=True)
    return cache


def policy_cell(
    antenna: str,
    k: int,
    side: float,
    seeds: list[int],
    samples: int,
    weights: list[Path],
    refine_s: float,
    refine_passes: int | None = None,
    starts: bool = False,
    nudge: bool = False,
) -> dict:
    """The policy's rows of one cell: mission times [layouts] per row and the time per mission."""
    import jax

    from mauav.env import layout_from_seed, make_env
    from mauav.generalist.planning import padded_size, plan_layouts
    from mauav.planners import plan_actions
    from mauav.policy import PlanPolicy

    config = _config(k, side)
    layouts = [layout_from_seed(s, config.scenario) for s in seeds]
    greedy_only = plan_layouts(config, layouts, antenna, 0, False, weights, warm_up=True)
    best = plan_layouts(
        config,
        layouts,
        antenna,
        samples,
        True,
        weights,
        warm_up=True,
        refine_s=refine_s,
        refine_passes=refine_passes,
        starts=starts,
        nudge=nudge,
    )
    nets = len(weights)
    n = nets * (8 * samples + (8 * padded_size(k) if starts else 0))
    of = f"best of {n}" + (
        f" ({nets * 8 * samples} samples, {nets * 8 * padded_size(k)} starts)" if starts else ""
    )
    of += f" ({nets} networks)" if nets > 1 else ""
    placed = f"{of} + placement"
    greedy = "greedy" if nets == 1 else f"greedy (the quicker of {nets} networks')"
    rows = {greedy: greedy_only.best, of: best.best, placed: best.placed}
    times = {
        greedy: greedy_only.policy_s / len(layouts),
        of: best.policy_s / len(layouts),
        placed: (best.policy_s + best.place_s) / len(layouts),
    }
    if nudge:
        rows[f"{placed} + nudge"] = best.nudged
        times[f"{placed} + nudge"] = (best.policy_s + best.place_s + best.nudge_s) / len(layouts)
    if refine_s > 0:
        bound = f"{refine_s:g} s" + (f" or {refine_passes} passes" if refine_passes else "")
        refined = f"{placed}{' + nudge' if nudge else ''} + refine ({bound})"
        rows[refined] = best.refined
        times[refined] = (best.policy_s + best.place_s + best.refine_s) / len(layouts)
    out = {}
    for name, plans in rows.items():
        missions, full = [], []
        for layout, plan in zip(layouts, plans, strict=True):
            env, params = make_env(config, antenna, layout)
            _, s = PlanPolicy(name, plan_actions(config, layout, antenna, plan)).rollout(
                env, params, jax.random.PRNGKey(0)
            )
            missions.append(s.mission_time_s)
            full.append(s.all_read)
        out[name] = {"missions": missions, "all_read": full, "time_per_mission_s": times[name]}
    return out


def speed(antennas: list[str], samples: int, weights_dir: Path | None, networks: int | None) -> None:
    """Wall time per mission, compiling excluded: greedy in a batch of 1,000 layouts (K = 20), best of N in
    a batch of 100 (K = 20), and both at K = 200 (batches of 100 and 10)."""
    from mauav.env import layout_from_seed
    from mauav.generalist.planning import plan_layouts
    from mauav.generalist.seeds import layout_seeds

    print("| antenna | K | mode | layouts in the batch | wall per mission |")
    print("|---|---|---|---|---|")
    for antenna in antennas:
        weights = weights_of(antenna, weights_dir, networks)
        of = f"best of {8 * samples * len(weights)}" + (
            f" ({len(weights)} networks)" if len(weights) > 1 else ""
        )
        for k, greedy_batch, best_batch in ((20, 1000, 100), (200, 100, 10)):
            config = _config(k, 200.0)
            for mode, n, s in (("greedy", greedy_batch, 0), (of, best_batch, samples)):
                layouts = [layout_from_seed(seed, config.scenario) for seed in layout_seeds("benchmark", n)]
                planned = plan_layouts(config, layouts, antenna, s, False, weights, warm_up=True)
                print(f"| {antenna} | {k} | {mode} | {n} | {1e3 * planned.policy_s / n:.2f} ms |", flush=True)


def select(antenna: str, folder: Path, samples: int) -> None:
    """Each weights file of ``folder`` on the selection layouts (see the module docstring)."""
    from mauav.generalist.seeds import layout_seeds

    files = sorted(folder.glob("*.msgpack"))
    if not files:
        raise SystemExit(f"--select: no .msgpack file in {folder}")
    seeds = layout_seeds("selection", SELECT_LAYOUTS)
    head = " | ".join(f"K={k}, L={side:g}: greedy / best of {8 * samples}" for k, side in SELECT_CELLS)
    print(f"| weights | {head} | best of {8 * samples} / first file's (geometric mean) |")
    print("|---" * (len(SELECT_CELLS) + 2) + "|")
    reference = None
    for path in files:
        means = []
        for k, side in SELECT_CELLS:
            rows = policy_cell(antenna, k, side, seeds, samples, [path], 0.0)
            greedy, best = (float(np.mean(r["missions"])) for r in list(rows.values())[:2])
            means.append((greedy, best))
        best_means = np.array([b for _, b in means])
        reference = best_means if reference is None else reference
        score = float(np.exp(np.mean(np.log(best_means / reference))))
        cells = " | ".join(f"{g:.2f} / {b:.2f} s" for g, b in means)
        print(f"| {path.name} | {cells} | {score:.4f} |", flush=True)


def curves(stem: Path) -> None:
    """The shipped weights' training curves (their metrics files in the package) as ``stem``.png and .pdf."""
    from importlib import resources

    from mauav.generalist.weights import SHIPPED
    from mauav.reports.plots import plot_generalist_curves
    from mauav.runs.metrics import read_metrics_csv

    folder = Path(str(resources.files("mauav") / "weights"))
    rows, fine_tuned_from = {}, {}
    # every shipped network of an antenna is its one base training, fine-tuned
    for antenna, files in SHIPPED.items():
        base = read_metrics_csv(folder / f"generalist-{antenna}-metrics.csv")
        step, wall = base[-1]["iteration"], base[-1]["wall_s"]
        for i, name in enumerate(files):
            ordinal = "" if i == 0 else ", second network" if i == 1 else f", network {i + 1}"
            label = antenna.upper() + ordinal
            rows[label] = base
            tuned = folder / f"{Path(name).stem}-finetune-metrics.csv"
            if tuned.is_file():  # the fine-tuning's steps and hours continue the base training's
                fine_tuned_from[label] = wall / 3600.0
                rows[label] = base + [
                    {**r, "iteration": r["iteration"] + step, "wall_s": r["wall_s"] + wall}
                    for r in read_metrics_csv(tuned)
                ]
    for path in plot_generalist_curves(rows, stem, fine_tuned_from):
        print(path)


def parse_cells(text: str) -> list[tuple[int, float]]:
    """``default``, ``main`` or ``K,L;K,L;...`` (argparse's type: a bad value is a one-line usage error)."""
    if text == "default":
        return DEFAULT_CELLS
    if text == "main":
        return DEFAULT_CELLS[:1]
    cells = []
    for part in text.split(";"):
        try:
            k, side = part.split(",")
            cells.append((int(k), float(side)))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"cell {part!r} is invalid: allowed is 'default', 'main' or K,L pairs split by ';' (20,200;50,100)"
            ) from None
    return cells


SAC_SETUPS = ("guided", "paper")


def sac_rows(antenna: str, seeds: list[int], budget_name: str, out: Path, workers: int) -> dict[str, dict]:
    """The per-layout SAC learners on the main cell's ``seeds``: missions, all-read flags and job wall times."""
    from mauav.experiments.paper import budget_for, learn_job
    from mauav.runs.jobs import best_evaluation, load_result, run_local

    budget = budget_for(budget_name)
    scenario = _config(20, 200.0).to_dict()  # the policy's and the planner's scenario
    jobs = {
        (setup, s): learn_job("sac", antenna, scenario, s, budget, setup)
        for setup in SAC_SETUPS
        for s in seeds
    }
    todo = [j for j in jobs.values() if load_result(out, j) is None]
    if todo:
        print(
            f"SAC: {len(todo)} per-layout jobs to train ({len(jobs) - len(todo)} cached), {workers} workers"
        )
        t0 = time.perf_counter()
        for outcome in run_local(todo, out, workers):
            status = "done" if outcome["ok"] else f"FAILED: {outcome['error']}"
            print(f"  {outcome['key']} {status} ({time.perf_counter() - t0:.0f} s)", flush=True)
    rows = {}
    for setup in SAC_SETUPS:
        missions, full, walls, label = [], [], [], None
        for s in seeds:
            job = jobs[(setup, s)]
            result = load_result(out, job)
            if result is None:
                raise SystemExit(f"SAC job {job.label()} has no result: see {out}/jobs/{job.key()}/error.txt")
            best = result["evaluations"][best_evaluation(result["evaluations"])]
            missions.append(best["mission_time_s"])
            full.append(best["all_read"])
            walls.append(result["job_wall_s"])
            label = job.method.label
        seeds_text = f"{budget.seeds} seeds, best seed" if budget.seeds > 1 else "1 seed"
        name = f"{label}, trained per layout, {budget.steps['sac'] // 1000}k steps x {seeds_text}"
        rows[name] = {"missions": missions, "all_read": full, "time_per_mission_s": float(np.mean(walls))}
    return rows


def report_row(
    cell: str,
    antenna: str,
    name: str,
    missions: list[float],
    all_read: list[bool],
    planner: np.ndarray,
    seconds: float,
    whole_job: bool = False,
) -> dict:
    """Print one row of the table (a mission time over the planner's on the same layouts) and return its JSON
    entry. ``seconds``: per mission, or a whole training job's (``whole_job``)."""
    m = np.asarray(missions)
    ratio, worst, full = m.mean() / planner.mean(), np.max(m / planner), np.mean(all_read)
    # a mission that left BDs unread ended early: its time is no plan's, so no ratio
    means = f"{ratio:.3f} ({m.mean():.2f} s) | {worst:.3f}" if full == 1 else "- | -"
    shown = f"{seconds:.0f} s" if whole_job else f"{1e3 * seconds:.1f} ms"
    print(f"| {cell} | {antenna} | {name} | {means} | {full:.0%} | {shown} |", flush=True)
    return {"mean_s": m.mean(), "ratio": ratio, "worst_ratio": worst, "all_read": full,
            "time_per_mission_s": seconds, "missions": m.tolist()}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=100, help="layouts per cell (default 100)")
    parser.add_argument(
        "--cells",
        type=parse_cells,
        default=DEFAULT_CELLS,
        help="'default', 'main' (K=20, L=200) or 'K,L;K,L;...'",
    )
    parser.add_argument("--antennas", default="ma,fpa")
    parser.add_argument("--samples", type=int, default=16, help="best of 8 x SAMPLES")
    parser.add_argument(
        "--weights-dir",
        type=Path,
        default=None,
        help="a folder with the shipped files' names (generalist-<antenna>*.msgpack; default: the package's)",
    )
    parser.add_argument(
        "--networks",
        type=int,
        default=None,
        help="use the first N of an antenna's weights files (the MA ships 2; default: all)",
    )
    parser.add_argument("--out", type=Path, default=Path("runs/bench-generalist"))
    parser.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    parser.add_argument(
        "--refine-s",
        type=float,
        default=0.5,
        help="seconds of refinement per layout in the last row (0: no row)",
    )
    parser.add_argument(
        "--refine-passes",
        type=int,
        default=None,
        help="also end the refinement after this many passes (by work)",
    )
    parser.add_argument(
        "--starts",
        action="store_true",
        help="best of N also flies a greedy rollout from each BD first under each symmetry (POMO)",
    )
    parser.add_argument(
        "--nudge", action="store_true", help="a row with the nudge post-step after the placement"
    )
    parser.add_argument("--planner-only", action="store_true", help="fill the planner cache and stop")
    parser.add_argument("--layouts-for-large", type=int, default=None, help="layouts per cell for K >= 100")
    parser.add_argument(
        "--speed", action="store_true", help="only the wall time per mission (batches of 1,000 and 100)"
    )
    parser.add_argument(
        "--curves",
        type=Path,
        default=None,
        metavar="STEM",
        help="only draw the shipped weights' training curves as STEM.png and STEM.pdf",
    )
    parser.add_argument(
        "--sac-layouts",
        type=int,
        default=0,
        help="per-layout SAC (guided and paper) on the main cell's first N",
    )
    parser.add_argument(
        "--sac-budget",
        default="default",
        choices=("tiny", "quick", "default", "full"),
        help="the SAC jobs' budget, as mauav reproduce's (default: 100k steps x 3 seeds)",
    )
    parser.add_argument(
        "--select", type=Path, default=None, metavar="DIR", help="only compare the weights files in DIR"
    )
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    if args.curves:
        curves(args.curves)
        return
    antennas = args.antennas.split(",")
    if args.select:
        if len(antennas) != 1:
            parser.error(
                "--select compares the weights files of one antenna: add --antennas ma or --antennas fpa"
            )
        import mauav.env

        for antenna in antennas:
            select(antenna, args.select, args.samples)
        return
    if args.speed:
        import mauav.env

        speed(antennas, args.samples, args.weights_dir, args.networks)
        return
    cells = args.cells

    from mauav.generalist.seeds import layout_seeds

    def seeds_of(k):
        n = args.layouts_for_large if (args.layouts_for_large and k >= 100) else args.layouts
        return layout_seeds("benchmark", n)

    tasks = [(a, k, side, s) for a in antennas for k, side in cells for s in seeds_of(k)]
    cache = plan_missing(tasks, args.out / "planner.csv", args.workers)
    if args.planner_only:
        return
    import mauav.env  # noqa: F401  (synchronous CPU dispatch before JAX starts)

    report = []
    print("| cell | antenna | row | mean / planner | worst layout / planner | all read | time per mission |")
    print("|---|---|---|---|---|---|---|")
    for antenna in antennas:
        for k, side in cells:
            seeds = seeds_of(k)
            planner = [cache[(antenna, k, side, s)] for s in seeds]
            p_missions = np.array([r["mission_time_s"] for r in planner])
            weights = weights_of(antenna, args.weights_dir, args.networks)
            rows = policy_cell(
                antenna,
                k,
                side,
                seeds,
                args.samples,
                weights,
                args.refine_s,
                args.refine_passes,
                args.starts,
                args.nudge,
            )
            cell = f"K={k}, L={side:g}, {len(seeds)} layouts"
            p_full = np.mean([r["all_read"] for r in planner])
            p_time = np.median([r["planning_time_s"] for r in planner])  # the first of a worker compiles
            print(
                f"| {cell} | {antenna} | planner | 1 ({p_missions.mean():.2f} s) | 1 | {p_full:.0%} | {p_time:.2f} s |"
            )
            entry = {"antenna": antenna, "k": k, "side_m": side, "layouts": len(seeds), "seeds": seeds,
                     "planner": {"mean_s": p_missions.mean(), "all_read": p_full, "time_per_mission_s": p_time,
                                 "missions": p_missions.tolist()}}  # fmt: skip
            for name, r in rows.items():
                entry[name] = report_row(
                    cell, antenna, name, r["missions"], r["all_read"], p_missions, r["time_per_mission_s"]
                )
            if args.sac_layouts and (k, side) == (20, 200.0):
                n = min(args.sac_layouts, len(seeds))
                subset = p_missions[:n]
                sub = f"K={k}, L={side:g}, first {n} layouts"
                print(f"| {sub} | {antenna} | planner | 1 ({subset.mean():.2f} s) | 1 | | |")
                learned = sac_rows(antenna, seeds[:n], args.sac_budget, args.out / "sac", args.workers)
                for name, r in {**rows, **learned}.items():
                    entry[f"first {n}: {name}"] = report_row(
                        sub, antenna, name, r["missions"][:n], r["all_read"][:n], subset,
                        r["time_per_mission_s"], whole_job=name in learned,
                    )  # fmt: skip
            report.append(entry)
    if args.json:  # per cell and row: means, ratios and each layout's mission (in the order of "seeds")
        from mauav.fileio import write_text_atomic

        write_text_atomic(args.json, json.dumps(report, indent=1, default=float))


if __name__ == "__main__":
    sys.exit(main())
