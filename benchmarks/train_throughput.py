"""Training throughput, memory and time to quality of our agents, with Stable-Baselines3 beside them.

Usage: python benchmarks/train_throughput.py [--steps 4000] [--skip-sb3] [--skip-default-run]
       python benchmarks/train_throughput.py --time-to-quality [--budget-s 600] [--setup paper]

1. our SAC, one environment, one gradient update per env step: env steps/s per
   seed for 64-64 and 256-256 networks (timed after the warm-up);
2. aggregate env steps/s at 64-64: 4 seeds vmapped in one process against one
   process per core (each pinned with taskset, one seed each);
3. Stable-Baselines3 SAC on our Gymnasium id with the same hyperparameters
   (needs ``pip install torch==2.13.0 stable-baselines3``), and the ratio;
4. the default ``mauav train`` run (SAC + MA, K = 20, L = 200, fixed layout):
   peak memory, wall time, and the wall-clock at which its mission time first
   came within 5% of its final value;
5. ``--time-to-quality`` (only that): the wall time until the deterministic
   policy reads every BD with a mission at most 1.5x, 1.3x, 1.2x and 1.1x the
   planner's (SAC + MA, paper layout, layout seed 0), like for like: ours in a
   setup without a teacher (``--setup``, default ``paper``, the best such in
   the ablation of docs/agents.md) against
   Stable-Baselines3 SAC with its default settings on ``mauav/MAUAV-MA-v0``,
   one run each, side by side, each with ``--budget-s`` of training; then our
   planner-guided SAC as its own row, labelled as learning from the planner
   (its planning time included). Evaluations are not counted; a level one
   learner never reached gives a lower bound on the ratio.
"""

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.agents.sac import SACConfig
from mauav.agents.train import make_train
from mauav.config import preset
from mauav.env import make_env
from mauav.runs.jobs import SINGLE_THREAD_XLA_FLAGS

WARMUP = 1000


def our_sac_steps_per_s(hidden: tuple[int, ...], steps: int, seeds: int = 1) -> float:
    """Env steps/s per process: compile, run the warm-up, then time ``steps`` updating steps."""
    env, env_params = make_env(preset("paper"), "ma")
    config = SACConfig(
        total_steps=WARMUP + steps,
        num_envs=1,
        updates_per_step=1.0,
        learning_starts=WARMUP,
        hidden=hidden,
        batch_size=256,
    )
    trainer = make_train(config, env, env_params, log_interval_steps=WARMUP)
    run = jax.jit(jax.vmap(trainer.run_windows, in_axes=(0, None, None)), static_argnums=1)
    keys = jnp.stack([jax.random.PRNGKey(i) for i in range(seeds)])
    state = jax.jit(jax.vmap(trainer.init))(keys)
    state, _ = run(state, 1, 0)  # warm-up window (random actions) and compilation
    jax.block_until_ready(state)
    windows = steps // WARMUP
    run(state, windows, 1)  # compile the timed length
    t0 = time.perf_counter()
    out, _ = run(state, windows, 1)
    jax.block_until_ready(out)
    return seeds * windows * WARMUP / (time.perf_counter() - t0)


def pinned_processes_steps_per_s(steps: int) -> float:
    """Aggregate env steps/s of one single-seed process per core (64-64), run at the same time."""
    cores = os.cpu_count() or 1
    code = (
        "import sys; sys.path.insert(0, 'benchmarks'); import train_throughput as t; "
        f"print(t.our_sac_steps_per_s((64, 64), {steps}))"
    )
    env = dict(os.environ, XLA_FLAGS=SINGLE_THREAD_XLA_FLAGS)
    procs = [
        subprocess.Popen(
            ["taskset", "-c", str(c), sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env
        )
        for c in range(cores)
    ]
    return sum(float(p.communicate()[0].strip().splitlines()[-1]) for p in procs)


def sb3_steps_per_s(hidden: tuple[int, ...], steps: int) -> float | None:
    try:
        import gymnasium
        from stable_baselines3 import SAC
    except ImportError:
        return None
    env = gymnasium.make("mauav/MAUAV-MA-v0")
    model = SAC(
        "MlpPolicy",
        env,
        learning_starts=WARMUP,
        batch_size=256,
        train_freq=1,
        gradient_steps=1,
        gamma=0.99,
        tau=0.005,
        learning_rate=3e-4,
        buffer_size=100_000,
        policy_kwargs={"net_arch": list(hidden)},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=WARMUP + 200)  # warm-up and the first updates
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t0)


