"""Training runs on disk: seeds vmapped in one process, chunked, checkpointed, resumable.

A run directory holds:

- ``run.json``: what was asked (algorithm, antenna, agent and scenario
  configuration, layout, seeds, package version): :mod:`mauav.runs.spec`;
- ``config.toml``: the resolved scenario; ``layout.json``: the fixed layout;
- ``metrics.jsonl`` and ``metrics.csv``: one row per seed and log window
  (:mod:`mauav.runs.metrics`);
- ``checkpoint.msgpack``: the whole train state of every seed (written
  atomically after each chunk; :mod:`mauav.runs.state`); ``--resume``
  continues from it.

This module builds a run and runs its training loop, and evaluates a run.
"""

import dataclasses
import time
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav import __version__
from mauav.agents.train import Trainer, make_train, window_plan
from mauav.checkpoint import CheckpointError, save_checkpoint
from mauav.config import ConfigError
from mauav.env import DataCollectionEnv, EnvParams, Layout, layout_from_seed, make_env, save_layout
from mauav.fileio import directory_lock, write_json_atomic, write_text_atomic
from mauav.interrupts import WorkAbandoned, run_interruptibly, stop_requested
from mauav.runs.metrics import check_finite, metrics_rows, read_metrics, write_metrics
from mauav.runs.prior_data import PRIOR_FILE, load_or_make_prior, uses_prior
from mauav.runs.progress import Progress
from mauav.runs.spec import RunSpec, check_spec, load_spec, spec_differences
from mauav.runs.state import (
    CHECKPOINT,
    checked_meta,
    load_actor_params,
    load_run_state,
    run_layout,
    seed_keys,
)
from mauav.scenario_file import dumps_toml


def build(
    spec: RunSpec, layout: Layout | None = None, out: Path | None = None, teacher: bool = True
) -> tuple[DataCollectionEnv, EnvParams, Trainer]:
    """Environment, its params and the trainer of ``spec``.

    An agent with prior data gets the run's ``prior.json`` in ``out`` (planned and
    written there first if it is missing; see ``prior_data.py``). With ``teacher``
    False the trainer is built without it (no planning, no prior.json read): its
    ``act`` and actor are the run's, which is all an evaluation needs.
    """
    config = spec.config()
    env, params = make_env(
        config, spec.antenna, layout, layout_seed=spec.layout_seed or 0, random_layouts=spec.random_layouts
    )
    agent = spec.agent_config()
    prior = None
    if uses_prior(agent) and not teacher:
        # an evaluation never updates: the teacher's terms go, and the RL loss is back (cloning alone needs them)
        rl = {"actor_rl_weight": 1.0} if hasattr(agent, "actor_rl_weight") else {}
        agent = dataclasses.replace(agent, prior_data="none", bc_weight=0.0, **rl)
    if uses_prior(agent):
        if spec.random_layouts:
            raise ConfigError(f"{spec.algo}.prior_data = {agent.prior_data!r} needs a fixed layout")
        prior = load_or_make_prior(out, env, params, agent.prior_margin_m, agent.prior_robust_m)
    trainer = make_train(agent, env, params, spec.log_interval_steps, prior=prior)
    return env, params, trainer


BYTES_PER_SEED_MARGIN = 3
"""Peak memory of training one seed, as a multiple of its train state (updates hold copies)."""


