"""A Ctrl-C ends a run cleanly wherever it lands (foilopt.interrupt): after the solve it lands in,
never inside a pool's or a future's lock, and through the Python API as through the command line.

Without foilopt's handler, a Ctrl-C inside Ipopt is swallowed: CasADi turns the KeyboardInterrupt
into a user-requested stop, the chain counts a failed attempt and retries it, and the front runs
on to its end (seen in a script calling ``foilopt.pareto``, as a notebook would).
"""

from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import Executor, Future
from contextlib import contextmanager
from pathlib import Path

import casadi as ca
import pytest

import foilopt
from foilopt import interrupt
from foilopt.studies import parallel

SPEC = {"solver": {"intervals": 24}, "panel": {"rescore": False}}


@pytest.fixture(autouse=True)
def no_request_left(monkeypatch):
    for name, value in (("_requested", False), ("_taken", False), ("_in_solver", False), ("_depth", 0),
                        ("_exit_on_request", False)):  # fmt: skip
        monkeypatch.setattr(interrupt, name, value)


@pytest.fixture
def python_sigint():
    """Ctrl-C takes Python's default action during the test, as in a script or a notebook (pytest's
    workers may ignore it, and an ignored signal is left ignored)."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


class CtrlCAtFirstIteration(ca.Callback):
    """An Ipopt iteration callback that sends this process a real SIGINT at the first iteration of
    the first solve: the signal arrives while Ipopt runs, as a Ctrl-C mostly does."""

    def __init__(self, nx: int, ng: int, n_p: int, state: dict) -> None:
        ca.Callback.__init__(self)
        self.sizes = {"f": 1, "x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": n_p}
        self.state = state
        self.construct("ctrl_c", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = self.sizes.get(ca.nlpsol_out(i), 0)
        return ca.Sparsity.dense(n) if n else ca.Sparsity(0, 0)

    def eval(self, arg):
        self.state["iterations"] += 1
        if not self.state["sent"]:
            self.state["sent"] = True
            os.kill(os.getpid(), signal.SIGINT)
        return [0]


@pytest.fixture
def ctrl_c_inside_ipopt(monkeypatch, python_sigint):
    """Every Ipopt solver built from now on gets :class:`CtrlCAtFirstIteration`."""
    state = {"sent": False, "iterations": 0}
    made = []  # the callbacks must outlive their solvers
    real = ca.nlpsol

    def nlpsol(name, plugin, nlp, opts):
        made.append(CtrlCAtFirstIteration(nlp["x"].numel(), nlp["g"].numel(), nlp["p"].numel(), state))
        return real(name, plugin, nlp, {**opts, "iteration_callback": made[-1]})

    monkeypatch.setattr(ca, "nlpsol", nlpsol)
    return state


@pytest.mark.parametrize("call", ["pareto", "optimize"])
def test_a_ctrl_c_inside_ipopt_through_the_python_api_ends_the_call_after_that_solve(
    call, tmp_path, ctrl_c_inside_ipopt
):
    """KeyboardInterrupt, once the solve it landed in has run to its end: nothing cached, Python's
    handler back in place, and no request left over to stop the next call. Without foilopt's
    handler CasADi stopped that solve instead: ``pareto`` then reported that no admissible cycle
    exists (its first solve is the minimum-peak NLP), or, later in a front, retried and ran on."""
    problem = foilopt.Problem.from_dict(SPEC)
    with pytest.raises(KeyboardInterrupt):
        if call == "pareto":
            foilopt.pareto(problem, points=3, cache_dir=str(tmp_path), mesh_check=False, background_baselines=False)
        else:
            foilopt.optimize(problem)
    assert ctrl_c_inside_ipopt["sent"] and ctrl_c_inside_ipopt["iterations"] > 1  # Ipopt went on after it
    assert not list(tmp_path.rglob("*.npz"))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    interrupt.check()  # nothing left to raise
    assert foilopt.optimize(problem).has_numbers  # the next call is not stopped


def test_deferrals_nest_and_the_outermost_raises():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            with interrupt.deferred():
                interrupt.request()
            done.append("inner ended")  # the inner block did not raise
            interrupt.request()  # still deferred
            done.append("outer ran on")
    assert done == ["inner ended", "outer ran on"]


@pytest.mark.parametrize("inner", [(signal.SIGINT,), (signal.SIGINT, signal.SIGTERM)], ids=["same", "more"])
def test_a_handler_inside_a_handler_keeps_the_outer_request(python_sigint, inner):
    """The command line routes SIGINT and SIGTERM and the API function it calls routes SIGINT again;
    an API function routing SIGINT may call code that routes both: the inner block must neither
    forget a request nor put the caller's handler back."""
    before = signal.getsignal(signal.SIGINT)
    reached = []
    with pytest.raises(KeyboardInterrupt), interrupt.handled((signal.SIGINT,)):
        with interrupt.deferred():
            interrupt.request()  # recorded by the outer block
            with interrupt.handled(inner):
                assert signal.getsignal(signal.SIGINT) is interrupt.request
            reached.append("the inner block ended without raising")
            assert signal.getsignal(signal.SIGINT) is interrupt.request
        reached.append("not here: the outer deferral takes it")
    assert reached == ["the inner block ended without raising"]
    assert signal.getsignal(signal.SIGINT) is before


