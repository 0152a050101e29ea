"""Ctrl-C as a request, not an exception, while work that must not be torn runs.

Raising ``KeyboardInterrupt`` in the middle of a JAX computation or while XLA
compiles can leave the C++ runtime half torn down, and the process then dies
with "pure virtual method called" (exit 134) and nothing saved. Inside
:func:`deferred_interrupts` the first Ctrl-C only sets a flag that the work
polls at safe points (:func:`stop_requested`: a training run checks it after
every log window, then checkpoints and stops); a second Ctrl-C ends the
process at once with status 130, keeping what was saved before.

A long compiled call (a log window of millions of steps) holds the main
thread inside XLA, where no Python signal handler runs. :func:`run_interruptibly`
runs such a call in a worker thread and keeps the main thread waiting in
Python, so a second Ctrl-C always quits at once, and a first one gives the
call a few seconds to finish before it is abandoned (:class:`WorkAbandoned`):
the caller then keeps what it saved before the call, and the process must end
with :func:`exit_now` (a normal interpreter exit would tear XLA's runtime
while the abandoned call still runs in its threads).
"""

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

_requested = False
_active = 0
_abandoned = False

GRACE_S = 3.0
"""How long a first Ctrl-C lets a running compiled call finish before :func:`run_interruptibly` abandons it."""


class WorkAbandoned(KeyboardInterrupt):
    """Ctrl-C came while a compiled call ran, and the call did not finish within the grace period."""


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


def run_interruptibly(
    fn: Callable[..., Any], *args: Any, grace_s: float = GRACE_S, poll_s: float = 0.05
) -> Any:
    """``fn(*args)`` in a worker thread while this (main) thread waits in Python, so that Ctrl-C is heard.

    Inside :func:`deferred_interrupts` a first Ctrl-C lets the call run ``grace_s`` seconds more; if it is
    still running then, :class:`WorkAbandoned` is raised (its result is dropped, and the process must end
    with :func:`exit_now`). A second Ctrl-C exits at once, as everywhere inside the block. Outside the main
    thread, or outside :func:`deferred_interrupts`, this is a plain call. The call's own exception is raised
    here."""
    if _active == 0 or threading.current_thread() is not threading.main_thread():
        return fn(*args)
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["value"] = fn(*args)
        except BaseException as err:  # handed to the main thread
            box["error"] = err

    worker = threading.Thread(target=work, name="mauav-compiled-call", daemon=True)
    worker.start()
    asked_at = None
    while worker.is_alive():
        worker.join(poll_s)
        if _requested and worker.is_alive():
            asked_at = time.monotonic() if asked_at is None else asked_at
            if time.monotonic() - asked_at >= grace_s:
                global _abandoned
                _abandoned = True
                raise WorkAbandoned
    if "error" in box:
        raise box["error"]
    return box["value"]


def work_abandoned() -> bool:
    """Whether a compiled call was abandoned by :func:`run_interruptibly` and may still be running."""
    return _abandoned


def exit_now(code: int) -> None:
    """End the process with ``code`` after flushing stdout and stderr, without the interpreter's exit hooks
    (used after :class:`WorkAbandoned`, when XLA may still be running the abandoned call)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)
