"""Ctrl-C as a request, not an exception, while work that must not be torn runs.

Raising ``KeyboardInterrupt`` in the middle of a JAX computation or while XLA
compiles can leave the C++ runtime half torn down, and the process then dies
with "pure virtual method called" (exit 134) and nothing saved. Inside
:func:`deferred_interrupts` the first Ctrl-C only sets a flag that the work
polls at safe points (:func:`stop_requested`: a training run checks it after
every log window, then checkpoints and stops); a second Ctrl-C ends the
process at once with status 130, keeping what was saved before.
"""

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator

_requested = False
_active = 0


def stop_requested() -> bool:
    """Whether Ctrl-C was pressed inside :func:`deferred_interrupts` (always False outside one)."""
    return _requested


def _handler(message: str, second: str):
    def handle(signum, frame) -> None:
        global _requested
        if _requested:
            sys.stderr.write(f"\n{second}\n")
            sys.stderr.flush()
            os._exit(130)
        _requested = True
        sys.stderr.write(f"\n{message}\n")
        sys.stderr.flush()

    return handle


@contextlib.contextmanager
def deferred_interrupts(
    message: str = "Ctrl-C: stopping at the next safe point (press Ctrl-C again to quit at once)",
    second: str = "stopped at once; what was saved before is kept",
) -> Iterator[None]:
    """Within the block the first SIGINT prints ``message`` and sets :func:`stop_requested`; a second
    prints ``second`` and exits with status 130. Outside the main thread it changes nothing."""
    global _requested, _active
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, _handler(message, second))
    _active += 1
    try:
        yield
    finally:
        _active -= 1
        signal.signal(signal.SIGINT, previous)
        if _active == 0:
            _requested = False


def ignore_interrupts() -> None:
    """From now on this process ignores Ctrl-C (called once a command is done, so that the
    interpreter's exit, with JAX's own exit hooks, is never torn by a late Ctrl-C)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