def test_an_interrupt_recorded_but_never_taken_is_taken_when_the_block_ends():
    """One that arrives while a cleanup is held (a pool's shutdown) and nothing checks after it."""
    with pytest.raises(KeyboardInterrupt), interrupt.handled((signal.SIGTERM,)):
        with interrupt.held():
            interrupt.request()
    interrupt.check()  # taken: none left over


def test_a_handler_left_behind_by_a_block_cut_short_is_replaced_by_python_s(python_sigint):
    """Were a block ever cut short between its install and its restore (a signal in a window of a few
    instructions), the next call must neither stop at once nor keep foilopt's handler after it."""
    signal.signal(signal.SIGINT, interrupt.request)
    interrupt._requested = True  # the request that cut it short
    with interrupt.handled((signal.SIGINT,)):
        interrupt.check()  # forgotten: a new call
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_deferral_in_another_thread_leaves_the_main_thread_s_alone():
    """Only the main thread runs signal handlers: a thread's solve ending while the main thread's
    still runs must not leave the main thread deferring for good."""
    inside, leave = threading.Event(), threading.Event()

    def solve_in_a_thread():
        with interrupt.deferred():
            inside.set()
            leave.wait(5)

    thread = threading.Thread(target=solve_in_a_thread)
    with interrupt.deferred():
        thread.start()
        inside.wait(5)
    leave.set()
    thread.join(5)
    with pytest.raises(KeyboardInterrupt):  # not deferred any more
        interrupt.request()


def _in_a_worker(marker: str, block: str) -> None:
    from foilopt.background import worker_start

    worker_start(os.getppid())
    if block != "outside":
        with interrupt.deferred():  # a solve, or a set of renames
            time.sleep(1.0)
            if block == "with a public call":  # a decorated function inside the block's task
                with interrupt.handled((signal.SIGINT,)):
                    pass
            Path(marker).write_text("the block ran to its end")
    time.sleep(30)


@pytest.mark.parametrize("block", ["in a block", "with a public call", "outside"])
def test_a_worker_stops_on_its_parent_s_sigterm_at_the_end_of_the_block_it_is_in(tmp_path, block):
    import multiprocessing

    marker = tmp_path / "marker"
    proc = multiprocessing.get_context("fork").Process(target=_in_a_worker, args=(str(marker), block))
    proc.start()
    time.sleep(0.3)
    proc.terminate()
    proc.join(15)  # still running after it (the 30 s after the block): exitcode None
    assert proc.exitcode == interrupt.WORKER_STOPPED
    assert marker.exists() == (block != "outside")


def _started_after_a_request(marker: str) -> None:
    from foilopt.background import worker_start

    worker_start(os.getppid())
    Path(marker).write_text("ran on")


