"""Training runs on disk: seeds vmapped in one process, chunked, checkpointed, resumable.

A run directory holds:

- ``run.json``: what was asked (algorithm, antenna, agent and scenario
  configuration, layout, seeds, package version);
- ``config.toml``: the resolved scenario; ``layout.json``: the fixed layout;
- ``metrics.jsonl`` and ``metrics.csv``: one row per seed and log window;
- ``checkpoint.msgpack``: the whole train state of every seed (written
  atomically after each chunk); ``--resume`` continues from it.
"""

import csv
import dataclasses
import io
import json
import math
import time
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav import __version__
from mauav.agents.registry import Algorithm, get_algorithm
from mauav.agents.train import Trainer, make_train
from mauav.config import Config, ConfigError
from mauav.env import (
    DataCollectionEnv,
    EnvParams,
    Layout,
    layout_from_seed,
    load_layout,
    make_env,
    save_layout,
)
from mauav.experiments.checkpoint import CheckpointError, load_checkpoint, read_meta, save_checkpoint
from mauav.experiments.prior_data import PRIOR_FILE, load_or_make_prior, uses_prior
from mauav.fileio import directory_lock, write_json_atomic, write_text_atomic
from mauav.interrupts import stop_requested
from mauav.physics.antennas import AntennaModel, get_antenna
from mauav.scenario_file import dumps_toml

CHECKPOINT = "checkpoint.msgpack"


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """Everything that defines a training run."""

    algo: str  # a registered algorithm's name
    antenna: str  # a registered antenna's name
    agent: dict[str, Any]  # the algorithm's hyperparameters (fields of its config class)
    scenario: dict[str, Any]  # Config.to_dict()
    layout_seed: int | None = 0  # None with random_layouts
    random_layouts: bool = False
    seeds: int = 1
    seed_base: int = 0
    log_interval_steps: int = 5_000

    @property
    def algorithm(self) -> Algorithm:
        return get_algorithm(self.algo)

    @property
    def antenna_model(self) -> AntennaModel:
        return get_antenna(self.antenna)

    @property
    def label(self) -> str:
        """``"SAC + MA"``."""
        return f"{self.algorithm.label} + {self.antenna_model.label}"

    def agent_config(self) -> Any:
        return self.algorithm.make_config(self.agent)

    def config(self) -> Config:
        return Config.from_dict(self.scenario)

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def build(
    spec: RunSpec, layout: Layout | None = None, out: Path | None = None
) -> tuple[DataCollectionEnv, EnvParams, Trainer]:
    """Environment, its params and the trainer of ``spec``.

    An agent with prior data gets the run's ``prior.json`` in ``out`` (planned and
    written there first if it is missing; see ``prior_data.py``).
    """
    config = spec.config()
    env, params = make_env(
        config, spec.antenna, layout, layout_seed=spec.layout_seed or 0, random_layouts=spec.random_layouts
    )
    agent = spec.agent_config()
    prior = None
    if uses_prior(agent):
        if spec.random_layouts:
            raise ConfigError(f"{spec.algo}.prior_data = {agent.prior_data!r} needs a fixed layout")
        prior = load_or_make_prior(out, env, params, agent.prior_margin_m, agent.prior_robust_m)
    trainer = make_train(agent, env, params, spec.log_interval_steps, prior=prior)
    return env, params, trainer


def seed_keys(spec: RunSpec) -> jax.Array:
    return jnp.stack([jax.random.PRNGKey(spec.seed_base + i) for i in range(spec.seeds)])


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def metrics_rows(
    metrics: Any, first_window: int, trainer: Trainer, spec: RunSpec, wall_s: float
) -> list[dict]:
    """Rows (one per seed and window) from stacked metrics of shape [seeds, windows, ...].

    Non-finite values are written as null (JSON has no NaN).
    """
    m = jax.tree.map(np.asarray, metrics)
    rows = []
    names = spec.algorithm.metric_names
    for s in range(m.episodes.shape[0]):
        for w in range(m.episodes.shape[1]):
            n = float(m.episodes[s, w])
            full = float(m.all_read[s, w])
            row = {
                "seed": spec.seed_base + s,
                "window": first_window + w,
                "env_steps": trainer.window_end_steps(first_window + w),
                "episodes": int(n),
                "mean_return": float(m.return_sum[s, w]) / n if n else None,
                "mean_mission_time_s": float(m.mission_time_sum[s, w]) / n if n else None,
                "mean_distance_m": float(m.distance_sum[s, w]) / n if n else None,
                "all_read_fraction": full / n if n else None,
                "mean_mission_time_all_read_s": float(m.all_read_time_sum[s, w]) / full if full else None,
                **{name: float(m.learner[s, w, i]) for i, name in enumerate(names)},
                "wall_s": round(wall_s, 3),
            }
            rows.append({k: _finite_or_none(v) if isinstance(v, float) else v for k, v in row.items()})
    return rows