def default_run() -> dict:
    out = Path(tempfile.mkdtemp(prefix="mauav-bench-"))
    try:
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "mauav.cli.main", "train", "--out", str(out / "run"), "--quiet"],
            check=True,
        )
        wall = time.perf_counter() - t0
        peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        rows = [json.loads(line) for line in (out / "run" / "metrics.jsonl").read_text().splitlines()]
        final = rows[-1]["mean_mission_time_s"]
        reached = next(
            r
            for r in rows
            if r["mean_mission_time_s"] is not None and r["mean_mission_time_s"] <= 1.05 * final
        )
        return {
            "wall_s": wall,
            "peak_mib": peak_mib,
            "final_mission_time_s": final,
            "steps_to_quality": reached["env_steps"],
            "wall_to_quality_s": reached["wall_s"],
            "total_steps": rows[-1]["env_steps"],
        }
    finally:
        shutil.rmtree(out, ignore_errors=True)


QUALITY = 1.10


def planner_mission_s(layout_seed: int = 0) -> float:
    from mauav.env.layout import layout_from_seed
    from mauav.env.rollout import rollout_actions
    from mauav.planners import plan_actions, plan_mission

    config = preset("paper")
    layout = layout_from_seed(layout_seed, config.scenario)
    plan = plan_mission(config, layout, "ma")
    env, params = make_env(config, "ma", layout)
    return rollout_actions(env, params, plan_actions(config, layout, "ma", plan))[1].mission_time_s


LEVELS = (float("inf"), 2.0, 1.5, 1.3, 1.2, QUALITY)
"""Qualities timed: an all-read deterministic mission at most this many times the planner's (inf: any)."""


def _evaluated(curve: list[dict], wall_s: float, steps: int, all_read: bool, mission_s: float) -> None:
    curve.append(
        {"wall_s": wall_s, "steps": steps, "all_read": bool(all_read), "mission_s": float(mission_s)}
    )


def ours_curve(setup: str, goal_s: float, budget_s: float, window: int = 5_000) -> list[dict]:
    """Our SAC + MA in the learning ``setup``, one seed, its setup's own number of steps (at most
    ``budget_s`` of training): evaluated deterministically after each ``window`` steps, stopping at
    ``goal_s``. Planning the prior data (a teacher-guided setup) and compiling count as training time."""
    from mauav.policy import LearnedPolicy
    from mauav.runs.setups import SETUPS, apply_setup
    from mauav.runs.spec import RunSpec
    from mauav.runs.training import build

    config, agents = apply_setup(SETUPS[setup], preset("paper"), ("sac",))
    spec = RunSpec("sac", "ma", agents["sac"], config.to_dict(), log_interval_steps=window, setup=setup)
    t0 = time.perf_counter()
    env, params, trainer = build(spec)
    state = jax.jit(trainer.init)(jax.random.PRNGKey(0))
    step = jax.jit(trainer.run_windows, static_argnums=1)
    trained_s, curve = time.perf_counter() - t0, []
    for w in range(trainer.full_windows):
        t1 = time.perf_counter()
        state, _ = step(state, 1, w)
        jax.block_until_ready(state)
        trained_s += time.perf_counter() - t1
        policy = LearnedPolicy("ours", trainer.act, trainer.actor_params(state))
        summary = policy.rollout(env, params, jax.random.PRNGKey(0))[1]
        _evaluated(curve, trained_s, trainer.window_end_steps(w), summary.all_read, summary.mission_time_s)
        if (summary.all_read and summary.mission_time_s <= goal_s) or trained_s >= budget_s:
            break
    return curve


