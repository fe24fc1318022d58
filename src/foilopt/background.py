"""Background workers: one process beside this one that computes while a chain solves on.

Two kinds use it, each with the same numbers as the work done in this process (the worker runs
the same code on the same numbers):

- the panel check (:class:`foilopt.ocp.panel_check.BackgroundPanel`), scoring each optimum
  while the chain solves its next point;
- the baseline search (:class:`foilopt.studies.ahead.BaselinesAhead`), searching every point's
  baseline before the chain reaches it.

A worker is a forked process where the platform forks safely (Linux), else a thread. It ends
with its parent however the parent ends; an interrupt is the parent's to handle. Where it dies
(killed, out of memory), its work is done in this process from then on, with a warning.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import time
import warnings
from collections.abc import Callable
from concurrent.futures import BrokenExecutor, Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path
from typing import Any, Self

from foilopt import interrupt

#: Whether a background worker runs in a forked process (else in a thread).
FORKS = sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


class BackgroundWorker:
    """One worker that runs tasks in the order submitted while the caller goes on: a forked
    process on Linux (a thread elsewhere). Use as a context manager: the worker stops on leaving
    it (on an interrupt or an error a process stops at once, or at the end of the solve it is in,
    :func:`stop_processes`; a thread finishes the task it is running).

    Parameters
    ----------
    executor : concurrent.futures.Executor, optional
        Where the tasks run (default: one worker, as above). It is shut down on leaving the context.
    """

    #: What the warning names when the worker dies, and what happens then.
    lost_message = "the background worker stopped: its work now runs in this process (the same numbers, later)"

    def __init__(self, executor: Executor | None = None) -> None:
        # A forked process where the platform forks safely (Linux): in a thread the worker's Python
        # loops hold the GIL against the solves'. Elsewhere a new process would re-import the
        # caller's script, which a script without a main guard does not survive: a thread.
        self._pool: Executor = executor or (forked_pool(1) if FORKS else ThreadPoolExecutor(max_workers=1))
        #: The worker died: every task since runs in this process.
        self.broken = False

    def _submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        """Start ``fn(*args)`` in the worker (here, at once, where it has died)."""
        if isinstance(self._pool, Here):  # computed here and now: no pool's lock to guard, an interrupt at once
            return self._pool.submit(fn, *args)
        if not self.broken:
            try:
                return unbroken(self._pool.submit, fn, *args)
            except BrokenExecutor:
                self._lost()
        return Here().submit(fn, *args)

    def result_of(self, future: Future, fn: Callable[..., Any], *args: Any) -> Any:
        """``future``'s result, or, where the worker died before it was in, ``fn(*args)`` computed here."""
        try:
            while True:  # short waits, an interrupt taken between them (see :func:`unbroken`)
                with interrupt.deferred():
                    try:
                        return future.result(timeout=WAIT)
                    except TimeoutError:
                        pass
        except BrokenExecutor:
            self._lost()
            return fn(*args)

    def _lost(self) -> None:
        # A worker that died with an interrupt requested was stopped by it: a SIGTERM to the whole
        # process group (``timeout``, ``kill -TERM -PGID``) ends the worker at once. The run stops
        # then; nothing is lost, nothing is computed here, and no warning joins its one line.
        interrupt.check()
        if not self.broken:
            self.broken = True
            warnings.warn(self.lost_message, RuntimeWarning, stacklevel=4)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        close(self._pool, stop=kind is not None)  # an interrupt or an error: now, not after its queue


#: How long :meth:`BackgroundWorker.result_of` waits at a time (s): an interrupt waits at most this.
WAIT = 0.05


def unbroken(call: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``call(*args, **kwargs)`` with an interrupt deferred to its end (:func:`foilopt.interrupt.deferred`).

    A Ctrl-C outside a solve raises KeyboardInterrupt at once, wherever the main thread is. Raised
    inside a pool's or a future's lock (a submit, a wait, ``done()``), it can leave the lock held,
    and the pool's manager thread then waits for it forever: the shutdown that follows hangs (seen
    once in CI, a background panel worker interrupted during a submit). Every call this process
    makes on a pool or a future goes through here, or defers the interrupt itself.
    """
    with interrupt.deferred():
        return call(*args, **kwargs)


class Here(Executor):
    """Runs each task as it is submitted, in this process (an error is raised there and then)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        done: Future = Future()
        done.set_result(fn(*args, **kwargs))
        return done


