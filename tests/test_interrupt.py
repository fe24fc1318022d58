"""A Ctrl-C ends a run cleanly wherever it lands (foilopt.interrupt): after the solve it lands in,
never inside a pool's or a future's lock, and through the Python API as through the command line.

Without foilopt's handler, a Ctrl-C inside Ipopt is swallowed: CasADi turns the KeyboardInterrupt
into a user-requested stop, the chain counts a failed attempt and retries it, and the front runs
on to its end (seen in a script calling ``foilopt.pareto``, as a notebook would).
"""

from __future__ import annotations

import os
import signal
from concurrent.futures import Executor, Future
from contextlib import contextmanager

import pytest

import foilopt
from foilopt import interrupt
from foilopt.ocp.ipopt import IpoptSolver
from foilopt.studies import parallel

SPEC = {"solver": {"intervals": 24}, "panel": {"rescore": False}}


@pytest.fixture(autouse=True)
def no_request_left(monkeypatch):
    monkeypatch.setattr(interrupt, "_requested", False)
    monkeypatch.setattr(interrupt, "_in_solver", False)


@pytest.fixture
def ctrl_c_in_first_solve(monkeypatch):
    """Every Ipopt solve made from now on receives a real SIGINT just before Ipopt starts, the first
    one only; ``finished`` counts the solves that then ran to their end."""
    state = {"sent": False, "finished": 0}
    original = IpoptSolver.function

    class Interrupted:
        def __init__(self, solver):
            self.solver = solver

        def __call__(self, **args):
            if not state["sent"]:
                state["sent"] = True
                os.kill(os.getpid(), signal.SIGINT)  # Python runs the handler at its next instruction
            out = self.solver(**args)
            state["finished"] += 1
            return out

        def stats(self):
            return self.solver.stats()

    monkeypatch.setattr(IpoptSolver, "function", lambda self, *a, **k: Interrupted(original(self, *a, **k)))
    return state


@pytest.mark.parametrize("call", ["pareto", "optimize"])
def test_a_ctrl_c_in_a_solve_of_the_python_api_ends_the_call_after_that_solve(call, tmp_path, ctrl_c_in_first_solve):
    """The solve it lands in runs to its end, then KeyboardInterrupt: nothing cached, the caller's
    handler back in place, and no request left over to stop the next call."""
    problem = foilopt.Problem.from_dict(SPEC)
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        if call == "pareto":
            foilopt.pareto(problem, points=3, cache_dir=str(tmp_path), mesh_check=False, background_baselines=False)
        else:
            foilopt.optimize(problem)
    assert ctrl_c_in_first_solve["finished"] == 1  # not cut short, and no solve after it
    assert not list(tmp_path.rglob("*.npz"))
    assert signal.getsignal(signal.SIGINT) is before
    assert not interrupt._requested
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


def test_a_handler_inside_a_handler_keeps_the_outer_request():
    """The command line routes SIGINT and SIGTERM; the API function it calls routes SIGINT again: the
    inner block must neither reset a request nor put the caller's handler back."""
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt), interrupt.handled():
        with interrupt.deferred():
            interrupt.request()  # recorded by the outer block
            with interrupt.handled((signal.SIGINT,)):
                assert signal.getsignal(signal.SIGINT) is interrupt.request
            assert interrupt._requested
    assert signal.getsignal(signal.SIGINT) is before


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