class TrainingDiverged(ConfigError):
    """The learner's losses turned non-finite or beyond :data:`LOSS_BOUND` (one line naming where)."""


LOSS_BOUND = 1e10
"""The largest magnitude a learner metric (loss, temperature) may reach before the run is stopped as
diverged. The env's returns are of order 10^2-10^4, so a critic's squared error beyond 10^10 is a
divergence, not learning; float32 overflows only at 3e38, long after the run stopped meaning anything."""


def check_finite(metrics: Any, first_window: int, trainer: Trainer, spec: RunSpec) -> None:
    """Raise :class:`TrainingDiverged` at the first window whose learner metrics are not finite or
    exceed :data:`LOSS_BOUND` in magnitude."""
    learner = np.asarray(metrics.learner, dtype=np.float64)  # [seeds, windows, n]
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(learner) | (np.abs(learner) > LOSS_BOUND)
    if not bad.any():
        return
    seed, window, metric = (int(v[0]) for v in np.nonzero(bad))
    w = first_window + window
    value = learner[seed, window, metric]
    what = "is not finite" if not np.isfinite(value) else f"reached {value:.3g}, beyond {LOSS_BOUND:g}"
    raise TrainingDiverged(
        f"training diverged: {spec.algorithm.metric_names[metric]} of seed {spec.seed_base + seed} {what} "
        f"in log window {w} (by {trainer.window_end_steps(w)} env steps); lower the learning "
        "rates or check the hyperparameters (the metrics up to there are kept)"
    )


def check_spec(spec: RunSpec) -> None:
    """Refuse a spec whose log interval is not a whole number of the algorithm's iterations, or whose
    seed count cannot fit in memory (one :class:`ConfigError` line each)."""
    if isinstance(spec.seeds, bool) or not isinstance(spec.seeds, int) or spec.seeds < 1:
        raise ConfigError(f"seeds = {spec.seeds!r} is invalid: allowed is an integer >= 1")
    interval = spec.log_interval_steps
    if isinstance(interval, bool) or not isinstance(interval, int) or interval < 1:
        raise ConfigError(f"log interval = {interval!r} is invalid: allowed is an integer >= 1")
    per_iter = spec.agent_config().steps_per_iteration
    if interval % per_iter:
        raise ConfigError(
            f"--log-interval = {interval} is invalid: it must be a multiple of {per_iter}, the env steps "
            f"of one {spec.algo} iteration (e.g. {max(per_iter, interval // per_iter * per_iter)})"
        )


def run_warnings(spec: RunSpec) -> list[str]:
    """One line for each thing about ``spec`` a user would not expect: a run that never updates."""
    agent = spec.agent_config()
    first = getattr(agent, "first_update_iteration", None)
    if first is not None and agent.total_steps // agent.steps_per_iteration <= first:
        return [
            f"this run never updates its networks: {spec.algo}.learning_starts = {agent.learning_starts} "
            f"(and batch_size = {agent.batch_size}) is not below its {agent.total_steps} steps, so its "
            "losses and alpha stay at their initial values; give more --steps or a smaller learning_starts"
        ]
    return []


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


def write_metrics(out: Path, rows: list[dict]) -> None:
    write_text_atomic(out / "metrics.jsonl", "".join(json.dumps(r, allow_nan=False) + "\n" for r in rows))
    if rows:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        write_text_atomic(out / "metrics.csv", buf.getvalue())


def read_metrics(out: Path) -> list[dict]:
    path = out / "metrics.jsonl"
    if not path.is_file():
        return []
    try:
        return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{str(path)!r} is corrupt: {err}") from None


