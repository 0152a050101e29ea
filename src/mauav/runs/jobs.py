"""Independent sweep jobs, keyed by their resolved configuration, and the engines that run them.

A :class:`Job` is plain data (JSON-able): train-and-evaluate a learner, or
plan with the classical planner, on one scenario and layout. Its key is a hash
of its resolved content, so a job shared by several experiments runs once,
and a finished job (``jobs/<key>/result.json`` exists) is skipped on rerun.
``run_job`` writes its result atomically; a failed job records its error in
``jobs/<key>/error.txt`` and does not stop the others.

Engines: ``local`` runs the jobs in a process pool, one process per core, each
pinned to its core and single-threaded (on CPU that measured faster than
vmapping seeds, see docs/agents.md); ``ray`` submits the same function as Ray
tasks to a cluster at an address or to a local Ray instance.
"""

import dataclasses
import hashlib
import json
import math
import os
import time
import traceback
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from mauav import __version__
from mauav.fileio import DirectoryLocked, directory_lock, write_json_atomic, write_text_atomic
from mauav.provenance import compute_environment

SINGLE_THREAD_XLA_FLAGS = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
"""XLA on one thread: each job of a pool owns one core."""

PLAN_JOB_OPTIONS = {"cetsp": {}, "nearest": {}, "cover": {}, "policy": {"place": True}}
"""Plan jobs' methods (registered in ``mauav.planning``) and the options they run with. The planners run
under their default work bound (``planners.base.default_rounds``), so a plan job's result is the same
under any load (on one CPU), and plan jobs run side by side, one per core; the policy uses the shipped
weights (the MA's two networks as one ensemble), best of N with the placement post-step (it never saw a
planner's mission)."""


BOUND_NODES = 4_000
"""A plan job's lower bound: its branch-and-bound's nodes (a bound by work, about 2 s at K = 20 on one core)."""


@dataclasses.dataclass(frozen=True)
class Method:
    """What produced a result: a learning algorithm or a planner, with an antenna (typed, never parsed)."""

    kind: str  # "learn" or "plan"
    antenna: str  # a registered antenna's name
    algo: str | None = None  # a registered algorithm's name, for learn
    planner: str | None = None  # a registered planning method (``mauav.planning``), for plan
    setup: str | None = None  # a learning setup shown in the label (None: not shown)
    teacher: bool = False  # the learner learns from the planner's mission (its label says so)

    @property
    def label(self) -> str:
        """``"SAC + MA (planner-guided)"``, ``"AC + MA (guided MDP, no teacher)"``, ``"planner + FPA"``."""
        from mauav.physics.antennas import get_antenna

        if self.kind == "learn":
            from mauav.runs.spec import learned_label

            return learned_label(self.algo, self.antenna, self.setup, self.teacher)
        from mauav.planning import get_method

        return f"{get_method(self.planner or 'cetsp').label_title} + {get_antenna(self.antenna).label}"


@dataclasses.dataclass(frozen=True)
class Job:
    """One unit of a sweep."""

    kind: str  # "learn" or "plan"
    antenna: str  # a registered antenna's name
    scenario: dict[str, Any]  # Config.to_dict()
    layout_seed: int
    algo: str | None = None  # a registered algorithm's name, for learn jobs
    agent: dict[str, Any] | None = None  # agent hyperparameters
    seeds: int = 1  # seeds trained together (vmapped) in one learn job
    log_interval_steps: int = 5_000
    planner: str | None = None  # for plan jobs: a key of PLAN_JOB_OPTIONS (None: the close-enough planner)
    setup: str | None = None  # learn jobs: a learning setup named in the label (None: not named)

    def __post_init__(self) -> None:
        if self.kind not in ("learn", "plan"):
            raise ValueError(f"job kind = {self.kind!r} is invalid: allowed is 'learn' or 'plan'")
        if self.planner is not None and self.planner not in PLAN_JOB_OPTIONS:
            raise ValueError(
                f"planner = {self.planner!r} is invalid: allowed is {', '.join(PLAN_JOB_OPTIONS)}"
            )

    def key(self) -> str:
        """Hash of the job's content (fields left at None do not count, so adding one keeps old keys)."""
        content = {k: v for k, v in dataclasses.asdict(self).items() if v is not None}
        text = json.dumps(content, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def method(self) -> Method:
        from mauav.runs.spec import uses_teacher

        return Method(
            self.kind,
            self.antenna,
            self.algo,
            self.planner if self.kind == "plan" else None,
            self.setup,
            uses_teacher(self.agent),
        )

    def label(self) -> str:
        sc = self.scenario["scenario"]
        return f"{self.method.label} K={sc['num_bds']} L={sc['side_m']:g} layout={self.layout_seed}"


def _read_result(path: Path) -> dict[str, Any] | None:
    """The result in ``path``, or None when it is missing or corrupt (a corrupt one is redone)."""
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, OSError):
        return None


def best_evaluation(evaluations: list[dict[str, Any]]) -> int:
    """Index of the best of a job's evaluations: the quickest that read every BD, else the quickest."""
    return min(
        range(len(evaluations)),
        key=lambda i: (not evaluations[i]["all_read"], evaluations[i]["mission_time_s"]),
    )


