"""Checkpoints in a safe format: one msgpack file (no pickle), written atomically.

The file holds ``{"format": "mauav-checkpoint", "version": 1, "meta": <JSON text>,
"state": <state dict of arrays>}``. ``meta`` carries the package version, the
algorithm, the agent and scenario configuration and the progress. Restoring
needs a template state of the same structure (built from the run's
configuration); any mismatch is one :class:`CheckpointError` line.
"""

import json
import os
from pathlib import Path
from typing import Any

import jax
import numpy as np
from flax import serialization

from mauav.fileio import write_bytes_atomic

FORMAT = "mauav-checkpoint"
VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint is missing, corrupt or does not match the run."""


def save_checkpoint(path: str | os.PathLike[str], state: Any, meta: dict[str, Any]) -> None:
    """Write ``state`` (any pytree of arrays) and ``meta`` (JSON-able) to ``path`` atomically."""
    host_state = jax.tree.map(np.asarray, state)
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "meta": json.dumps(meta),
        "state": serialization.to_state_dict(host_state),
    }
    write_bytes_atomic(path, serialization.msgpack_serialize(payload))


def read_meta(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The metadata of a checkpoint (without building its state)."""
    return _read(path)[0]


def _read(path: str | os.PathLike[str]) -> tuple[dict[str, Any], Any]:
    file = Path(path)
    if not file.is_file():
        raise CheckpointError(f"checkpoint {str(file)!r} does not exist")
    try:
        payload = serialization.msgpack_restore(file.read_bytes())
    except Exception as err:  # msgpack raises several unrelated types on garbage
        raise CheckpointError(f"checkpoint {str(file)!r} is corrupt: {type(err).__name__}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{str(file)!r} is not a mauav checkpoint")
    if payload.get("version") != VERSION:
        raise CheckpointError(
            f"checkpoint {str(file)!r} has format version {payload.get('version')}, expected {VERSION}"
        )
    try:
        meta = json.loads(payload["meta"])
    except (KeyError, TypeError, json.JSONDecodeError):
        raise CheckpointError(f"checkpoint {str(file)!r} is corrupt: bad metadata") from None
    return meta, payload.get("state")


def load_checkpoint(path: str | os.PathLike[str], template: Any) -> tuple[Any, dict[str, Any]]:
    """Restore a state shaped like ``template`` and the metadata; mismatches raise CheckpointError."""
    meta, raw = _read(path)
    try:
        state = serialization.from_state_dict(template, raw)
    except (KeyError, ValueError, TypeError) as err:
        raise CheckpointError(f"checkpoint {str(path)!r} does not match this run: {err}") from None
    want = jax.tree.leaves(template)
    got = jax.tree.leaves(state)
    if len(want) != len(got):
        raise CheckpointError(f"checkpoint {str(path)!r} does not match this run: different structure")
    for w, g in zip(want, got, strict=True):
        if np.shape(w) != np.shape(g):
            raise CheckpointError(
                f"checkpoint {str(path)!r} does not match this run: array of shape {np.shape(g)}, expected {np.shape(w)}"
            )
    state = jax.tree.map(lambda w, g: np.asarray(g, dtype=np.asarray(w).dtype), template, state)
    return state, meta
