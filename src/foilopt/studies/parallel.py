"""One way to run independent tasks: in this process, in local worker processes, or on a Dask
cluster, behind the ``concurrent.futures`` interface (Dask's ``Client.get_executor()``).

Tasks take and return numbers only (CasADi objects do not pickle): each worker rebuilds its
solvers from the problem spec. ``pareto``, ``sweep`` and ``regenerate`` all run through
:func:`run_tasks`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from contextlib import contextmanager
from typing import Any

from foilopt.background import FORKS, WAIT, close, forked_pool, unbroken


@contextmanager
def executor(jobs: int = 1, scheduler: str | None = None) -> Iterator[Executor | None]:
    """A ``concurrent.futures`` executor: the Dask cluster at ``scheduler`` (``tcp://host:port``),
    else ``jobs`` local worker processes, else None (run in this process).

    On an interrupt or an error the local workers are stopped (finished work is already cached by
    the callers): at once, or at the end of the solve they are in, not of their whole task
    (:func:`foilopt.background.stop_processes`).
    """
    if scheduler:
        from distributed import Client

        with Client(scheduler, timeout="30s") as client:
            yield client.get_executor(pure=False)
        return
    if jobs <= 1:
        yield None
        return
    # Forked where that is safe (Linux), the workers ignore Ctrl-C (the terminal sends it to all of
    # them) and stop on terminate(): this process decides, as for the background workers. Elsewhere
    # (a fresh interpreter each) they keep Python's defaults.
    pool = forked_pool(jobs) if FORKS else ProcessPoolExecutor(max_workers=jobs)
    stop = True  # an interrupt, or a task's error that ends the run: no point finishing the others
    try:
        yield pool
        stop = False
    finally:
        close(pool, stop)


def run_tasks(
    fn: Callable[..., Any],
    tasks: Sequence[tuple],
    jobs: int = 1,
    scheduler: str | None = None,
    on_done: Callable[[int, Any], None] | None = None,
) -> list[Any]:
    """``[fn(*t) for t in tasks]``, run in parallel as :func:`executor` says; results in task order.

    ``on_done(i, result)`` is called as each task finishes (in completion order; tasks found done
    together, in task order).
    """
    results: list[Any] = [None] * len(tasks)
    with executor(jobs if len(tasks) > 1 else 1, scheduler) as pool:
        if pool is None:
            for i, args in enumerate(tasks):
                results[i] = fn(*args)
                if on_done:
                    on_done(i, results[i])
            return results
        # Every call on the pool or a future is unbroken (foilopt.background.unbroken): an interrupt
        # raised inside one's lock could leave it held, and the pool's shutdown would then hang.
        futures = {unbroken(pool.submit, fn, *args): i for i, args in enumerate(tasks)}
        pending = set(futures)
        while pending:  # short waits, an interrupt taken between them
            done, pending = unbroken(wait, pending, timeout=WAIT, return_when=FIRST_COMPLETED)
            for fut in sorted(done, key=futures.__getitem__):
                i = futures[fut]
                results[i] = unbroken(fut.result)
                if on_done:
                    on_done(i, results[i])
    return results
