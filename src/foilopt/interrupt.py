"""Clean interrupts (Ctrl-C, SIGTERM) for long runs.

CasADi turns a KeyboardInterrupt raised inside Ipopt into a user-requested stop (and
prints a warning), so the signal alone would not end a sweep: the stopped solve would count as
a failed attempt, be retried, and the run would go on. So the handler is :func:`request`: outside
a solve it interrupts at once; inside one (:func:`deferred`) it only records the request, the
solve finishes (a fraction of a second), and :func:`check` raises right after it, before
anything is cached or written. A set of result files is renamed into place in such a block too,
so an interrupt never leaves it half replaced.

The command line installs it for SIGINT and SIGTERM (:func:`handled`); the public functions
that solve (``optimize``, ``pareto``, ``sweep``, ...) install it for SIGINT while they run
(:func:`clean`), so a notebook's interrupt takes the same path. Python runs signal handlers in
the main thread only, so all of this concerns the main thread: elsewhere these do nothing.

A worker process (:func:`worker_mode`) is stopped by its parent's SIGTERM: at once, or at the
end of the solve or rename it is in.
"""

from __future__ import annotations

import functools
import os
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import ParamSpec, TypeVar

_requested = False  # an interrupt arrived (and is not yet forgotten by the outermost handled block)
_taken = False  # ... and was raised as KeyboardInterrupt
_in_solver = False  # a deferred or held block runs: a request only records
_depth = 0  # handled blocks open (the main thread's)
_exit_on_request = False  # a worker process: a request ends the process instead of raising

#: The exit status of a worker stopped by a request (as a shell reports death by SIGTERM).
WORKER_STOPPED = 128 + signal.SIGTERM

_P = ParamSpec("_P")
_R = TypeVar("_R")


def request(signum: int | None = None, frame: object = None) -> None:
    """Signal handler: remember the request; interrupt now unless a solve is running."""
    global _requested
    _requested = True
    if not _in_solver:
        _take()


def _take() -> None:
    global _taken
    if _exit_on_request:
        os._exit(WORKER_STOPPED)
    _taken = True
    raise KeyboardInterrupt


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def held() -> Iterator[None]:
    """Record an interrupt during the block without raising it, even at its end (cleanup that must
    not be cut short, where the caller raises or checks afterwards). Blocks nest."""
    global _in_solver
    if not _main_thread():  # no handler runs elsewhere, and the flag is the main thread's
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
    """Run a solve (or a set of renames) to its end even if an interrupt arrives; take it right
    after (at the end of the outermost block, where they nest)."""
    outer = _in_solver
    with held():
        yield
    if not outer:
        check()


def check() -> None:
    """Take an interrupt that was requested (call between solves): KeyboardInterrupt, or in a
    worker process its end."""
    if _requested and _main_thread():
        _take()


def worker_mode() -> None:
    """In a new worker process: a request from now on ends the process (:data:`WORKER_STOPPED`),
    at once or at the end of the block it arrives in; and one recorded before the worker started
    (by the parent before the fork, or by the worker since, in the deferral it inherited) ends it
    now. The worker is one handled block that never closes: a public function its task calls
    neither forgets a request nor puts another SIGTERM handler in place."""
    global _exit_on_request, _in_solver, _depth
    _exit_on_request = True
    _in_solver, _depth = False, 1
    if _requested:
        os._exit(WORKER_STOPPED)


def _default(s: signal.Signals) -> object:
    return signal.default_int_handler if s == signal.SIGINT else signal.SIG_DFL


@contextmanager
def handled(
    signals: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM), owner: bool = False
) -> Iterator[None]:
    """Route ``signals`` to :func:`request` for the duration of the block, then put the caller's
    handlers back. An interrupt recorded but never taken in it (one that arrived while a cleanup
    was held, or while the handlers went back) is taken at the end of the outermost block, where
    its body ended normally.

    A signal that an enclosing block routes already is left to it (and so is a request it has
    recorded); so is one the caller ignores (a worker process), unless the block is the process's
    ``owner`` (the command line: a job started in the background ignores SIGINT, and ``kill -INT``
    still stops it), and one whose handler Python did not set (an embedding host's). Outside the
    main thread, where Python sets no handler, the block changes nothing.
    """
    global _requested, _taken, _depth
    if not _main_thread():
        yield
        return
    outermost = _depth == 0
    previous = {s: signal.getsignal(s) for s in signals}
    if outermost:  # a handler left by a block cut short: the caller's was Python's default
        previous = {s: _default(s) if h is request else h for s, h in previous.items()}
        _requested = _taken = False
    left = (request, None) if owner else (request, signal.SIG_IGN, None)
    mine = [s for s, handler in previous.items() if handler not in left]
    try:
        _depth += 1
        before = _requested
        with held():  # a signal between two installs is taken right after them
            for s in mine:
                signal.signal(s, request)
        if _requested and not before and not _in_solver:
            _take()
        yield
    except SystemError as exc:
        # The handler's KeyboardInterrupt, raised while a C function ran Python code (NumPy reading
        # a CasADi matrix through its __array__), comes back as a SystemError caused by it.
        if _requested and isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        raise
    finally:
        with held():  # not cut short between two restores
            _depth -= 1  # first: a signal after SIGINT's restore meets Python's handler, not a hold
            for s in mine:
                signal.signal(s, previous[s])
        untaken = _requested and not _taken
        if outermost:
            _requested = _taken = False  # a later solve outside any block must not take it again
    if untaken and outermost:  # the block ended normally, the interrupt not yet taken
        _take()


def clean(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Decorate a public function that solves: Ctrl-C while it runs (in the main thread) raises
    KeyboardInterrupt after the solve it lands in, instead of stopping Ipopt, which would count
    as a failed attempt and be retried. SIGTERM is left to the caller's own handling."""

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with handled((signal.SIGINT,)):
            return fn(*args, **kwargs)

    return wrapper