def job_dir(root: Path, job: Job) -> Path:
    return root / "jobs" / job.key()


def result_path(root: Path, job: Job) -> Path:
    return job_dir(root, job) / "result.json"


def run_job(job_dict: dict[str, Any], root: str, progress: bool = False) -> dict[str, Any]:
    """Run one job (in any process); returns ``{"key", "ok", "error"}``. Never raises (but on Ctrl-C)."""
    job = Job(**job_dict)
    out = job_dir(Path(root), job)
    try:
        with directory_lock(out, "job"):
            if _read_result(out / "result.json") is not None:
                return {"key": job.key(), "ok": True, "error": None, "skipped": True}
            write_json_atomic(out / "job.json", dataclasses.asdict(job))
            started = time.perf_counter()
            result = _learn(job, out, progress) if job.kind == "learn" else _plan(job)
            result |= {
                "job": dataclasses.asdict(job),
                "mauav_version": __version__,
                "environment": compute_environment(),  # the machine that ran it (a Ray cluster has several)
                "job_wall_s": time.perf_counter() - started,  # the whole job, as reports/timing.py sums it
            }
            write_json_atomic(out / "result.json", result)
            (out / "error.txt").unlink(missing_ok=True)
            return {"key": job.key(), "ok": True, "error": None, "skipped": False}
    except DirectoryLocked as err:  # another process runs this job now: not a failure of the job
        return {"key": job.key(), "ok": False, "error": str(err), "skipped": False, "busy": True}
    except Exception as err:  # a failed job is reported, never fatal to the sweep
        write_text_atomic(out / "error.txt", traceback.format_exc())
        return {"key": job.key(), "ok": False, "error": f"{type(err).__name__}: {err}", "skipped": False}


def _learn(job: Job, out: Path, progress: bool = False) -> dict[str, Any]:
    from mauav.runs.metrics import read_metrics
    from mauav.runs.prior_data import teacher_summary
    from mauav.runs.spec import RunSpec
    from mauav.runs.training import evaluate_run, train_or_resume

    spec = RunSpec(
        algo=job.algo,
        antenna=job.antenna,
        agent=job.agent,
        scenario=job.scenario,
        layout_seed=job.layout_seed,
        seeds=job.seeds,
        log_interval_steps=job.log_interval_steps,
        setup=job.setup,
    )
    run = out / "run"
    summary = train_or_resume(spec, run, progress=progress)
    evaluations = evaluate_run(run)
    teacher = teacher_summary(run)
    return {
        "metrics": read_metrics(run),
        "wall_s": summary["wall_s"],
        **({"teacher": teacher} if teacher is not None else {}),
        "evaluations": [s.to_dict() for _, s in evaluations],
        "trajectories": [t.to_dict() for t, _ in evaluations],
    }


def _plan(job: Job) -> dict[str, Any]:
    from mauav.config import Config
    from mauav.env.layout import layout_from_seed
    from mauav.planners import lower_bound
    from mauav.planning import get_method

    config = Config.from_dict(job.scenario)
    layout = layout_from_seed(job.layout_seed, config.scenario)
    name = job.planner or "cetsp"
    method = get_method(name)
    plan = method.planner.plan(config, layout, job.antenna, method.make_options(PLAN_JOB_OPTIONS[name]))
    summary = plan.summary
    bound = lower_bound(
        config, layout, job.antenna, math.inf, upper_m=summary.distance_m, max_nodes=BOUND_NODES
    )
    return {
        "evaluations": [summary.to_dict()],
        "trajectories": [plan.trajectory.to_dict()],
        "planning_time_s": plan.planning_time_s,
        "plan_label": plan.label,
        "lower_bound_s": bound.mission_time_s,
        "lower_bound_distance_m": bound.distance_m,
        "lower_bound": dataclasses.asdict(bound) | {"mission_time_s": bound.mission_time_s},
    }


# ---------------------------------------------------------------- engines
def _die_with_parent() -> None:
    """Linux: the kernel kills this worker when its parent dies (even by kill -9)."""
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the pool's own broken-pipe check remains
        pass
    if os.getppid() == 1:  # the parent died before prctl took effect
        os._exit(1)


def _pin_worker(counter: Any, cores: list[int]) -> None:
    _die_with_parent()
    with counter.get_lock():
        index = counter.value
        counter.value += 1
    if hasattr(os, "sched_setaffinity") and cores:
        os.sched_setaffinity(0, {cores[index % len(cores)]})


