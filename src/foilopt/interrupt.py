"""Clean interrupts (Ctrl-C, SIGTERM) for long runs.

CasADi turns a KeyboardInterrupt raised inside Ipopt into a user-requested stop (and
prints a warning), so the signal alone would not end a sweep: the stopped solve would count as
a failed attempt, be retried, and the run would go on. So the handler is :func:`request`: outside
a solve it interrupts at once; inside one (:func:`deferred`) it only records the request, the
solve finishes (a fraction of a second), and :func:`check` raises right after it, before
anything is cached or written.

The command line installs it for SIGINT and SIGTERM (:func:`handled`); the public functions
that solve (``optimize``, ``pareto``, ``sweep``, ...) install it for SIGINT while they run
(:func:`clean`), so a notebook's interrupt takes the same path.
"""

from __future__ import annotations

import functools
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import ParamSpec, TypeVar

_requested = False
_in_solver = False

_P = ParamSpec("_P")
_R = TypeVar("_R")


def request(signum: int | None = None, frame: object = None) -> None:
    """Signal handler: remember the request; interrupt now unless a solve is running."""
    global _requested
    _requested = True
    if not _in_solver:
        raise KeyboardInterrupt


@contextmanager
def deferred() -> Iterator[None]:
    """Run a solve to its end even if an interrupt arrives; raise it right after (at the end of
    the outermost one, where they nest)."""
    global _in_solver
    outer = _in_solver
    _in_solver = True
    try:
        yield
    finally:
        _in_solver = outer
    if not outer:
        check()


def check() -> None:
    """Raise KeyboardInterrupt if an interrupt was requested (call between solves)."""
    if _requested:
        raise KeyboardInterrupt


@contextmanager
def handled(signals: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)) -> Iterator[None]:
    """Route ``signals`` to :func:`request` for the duration of the block.

    Inside a block that routes them already, or outside the main thread (where Python lets no
    handler be set), it changes nothing.
    """
    global _requested
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in signals}
    mine = [s for s, handler in previous.items() if handler is not request]
    if not mine:  # an enclosing block routes them: its request stays recorded
        yield
        return
    _requested = False
    for s in mine:
        signal.signal(s, request)
    try:
        yield
    except SystemError as exc:
        # The handler's KeyboardInterrupt, raised while a C function ran Python code (NumPy reading
        # a CasADi matrix through its __array__), comes back as a SystemError caused by it.
        if _requested and isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        raise
    finally:
        for s in mine:
            signal.signal(s, previous[s])
        _requested = False  # served: a later solve outside any block must not raise it again


def clean(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Decorate a public function that solves: Ctrl-C while it runs (in the main thread) raises
    KeyboardInterrupt after the solve it lands in, instead of stopping Ipopt, which would count
    as a failed attempt and be retried. SIGTERM is left to the caller's own handling."""

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with handled((signal.SIGINT,)):
            return fn(*args, **kwargs)

    return wrapper
