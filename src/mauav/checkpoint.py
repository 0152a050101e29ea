"""Checkpoints in a safe format: one msgpack file (no pickle), written atomically.

The file holds ``{"format": "mauav-checkpoint", "version": 2, "meta": <JSON text>,
"state": <msgpack bytes of the state dict>, "sha256": <hex digest of state and meta>}``.
``meta`` carries the package version, the run's spec and the progress.
Loading recomputes the checksum (a flipped byte is caught) and restoring
needs a template state of the same structure (built from the run's
configuration); any mismatch is one :class:`CheckpointError` line.
"""

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import numpy as np
from flax import serialization

from mauav.fileio import write_bytes_atomic

FORMAT = "mauav-checkpoint"
VERSION = 2


class CheckpointError(ValueError):
    """A checkpoint is missing, corrupt or does not match the run."""


def save_checkpoint(path: str | os.PathLike[str], state: Any, meta: dict[str, Any]) -> None:
    """Write ``state`` (any pytree of arrays) and ``meta`` (JSON-able) to ``path`` atomically."""
    host_state = jax.tree.map(np.asarray, state)
    state_bytes = serialization.msgpack_serialize(serialization.to_state_dict(host_state))
    meta_text = json.dumps(meta)
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "meta": meta_text,
        "state": state_bytes,
        "sha256": _digest(state_bytes, meta_text),
    }
    write_bytes_atomic(path, serialization.msgpack_serialize(payload))


def _digest(state_bytes: bytes, meta_text: str) -> str:
    return hashlib.sha256(state_bytes + b"\0" + meta_text.encode()).hexdigest()


def read_meta(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The metadata of a checkpoint (checksum verified; the state is not deserialised)."""
    return _read(path, with_state=False)[0]


def _read(path: str | os.PathLike[str], with_state: bool = True) -> tuple[dict[str, Any], Any]:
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
    state_bytes, meta_text = payload.get("state"), payload.get("meta")
    if not isinstance(state_bytes, bytes) or not isinstance(meta_text, str):
        raise CheckpointError(f"checkpoint {str(file)!r} is corrupt: missing state or metadata")
    if payload.get("sha256") != _digest(state_bytes, meta_text):
        raise CheckpointError(
            f"checkpoint {str(file)!r} is corrupt: its checksum does not match its contents"
        )
    try:
        meta = json.loads(meta_text)
        if not isinstance(meta, dict):
            raise TypeError
        state = serialization.msgpack_restore(state_bytes) if with_state else None
    except Exception:
        raise CheckpointError(f"checkpoint {str(file)!r} is corrupt: bad metadata or state") from None
    return meta, state


ADDED_FIELDS = ("idle_steps",)
"""State fields added after checkpoint format v2 (mauav 0.1.0): a checkpoint without one gets the
template's (initial) value, so runs saved before keep loading."""


def _with_new_fields(template: Any, raw: Any) -> Any:
    """``raw`` with each of ``ADDED_FIELDS`` that the template has and ``raw`` lacks taken from the template."""
    if not isinstance(template, dict) or not isinstance(raw, dict):
        return raw
    out = {
        key: _with_new_fields(template[key], value) if key in template else value
        for key, value in raw.items()
    }
    for key in ADDED_FIELDS:
        if key in template and key not in raw:
            out[key] = template[key]
    return out


def load_checkpoint(
    path: str | os.PathLike[str],
    template: Any,
    part: str | None = None,
    check_meta: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Restore a state shaped like ``template`` and the metadata; mismatches raise CheckpointError.
    ``template`` None returns the state (or its ``part``) as saved: nested dicts of arrays, the checksum
    verified.

    With ``part``, only that field of the saved state (e.g. ``"actor_params"``) is restored, shaped
    like ``template``: what evaluation needs, whatever else the state holds. ``check_meta`` sees
    the metadata before the state is restored (a checkpoint of another run is named as such, not
    as a shape mismatch), from the same single read of the file.
    """
    meta, raw = _read(path)
    if check_meta is not None:
        check_meta(meta)
    if part is not None:
        if not isinstance(raw, dict) or part not in raw:
            raise CheckpointError(
                f"checkpoint {str(path)!r} does not match this run: no {part!r} in its state"
            )
        raw = raw[part]
    if template is None:  # as saved (checksum verified): for files whose structure is known good
        return raw, meta
    try:
        raw = _with_new_fields(serialization.to_state_dict(template), raw)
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