def check_memory(spec: RunSpec, trainer: Trainer) -> None:
    """Refuse ``spec.seeds`` whose train states would not fit in this machine's available memory."""
    shapes = jax.eval_shape(trainer.init, jax.random.PRNGKey(0))
    per_seed = sum(int(np.prod(s.shape)) * s.dtype.itemsize for s in jax.tree.leaves(shapes))
    need = per_seed * spec.seeds * BYTES_PER_SEED_MARGIN
    available = available_memory_bytes()
    if available is not None and need > 0.8 * available:
        fit = max(1, int(0.8 * available // (per_seed * BYTES_PER_SEED_MARGIN)))
        raise ConfigError(
            f"--seeds = {spec.seeds} needs about {need / 2**30:.1f} GiB ({per_seed / 2**20:.1f} MiB of train "
            f"state per seed), more than the {available / 2**30:.1f} GiB available: at most about {fit} seeds "
            "fit (a smaller buffer_size fits more)"
        )


def available_memory_bytes() -> int | None:
    """MemAvailable of /proc/meminfo [bytes] (None where it cannot be read)."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during training; ``message`` says truly what was saved."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def train_run(
    spec: RunSpec | None,
    out_dir: str | Path,
    resume: bool = False,
    progress: bool = True,
    layout: Layout | None = None,
    checkpoint_interval_s: float = 30.0,
    stop_after_windows: int | None = None,
) -> dict[str, Any]:
    """Train (or continue training) the run ``spec`` in ``out_dir``; returns a short summary.

    With ``resume``, ``spec`` (or None: the saved one) must match the saved
    run in every field but the agent's ``total_steps``; a larger
    ``total_steps`` extends the run from its checkpoint. The directory is
    locked for the call. Metrics are written after every log window, the
    checkpoint after the first window, then every ``checkpoint_interval_s``
    seconds, at the end and on Ctrl-C (:class:`Interrupted` says what was
    kept). Non-finite losses stop the run (:class:`TrainingDiverged`).
    ``stop_after_windows`` ends the call early, as an interruption would,
    after a checkpoint: for tests of ``resume``.
    """
    out = Path(out_dir)
    if spec is not None:
        check_spec(spec)  # before the lock creates ``out``: a refused spec leaves nothing behind
    with directory_lock(out, "training run"):
        return _train_locked(spec, out, resume, progress, layout, checkpoint_interval_s, stop_after_windows)


@dataclasses.dataclass(frozen=True)
class _Resumed:
    """What a resume starts from: the saved spec, its checkpoint's metadata and the run's layout."""

    saved: RunSpec
    meta: dict[str, Any]
    layout: Layout | None


def _open_resume(out: Path, spec: RunSpec) -> _Resumed:
    """Check that ``spec`` may continue the run in ``out`` (one line naming what differs, if not)."""
    if not (out / CHECKPOINT).is_file():
        raise CheckpointError(f"nothing to resume in {str(out)!r}: no {CHECKPOINT}")
    saved = load_spec(out)
    differences = spec_differences(saved, spec)
    if differences:
        raise ConfigError(
            f"--resume: the run in {str(out)!r} differs from what was asked ({'; '.join(differences)}); "
            "start a new run with another --out"
        )
    meta = checked_meta(out, saved)
    steps_done, asked = int(meta["env_steps"]), int(spec.agent["total_steps"])
    if asked < steps_done:
        raise ConfigError(
            f"--resume: the run in {str(out)!r} has already trained {steps_done} steps, more than the "
            f"{asked} asked"
        )
    if asked != int(saved.agent["total_steps"]):  # an extension: the saved windows must be whole
        windows = window_plan(
            int(saved.agent["total_steps"]),
            saved.agent_config().steps_per_iteration,
            saved.log_interval_steps,
        )
        if windows.tail_steps and int(meta["windows_done"]) >= windows.total_windows:
            raise ConfigError(
                f"--resume: the run in {str(out)!r} ended with a short last log window "
                f"({windows.tail_steps} steps), so it cannot be extended window by window; "
                "start a new run with another --out"
            )
    return _Resumed(saved, meta, run_layout(out, saved))


def _start_fresh(out: Path, spec: RunSpec, params: EnvParams) -> None:
    """Write a new run's run.json, config.toml and layout.json."""
    write_json_atomic(out / "run.json", spec.to_json())
    write_text_atomic(out / "config.toml", dumps_toml(spec.config()))
    if not spec.random_layouts:
        save_layout(params.layout, out / "layout.json", float(spec.config().scenario.side_m))


def _summary(out: Path, env_steps: int, wall_s: float, rows: list[dict], last_window: int) -> dict[str, Any]:
    return {
        "out": str(out),
        "env_steps": env_steps,
        "wall_s": wall_s,
        "final": [r for r in rows if r["window"] == last_window],
    }


def _train_locked(
    spec: RunSpec | None,
    out: Path,
    resume: bool,
    progress: bool,
    layout: Layout | None,
    checkpoint_interval_s: float,
    stop_after_windows: int | None,
) -> dict[str, Any]:
    resumed = None
    if resume:
        if spec is None:
            spec = load_spec(out)
            check_spec(spec)
        resumed = _open_resume(out, spec)
        layout = resumed.layout
    elif (out / CHECKPOINT).is_file():
        raise ConfigError(f"{str(out)!r} already holds a run: pass --resume, or choose another --out")
    if spec is None:
        raise ConfigError("a new training run needs its spec")
    if resumed is None:
        # (a run.json without a checkpoint is a run interrupted before its first checkpoint: start over)
        out.mkdir(parents=True, exist_ok=True)
        (out / PRIOR_FILE).unlink(missing_ok=True)  # a fresh run plans its own prior data
    if uses_prior(spec.agent_config()):
        # a seed count beyond memory is refused before the teacher is planned (a planner run, prior.json):
        # the teacher's transitions are a few dozen, the replay buffers and networks are the train state
        check_memory(spec, build(spec, layout, out, teacher=False)[2])
    _env, params, trainer = build(spec, layout, out)
    check_memory(spec, trainer)
    if resumed is None:
        _start_fresh(out, spec, params)
    elif int(resumed.meta["windows_done"]) >= trainer.total_windows:
        # finished: report from the metadata without loading the (large) state
        done = trainer.total_windows
        rows = [r for r in read_metrics(out) if r["window"] < done]
        return _summary(
            out, trainer.window_end_steps(done - 1), float(resumed.meta.get("wall_s", 0.0)), rows, done - 1
        )
    return _train_windows(spec, out, trainer, resumed, progress, checkpoint_interval_s, stop_after_windows)


def _train_windows(
    spec: RunSpec,
    out: Path,
    trainer: Trainer,
    resumed: _Resumed | None,
    progress: bool,
    checkpoint_interval_s: float,
    stop_after_windows: int | None,
) -> dict[str, Any]:
    """The training loop: one log window per jitted call, metrics after each, checkpoints as documented
    in :func:`train_run`; run.json takes ``spec`` with each checkpoint (an extension's new length
    included), so the two always agree."""
    run_chunk = jax.jit(jax.vmap(trainer.run_windows, in_axes=(0, None, None)), static_argnums=1)
    run_last = jax.jit(jax.vmap(trainer.run_last, in_axes=(0, None)))
    if resumed is not None:
        # total_steps does not change the state's shape: the saved spec's template fits
        state, meta = load_run_state(out, resumed.saved, trainer)
        done_windows = int(meta["windows_done"])
        rows = [r for r in read_metrics(out) if r["window"] < done_windows]
        wall0 = float(meta.get("wall_s", 0.0))
    else:
        state = jax.jit(jax.vmap(trainer.init))(seed_keys(spec))
        done_windows, rows, wall0 = 0, [], 0.0

    total = trainer.total_windows

    def steps_at(windows: int) -> int:
        return trainer.window_end_steps(windows - 1) if windows else 0

    bar = Progress(trainer.total_steps, steps_at(done_windows), progress, f"{spec.label} x{spec.seeds}")
    t0 = time.perf_counter()
    last_checkpoint = t0
    stop_at = total if stop_after_windows is None else min(total, done_windows + stop_after_windows)
    saved_windows = done_windows

    def checkpoint(windows: int) -> None:
        meta = {
            "mauav_version": __version__,
            "windows_done": windows,
            "env_steps": steps_at(windows),
            "wall_s": wall0 + time.perf_counter() - t0,
            "spec": spec.to_json(),
        }
        save_checkpoint(out / CHECKPOINT, state, meta)
        write_json_atomic(out / "run.json", spec.to_json())  # the same spec as the checkpoint's

    try:
        if stop_requested():  # Ctrl-C while the run was being built
            raise KeyboardInterrupt
        while done_windows < stop_at:
            # in a worker thread, so that Ctrl-C is heard during a long window (mauav.interrupts)
            if done_windows < trainer.full_windows:
                call = lambda s, w: jax.block_until_ready(run_chunk(s, 1, w))  # noqa: E731
            else:
                call = lambda s, w: jax.block_until_ready(run_last(s, w))  # noqa: E731
            new_state, metrics = run_interruptibly(call, state, done_windows)
            wall = wall0 + time.perf_counter() - t0
            new_rows = metrics_rows(metrics, done_windows, trainer, spec, wall)
            check_finite(metrics, done_windows, trainer, spec)
            state, rows = new_state, rows + new_rows
            done_windows += 1
            write_metrics(out, rows)
            now = time.perf_counter()
            if done_windows == 1 or now - last_checkpoint >= checkpoint_interval_s or done_windows == stop_at:
                checkpoint(done_windows)
                saved_windows, last_checkpoint = done_windows, now
            bar.update(steps_at(done_windows) - steps_at(done_windows - 1), rows[-spec.seeds :])
            if stop_requested():  # Ctrl-C during the window (deferred_interrupts): stop here, cleanly
                raise KeyboardInterrupt
    except KeyboardInterrupt as stop:
        if done_windows > saved_windows:
            checkpoint(done_windows)  # the state of the last finished window
            saved_windows = done_windows
        dropped = ""
        if isinstance(stop, WorkAbandoned):
            first, last = steps_at(done_windows), trainer.window_end_steps(done_windows)
            dropped = f"the log window under way (env steps {first} to {last}) was dropped; "
        if saved_windows:
            raise Interrupted(
                f"{dropped}checkpoint at {steps_at(saved_windows)} env steps saved in {str(out)!r}: "
                "rerun with --resume"
            ) from None
        raise Interrupted(f"{dropped}nothing was trained yet, so nothing was saved in {str(out)!r}") from None
    finally:
        bar.close()
    return _summary(out, steps_at(done_windows), wall0 + time.perf_counter() - t0, rows, done_windows - 1)


def train_or_resume(spec: RunSpec, out_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Train ``spec`` into ``out_dir``, or continue it from its checkpoint if there is one."""
    resume = (Path(out_dir) / CHECKPOINT).is_file()
    return train_run(spec, out_dir, resume=resume, progress=progress)


def evaluate_run(out_dir: str | Path, layout: Layout | None = None) -> list[tuple[Any, Any]]:
    """Deterministic evaluation of every seed of a run on ``layout`` (default: the run's own).

    Returns one (Trajectory, MissionSummary) per seed. Only the actor is read from the checkpoint
    and the run's teacher is never needed (a guided run evaluates without its prior.json).
    """
    from mauav.policy import LearnedPolicy

    out = Path(out_dir)
    spec = load_spec(out)
    if layout is None:
        layout = run_layout(out, spec)
        if layout is None:  # trained on random layouts: evaluate on the layout of seed 0
            layout = layout_from_seed(0, spec.config().scenario)
    env, params, trainer = build(spec, layout, out, teacher=False)
    actor = load_actor_params(out, spec, trainer)
    results = []
    for i in range(spec.seeds):
        seed_params = jax.tree.map(lambda x, i=i: jnp.asarray(x[i]), actor)
        policy = LearnedPolicy(f"{spec.label}, seed {spec.seed_base + i}", trainer.act, seed_params)
        results.append(policy.rollout(env, params, jax.random.PRNGKey(i)))
    return results
