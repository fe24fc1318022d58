"""The baselines searched ahead in a background worker (foilopt.studies.ahead): the same rows as
the search in this process, the searches really done in the worker, only the points still to
solve searched, and a dead worker's searches done here."""

from __future__ import annotations

import threading
import time
from concurrent.futures import Executor, Future

import pandas as pd
import pytest

import foilopt
from foilopt import background
from foilopt.model.baseline import Baselines
from foilopt.studies import ahead as ahead_module
from foilopt.studies import chains
from foilopt.studies.ahead import BaselineWorker
from foilopt.studies.chains import Chain, run_chain

from .conftest import ROOT, kill_once

SPEC = {"solver": {"intervals": 24}, "panel": {"rescore": False}}
LIMITS = (4.0, 3.0, 2.0, 1.2, 0.9)


def _chain(**kw) -> Chain:
    spec = foilopt.Problem.from_dict(SPEC).to_dict()
    return Chain(spec=spec, channel="heave", limits=LIMITS, mesh_check=False, **kw)


def _table(rows: list[dict]) -> str:
    return pd.DataFrame(rows).drop(columns="solve_time").to_csv()


class Recording(Executor):
    """Runs each task when submitted, here, and records the limits it was given."""

    def __init__(self) -> None:
        self.limits: list[float] = []

    def submit(self, fn, /, *args, **kwargs) -> Future:
        self.limits.append(args[1].heave_accel)
        done: Future = Future()
        done.set_result(fn(*args, **kwargs))
        return done


@pytest.fixture
def searches_here(monkeypatch):
    """The limits of every baseline search this process runs (a forked worker's are not seen)."""
    calls = []
    real = Baselines.best

    def counted(self, *args, **kwargs):
        calls.append(args[0])
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Baselines, "best", counted)
    return calls


def _rig_chain() -> Chain:
    """A front against the heave actuator's force: the baselines' search over amplitude scales
    under a load limit (``BetaFamily._largest_load_scale``)."""
    from foilopt.studies.pareto import front_limits

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-rig.toml").replace(intervals=24, rescore=False)
    limits, _ = front_limits(problem, "heave_force", 4)
    return Chain(spec=problem.to_dict(), channel="heave_force", limits=tuple(limits), mesh_check=False)


def _free_chain() -> Chain:
    """Free mode: both prescribed beta families searched, the better one kept."""
    free = {"motion": {"kinematics": "free"}, "limits": {"heave_accel_ratio": 1.0, "pitch_accel_ratio": 1.5}}
    spec = foilopt.Problem.from_dict({**SPEC, **free}).to_dict()
    return Chain(spec=spec, channel="heave", limits=LIMITS[:3], mesh_check=False)


@pytest.mark.parametrize("make", [_chain, _rig_chain, _free_chain], ids=["heave", "heave_force", "free"])
def test_baselines_searched_ahead_give_the_inline_rows(searches_here, make):
    """Bit for bit, timings aside; and with the worker a forked process, no point's search ran in
    this process (so the worker, not a fallback, made the rows)."""
    if not background.FORKS:
        pytest.skip("the background worker is a thread here")
    chain = make()
    inline = run_chain(chain)
    assert len(searches_here) >= len(chain.limits)
    searches_here.clear()
    with BaselineWorker() as worker:
        ahead = run_chain(chain, baseline_worker=worker)
    assert searches_here == []
    assert _table(ahead) == _table(inline)


@pytest.mark.parametrize("tight_first", [False, True])
def test_only_the_points_still_to_solve_are_searched_in_the_order_solved(tmp_path, tight_first):
    """A chain resumed from a cache holding its first two points (in the order solved) hands the
    worker the other three, in the order the forward pass reaches them."""
    spec = {**SPEC, "solver": {**SPEC["solver"], "front_order": "tight_first" if tight_first else "loose_first"}}
    chain = Chain(spec=foilopt.Problem.from_dict(spec).to_dict(), channel="heave", limits=LIMITS, mesh_check=False)
    order = list(chain.order())
    full = run_chain(chain, cache_dir=str(tmp_path))
    for i in order[2:]:  # keep the first two solved
        (tmp_path / f"{chain.point_key(i)}.npz").unlink()
    recorded = Recording()
    with BaselineWorker(recorded) as worker:
        resumed = run_chain(chain, cache_dir=str(tmp_path), baseline_worker=worker)
    assert recorded.limits == [LIMITS[i] for i in order[2:]]
    assert _table(resumed) == _table(full)


SEARCH = ahead_module.search


def held_after_the_first(problem, limits, objective, min_ct):
    """The worker's search, but every point's after the first held (until the worker is killed)."""
    if limits.heave_accel != LIMITS[0]:
        time.sleep(120)
    return SEARCH(problem, limits, objective, min_ct)


