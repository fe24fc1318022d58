"""A chain's baselines searched ahead, in a background worker, while the chain solves.

Every point of a front or sweep starts with the search for its baseline, the best admissible
modified(beta) profile (:class:`foilopt.model.baseline.Baselines`): on paper-st04's 40-point
front without the mesh check that search is about a fifth of the time (0.42 s of 2.2 s). It
needs only the problem and the point's limits, all known before the chain starts, and the chain
needs a point's baseline only when it gets there. So when a chain reaches its first point not in
the cache, :meth:`BaselineWorker.ahead` hands the search of every point still to solve to one
background worker (:class:`foilopt.background.BackgroundWorker`), and the chain takes each result
when it reaches that point (:class:`BaselinesAhead`): a warm solve at N = 100 takes longer than a
search, so after the first point nothing waits.

The numbers are those of the search in this process, to the bit: the worker runs the same code
on the same numbers, and a search's result does not depend on what the beta families' caches held
before it (they keep pure functions of beta and scale). Where the worker dies, each point's
baseline is searched here when the chain reaches it, with a warning.
"""

from __future__ import annotations

from collections.abc import Iterable
from concurrent.futures import Future

from foilopt.background import BackgroundWorker
from foilopt.io.schema import Problem
from foilopt.model.baseline import Baseline, Baselines
from foilopt.model.limits import Limits
from foilopt.ocp.solve import baseline_floor, objective_name

#: In the process that runs :func:`search` (the worker): the beta families of the last problem
#: searched (a sweep's chains are other problems; one kept at a time bounds the memory).
_FAMILIES: dict[Problem, Baselines] = {}


def search(problem: Problem, limits: Limits, objective: str, min_ct: float | None) -> Baseline:
    """``Baselines(problem).best(limits, objective, min_ct)``, the families kept between calls."""
    if problem not in _FAMILIES:
        _FAMILIES.clear()
        _FAMILIES[problem] = Baselines(problem)
    return _FAMILIES[problem].best(limits, objective, min_ct)


class BaselineWorker(BackgroundWorker):
    """The worker that searches baselines ahead of the chains of one run (:meth:`ahead`)."""

    lost_message = (
        "the baseline search's background worker stopped: the baselines are now searched in this process "
        "(the same numbers, later)"
    )

    def ahead(self, problem: Problem, limits: Iterable[Limits]) -> BaselinesAhead:
        """Start the search for each of ``limits``, in order, as :meth:`Optimizer.solve` asks for it;
        returns what to set the chain's ``Optimizer.baselines`` to. Once the worker has died, nothing
        is started: each search is done here when the chain asks for it."""
        objective, min_ct = objective_name(problem), baseline_floor(problem)
        futures = {} if self.broken else {lim: self._submit(search, problem, lim, objective, min_ct) for lim in limits}
        return BaselinesAhead(self, problem, objective, min_ct, futures)

    def __exit__(self, kind, value, traceback) -> None:
        super().__exit__(kind, value, traceback)
        _FAMILIES.clear()  # where the worker was a thread, the families are this process's


class BaselinesAhead:
    """The baselines of a chain's points, searched by a :class:`BaselineWorker`: the interface of
    :class:`~foilopt.model.baseline.Baselines` (:meth:`best`), which the chain's
    :class:`~foilopt.ocp.solve.Optimizer` asks instead of its own. A search not started ahead
    (other limits, another objective) is done here."""

    def __init__(
        self,
        worker: BaselineWorker,
        problem: Problem,
        objective: str,
        min_ct: float | None,
        futures: dict[Limits, Future],
    ) -> None:
        self.worker, self.problem = worker, problem
        self._objective, self._min_ct, self._futures = objective, min_ct, futures
        self._here: Baselines | None = None

    def here(self, limits: Limits, objective: str = "ct", min_ct: float | None = None) -> Baseline:
        """The search in this process."""
        self._here = self._here or Baselines(self.problem)
        return self._here.best(limits, objective, min_ct)

    def best(self, limits: Limits, objective: str = "ct", min_ct: float | None = None) -> Baseline:
        """The best admissible member for ``limits`` (:meth:`Baselines.best`): the worker's, waited for."""
        future = self._futures.get(limits)
        if future is None or (objective, min_ct) != (self._objective, self._min_ct):
            return self.here(limits, objective, min_ct)
        return self.worker.result_of(future, self.here, limits, objective, min_ct)
