"""Traced programs kept between processes (``jax.export``), so a repeated command neither traces nor compiles.

JAX's persistent compilation cache (``jax_setup.use_compilation_cache``) keeps
XLA's compiled code between processes, but every new process still *traces*
each jitted function (runs its Python on abstract values) and lowers it before
the cache can be asked: for the policy's planning programs that was most of a
repeated ``mauav plan --method policy`` call (docs/generalist.md "Speed").

:func:`cached_jit` is ``jax.jit`` that also keeps the traced program on disk,
exported with ``jax.export`` (StableHLO, JAX's stable serialisation), in
``programs/`` under the compilation cache's folder. A later process with the
same inputs (static arguments, array shapes and dtypes) loads it instead of
tracing, and its compiled code then comes from the compilation cache. A stored
program is found by a key of the function, its static arguments, the input
structure, shapes and dtypes, the platform and a fingerprint of the code that
traced it (every ``.py`` file of the package, and the versions of jax, jaxlib
and flax), so a changed source or version never reuses an old program. The
results are those of ``jax.jit``: the same program, compiled the same way.

Where this cannot apply it is ``jax.jit`` as it is: the cache is off
(``MAUAV_COMPILATION_CACHE=off``), the call is inside another trace, a static
argument has no stable text (an object shown by its address), or the program
cannot be exported or stored (a read-only cache folder); a stored program that
cannot be read is made again.
"""

import dataclasses
import functools
import hashlib
import importlib.metadata
import inspect
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp

from mauav.jax_setup import compilation_cache_dir

STATS = {"loaded": 0, "exported": 0, "jit": 0}
"""Calls of this process by how their program was found: loaded from disk, traced and stored, or plain jit."""


class _Unstable(Exception):
    """A static argument whose text differs between processes (it shows a memory address)."""


_PLAIN = (type(None), bool, int, float, str, bytes)


def stable_text(value: Any) -> str:
    """Text of a static argument that is the same in every process and names everything that shapes the
    program: objects that define ``_identity()`` (the package's envs and models, equal when built alike)
    by their type and identity, containers item by item, other objects of the package by their type and
    ``repr``, plain values by ``repr``. Raises ``_Unstable`` for an object whose code is not the package's
    (a user's antenna or env class: its source is not in :func:`code_fingerprint`, so a stored program
    could outlive an edit of it) and for a ``repr`` with a memory address."""
    if isinstance(value, tuple | list):
        return "(" + ", ".join(map(stable_text, value)) + ")"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{stable_text(k)}: {stable_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, _PLAIN):
        return repr(value)
    kind = type(value)
    name = f"{kind.__module__}.{kind.__qualname__}"
    if not (kind.__module__ == "mauav" or kind.__module__.startswith("mauav.")):
        raise _Unstable(name)
    identity = getattr(value, "_identity", None)
    text = stable_text(identity()) if callable(identity) else repr(value)
    if " at 0x" in text:
        raise _Unstable(text)
    return f"{name}:{text}"


@functools.cache
def code_fingerprint() -> str:
    """A hash of every ``.py`` file of the package and of the versions of the libraries that trace."""
    digest = hashlib.sha256()
    root = Path(__file__).parent
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    for package in ("jax", "jaxlib", "flax"):
        try:
            digest.update(f"{package}=={importlib.metadata.version(package)}".encode())
        except importlib.metadata.PackageNotFoundError:
            digest.update(package.encode())
    return digest.hexdigest()


def program_dir() -> Path | None:
    """Where exported programs are kept (``programs/`` in the compilation cache's folder); None: off."""
    folder = compilation_cache_dir()
    return None if folder is None else Path(folder) / "programs"