def test_a_worker_forked_after_a_request_ends_at_its_start(tmp_path):
    """A request recorded before the fork (a Ctrl-C during the submit that forks it) is the worker's
    too: it stops at once instead of running its task."""
    import multiprocessing

    marker = tmp_path / "marker"
    interrupt._requested = True
    proc = multiprocessing.get_context("fork").Process(target=_started_after_a_request, args=(str(marker),))
    proc.start()
    interrupt._requested = False
    proc.join(15)
    assert proc.exitcode == interrupt.WORKER_STOPPED and not marker.exists()


def _deaf_to_sigterm(ready: str) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    Path(ready).write_text("deaf")
    time.sleep(30)


def test_a_worker_that_does_not_stop_is_killed_after_the_grace(tmp_path, sigkills):
    """A worker that ignores SIGTERM is SIGKILLed after the grace, and the ``sigkills`` record (which
    the at-once tests assert empty) sees it."""
    from concurrent.futures import ProcessPoolExecutor

    from foilopt.background import stop_processes

    ready = tmp_path / "ready"
    pool = ProcessPoolExecutor(max_workers=1)
    pool.submit(_deaf_to_sigterm, str(ready))
    deadline = time.monotonic() + 30
    while not ready.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert ready.exists()
    (proc,) = pool._processes.values()
    stop_processes(pool, grace=0.5)
    assert proc.exitcode == -signal.SIGKILL  # not the SIGTERM, which it ignores
    assert sigkills == [proc.pid]
    pool.shutdown(wait=True, cancel_futures=True)


def _held_for_30_s(value: int) -> int:
    time.sleep(30)
    return value


def test_a_worker_stopped_by_the_run_s_own_interrupt_is_not_lost():
    """A SIGTERM to the whole process group (``timeout``, ``kill -TERM -PGID``) ends the background
    worker at once and records an interrupt here. The worker's death is then the run's stop: its
    task is not computed here and no 'worker stopped' warning joins the interrupted line (a
    reviewer's ``timeout -s TERM 5 foilopt pareto ...`` printed one, from an interrupted chain
    collecting its panel scores)."""
    import warnings

    from foilopt.background import FORKS, BackgroundWorker, unbroken

    if not FORKS:
        pytest.skip("the background worker is a thread here")
    computed: list[str] = []
    with warnings.catch_warnings(record=True) as warned, pytest.raises(KeyboardInterrupt):
        warnings.simplefilter("always")
        with BackgroundWorker() as worker:
            future = worker._submit(_held_for_30_s, 1)
            (proc,) = worker._pool._processes.values()
            proc.terminate()  # the worker's share of the group's SIGTERM: it ends at once
            deadline = time.monotonic() + 10
            while not unbroken(future.done) and time.monotonic() < deadline:
                time.sleep(0.02)
            assert unbroken(future.done)  # failed: the pool is broken
            with interrupt.held():
                interrupt.request()  # this process's share, recorded while it waits (a deferral)
            worker.result_of(future, computed.append, "here")
    assert computed == []
    assert not [w for w in warned if issubclass(w.category, RuntimeWarning)]


class CtrlCInSubmit(Executor):
    """A pool whose submit is interrupted half-way, inside its lock (the handler runs as a signal
    would); its futures are done at once."""

    def __init__(self) -> None:
        self.submitted = 0

    def submit(self, fn, /, *args, **kwargs) -> Future:
        interrupt.request()  # raises at once where nothing defers it
        self.submitted += 1
        done: Future = Future()
        done.set_result(fn(*args, **kwargs))
        return done


def test_an_interrupt_in_a_worker_pools_submit_is_taken_after_it(monkeypatch):
    pool = CtrlCInSubmit()

    @contextmanager
    def executor(jobs, scheduler):
        yield pool

    monkeypatch.setattr(parallel, "executor", executor)
    with pytest.raises(KeyboardInterrupt):
        parallel.run_tasks(abs, [(-1,), (-2,)], jobs=2)
    assert pool.submitted == 1  # the first submit finished; the interrupt came right after it


