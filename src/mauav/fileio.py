"""Atomic file writes: a temporary file in the target folder, then a rename.

An interrupted run never leaves a half-written result behind.
"""

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary sibling file and ``os.replace``."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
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


def read_document(path: str | os.PathLike[str], what: str, error: type[Exception], fmt: str = "json") -> Any:
    """Parse a JSON or TOML file; a missing or unparsable file raises ``error`` with one line."""
    import tomllib

    file = Path(path)
    source = f"{what} {str(file)!r}"
    if not file.is_file():
        raise error(f"{source} does not exist")
    try:
        with open(file, "rb") as handle:
            raw = handle.read(MAX_DOCUMENT_BYTES + 1)
    except OSError as err:
        raise error(f"{source} cannot be read: {err.strerror or err}") from None
    if len(raw) > MAX_DOCUMENT_BYTES:
        raise error(f"{source} is larger than {MAX_DOCUMENT_BYTES // 2**20} MiB")
    try:
        text = raw.decode("utf-8")
        return json.loads(text) if fmt == "json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise error(f"{source} is not valid {fmt.upper()}: {err}") from None
    except RecursionError:
        raise error(f"{source} is nested too deeply to be a {what}") from None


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