def sb3_curve(goal_s: float, budget_s: float, every: int = 5_000) -> list[dict] | None:
    """SB3 SAC with its defaults on mauav/MAUAV-MA-v0 (the paper's MDP, no teacher): learn ``every``
    steps, evaluate deterministically, until ``goal_s`` or ``budget_s`` of training. None: not installed."""
    try:
        import gymnasium
        from stable_baselines3 import SAC
    except ImportError:
        return None
    env, probe = gymnasium.make("mauav/MAUAV-MA-v0"), gymnasium.make("mauav/MAUAV-MA-v0")
    model = SAC("MlpPolicy", env, seed=0, device="cpu")
    trained_s, steps, curve = 0.0, 0, []
    while trained_s < budget_s:
        t0 = time.perf_counter()
        model.learn(total_timesteps=every, reset_num_timesteps=False)
        trained_s += time.perf_counter() - t0
        steps += every
        obs, _ = probe.reset(seed=0)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = probe.step(action)
            done = terminated or truncated
        mission = float(info["episode_mission_time_s"])
        _evaluated(curve, trained_s, steps, terminated, mission)
        if terminated and mission <= goal_s:
            break
    return curve


def _level(level: float) -> str:
    return "all read" if level == float("inf") else f"<= {level}x"


def first_reached(curve: list[dict], goal_s: float) -> dict | None:
    """The first evaluation of ``curve`` that read every BD within ``goal_s``, or None."""
    return next((c for c in curve if c["all_read"] and c["mission_s"] <= goal_s), None)


def _describe(curve: list[dict], planner_s: float) -> str:
    cells = []
    for level in LEVELS:
        hit = first_reached(curve, level * planner_s)
        cells.append(f"{hit['wall_s']:.1f} s ({hit['steps']:,} steps)" if hit else "not reached")
    finished = [c["mission_s"] for c in curve if c["all_read"]]
    best = f"{min(finished) / planner_s:.3f}x" if finished else "never read every BD"
    last = curve[-1]
    return " | ".join(cells) + f" | {best} | {last['steps']:,} steps, {last['wall_s']:.0f} s |"


