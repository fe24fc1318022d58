"""Clean interrupts (Ctrl-C, SIGTERM) for long runs.

CasADi turns a KeyboardInterrupt raised inside Ipopt into a user-requested stop (and
prints a warning), so the signal alone would not end a sweep. The command line installs
:func:`request` as the handler: outside a solve it interrupts at once; inside one
(:func:`deferred`) it only records the request, the solve finishes (a fraction of a
second), and :func:`check` raises right after it, before anything is cached or written.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager

_requested = False
_in_solver = False


def request(signum: int | None = None, frame: object = None) -> None:
    """Signal handler: remember the request; interrupt now unless a solve is running."""
    global _requested
    _requested = True
    if not _in_solver:
        raise KeyboardInterrupt


@contextmanager
def deferred() -> Iterator[None]:
    """Run a solve to its end even if an interrupt arrives; raise it right after."""
    global _in_solver
    _in_solver = True
    try:
        yield
    finally:
        _in_solver = False
    check()


def check() -> None:
    """Raise KeyboardInterrupt if an interrupt was requested (call between solves)."""
    if _requested:
        raise KeyboardInterrupt


@contextmanager
def handled() -> Iterator[None]:
    """Route SIGINT and SIGTERM to :func:`request` for the duration of the block."""
    global _requested
    _requested = False
    previous = {s: signal.signal(s, request) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    except SystemError as exc:
        # The handler's KeyboardInterrupt, raised while a C function ran Python code (NumPy reading
        # a CasADi matrix through its __array__), comes back as a SystemError caused by it.
        if _requested and isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        raise
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