def _pool_worker_init(counter: Any, cores: list[int]) -> None:
    """A pool worker: dies with its parent, pinned to one core, and leaves Ctrl-C to the parent
    (which stops the whole pool at once: :func:`run_local`)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _pin_worker(counter, cores)


def _call(task: Callable[[dict[str, Any], str], dict], job_dict: dict[str, Any], root: str) -> dict:
    return task(job_dict, root)


def run_local(
    jobs: list[Job],
    root: Path,
    workers: int | None = None,
    on_done: Callable[[Job, dict], None] | None = None,
    task: Callable[[dict[str, Any], str], dict] = run_job,
) -> list[dict]:
    """Run ``jobs`` in a process pool, one single-threaded process per core.

    Ctrl-C terminates every worker at once (a running job keeps its last
    training checkpoint and resumes on rerun) and re-raises ``KeyboardInterrupt``.
    ``task(job_dict, root)`` is :func:`run_job` (another for tests).
    """
    import multiprocessing

    cores = (
        sorted(os.sched_getaffinity(0))
        if hasattr(os, "sched_getaffinity")
        else list(range(os.cpu_count() or 1))
    )
    workers = min(workers or len(cores), max(1, len(jobs)))
    # children read these when they start JAX: one thread each, no oversubscription
    os.environ.setdefault("XLA_FLAGS", SINGLE_THREAD_XLA_FLAGS)
    ctx = multiprocessing.get_context("spawn")
    counter = ctx.Value("i", 0)
    outcomes = []
    pool = ctx.Pool(workers, initializer=_pool_worker_init, initargs=(counter, cores))
    try:
        pending = {
            i: pool.apply_async(_call, (task, dataclasses.asdict(j), str(root))) for i, j in enumerate(jobs)
        }
        while pending:
            for i in [i for i, r in pending.items() if r.ready()]:
                outcome = pending.pop(i).get()
                outcomes.append(outcome)
                if on_done:
                    on_done(jobs[i], outcome)
            if pending:
                next(iter(pending.values())).wait(0.2)
        pool.close()
    except BaseException:
        pool.terminate()  # Ctrl-C or an error: stop every worker now, never wait for their jobs
        raise
    finally:
        pool.join()
    return outcomes


def run_with_progress(
    jobs: list[Job],
    root: Path,
    desc: str,
    progress: bool = True,
    engine: str = "local",
    address: str | None = None,
    on_failure: Callable[[Job, dict], None] | None = None,
) -> None:
    """Run ``jobs`` on the local or the Ray engine with a progress bar of finished jobs;
    ``on_failure(job, outcome)`` is called as each failed job reports (the others go on)."""
    if not jobs:
        return
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(jobs), unit="job", desc=desc)

    def done(job: Job, outcome: dict) -> None:
        if not outcome["ok"] and on_failure is not None:
            on_failure(job, outcome)
        if bar is not None:
            bar.update(1)

    try:
        if engine == "local":
            run_local(jobs, root, on_done=done)
        else:
            run_ray(jobs, root, address, on_done=done)
    finally:
        if bar is not None:
            bar.close()


def run_ray(
    jobs: list[Job],
    root: Path,
    address: str | None = None,
    on_done: Callable[[Job, dict], None] | None = None,
) -> list[dict]:
    """Run ``jobs`` as Ray tasks (a cluster at ``address``, or a local instance)."""
    try:
        import ray
    except ImportError:
        raise RuntimeError("the ray engine needs Ray: pip install 'mauav[ray]'") from None
    started = False
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            flags = {"XLA_FLAGS": SINGLE_THREAD_XLA_FLAGS}
            ray.init(
                num_cpus=os.cpu_count(),
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": flags},
            )
        started = True
    try:
        task = ray.remote(num_cpus=1)(run_job)
        refs = {task.remote(dataclasses.asdict(j), str(root.resolve())): j for j in jobs}
        outcomes = []
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            outcome = ray.get(done[0])
            outcomes.append(outcome)
            if on_done:
                on_done(refs[done[0]], outcome)
        return outcomes
    finally:
        if started:
            ray.shutdown()


def pending_jobs(jobs: Iterable[Job], root: Path) -> list[Job]:
    """Unique jobs whose result is not on disk yet."""
    seen, out = set(), []
    for job in jobs:
        key = job.key()
        if key not in seen and _read_result(result_path(root, job)) is None:
            seen.add(key)
            out.append(job)
    return out


def missing_jobs(manifest: dict[str, Any], root: Path) -> list[str]:
    """Labels of the jobs a sweep's manifest lists (``experiments -> point -> [job]``) that have no
    result in ``root`` (not run yet, interrupted, or failed), each once, in order."""
    seen, out = set(), []
    for points in manifest.get("experiments", {}).values():
        for jobs in points.values():
            for job_dict in jobs:
                job = Job(**job_dict)
                if job.key() not in seen and load_result(root, job) is None:
                    out.append(job.label())
                seen.add(job.key())
    return out


def partial_note(missing: list[str], total: int | None = None) -> str | None:
    """One line saying a sweep is partial and which jobs it lacks (None when nothing is missing)."""
    if not missing:
        return None
    shown = "; ".join(missing[:6]) + (f"; and {len(missing) - 6} more" if len(missing) > 6 else "")
    of = f" of {total}" if total else ""
    return f"partial results: {len(missing)}{of} job(s) have no result yet ({shown}); rerun mauav reproduce to finish"


def load_result(root: Path, job: Job) -> dict[str, Any] | None:
    """The job's result, or None when it has none yet (or a corrupt one, to be redone)."""
    return _read_result(result_path(root, job))