def test_a_dead_baseline_worker_hands_the_searches_to_this_process(monkeypatch, searches_here):
    """The worker killed after the first point, its other searches unfinished: those run here,
    with a warning, and the rows are the inline ones."""
    if not background.FORKS:
        pytest.skip("the background worker is a thread here")
    inline = run_chain(_chain())
    searches_here.clear()
    killed: list[int] = []
    monkeypatch.setattr(ahead_module, "search", held_after_the_first)
    with BaselineWorker() as worker, pytest.warns(RuntimeWarning, match="baseline search's background worker stopped"):
        rows = run_chain(_chain(), baseline_worker=worker, on_point=kill_once(worker, killed))
    assert killed and worker.broken
    assert [lim.heave_accel for lim in searches_here] == list(LIMITS[1:])  # the first came from the worker
    assert _table(rows) == _table(inline)


def test_after_the_worker_died_each_search_waits_for_its_point(searches_here):
    """Once the worker is broken, a later chain's searches are not all run here at once (one that
    raised would stop the chain before its first point): each runs when the chain asks for it."""
    from foilopt.model.evaluate import reference_of
    from foilopt.model.limits import resolve_limits

    problem = foilopt.Problem.from_dict(SPEC)
    limits = [resolve_limits(problem, reference_of(problem)).with_(heave_accel=a) for a in LIMITS[:2]]
    recorded = Recording()
    with BaselineWorker(recorded) as worker:
        worker.broken = True
        ahead = worker.ahead(problem, limits)
        assert recorded.limits == [] and searches_here == []
        found = ahead.best(limits[1], "ct", None)
    assert [lim.heave_accel for lim in searches_here] == [LIMITS[1]]
    assert found == Baselines(problem).best(limits[1], "ct", None)


def test_fronts_and_sweeps_search_baselines_ahead_where_no_panel_worker_runs(monkeypatch):
    """``run_chains`` in one process hands its chains a baseline worker where a second CPU is
    free and the panel check is not in the background (its worker is then the bottleneck); none
    where the caller says no, or where no second CPU is free."""
    seen = []

    def fake(c, cache_dir, on_point=None, panel=None, baseline_worker=None):
        seen.append((panel is not None, baseline_worker is not None))
        return []

    monkeypatch.setattr(chains, "run_chain", fake)
    monkeypatch.setattr(chains, "background_possible", lambda: True)
    chains.run_chains([_chain(rescore=(True,) * 5)])  # the panel in the background: the search here
    chains.run_chains([_chain()])
    chains.run_chains([_chain()], background_baselines=False)
    monkeypatch.setattr(chains, "background_possible", lambda: False)
    chains.run_chains([_chain()])
    chains.run_chains([_chain()], background_baselines=True)
    assert seen == [(True, False), (False, True), (False, False), (False, False), (False, True)]


def test_pareto_checks_the_background_baselines_flag():
    with pytest.raises(TypeError, match="background_baselines = 'no': expected True, False or None"):
        foilopt.pareto(foilopt.Problem.from_dict(SPEC), limits=[3.0], background_baselines="no")


def held(problem, limits, objective, min_ct):
    """The worker's search, held (until the worker is stopped)."""
    time.sleep(120)
    return SEARCH(problem, limits, objective, min_ct)


def test_an_interrupted_build_stops_the_worker_without_a_traceback(monkeypatch, capfd, sigkills):
    """A SIGTERM landing in a chain's build, its 5 baseline searches queued in the worker: the
    worker is stopped at once, and its pool's manager thread raises nothing (in CI it printed an
    InvalidStateError traceback, the chain's searches having been cancelled before the stop)."""
    if not background.FORKS:
        pytest.skip("the background worker is a thread here")
    errors: list[str] = []
    monkeypatch.setattr(threading, "excepthook", lambda args: errors.append(args.exc_type.__name__))
    monkeypatch.setattr(ahead_module, "search", held)

    def interrupted(*args, **kwargs):
        time.sleep(0.3)  # the worker has taken its first search
        raise KeyboardInterrupt

    monkeypatch.setattr(chains, "Optimizer", interrupted)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt), BaselineWorker() as worker:
        run_chain(_chain(), baseline_worker=worker)
    # stopped, not waited for: a search takes 120 s (a bound far from both, not a speed target),
    # and by the SIGTERM, not the SIGKILL after the 5 s grace
    assert time.monotonic() - start < 30.0 and sigkills == []
    assert errors == []  # the check Python 3.11 needs (CPython gh-107219 fixed it in later versions)
    assert capfd.readouterr().err == ""  # nothing from the worker either