def forked_pool(workers: int) -> ProcessPoolExecutor:
    """``workers`` forked worker processes (Linux: :data:`FORKS`), each started by :func:`worker_start`."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"),
                               initializer=worker_start, initargs=(os.getpid(),))  # fmt: skip


def close(pool: Executor, stop: bool) -> None:
    """Shut ``pool`` down, its worker processes first stopped where ``stop`` (:func:`stop_processes`),
    with an interrupt held meanwhile: a second Ctrl-C must not cut the cleanup short (see
    :func:`unbroken`). Quick either way: the workers are stopped, or idle.

    Nothing in foilopt calls a pool future's ``cancel()``: stopped with a future so cancelled
    still queued, Python 3.11's process pool raises InvalidStateError in its manager thread, a
    traceback on stderr (CPython gh-107219; seen in CI after a sweep's SIGTERM landed in a build
    that had cancelled its chain's baseline searches). The shutdown's ``cancel_futures`` is safe:
    the manager thread cancels those itself, and drops them from its queue."""
    with interrupt.held():
        if stop:
            stop_processes(pool)
        pool.shutdown(wait=True, cancel_futures=True)


def stop_processes(pool: Executor, grace: float = 5.0) -> None:
    """Stop ``pool``'s worker processes (none where it is not a process pool): SIGTERM, which a
    worker takes at once or at the end of its solve or rename (:func:`worker_start`), then SIGKILL
    for any still alive ``grace`` seconds later."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # the pool's own, no other
    for proc in procs:
        proc.terminate()
    deadline = time.monotonic() + grace
    for proc in procs:
        # join() returns once the worker's sentinel closes, which an exiting worker does before it
        # has exited: is_alive() is then still true for a moment (longer on a loaded machine), and
        # a SIGKILL there would hit a worker that took the SIGTERM. Only one alive at the deadline is.
        while proc.is_alive() and time.monotonic() < deadline:
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                time.sleep(0.01)
        if proc.is_alive():
            proc.kill()
            proc.join(grace)


#: prctl(2)'s request for a signal when the parent dies (Linux).
_PR_SET_PDEATHSIG = 1


def worker_start(parent: int) -> None:
    """In a forked worker process: Ctrl-C is the parent's to handle (the terminal sends it to every
    process of the run); the parent's SIGTERM (``terminate()``) stops the worker at once, or at the
    end of the solve or rename it is in (:func:`foilopt.interrupt.worker_mode`), never half-way
    through a set of result files; and the worker ends with its parent even where the parent
    cannot stop it (killed, crashed), or it would hold the folder's lock and the terminal's output
    open."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, interrupt.request)
    interrupt.worker_mode()  # the fork copied the parent's state, forked inside a submit's deferral
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError, TypeError):  # no prctl: an orphan waits on its queue
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(0)


def cgroup_cpu_quota(root: Path = Path("/sys/fs/cgroup"), membership: Path = Path("/proc/self/cgroup")) -> float | None:
    """The CPUs this process's cgroup lets it use (its CPU quota over its period; the smallest one
    along the group's path up to ``root``), or None where none is set or none can be read.

    A container often sees every CPU of its host (``sched_getaffinity``) but may use only its quota:
    a second process beside this one would then share the same CPU time, not add to it. cgroup v2
    (``cpu.max``: "quota period", or "max period") and v1 (``cpu/cpu.cfs_quota_us``, -1 for none,
    over ``cpu.cfs_period_us``) are read; anything unreadable counts as no quota.
    """
    try:
        lines = membership.read_text().splitlines()
    except OSError:
        lines = []
    quotas = []
    for line in lines:
        _, controllers, path = (line.split(":", 2) + ["", ""])[:3]
        if controllers == "":  # v2: "0::/path"
            folder, files = root, ("cpu.max",)
        elif "cpu" in controllers.split(","):  # v1: "4:cpu,cpuacct:/path"
            folder, files = root / "cpu", ("cpu.cfs_quota_us", "cpu.cfs_period_us")
        else:
            continue
        group = folder / path.strip("/")
        for level in (group, *group.parents):
            with contextlib.suppress(OSError, ValueError):
                if len(files) == 1:
                    quota, period = (level / files[0]).read_text().split()[:2]
                else:
                    quota, period = ((level / name).read_text().strip() for name in files)
                if quota not in ("max", "-1") and float(period) > 0:
                    quotas.append(float(quota) / float(period))
            if level == folder:
                break
    return min(quotas, default=None)


def usable_cpus() -> float:
    """The CPUs this process may use: those it may run on (its affinity), at most its cgroup's CPU
    quota (:func:`cgroup_cpu_quota`)."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    quota = cgroup_cpu_quota()
    return float(cpus) if quota is None else min(float(cpus), quota)


def background_possible() -> bool:
    """Whether the default is a background process beside this one: on Linux (elsewhere it would be
    a thread, no faster where the worker's Python loops hold the GIL), two CPUs or more for this
    process (:func:`usable_cpus`: a container's quota counts), and this process not a worker itself
    (a front's chains on worker processes or a Dask cluster already keep the CPUs busy)."""
    return FORKS and usable_cpus() >= 2 and multiprocessing.parent_process() is None