def time_to_quality(budget_s: float, setup: str = "paper", json_out: str | None = None) -> None:
    """Side by side, one seed each: our SAC in ``setup`` (no teacher: like for like) and SB3 SAC with its
    defaults, each with ``budget_s`` of training; then our planner-guided SAC, labelled as using the planner."""
    from mauav.runs.setups import SETUPS, apply_setup
    from mauav.runs.spec import uses_teacher

    planner = planner_mission_s()
    goal = QUALITY * planner
    print(
        f"planner + MA on layout seed 0: {planner:.2f} s; time until the deterministic policy reads every BD"
    )
    print(
        f"at all, then within 2x, 1.5x, 1.3x, 1.2x, 1.1x of it (evaluations not counted; training budget {budget_s:.0f} s each)"
    )
    print()
    print("| learner | teacher | " + " | ".join(_level(lv) for lv in LEVELS) + " | best all-read | ran |")
    print("|---|---|" + "---|" * (len(LEVELS) + 2))
    _, agents = apply_setup(SETUPS[setup], preset("paper"), ("sac",))
    if uses_teacher(agents["sac"]):
        raise SystemExit(
            f"--setup {setup} learns from the planner: the like-for-like row needs a setup without"
        )
    ours = ours_curve(setup, goal, budget_s)
    print(f"| mauav SAC + MA ({SETUPS[setup].label_for(False)}) | none | {_describe(ours, planner)}")
    sb3 = sb3_curve(goal, budget_s)
    if sb3 is None:
        print("| Stable-Baselines3 SAC | not installed (pip install torch==2.13.0 stable-baselines3) |")
    else:
        print(f"| Stable-Baselines3 SAC, defaults, paper MDP | none | {_describe(sb3, planner)}")
    guided = ours_curve("guided", goal, budget_s)
    print(f"| mauav SAC + MA (planner-guided) | the planner's mission | {_describe(guided, planner)}")
    print()
    if json_out is not None:  # every evaluation, to recompute any level
        curves = {"planner_s": planner, "setup": setup, "ours": ours, "sb3": sb3, "guided": guided}
        Path(json_out).write_text(json.dumps(curves, indent=1))
    if sb3 is None:
        return
    for level in LEVELS:
        a, b = first_reached(ours, level * planner), first_reached(sb3, level * planner)
        name = _level(level)
        if a and b:
            print(f"{name}, like for like: mauav {a['wall_s']:.1f} s, SB3 {b['wall_s']:.1f} s: "
                  f"{b['wall_s'] / a['wall_s']:.1f}x sooner")  # fmt: skip
        elif a:
            last = sb3[-1]["wall_s"]
            print(f"{name}, like for like: mauav is more than {last / a['wall_s']:.1f}x sooner (SB3 never)")
        elif b:
            print(f"{name}, like for like: SB3 reached it in {b['wall_s']:.1f} s, mauav did not")
        else:
            print(f"{name}: neither reached it without a teacher")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--skip-sb3", action="store_true")
    parser.add_argument("--skip-default-run", action="store_true")
    parser.add_argument("--skip-pinned", action="store_true")
    parser.add_argument("--sb3-repeats", type=int, default=2, help="SB3 is timed this many times; best kept.")
    parser.add_argument("--time-to-quality", action="store_true", help="Only the time-to-quality comparison.")
    parser.add_argument("--json", default=None, help="--time-to-quality: also write every evaluation here.")
    parser.add_argument(
        "--budget-s", type=float, default=600.0, help="Each learner's training time limit there."
    )
    parser.add_argument(
        "--setup",
        default="paper",
        help="Our like-for-like learner's setup, one without a teacher (paper: the best such in the ablation).",
    )
    parser.add_argument(
        "--results",
        default=None,
        help="also write the figures, the command and the machine to this JSON file",
    )
    args = parser.parse_args()
    if args.time_to_quality:
        time_to_quality(args.budget_s, args.setup, args.json)
        return
    print(
        f"jax {jax.__version__} on {jax.devices()[0].platform}, {os.cpu_count()} cores; "
        f"SAC, 1 env, 1 update per env step, batch 256, K = 20"
    )
    ours = {}
    record: dict = {"steps": args.steps}
    for hidden in ((64, 64), (256, 256)):
        ours[hidden] = our_sac_steps_per_s(hidden, args.steps)
        record[f"mauav_sac_{hidden[0]}_steps_per_s"] = ours[hidden]
        print(f"mauav SAC {hidden[0]}-{hidden[1]}: {ours[hidden]:8.0f} env steps/s per seed")
    vmapped = our_sac_steps_per_s((64, 64), args.steps, seeds=4)
    record["mauav_sac_64_4_seeds_vmapped_steps_per_s"] = vmapped
    print(f"mauav SAC 64-64, 4 seeds vmapped in one process: {vmapped:8.0f} env steps/s in total")
    if shutil.which("taskset") and not args.skip_pinned:
        pinned = pinned_processes_steps_per_s(args.steps)
        record["mauav_sac_64_pinned_processes_steps_per_s"] = pinned
        print(f"mauav SAC 64-64, one pinned process per core:   {pinned:8.0f} env steps/s in total")
    if not args.skip_sb3:
        for hidden in ((64, 64), (256, 256)):
            runs = [sb3_steps_per_s(hidden, max(args.steps // 2, 1000)) for _ in range(args.sb3_repeats)]
            sb3 = None if runs[0] is None else max(runs)
            if sb3 is None:
                print(
                    "Stable-Baselines3 not installed (pip install torch==2.13.0 stable-baselines3): skipped"
                )
                break
            record[f"sb3_sac_{hidden[0]}_steps_per_s"] = sb3
            record[f"ratio_{hidden[0]}"] = ours[hidden] / sb3
            print(
                f"SB3 SAC {hidden[0]}-{hidden[1]}: {sb3:8.0f} env steps/s  -> mauav is {ours[hidden] / sb3:.1f}x"
            )
    if not args.skip_default_run:
        r = default_run()
        record["default_run"] = r
        print(
            f"default `mauav train` (SAC + MA, {r['total_steps']} steps): {r['wall_s']:.0f} s wall, "
            f"peak memory {r['peak_mib']:.0f} MiB, final mission time {r['final_mission_time_s']:.1f} s "
            f"(stochastic policy), within 5% of it after {r['steps_to_quality']} steps / {r['wall_to_quality_s']:.0f} s"
        )
    if args.results:
        from mauav.provenance import write_results_file

        write_results_file(
            args.results, "python benchmarks/train_throughput.py " + " ".join(sys.argv[1:]), **record
        )
        print(f"-> {args.results}")


if __name__ == "__main__":
    main()