def _write_atomic(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def cached_jit(fun: Callable | None = None, *, static_argnames: tuple[str, ...] = ()) -> Callable:
    """``jax.jit(fun, static_argnames=...)`` whose traced program is kept on disk (see the module docstring).

    Usable as ``@cached_jit`` or ``@cached_jit(static_argnames=(...))``. The outputs must be arrays in
    tuples, lists, dicts, and NamedTuples or pytree dataclasses marked :func:`returnable`.
    """
    if fun is None:
        return functools.partial(cached_jit, static_argnames=static_argnames)
    jitted = jax.jit(fun, static_argnames=static_argnames)
    signature = inspect.signature(fun)
    loaded: dict[str, Callable] = {}  # this process's programs by key, each wrapped in one jit

    @functools.wraps(fun)
    def call(*args, **kwargs):
        folder = program_dir()
        if folder is None:
            return _plain(jitted, args, kwargs)
        bound = signature.bind(*args, **kwargs)
        bound.apply_defaults()
        statics = {n: bound.arguments[n] for n in static_argnames if n in bound.arguments}
        dynamic = {n: v for n, v in bound.arguments.items() if n not in statics}
        leaves, tree = jax.tree.flatten(dynamic)
        if any(isinstance(leaf, jax.core.Tracer) for leaf in leaves):
            return _plain(jitted, args, kwargs)
        try:
            static = stable_text(statics)
        except _Unstable:
            return _plain(jitted, args, kwargs)
        leaves = [jnp.asarray(leaf) for leaf in leaves]
        specs = [
            jax.ShapeDtypeStruct(x.shape, x.dtype, weak_type=getattr(x, "weak_type", False)) for x in leaves
        ]
        digest = hashlib.sha256()
        for part in (
            fun.__module__,
            fun.__qualname__,
            static,
            str(tree),
            str([(s.shape, str(s.dtype), s.weak_type) for s in specs]),
            jax.default_backend(),
            str(jax.config.jax_enable_x64),
            code_fingerprint(),
        ):
            digest.update(part.encode())
            digest.update(b"\0")
        key = digest.hexdigest()[:32]
        program = loaded.get(key)
        if program is None:
            path = folder / f"{fun.__qualname__.replace('.', '-')}-{key}.jaxexport"
            exported = _read(path)
            if exported is None:

                def flat(*xs):
                    return fun(**tree.unflatten(xs), **statics)

                try:
                    exported = jax.export.export(jax.jit(flat))(*specs)
                    data = exported.serialize()
                except Exception:
                    return _plain(jitted, args, kwargs)
                try:
                    _write_atomic(path, bytes(data))
                except OSError:
                    pass  # not kept (a read-only cache): this call still uses the traced program
                STATS["exported"] += 1
            else:
                STATS["loaded"] += 1
            program = loaded[key] = jax.jit(exported.call)
        return program(*leaves)

    call.jitted = jitted  # type: ignore[attr-defined]
    return call


def returnable(cls: type) -> type:
    """Let programs kept on disk return ``cls`` (a NamedTuple, or a dataclass registered as a pytree such as
    flax's ``struct.dataclass``, whose static fields are JSON values); returns ``cls`` (a class decorator)."""
    name = f"{cls.__module__}.{cls.__qualname__}"
    try:
        if issubclass(cls, tuple) and hasattr(cls, "_fields"):
            jax.export.register_namedtuple_serialization(cls, serialized_name=name)
        elif dataclasses.is_dataclass(cls):
            jax.export.register_pytree_node_serialization(
                cls,
                serialized_name=name,
                serialize_auxdata=lambda aux: json.dumps(list(aux)).encode(),
                deserialize_auxdata=lambda data: tuple(json.loads(data)),
            )
        else:
            raise TypeError(f"returnable: {name} is neither a NamedTuple nor a dataclass")
    except ValueError:  # registered before (a module imported again)
        pass
    return cls


def _plain(jitted: Callable, args: tuple, kwargs: dict) -> Any:
    STATS["jit"] += 1
    return jitted(*args, **kwargs)


def _read(path: Path) -> "jax.export.Exported | None":
    try:
        return jax.export.deserialize(bytearray(path.read_bytes()))
    except FileNotFoundError:
        return None
    except Exception:
        return None
