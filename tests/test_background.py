"""A Ctrl-C never cuts a background worker's pool or future calls short (foilopt.background): it
is taken right after them. Raised inside their locks it could leave one held, and the pool's
shutdown then hung (seen once in CI: a panel worker interrupted during a submit)."""

from __future__ import annotations

from concurrent.futures import Executor, Future

import pytest

from foilopt import interrupt
from foilopt.background import BackgroundWorker, unbroken


@pytest.fixture(autouse=True)
def no_request_left(monkeypatch):
    monkeypatch.setattr(interrupt, "_requested", False)
    monkeypatch.setattr(interrupt, "_in_solver", False)


class CtrlCDuringSubmit(Executor):
    """A pool whose submit is interrupted half-way (the handler runs as a signal would)."""

    def __init__(self) -> None:
        self.finished = False

    def submit(self, fn, /, *args, **kwargs) -> Future:
        interrupt.request()  # raises at once where nothing defers it
        self.finished = True
        done: Future = Future()
        done.set_result(None)
        return done


class CtrlCDuringWait(Future):
    """A future whose wait is interrupted, inside its lock."""

    finished = False

    def result(self, timeout=None):
        with self._condition:
            interrupt.request()
            self.finished = True
        raise TimeoutError


def test_an_interrupt_during_a_submit_is_taken_after_it():
    pool = CtrlCDuringSubmit()
    with pytest.raises(KeyboardInterrupt):
        BackgroundWorker(pool)._submit(print)
    assert pool.finished


def test_an_interrupt_during_a_wait_is_taken_after_it_with_the_lock_free():
    future = CtrlCDuringWait()
    with pytest.raises(KeyboardInterrupt):
        BackgroundWorker(CtrlCDuringSubmit()).result_of(future, print)
    assert future.finished and future._condition.acquire(blocking=False)  # not left held


def test_unbroken_defers_an_interrupt_to_the_end_of_its_call():
    done = []
    with pytest.raises(KeyboardInterrupt):
        unbroken(lambda: (interrupt.request(), done.append(1)))
    assert done == [1]
    with pytest.raises(KeyboardInterrupt):  # without it, the request cuts the call short
        (interrupt.request(), done.append(2))
    assert done == [1]
