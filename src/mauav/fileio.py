"""Atomic file writes: a temporary file in the target folder, then a rename.

An interrupted run never leaves a half-written result behind.
"""

import contextlib
import errno
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any


class NotAFile(ValueError):
    """An input or output path is something other than a regular file (a device, a folder, a loop)."""


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a named pipe"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def path_problem(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` is not a readable regular file (``"does not exist"``, ``"is a character device"``,
    ``"is a symbolic link loop"``, ...), or None when it is one."""
    file = Path(path)
    if str(path) == "":
        return "is an empty path"
    try:
        mode = file.stat().st_mode
    except OSError as err:
        if err.errno == errno.ELOOP:
            return "is a symbolic link loop"
        if err.errno == errno.ENOTDIR:
            return "does not exist (a file is in the way of its folder)"
        if err.errno == errno.EACCES:
            return "cannot be read: permission denied"
        if file.is_symlink():
            return "is a broken symbolic link"
        return "does not exist"
    if stat.S_ISREG(mode):
        return None
    return f"is {_kind(mode)}, not a file"


def check_output_path(path: str | os.PathLike[str]) -> None:
    """Refuse an output ``path`` that is empty or exists as anything but a regular file (a device such
    as /dev/full, a folder, a pipe, a link loop): :class:`NotAFile`, one line. (Outputs against inputs:
    :func:`check_paths`.)"""
    if str(path) == "":
        raise NotAFile("an empty output path was given: name a file")
    target = Path(path)
    try:
        mode = target.stat().st_mode
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise NotAFile(f"output {str(target)!r} is a symbolic link loop") from None
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        raise NotAFile(f"output {str(target)!r} is {_kind(mode)}: refusing to replace it; name a file")


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file: the same resolved path, or (both existing) a hard or symbolic
    link to it."""
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)


def _inside(path: Path, folder: Path) -> bool:
    return Path(os.path.realpath(path)).is_relative_to(os.path.realpath(folder))


def check_paths(
    outputs: dict[str, Any] | None = None,
    inputs: dict[str, Any] | None = None,
    output_dirs: dict[str, Any] | None = None,
) -> None:
    """The one rule of every command's paths, checked before any work; each break is one
    :class:`NotAFile` line naming both options.

    ``outputs``, ``inputs`` and ``output_dirs`` map what names a path (an option, ``"--save-plan"``) to
    the path (None: not given; a tuple: several, as ``--weights``). An output file is new or a regular
    file (:func:`check_output_path`); no two outputs are one file; no output is an input (the same
    path, or a link to it); and no input lies in an output directory (a run folder the command writes
    into is its own).
    """
    out_files = _flatten(outputs)
    in_files = _flatten(inputs)
    for _, path in out_files:
        check_output_path(path)
    for i, (name, path) in enumerate(out_files):
        for other, other_path in out_files[i + 1 :]:
            if _same_file(Path(path), Path(other_path)):
                raise NotAFile(f"{name} and {other} name the same file {str(path)!r}: give each its own")
        for source, source_path in in_files:
            if _same_file(Path(path), Path(source_path)):
                raise NotAFile(
                    f"output {name} {str(path)!r} is the input {source} {str(source_path)!r}: refusing "
                    "to write over it"
                )
    for name, folder in _flatten(output_dirs):
        for source, source_path in in_files:
            if _inside(Path(source_path), Path(folder)):
                raise NotAFile(
                    f"the input {source} {str(source_path)!r} is inside {name} {str(folder)!r}, which this "
                    "command writes into: give an input from another folder (or copy it out first)"
                )