def test_an_interrupt_in_a_worker_pools_wait_is_taken_after_it(monkeypatch):
    real_wait = parallel.wait
    waits = []

    def interrupted_wait(futures, **kwargs):
        interrupt.request()
        waits.append(1)
        return real_wait(futures, **kwargs)

    class AtOnce(Executor):
        def submit(self, fn, /, *args, **kwargs) -> Future:
            done: Future = Future()
            done.set_result(fn(*args, **kwargs))
            return done

    @contextmanager
    def executor(jobs, scheduler):
        yield AtOnce()

    monkeypatch.setattr(parallel, "executor", executor)
    monkeypatch.setattr(parallel, "wait", interrupted_wait)
    seen = []
    with pytest.raises(KeyboardInterrupt):
        parallel.run_tasks(abs, [(-1,), (-2,)], jobs=2, on_done=lambda i, r: seen.append(r))
    assert waits == [1] and seen == []  # the wait finished; nothing was handed on after the interrupt


def test_a_real_pool_still_runs_its_tasks_in_order():
    assert parallel.run_tasks(pow, [(2, k) for k in range(6)], jobs=2) == [2**k for k in range(6)]


def _work_for_half_a_minute() -> None:
    time.sleep(30)  # between solves: a worker takes a stop here at once


def test_an_interrupt_stops_the_worker_pool_at_once_not_after_its_tasks(python_sigint, sigkills):
    """``terminate()`` stops a pool worker between its solves at once: the worker neither inherits
    the parent's handler nor its deferral (the pool forks its workers inside a deferred submit).
    Not the SIGKILL after the 5 s grace either (none is sent), nor the task's end (the bound is
    half a task, far from both outcomes: a behaviour, not a speed target)."""
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt), interrupt.handled():
            timer.start()
            parallel.run_tasks(_work_for_half_a_minute, [(), (), ()], jobs=2)
    finally:
        timer.cancel()
    assert time.perf_counter() - start < 15  # not a task's 30 s
    assert sigkills == []  # every worker took the SIGTERM


def _fail_or_solve(fail: bool) -> None:
    if fail:
        raise ArithmeticError("a task's error")
    _work_for_half_a_minute()


def test_a_task_s_error_stops_the_other_workers_at_once(sigkills):
    """The error ends the run: the other worker's half-minute task is not waited for, and the
    worker takes the SIGTERM (no SIGKILL after the grace)."""
    start = time.perf_counter()
    with pytest.raises(ArithmeticError, match="a task's error"):
        parallel.run_tasks(_fail_or_solve, [(False,), (True,)], jobs=2)
    assert time.perf_counter() - start < 15  # not the other task's 30 s
    assert sigkills == []


def test_a_held_block_records_an_interrupt_and_leaves_it_to_the_caller():
    with interrupt.held():
        with interrupt.held():
            interrupt.request()
        interrupt.request()  # the outer block still holds it
    assert interrupt._requested
    with pytest.raises(KeyboardInterrupt):
        interrupt.check()


def test_an_ignored_signal_stays_ignored():
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupt.handled():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) is interrupt.request  # the other one routed
    finally:
        signal.signal(signal.SIGINT, before)


def test_an_interrupt_caught_inside_the_block_is_not_raised_again_when_it_ends():
    """The block's own code took it (a test's pytest.raises, a caller's except): leaving the block
    must not raise it a second time."""
    with interrupt.handled((signal.SIGTERM,)):
        with pytest.raises(KeyboardInterrupt), interrupt.deferred():
            interrupt.request()
    interrupt.check()  # and none is left over


def test_the_command_line_takes_sigint_even_where_its_shell_ignores_it():
    """A job started in the background (``foilopt sweep ... &`` in a script) starts with SIGINT
    ignored; ``kill -INT`` must still stop it cleanly. An API call leaves it ignored."""
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupt.handled(owner=True):
            assert signal.getsignal(signal.SIGINT) is interrupt.request
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)
