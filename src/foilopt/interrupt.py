"""Clean interrupts (Ctrl-C, SIGTERM) for long runs.

CasADi turns a KeyboardInterrupt raised inside Ipopt into a user-requested stop (and
prints a warning), so the signal alone would not end a sweep: the stopped solve would count as
a failed attempt, be retried, and the run would go on. So the handler is :func:`request`: outside
a solve it interrupts at once; inside one (:func:`deferred`) it only records the request, the
solve finishes (a fraction of a second), and :func:`check` raises right after it, before
anything is cached or written.

The command line installs it for SIGINT and SIGTERM (:func:`handled`); the public functions
that solve (``optimize``, ``pareto``, ``sweep``, ...) install it for SIGINT while they run
(:func:`clean`), so a notebook's interrupt takes the same path. Python runs signal handlers in
the main thread only, so all of this concerns the main thread: elsewhere these do nothing.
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


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def held() -> Iterator[None]:
    """Record an interrupt during the block without raising it, even at its end (cleanup that must
    not be cut short, where the caller raises or checks afterwards). Blocks nest."""
    global _in_solver
    if not _main_thread():  # no handler runs here, and the flag is the main thread's
        yield
        return
    outer = _in_solver
    _in_solver = True
    try:
        yield
    finally:
        _in_solver = outer


@contextmanager
def deferred() -> Iterator[None]:
    """Run a solve to its end even if an interrupt arrives; raise it right after (at the end of
    the outermost one, where they nest)."""
    outer = _in_solver
    with held():
        yield
    if not outer:
        check()


def reset() -> None:
    """Forget any request and deferral (a new process forked from one in the middle of either)."""
    global _requested, _in_solver
    _requested = _in_solver = False


def check() -> None:
    """Raise KeyboardInterrupt if an interrupt was requested (call between solves)."""
    if _requested and _main_thread():
        raise KeyboardInterrupt


@contextmanager
def handled(signals: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)) -> Iterator[None]:
    """Route ``signals`` to :func:`request` for the duration of the block, then put the caller's
    handlers back.

    A signal that an enclosing block routes already is left to it (and so is a request it has
    recorded); so is one the caller ignores (a worker process, a job started in the background),
    and one whose handler Python did not set (an embedding host's). Outside the main thread, where
    Python sets no handler, the block changes nothing.
    """
    global _requested
    if not _main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in signals}
    nested = any(handler is request for handler in previous.values())
    mine = [s for s, handler in previous.items() if handler not in (request, signal.SIG_IGN, None)]
    if not nested:
        _requested = False
    try:
        before = _requested
        with held():  # a signal between two installs is taken right after them
            for s in mine:
                signal.signal(s, request)
        if _requested and not before:
            raise KeyboardInterrupt
        yield
    except SystemError as exc:
        # The handler's KeyboardInterrupt, raised while a C function ran Python code (NumPy reading
        # a CasADi matrix through its __array__), comes back as a SystemError caused by it.
        if _requested and isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        raise
    finally:
        served = _requested  # raised already (and perhaps caught inside the block)
        with held():  # not cut short between two restores
            for s in mine:
                signal.signal(s, previous[s])
        late = _requested and not served  # arrived while the handlers went back
        if not nested:
            _requested = False  # a later solve outside any block must not raise it again
    if late:  # the block ended normally, the interrupt not yet taken
        raise KeyboardInterrupt


def clean(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Decorate a public function that solves: Ctrl-C while it runs (in the main thread) raises
    KeyboardInterrupt after the solve it lands in, instead of stopping Ipopt, which would count
    as a failed attempt and be retried. SIGTERM is left to the caller's own handling."""

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with handled((signal.SIGINT,)):
            return fn(*args, **kwargs)

    return wrapper