def _flatten(named: dict[str, Any] | None) -> list[tuple[str, str]]:
    out = []
    for name, value in (named or {}).items():
        for path in value if isinstance(value, list | tuple) else (value,):
            if path is not None and str(path) != "":
                out.append((name, str(path)))
    return out


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes, durable: bool = True) -> None:
    """Write ``data`` to ``path`` via a temporary sibling file and ``os.replace``.

    A ``path`` that exists as anything but a regular file (a device, a folder)
    is refused (:class:`NotAFile`): the rename would replace the node itself.
    ``durable``: the data reach the disk (``fsync``) before the rename; a cache
    that can make a lost file again passes False (no wait for the disk).
    """
    check_output_path(path)
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            if durable:
                handle.flush()
                os.fsync(handle.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file normal permissions
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))


MAX_DOCUMENT_BYTES = 256 * 2**20
"""The largest configuration, layout or plan file read [bytes]."""


def read_text(path: str | os.PathLike[str], what: str, error: type[Exception]) -> str:
    """The UTF-8 text of a file; a missing, unreadable or oversized file raises ``error`` with one line."""
    file = Path(path)
    source = f"{what} {str(file)!r}"
    problem = path_problem(file)
    if problem is not None:
        raise error(f"{source} {problem}")
    try:
        with open(file, "rb") as handle:
            raw = handle.read(MAX_DOCUMENT_BYTES + 1)
    except OSError as err:
        raise error(f"{source} cannot be read: {err.strerror or err}") from None
    if len(raw) > MAX_DOCUMENT_BYTES:
        raise error(f"{source} is larger than {MAX_DOCUMENT_BYTES // 2**20} MiB")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(f"{source} is not UTF-8 text: {err}") from None


def read_document(path: str | os.PathLike[str], what: str, error: type[Exception], fmt: str = "json") -> Any:
    """Parse a JSON or TOML file; a missing or unparsable file raises ``error`` with one line."""
    import tomllib

    source = f"{what} {str(Path(path))!r}"
    text = read_text(path, what, error)
    try:
        return json.loads(text) if fmt == "json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as err:
        raise error(f"{source} is not valid {fmt.upper()}: {err}") from None
    except RecursionError:
        raise error(f"{source} is nested too deeply to be a {what}") from None


def nan_to_none(values: Any) -> list[float | None]:
    """A 1-D array as a JSON list: NaN (JSON has none) becomes null."""
    import numpy as np

    return [None if np.isnan(v) else float(v) for v in np.asarray(values, np.float64).reshape(-1)]


def write_json_atomic(path: str | os.PathLike[str], data: Any) -> None:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


class DirectoryLocked(ValueError):
    """Another process holds the lock of a directory."""


class NotWritable(ValueError):
    """A directory cannot be created or written (checked before the work, not after)."""


def ensure_writable_dir(directory: str | os.PathLike[str]) -> Path:
    """Create ``directory`` if needed and check a file can be written there; else one :class:`NotWritable` line."""
    folder = Path(directory)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-test.")
        os.close(fd)
        os.unlink(probe)
    except FileExistsError:
        raise NotWritable(f"cannot use {str(folder)!r} as a directory: a file is in the way") from None
    except NotADirectoryError:
        raise NotWritable(f"cannot create {str(folder)!r}: a file is in the way of its path") from None
    except PermissionError:
        raise NotWritable(f"cannot write into {str(folder)!r}: permission denied") from None
    except OSError as err:
        raise NotWritable(f"cannot write into {str(folder)!r}: {err.strerror or err}") from None
    return folder


@contextlib.contextmanager
def directory_lock(directory: str | os.PathLike[str], what: str = "run"):
    """Hold an exclusive lock on ``directory`` (its ``.lock`` file) for the ``with`` block.

    The lock is advisory (``flock``) and dies with its process, so a killed run
    never leaves a stale lock. A second holder gets :class:`DirectoryLocked` at once.
    """
    import fcntl

    folder = ensure_writable_dir(directory)
    handle = open(folder / ".lock", "a+")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise DirectoryLocked(
                f"another mauav process is using {str(folder)!r} (its {what} is locked); wait for it or choose another --out"
            ) from None
        yield folder
    finally:
        handle.close()