def load_spec(out: Path) -> RunSpec:
    path = out / "run.json"
    if not path.is_file():
        raise ConfigError(f"{str(out)!r} is not a run directory (no run.json)")
    try:
        return RunSpec(**json.loads(path.read_text()))
    except (json.JSONDecodeError, TypeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{str(path)!r} is corrupt: {err}") from None


def _with_defaults(spec: RunSpec) -> dict[str, Any]:
    """``spec`` as JSON with every agent and scenario field a later version added at its default
    (so a run saved before a field existed still matches a request that leaves it at its default)."""
    data = spec.to_json()
    try:
        algorithm = get_algorithm(spec.algo)
        data["agent"] = {**algorithm.config_dict(algorithm.config_class()), **data["agent"]}
    except (ConfigError, TypeError):
        pass
    try:
        full = Config.from_dict(data["scenario"]).to_dict()
        data["scenario"] = {s: {**full.get(s, {}), **data["scenario"].get(s, {})} for s in full}
    except (ConfigError, TypeError, AttributeError):
        pass
    return data


def spec_differences(saved: RunSpec, requested: RunSpec, with_total_steps: bool = False) -> list[str]:
    """``"field: saved -> requested"`` for every field that differs (the agent's total_steps aside,
    unless ``with_total_steps``).

    A field missing from either (saved by an earlier version) counts as its default.
    """
    out = []
    a, b = _with_defaults(saved), _with_defaults(requested)
    skip = () if with_total_steps else ("total_steps",)
    for key in a:
        if key == "agent":
            agent_a = {k: v for k, v in a[key].items() if k not in skip}
            agent_b = {k: v for k, v in b[key].items() if k not in skip}
            for name in sorted(set(agent_a) | set(agent_b)):
                if agent_a.get(name) != agent_b.get(name):
                    out.append(f"{saved.algo}.{name}: {agent_a.get(name)!r} -> {agent_b.get(name)!r}")
        elif key == "scenario":
            for section in sorted(set(a[key]) | set(b[key])):
                sa, sb = a[key].get(section, {}), b[key].get(section, {})
                for name in sorted(set(sa) | set(sb)):
                    if sa.get(name) != sb.get(name):
                        out.append(f"{section}.{name}: {sa.get(name)!r} -> {sb.get(name)!r}")
        elif a[key] != b[key]:
            out.append(f"{key}: {a[key]!r} -> {b[key]!r}")
    return out


def run_layout(out: Path, spec: RunSpec) -> Layout | None:
    """The run's fixed layout, from its layout.json (None for random layouts); refuses when it is gone."""
    if spec.random_layouts:
        return None
    path = out / "layout.json"
    if not path.is_file():
        raise ConfigError(
            f"{str(out)!r} was trained on a fixed layout but its layout.json is missing: restore it "
            "(`mauav evaluate` can take --layout FILE or --layout-seed N instead)"
        )
    return load_layout(path, spec.config().scenario)


def checked_meta(out: Path, spec: RunSpec) -> dict[str, Any]:
    """The metadata of the checkpoint in ``out``, checked to belong to ``spec`` (the run's run.json) in
    every field, total_steps included: a checkpoint copied from another run, even one that differs only
    in its length, is one :class:`CheckpointError` line. (An extension writes run.json only after its
    first checkpoint, so the two always agree.)"""
    meta = read_meta(out / CHECKPOINT)
    saved = meta.get("spec")
    if not isinstance(saved, dict):
        raise CheckpointError(f"checkpoint in {str(out)!r} does not say which run it belongs to")
    try:
        differences = spec_differences(RunSpec(**saved), spec, with_total_steps=True)
    except TypeError:
        raise CheckpointError(f"checkpoint in {str(out)!r} has a corrupt run spec") from None
    if differences:
        raise CheckpointError(
            f"checkpoint in {str(out)!r} belongs to another run than its run.json ({'; '.join(differences)})"
        )
    if not isinstance(meta.get("windows_done"), int) or not isinstance(meta.get("env_steps"), int):
        raise CheckpointError(f"checkpoint in {str(out)!r} is corrupt: no progress recorded")
    return meta


def load_run_state(out: Path, spec: RunSpec, trainer: Trainer) -> tuple[Any, dict]:
    """The checkpointed, seed-batched train state of the run in ``out``, checked to belong to ``spec``."""
    checked_meta(out, spec)
    template = jax.eval_shape(jax.vmap(trainer.init), seed_keys(spec))
    template = jax.tree.map(lambda s: np.zeros(s.shape, s.dtype), template)
    return load_checkpoint(out / CHECKPOINT, template)


class Progress:
    """tqdm progress bar with steps/s, ETA, recent return and mission time (silent if disabled)."""

    def __init__(self, total: int, initial: int, enabled: bool, desc: str) -> None:
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm

            self.bar = tqdm(
                total=total, initial=initial, unit="step", unit_scale=True, desc=desc, dynamic_ncols=True
            )

    def update(self, steps: int, rows: list[dict]) -> None:
        if self.bar is None:
            return
        recent = [r for r in rows[-max(1, len(rows) // 4) :] if r["mean_return"] is not None]
        if recent:
            ret = np.mean([r["mean_return"] for r in recent])
            mt = np.mean([r["mean_mission_time_s"] for r in recent])
            full = np.mean([r["all_read_fraction"] for r in recent])
            self.bar.set_postfix_str(f"return {ret:.0f}, mission {mt:.1f} s, all read {full:.0%}")
        self.bar.update(steps)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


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
    with directory_lock(out, "training run"):
        return _train_locked(spec, out, resume, progress, layout, checkpoint_interval_s, stop_after_windows)


def _train_locked(spec, out, resume, progress, layout, checkpoint_interval_s, stop_after_windows):
    ckpt = out / CHECKPOINT
    if resume:
        if not ckpt.is_file():
            raise CheckpointError(f"nothing to resume in {str(out)!r}: no {CHECKPOINT}")
        saved = load_spec(out)
        spec = spec or saved
        differences = spec_differences(saved, spec)
        if differences:
            raise ConfigError(
                f"--resume: the run in {str(out)!r} differs from what was asked ({'; '.join(differences)}); "
                "start a new run with another --out"
            )
        meta = checked_meta(ckpt.parent, saved)
        layout = run_layout(out, saved)
        steps_done = int(meta.get("env_steps", 0))
        asked = int(spec.agent["total_steps"])
        if asked < steps_done:
            raise ConfigError(
                f"--resume: the run in {str(out)!r} has already trained {steps_done} steps, more than the "
                f"{asked} asked"
            )
    elif ckpt.is_file():
        raise ConfigError(f"{str(out)!r} already holds a run: pass --resume, or choose another --out")
    # (a run.json without a checkpoint is a run interrupted before its first checkpoint: start over)
    if not resume:
        out.mkdir(parents=True, exist_ok=True)
        (out / PRIOR_FILE).unlink(missing_ok=True)  # a fresh run plans its own prior data
    check_spec(spec)
    _env, params, trainer = build(spec, layout, out)
    check_memory(spec, trainer)
    if resume:
        if spec.agent["total_steps"] != saved.agent["total_steps"]:
            _, _, saved_trainer = build(saved, layout, out)  # its windows: can the run grow?
            done_w = int(meta["windows_done"])
            if saved_trainer.tail_steps and done_w >= saved_trainer.total_windows:
                raise ConfigError(
                    f"--resume: the run in {str(out)!r} ended with a short last log window "
                    f"({saved_trainer.tail_steps} steps), so it cannot be extended window by window; "
                    "start a new run with another --out"
                )
            # run.json takes the new length with the extension's first checkpoint (see checkpoint below)
    else:
        write_json_atomic(out / "run.json", spec.to_json())
        write_text_atomic(out / "config.toml", dumps_toml(spec.config()))
        if not spec.random_layouts:
            save_layout(params.layout, out / "layout.json", float(spec.config().scenario.side_m))

    if resume and int(meta["windows_done"]) >= trainer.total_windows:
        # finished: report from the metadata without loading the (large) state
        rows = [r for r in read_metrics(out) if r["window"] < trainer.total_windows]
        done = trainer.total_windows
        return {
            "out": str(out),
            "env_steps": trainer.window_end_steps(done - 1),
            "wall_s": float(meta.get("wall_s", 0.0)),
            "final": [r for r in rows if r["window"] == done - 1],
        }
    run_chunk = jax.jit(jax.vmap(trainer.run_windows, in_axes=(0, None, None)), static_argnums=1)
    run_last = jax.jit(jax.vmap(trainer.run_last, in_axes=(0, None)))
    if resume:
        state, meta = load_run_state(out, saved, trainer)  # total_steps does not change the state's shape
        done_windows = int(meta["windows_done"])
        rows = [r for r in read_metrics(out) if r["window"] < done_windows]
        wall0 = float(meta.get("wall_s", 0.0))
    else:
        state = jax.jit(jax.vmap(trainer.init))(seed_keys(spec))
        done_windows, rows, wall0 = 0, [], 0.0

    total = trainer.total_windows
    steps_at = lambda w: trainer.window_end_steps(w - 1) if w else 0  # noqa: E731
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
            if done_windows < trainer.full_windows:
                new_state, metrics = run_chunk(state, 1, done_windows)
            else:
                new_state, metrics = run_last(state, done_windows)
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
    except KeyboardInterrupt:
        if done_windows > saved_windows:
            checkpoint(done_windows)  # the state of the last finished window
            saved_windows = done_windows
        if saved_windows:
            raise Interrupted(
                f"checkpoint at {steps_at(saved_windows)} env steps saved in {str(out)!r}: rerun with --resume"
            ) from None
        raise Interrupted(f"nothing was trained yet, so nothing was saved in {str(out)!r}") from None
    finally:
        bar.close()
    return {
        "out": str(out),
        "env_steps": steps_at(done_windows),
        "wall_s": wall0 + time.perf_counter() - t0,
        "final": [r for r in rows if r["window"] == done_windows - 1],
    }


def train_or_resume(spec: RunSpec, out_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Train ``spec`` into ``out_dir``, or continue it from its checkpoint if there is one."""
    resume = (Path(out_dir) / CHECKPOINT).is_file()
    return train_run(spec, out_dir, resume=resume, progress=progress)


def checkpoint_progress(out_dir: str | Path) -> dict[str, Any]:
    """What the run's checkpoint holds: ``env_steps`` trained of ``total_steps``, whether the run is
    ``complete``, and whether a process is ``training`` it now (its directory is locked)."""
    from mauav.fileio import DirectoryLocked

    out = Path(out_dir)
    spec = load_spec(out)
    meta = checked_meta(out, spec)
    try:
        with directory_lock(out, "training run"):
            training = False
    except DirectoryLocked:
        training = True
    total = int(spec.agent["total_steps"])
    return {
        "env_steps": int(meta["env_steps"]),
        "total_steps": total,
        "complete": int(meta["env_steps"]) >= total,
        "training": training,
    }


def progress_note(progress: dict[str, Any]) -> str | None:
    """One line when an evaluation is of an unfinished run (None when the run is complete)."""
    if progress["complete"]:
        return None
    state = "is still training" if progress["training"] else "stopped early (continue it with --resume)"
    return (
        f"the run {state}: this evaluates its checkpoint at {progress['env_steps']} of "
        f"{progress['total_steps']} env steps"
    )


def evaluate_run(out_dir: str | Path, layout: Layout | None = None) -> list[tuple[Any, Any]]:
    """Deterministic evaluation of every seed of a run on ``layout`` (default: the run's own).

    Returns one (Trajectory, MissionSummary) per seed.
    """
    from mauav.policy import LearnedPolicy

    out = Path(out_dir)
    spec = load_spec(out)
    if layout is None:
        layout = run_layout(out, spec)
        if layout is None:  # trained on random layouts: evaluate on the layout of seed 0
            layout = layout_from_seed(0, spec.config().scenario)
    env, params, trainer = build(spec, layout, out)
    state, _ = load_run_state(out, spec, trainer)
    actor = trainer.actor_params(state)
    results = []
    for i in range(spec.seeds):
        seed_params = jax.tree.map(lambda x, i=i: jnp.asarray(x[i]), actor)
        policy = LearnedPolicy(f"{spec.label}, seed {spec.seed_base + i}", trainer.act, seed_params)
        results.append(policy.rollout(env, params, jax.random.PRNGKey(i)))
    return results
