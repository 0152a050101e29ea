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

The package also ships traced programs (``SHIPPED_FOLDER``: the generalist
policy's, for the shapes of ``mauav.generalist.shipped_programs``), looked up
by the same key after the user's folder, so a user's first ``mauav plan
--method policy`` does not trace them either. The key's fingerprint covers
only the code a traced program can run: the package's layers below the run
machinery (``cli``, ``experiments``, ``reports`` and ``runs`` are left out;
the layer contract keeps the lower layers from calling them, and a static
argument of a class of theirs is refused). A shipped program made by other
code or other library versions therefore never matches and is never used;
it costs only the tracing it would have saved.

A program's compiled code is kept as well, beside it in ``executables/`` (XLA's executable, serialised by
``jax.experimental.serialize_executable``), keyed by the program's key and the machine that compiled it
(:func:`machine_fingerprint`: the CPU's model and flags, the XLA flags and options): a later process on
the same machine loads it and calls it without lowering the program or asking the compilation cache
(for a repeated ``mauav plan --method policy`` call: lowering its 8 programs, and the LAPACK set-up JAX
runs for any exported program on the CPU, which imports SciPy; the call took 2.85-3.07 s instead of
3.04-3.71 s on the 2-core test machine). A program that calls LAPACK
is not kept so (its kernels need that set-up); a file that fails its checksum or cannot be loaded is
compiled again. Only the user's folder holds executables, never the package (they are machine code).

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
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import jax

from mauav.fileio import write_bytes_atomic
from mauav.jax_setup import compilation_cache_dir

STATS = {"loaded": 0, "shipped": 0, "exported": 0, "jit": 0, "prepared": 0, "executables": 0}
"""This process's programs by how they were found: loaded from the user's folder, loaded from the package's
(``SHIPPED_FOLDER``), traced and stored, plain jit (calls), compiled ahead (``prepare``), and compiled
code loaded from the user's folder (``executables``)."""

SHIPPED_FOLDER = Path(__file__).parent / "weights" / "programs"
"""Traced programs shipped with the package, read-only (``mauav.generalist.shipped_programs`` makes them)."""

SHIPPED_ENV = "MAUAV_SHIPPED_PROGRAMS"
"""``off``: do not look in ``SHIPPED_FOLDER`` (trace as if nothing were shipped: a benchmark's baseline)."""


def _shipped_folder() -> Path | None:
    off = os.environ.get(SHIPPED_ENV, "").strip().lower() in ("0", "off", "none")
    return None if off else SHIPPED_FOLDER


UNTRACED = ("cli", "experiments", "reports", "runs")
"""The package's layers above the generalist: no traced program runs their code (the layer contract), so
:func:`code_fingerprint` leaves them out and :func:`stable_text` refuses their objects."""


class _Unstable(Exception):
    """A static argument whose text differs between processes (it shows a memory address)."""


_PLAIN = (type(None), bool, int, float, str, bytes)


def stable_text(value: Any) -> str:
    """Text of a static argument that is the same in every process and names everything that shapes the
    program: objects that define ``_identity()`` (the package's envs and models, equal when built alike)
    by their type and identity, containers item by item, other objects of the package by their type and
    ``repr``, plain values by ``repr``. Raises ``_Unstable`` for an object whose code is not the package's
    (a user's antenna or env class: its source is not in :func:`code_fingerprint`, so a stored program
    could outlive an edit of it), for one of the layers in ``UNTRACED`` (likewise), and for a ``repr``
    with a memory address."""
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
    parts = kind.__module__.split(".")
    if len(parts) > 1 and parts[1] in UNTRACED:
        raise _Unstable(name)  # its code is not in the fingerprint
    identity = getattr(value, "_identity", None)
    text = stable_text(identity()) if callable(identity) else repr(value)
    if " at 0x" in text:
        raise _Unstable(text)
    return f"{name}:{text}"


def fingerprinted_files() -> list[Path]:
    """The package's ``.py`` files a traced program can run: all but those of the ``UNTRACED`` layers."""
    root = Path(__file__).parent
    return [path for path in sorted(root.rglob("*.py")) if path.relative_to(root).parts[0] not in UNTRACED]


@functools.cache
def code_fingerprint() -> str:
    """A hash of :func:`fingerprinted_files` (names and bytes) and of the versions of the libraries that
    trace."""
    digest = hashlib.sha256()
    root = Path(__file__).parent
    for path in fingerprinted_files():
        digest.update(str(path.relative_to(root).as_posix()).encode())
        digest.update(path.read_bytes())
    for package in ("jax", "jaxlib", "flax"):
        try:
            digest.update(f"{package}=={importlib.metadata.version(package)}".encode())
        except importlib.metadata.PackageNotFoundError:
            digest.update(package.encode())
    return digest.hexdigest()


_type_of = getattr(jax, "typeof", None) or jax.core.get_aval
"""A value's abstract type (shape, dtype, weak type): ``jax.typeof``, named ``jax.core.get_aval`` before it."""


def program_dir() -> Path | None:
    """Where exported programs are kept (``programs/`` in the compilation cache's folder); None: off."""
    folder = compilation_cache_dir()
    return None if folder is None else Path(folder) / "programs"


def program_name(fun: Callable, key: str) -> str:
    """The file name of ``fun``'s program of ``key`` (in the user's folder and in ``SHIPPED_FOLDER``)."""
    return f"{fun.__qualname__.replace('.', '-')}-{key}.jaxexport"


class _Plain(Exception):
    """This call cannot use a stored program: ``jax.jit`` as it is."""


_BACKGROUND = ThreadPoolExecutor(max_workers=2, thread_name_prefix="mauav-compile")
"""Where :meth:`CachedJit.prepare` compiles ahead of a call (XLA compiles without Python's lock, so a
program compiles there while the caller traces or compiles another)."""


REGISTERED: list["CachedJit"] = []
"""Every :class:`CachedJit` of this process, in the order they were made."""


class CachedJit:
    """``jax.jit`` of ``fun`` whose traced program is kept on disk: see the module docstring and
    :func:`cached_jit`."""

    def __init__(self, fun: Callable, static_argnames: tuple[str, ...]) -> None:
        functools.update_wrapper(self, fun)
        self.fun = fun
        self.static_argnames = tuple(static_argnames)
        self.jitted = jax.jit(fun, static_argnames=static_argnames)
        self._signature = inspect.signature(fun)
        self._exports: dict[str, jax.export.Exported] = {}  # this process's traced programs by key
        self._programs: dict[str, Callable | Future] = {}  # their compiled callables (or one on the way)
        self._lock = threading.Lock()
        REGISTERED.append(self)

    def __call__(self, *args, **kwargs):
        try:
            key, statics, tree, specs, leaves = self._inputs(args, kwargs)
        except _Plain:
            return _plain(self.jitted, args, kwargs)
        program = self._programs.get(key)
        if isinstance(program, Future):
            try:
                program = program.result()  # compiled ahead (prepare): wait for it
            except Exception:
                program = None
        if program is None:
            exported = self._exported(key, statics, tree, specs)
            if exported is None:
                return _plain(self.jitted, args, kwargs)
            program = self._programs[key] = self._compiled(key, exported, specs)
        return program(*leaves)

    def out_shapes(self, *args, **kwargs) -> Any:
        """The outputs' shapes and dtypes (``jax.ShapeDtypeStruct`` leaves) for these inputs, from the
        program the call will run (traced, or loaded, here and kept for the call); array inputs may be
        ``jax.ShapeDtypeStruct``. Falls back to ``jax.eval_shape``."""
        try:
            key, statics, tree, specs, _ = self._inputs(args, kwargs)
            exported = self._exported(key, statics, tree, specs)
        except _Plain:
            exported = None
        if exported is None:
            statics, dynamic = self._split(args, kwargs)
            return jax.eval_shape(functools.partial(self.jitted, **statics), **dynamic)
        return jax.tree.unflatten(exported.out_tree, [_spec(a) for a in exported.out_avals])

    def prepare(self, *args, **kwargs) -> None:
        """Trace (or load) and compile the program of these inputs in a background thread, so a later call
        with inputs of the same shapes finds it ready (and waits for it if it is not yet); array inputs may
        be ``jax.ShapeDtypeStruct``. Does nothing where the call would be plain ``jax.jit``."""
        try:
            key, statics, tree, specs, _ = self._inputs(args, kwargs)
        except _Plain:
            return
        with self._lock:
            if key in self._programs:
                return

            def compile_ahead() -> Callable:
                exported = self._exported(key, statics, tree, specs)
                if exported is None:
                    raise _Plain(key)
                compiled = self._compiled(key, exported, specs)
                STATS["prepared"] += 1
                return compiled

            self._programs[key] = _BACKGROUND.submit(compile_ahead)

    def _split(self, args: tuple, kwargs: dict) -> tuple[dict, dict]:
        """(static arguments, the others) of a call, by name, defaults filled in."""
        bound = self._signature.bind(*args, **kwargs)
        bound.apply_defaults()
        statics = {n: bound.arguments[n] for n in self.static_argnames if n in bound.arguments}
        return statics, {n: v for n, v in bound.arguments.items() if n not in statics}

    def _inputs(self, args: tuple, kwargs: dict):
        """(key, statics, input structure, input specs, input leaves); raises ``_Plain`` where this call
        must be plain ``jax.jit``."""
        if program_dir() is None:
            raise _Plain("cache off")
        statics, dynamic = self._split(args, kwargs)
        leaves, tree = jax.tree.flatten(dynamic)
        if any(isinstance(leaf, jax.core.Tracer) for leaf in leaves):
            raise _Plain("inside a trace")
        try:
            static = stable_text(statics)
        except _Unstable as e:
            raise _Plain(str(e)) from e
        # the inputs' types without a device op: ``jnp.asarray`` of a host array runs (and, in a new process,
        # loads) a small program per shape and dtype, which was most of a repeated call's JAX time
        specs = [leaf if isinstance(leaf, jax.ShapeDtypeStruct) else _spec(_type_of(leaf)) for leaf in leaves]
        digest = hashlib.sha256()
        for part in (
            self.fun.__module__,
            self.fun.__qualname__,
            static,
            str(tree),
            str([(s.shape, str(s.dtype), s.weak_type) for s in specs]),
            jax.default_backend(),
            str(jax.config.jax_enable_x64),
            code_fingerprint(),
        ):
            digest.update(part.encode())
            digest.update(b"\0")
        return digest.hexdigest()[:32], statics, tree, specs, leaves

    def _compiled(self, key: str, exported: "jax.export.Exported", specs: list) -> Callable:
        """``exported`` compiled for ``specs``: its executable from the user's folder, else compiled (with
        the compilation cache) and its executable kept there."""
        path = executable_path(self.fun, key)
        if path is not None and (loaded := _read_executable(path, exported, len(specs))) is not None:
            STATS["executables"] += 1
            return loaded
        _COMPILING.from_cache = False
        compiled = _jit(exported.call).lower(*specs).compile()
        if path is not None and not _COMPILING.from_cache:
            _write_executable(path, compiled, exported)
        return compiled

    def _exported(self, key: str, statics: dict, tree, specs: list) -> "jax.export.Exported | None":
        """The traced program of ``key``: this process's, else the user's stored one, else the package's
        (``SHIPPED_FOLDER``), else traced now and stored; None where it cannot be exported."""
        exported = self._exports.get(key)
        if exported is not None:
            return exported
        name = program_name(self.fun, key)
        path = program_dir() / name
        if (exported := _read(path)) is not None:
            STATS["loaded"] += 1
        elif (shipped := _shipped_folder()) is not None and (exported := _read(shipped / name)) is not None:
            STATS["shipped"] += 1
        else:

            def flat(*xs):
                return self.fun(**tree.unflatten(xs), **statics)

            try:
                exported = jax.export.export(jax.jit(flat))(*specs)
                data = exported.serialize()
            except Exception:
                return None
            try:
                write_bytes_atomic(path, bytes(data), durable=False)
            except (OSError, ValueError):
                pass  # not kept (a read-only cache): this process still uses the traced program
            STATS["exported"] += 1
        self._exports[key] = exported
        return exported


COMPILER_OPTIONS = (
    {}
    if "xla_backend_optimization_level" in os.environ.get("XLA_FLAGS", "")
    else {"xla_backend_optimization_level": 1}
)
"""XLA options of the stored programs: the backend's optimisation level 1, not XLA's default, unless the
user's ``XLA_FLAGS`` set a level (theirs wins). Measured with the policy on the 2-core test machine
(docs/generalist.md "Speed"): its decoding program of one layout compiled in 3.5 s instead of 5.3 s and ran as
fast; 1,000 layouts planned from an empty cache in 50.7 s instead of 90.8 s, again in 41.0 s instead of
43.7 s. The paper layout's planner and policy missions came out the same to the last bit as at the
default level; a level can change the last bit of a float elsewhere (fused multiply-adds), so compare
missions flown by the same programs."""


@functools.cache
def machine_fingerprint() -> str:
    """A hash of what a compiled executable depends on beyond its program: the CPU (model name and
    instruction-set flags, from ``/proc/cpuinfo`` where there is one), the backend's platform version,
    ``XLA_FLAGS`` and :data:`COMPILER_OPTIONS`; two machines with the same fingerprint run each other's
    executables."""
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as info:
            wanted = ("model name", "flags", "Features", "CPU part")
            cpu = "\n".join(sorted({line.strip() for line in info if line.startswith(wanted)}))
    except OSError:
        pass
    try:
        from jax.extend.backend import get_backend

        version = get_backend().platform_version
    except Exception:
        version = ""
    digest = hashlib.sha256()
    for part in (
        cpu,
        version,
        os.environ.get("XLA_FLAGS", ""),
        json.dumps(COMPILER_OPTIONS, sort_keys=True),
    ):
        digest.update(str(part).encode())
        digest.update(b"\0")
    return digest.hexdigest()[:16]


def executable_path(fun: Callable, key: str) -> Path | None:
    """Where ``fun``'s compiled program of ``key`` is kept on this machine (``executables/`` beside
    ``programs/``); None: the cache is off."""
    folder = program_dir()
    if folder is None:
        return None
    return folder.parent / "executables" / f"{program_name(fun, key)}-{machine_fingerprint()}.xlaexec"


_EXECUTABLE_MAGIC = b"mauav-xla-executable-1\n"

_COMPILING = threading.local()
"""``from_cache``: this thread's last compile came from JAX's persistent compilation cache. Such an
executable serialises without its machine code on the CPU (measured with jax 0.10.2: loaded again it fails
at its first call, "Function ... not found"), so only an executable compiled here is kept."""


def _note_cache_hit(event: str, **_: Any) -> None:
    if event == "/jax/compilation_cache/cache_hits":
        _COMPILING.from_cache = True


jax.monitoring.register_event_listener(_note_cache_hit)


def _write_executable(path: Path, compiled: Any, exported: "jax.export.Exported") -> None:
    """Keep ``compiled`` at ``path`` (magic, the payload's SHA-256, the payload), unless its program calls
    LAPACK or it cannot be serialised or written (then it is only not kept)."""
    try:
        if "lapack" in exported.mlir_module():
            return
        from jax.experimental import serialize_executable

        payload = bytes(serialize_executable.serialize(compiled)[0])
        write_bytes_atomic(
            path, _EXECUTABLE_MAGIC + hashlib.sha256(payload).digest() + payload, durable=False
        )
    except Exception:
        pass


def _read_executable(path: Path, exported: "jax.export.Exported", n_inputs: int) -> Callable | None:
    """The executable kept at ``path`` for ``exported`` with ``n_inputs`` flat inputs; None where there is
    none, its checksum fails or it cannot be loaded."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    head = len(_EXECUTABLE_MAGIC)
    payload = data[head + 32 :]
    if data[:head] != _EXECUTABLE_MAGIC or hashlib.sha256(payload).digest() != data[head : head + 32]:
        path.unlink(missing_ok=True)  # damaged: compiled again, and kept again when compiled here
        return None
    try:
        from jax.experimental import serialize_executable

        in_tree = jax.tree.structure((tuple(range(n_inputs)), {}))
        return serialize_executable.deserialize_and_load(payload, in_tree, exported.out_tree)
    except Exception:
        return None


def _jit(fun: Callable) -> Callable:
    return jax.jit(fun, compiler_options=COMPILER_OPTIONS)


def _spec(aval: Any) -> jax.ShapeDtypeStruct:
    return jax.ShapeDtypeStruct(aval.shape, aval.dtype, weak_type=aval.weak_type)


def cached_jit(fun: Callable | None = None, *, static_argnames: tuple[str, ...] = ()) -> Callable:
    """``jax.jit(fun, static_argnames=...)`` whose traced program is kept on disk (see the module docstring).

    Usable as ``@cached_jit`` or ``@cached_jit(static_argnames=(...))``. The outputs must be arrays in
    tuples, lists, dicts, and NamedTuples or pytree dataclasses marked :func:`returnable`. The result
    (a :class:`CachedJit`) also has ``jitted`` (the plain ``jax.jit``), :meth:`~CachedJit.out_shapes` and
    :meth:`~CachedJit.prepare` (compile ahead in a background thread).
    """
    if fun is None:
        return functools.partial(cached_jit, static_argnames=static_argnames)
    return CachedJit(fun, static_argnames)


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
