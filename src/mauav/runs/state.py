"""A run directory's saved state: its layout, its checkpoint (checked to belong to the run) and what
the checkpoint holds."""

from pathlib import Path
from typing import Any

import jax
import numpy as np

from mauav.agents.train import Trainer
from mauav.checkpoint import CheckpointError, load_checkpoint, read_meta
from mauav.config import ConfigError
from mauav.env import Layout, load_layout
from mauav.fileio import directory_lock
from mauav.runs.spec import RunSpec, load_spec, spec_differences

CHECKPOINT = "checkpoint.msgpack"


def seed_keys(spec: RunSpec) -> jax.Array:
    import jax.numpy as jnp

    return jnp.stack([jax.random.PRNGKey(spec.seed_base + i) for i in range(spec.seeds)])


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
    check_belongs(out, meta, spec)
    return meta


def check_belongs(out: Path, meta: dict[str, Any], spec: RunSpec) -> None:
    """Refuse checkpoint metadata ``meta`` (of the run in ``out``) that is not ``spec``'s (see
    :func:`checked_meta`)."""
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


def load_run_state(out: Path, spec: RunSpec, trainer: Trainer) -> tuple[Any, dict]:
    """The checkpointed, seed-batched train state of the run in ``out``, checked to belong to ``spec``."""
    belongs = lambda meta: check_belongs(out, meta, spec)  # noqa: E731
    return load_checkpoint(out / CHECKPOINT, _state_template(spec, trainer), check_meta=belongs)


def load_actor_params(out: Path, spec: RunSpec, trainer: Trainer) -> Any:
    """Only the seed-batched actor parameters of the run's checkpoint (checked to belong to ``spec``):
    evaluation needs nothing else, so ``trainer`` may be one built without the run's prior data."""
    template = _state_template(spec, trainer)
    part = "actor_params" if hasattr(template, "actor_params") else "params"
    belongs = lambda meta: check_belongs(out, meta, spec)  # noqa: E731
    actor, _ = load_checkpoint(
        out / CHECKPOINT, trainer.actor_params(template), part=part, check_meta=belongs
    )
    return actor


def _state_template(spec: RunSpec, trainer: Trainer) -> Any:
    """Zeros shaped like the seed-batched train state of ``spec`` (to restore a checkpoint into)."""
    template = jax.eval_shape(jax.vmap(trainer.init), seed_keys(spec))
    return jax.tree.map(lambda s: np.zeros(s.shape, s.dtype), template)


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
