"""Continuation chains: a list of limits solved loose to tight (or tight to loose, ``[solver]
front_order``), each point warm-started from its neighbour, each finished point cached
(:mod:`foilopt.io.cache`); then a backward pass: a point that a tighter one beats is re-solved from
that point's cycle (:func:`worth_re_solving`), and one a mesh-checked tighter point still beats is
flagged (:func:`beaten_by`).

A chain is described by numbers only (the problem as a dict, the limit values), so it can be
shipped to any worker (:mod:`foilopt.studies.parallel`): each worker rebuilds its NLPs from the
spec (CasADi objects do not pickle).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext, suppress
from dataclasses import dataclass
from typing import Any

import numpy as np

from foilopt import interrupt
from foilopt.background import background_possible
from foilopt.io.cache import PointCache, cache_key
from foilopt.io.results import remove_stale_temporaries
from foilopt.io.schema import Problem, ProblemError, bad_value
from foilopt.model.evaluate import reference_of
from foilopt.model.limits import LIMIT_UNITS, Limits, resolve_limits, with_limits
from foilopt.ocp.ipopt import NLPResult
from foilopt.ocp.panel_check import BackgroundPanel, Pending
from foilopt.ocp.quality import mesh_tolerance_abs
from foilopt.ocp.solution import MESH_CHECKED, WITH_NUMBERS, MeshSolve, Solution
from foilopt.ocp.solve import Optimizer, objective_name
from foilopt.progress import bar
from foilopt.studies.ahead import BaselineWorker
from foilopt.studies.parallel import run_tasks
from foilopt.studies.swept import limit_name, reference_peak, swept

#: Between the notes of a point in its table's ``notes`` column (a note has semicolons of its own).
NOTE_SEPARATOR = " | "
#: Columns of a front's table, in order.
FRONT_COLUMNS = (
    "limit", "limit_ratio", "status", "ct", "cp", "efficiency", "intervals", "achieved_strouhal", "max_alpha_eff_deg",
    "peak_heave_force", "peak_pitch_torque",
    "baseline_profile", "baseline_beta", "baseline_scale", "baseline_ct", "baseline_efficiency", "gain",
    "ct_panel", "efficiency_panel", "baseline_ct_panel", "gain_panel", "confirmed",
    "slope", "converged", "mesh_change", "iterations", "solve_time", "solver", "attempts",
    "restarted_from", "beaten_by", "message", "notes",
)  # fmt: skip
#: The columns a backward re-solve that replaces a point adds the point's own to (what it cost counts too).
SUMMED = ("attempts", "iterations", "solve_time")
#: Statuses a point that a tighter one beats (:func:`beaten_by`) takes: it is not the best cycle under its
#: own limits, and a limit that a tighter point's cycle meets is not infeasible.
BEATEN_STATUS = {"optimal": "unconverged", "unverified": "unconverged", "unconfirmed": "unconverged",
                 "infeasible": "failed"}  # fmt: skip


@dataclass(frozen=True)
class Chain:
    """One continuation chain: a problem and the values of one acceleration limit, loose to tight.

    Attributes
    ----------
    spec : dict
        The problem, as :meth:`Problem.to_dict` gives it.
    channel : str
        Which limit is swept: "heave" or "pitch" (an acceleration limit) or an actuator load
        limit (:data:`foilopt.studies.swept.SWEPT`).
    limits : tuple of float
        The limit values (m/s^2 or rad/s^2), loose to tight: solved in this order, or in the
        reverse with ``[solver] front_order = "tight_first"`` (:attr:`tight_first`).
    tags : tuple of (str, value)
        Extra columns for every row (the design point of a sweep).
    mesh_check : bool
        Run the mesh and regularization re-solves at every point.
    rescore : tuple of bool
        Re-score point i by the panel method (``[panel] every``); empty: the problem's own setting.
    """

    spec: dict
    channel: str
    limits: tuple[float, ...]
    tags: tuple[tuple[str, Any], ...] = ()
    mesh_check: bool = True
    rescore: tuple[bool, ...] = ()

    @property
    def tight_first(self) -> bool:
        """Whether the forward pass solves the tightest limit first (``[solver] front_order``)."""
        return self.spec.get("solver", {}).get("front_order") == "tight_first"

    def order(self) -> range:
        """The points' indices (``limits`` runs loose to tight) in the order the forward pass solves them."""
        n = len(self.limits)
        return range(n - 1, -1, -1) if self.tight_first else range(n)

    def point_key(self, i: int) -> str:
        """Cache key of point ``i``: the spec, the channel and the path of limits up to it, in
        the order solved (a warm-started point depends on the points before it)."""
        path = self.limits[i:][::-1] if self.tight_first else self.limits[: i + 1]
        return cache_key({"spec": self.spec, "channel": self.channel, "path": path,
                          "mesh_check": self.mesh_check, "rescore": self.rescore[i] if self.rescore else None})  # fmt: skip


def solution_row(sol: Solution, name: str, reference_peak: float, attempts: int) -> dict[str, Any]:
    """One table row of a solved point, whose swept limit is ``name`` (a :class:`Limits` field):
    figures wherever the status has them (:data:`~foilopt.ocp.solution.WITH_NUMBERS`), NaN elsewhere;
    ``converged`` empty where the mesh check did not run; the status :meth:`Solution.settled`
    (``optimal`` only where verified)."""
    sol = sol.settled()
    limit = getattr(sol.limits, name)
    return {
        "limit": limit,
        "limit_ratio": limit / reference_peak,
        "status": sol.status,
        "ct": sol.ct,
        "cp": sol.cp,
        "efficiency": sol.efficiency,
        "intervals": sol.intervals,
        "achieved_strouhal": sol.achieved_strouhal,
        "max_alpha_eff_deg": sol.max_alpha_eff_deg,
        "peak_heave_force": sol.actuators.get("peak_heave_force", math.nan),
        "peak_pitch_torque": sol.actuators.get("peak_pitch_torque", math.nan),
        "baseline_profile": sol.baseline_profile,
        "baseline_beta": sol.baseline_beta,
        "baseline_scale": sol.baseline_scale,
        "baseline_ct": sol.baseline_ct,
        "baseline_efficiency": sol.baseline_efficiency,
        "gain": sol.gain,
        "ct_panel": sol.ct_panel,
        "efficiency_panel": sol.efficiency_panel,
        "baseline_ct_panel": sol.baseline_ct_panel,
        "gain_panel": sol.gain_panel,
        "confirmed": sol.confirmed,
        "slope": sol.sensitivity.get(name, math.nan),
        "converged": sol.converged,
        "mesh_change": sol.mesh_change,
        "iterations": sol.iterations,
        "solve_time": sol.solve_time,
        "solver": sol.solver,
        "attempts": attempts,
        "restarted_from": math.nan,
        "beaten_by": math.nan,
        "message": sol.message,  # an unverified point's says what was not verified
        # what a status cannot say (the achieved St, a thrust the panel method halves, an angle beyond the
        # measured ones): a map user read the model's CT as the point's thrust without them
        "notes": NOTE_SEPARATOR.join(sol.notes),
    }


def _arrays(sol: Solution) -> dict[str, Any]:
    """What the next point of a chain needs from this one to warm-start: every mesh it solved."""
    out: dict[str, Any] = {}
    for n, mesh in sol.meshes.items():
        if mesh.result.success:
            r = mesh.result
            out.update({f"w_{n}": r.w, f"lam_x_{n}": r.lam_x, f"lam_g_{n}": r.lam_g, f"backoff_{n}": mesh.backoff})
    return out


def _warm_start_from(arrays: dict[str, Any], problem: Problem, limits: Limits) -> Solution | None:
    """A stand-in for a cached point: just what :meth:`Optimizer.solve` warm-starts from."""
    meshes = {}
    for key in arrays:
        if key.startswith("w_"):
            n = int(key[2:])
            res = NLPResult(arrays[key], arrays[f"lam_x_{n}"], arrays[f"lam_g_{n}"], math.nan, "Solve_Succeeded",
                            True, 0, 0.0)  # fmt: skip
            meshes[n] = MeshSolve(n, res, arrays[f"backoff_{n}"])
    if not meshes:
        return None
    return Solution(status="optimal", message="", problem=problem, limits=limits, meshes=meshes)


def run_chain(
    chain: Chain,
    cache_dir: str | None = None,
    on_point: Callable[[dict], None] | None = None,
    on_solution: Callable[[int, Optimizer, Solution], None] | None = None,
    panel: BackgroundPanel | None = None,
    baseline_worker: BaselineWorker | None = None,
) -> list[dict]:
    """Solve a chain point by point, warm-starting each from the last optimum (loose to tight, or
    tight to loose: :meth:`Chain.order`); then go back over it, tight to loose, re-solving each
    point that a tighter one beats from that point's cycle (:func:`worth_re_solving`).

    Tight to loose, each warm start is a cycle that meets the new, looser limit; loose to tight,
    it violates it by the limit's step (``benchmarks/optimum_spread.py`` compares the two).

    A point whose warm start fails is retried cold (inside :meth:`Optimizer.solve`); one that
    still fails is recorded with its status and reason and the chain goes on from the last
    optimum. The backward re-solve replaces a point where it beats it and is mesh-checked at least as
    well (``restarted_from`` is then the tighter limit), and else is named in the point's message;
    it is not tried from the cycle the forward solve started from (tight first, a tighter
    neighbour's), where it would only repeat that solve. A point that a mesh-checked tighter one still
    beats is flagged (:func:`beaten_by`, :func:`flag_beaten`). Finished
    points, re-solves included, are cached under ``cache_dir`` and skipped on a rerun. This is the
    function workers run: it takes numbers, returns numbers. In one process, ``on_solution`` sees
    each point solved here (not taken from the cache) that goes into the table, with its index
    and optimizer, as :meth:`Optimizer.solve` returned it with ``settle=False`` (its row's status is
    the settled one): a point the backward pass replaces is seen twice, the second time replacing the
    first.

    ``panel`` scores the points' cycles in a background worker (:class:`BackgroundPanel`) while
    the chain solves on: the same numbers and statuses as the inline panel check. Nothing the
    passes decide depends on the panel check (it moves a point between ``optimal`` and
    ``unconfirmed``, which rank alike), so each point's panel columns are filled in, and the point
    cached and seen, once its scores are in (after a later solve; a point the backward pass has
    replaced by then is not seen).

    ``baseline_worker`` searches the baselines of the points still to solve in a background worker,
    started when the chain reaches the first of them (:class:`foilopt.studies.ahead.BaselinesAhead`):
    the same baselines as the search in this process, to the bit.
    """
    problem = Problem.from_dict(chain.spec, source=chain.spec.get("name", "<chain>"))
    name = limit_name(chain.channel)
    ref_peak = reference_peak(problem, chain.channel)
    if swept(chain.channel).structural and chain.limits:  # its rows exist only in an NLP built with it set
        problem = with_limits(problem, **{swept(chain.channel).key: float(chain.limits[0])})
    limits = resolve_limits(problem, reference_of(problem))
    cache = PointCache(cache_dir)
    opt: Optimizer | None = None  # built on the first point not in the cache
    tags = dict(chain.tags)
    limits_at = lambda i: limits.with_(**{name: float(chain.limits[i])})  # noqa: E731

    def point(
        i: int, key: str, warm: Solution | None, restarted_from: float = math.nan, forward: bool = False
    ) -> tuple[dict, Solution | None]:
        """Point ``i``'s row and what a neighbour warm-starts from, cached under ``key``; with a
        background panel, a row without its panel columns until its scores are in (:func:`finish`)."""
        nonlocal opt
        point_limits = limits_at(i)
        cached = cache.load(key)
        if cached is not None:
            row, arrays = cached
            return {**tags, **row}, _warm_start_from(arrays, problem, point_limits)
        if opt is None:
            # The baseline searches of every point still to solve, in the order solved, start before
            # the build, which the first of them then overlaps.
            ahead = None
            if baseline_worker is not None:
                ahead = baseline_worker.ahead(problem, [limits_at(j) for j in chain.order() if not cache.has(keys[j])])
            # A build that raises ends the run, and the worker's context stops its searches then.
            opt = Optimizer(problem, mesh_check=chain.mesh_check)
            if ahead is not None:
                opt.baselines = ahead
        rescore = chain.rescore[i] if chain.rescore else problem.panel.rescore
        defer = panel is not None and rescore
        # not settled: a deferred panel check completes the point, and its row is settled then
        sol = opt.solve(point_limits, warm=warm, rescore=rescore and not defer, settle=False)
        interrupt.check()  # an interrupted solve is neither cached nor reported
        attempts = 1 + sum("failed (" in n for n in sol.notes)  # each retry leaves a note
        row = {**solution_row(sol, name, ref_peak, attempts), "restarted_from": restarted_from}
        arrays = _arrays(sol)
        out = {**tags, **row}
        if defer and sol.has_numbers:
            deferred[key] = _Deferred(i, row, out, arrays, panel.submit(sol), forward)  # type: ignore[union-attr]
            counted_later.add(key)
        else:
            cache.save(key, row, arrays)
            solved[key] = sol
        finish(wait=False)
        return out, _warm_start_from(arrays, problem, point_limits)  # numbers, not the whole solution

    def seen(i: int, key: str) -> None:
        sol = solved.pop(key, None)
        if sol is not None and on_solution:
            on_solution(i, opt, sol)  # type: ignore[arg-type]

    def finish(wait: bool) -> None:
        """Each deferred point whose panel scores are in (``wait``: every one, waiting for them):
        its row completed in place (the tables hold the same dicts), cached, seen if it is in the
        table, and counted by ``on_point`` if the forward pass solved it."""
        for key in list(deferred):
            d = deferred[key]
            if not (wait or d.scores.done()):
                break  # the worker scores in order: the later ones are not in either
            try:
                sol = d.scores.result()
            except Exception as exc:
                del deferred[key]  # not cached: a rerun solves and scores it again
                exc.add_note(f"while the panel method scored {name} = {chain.limits[d.i]:.6g} ({problem.source})")
                raise
            final = {**solution_row(sol, name, ref_peak, d.row["attempts"]), "restarted_from": d.row["restarted_from"]}
            cache.save(key, final, d.arrays)
            d.out.update({k: v for k, v in final.items() if k not in SUMMED})  # a replaced point's cost stays summed
            del deferred[key]
            solved[key] = sol
            if keys[d.i] == key:
                seen(d.i, key)
            if d.forward and on_point:
                on_point(d.out)

    solved: dict[str, Solution] = {}  # key -> the solution solved here (not cached before)
    deferred: dict[str, _Deferred] = {}  # key -> a point whose panel scores the background worker computes
    counted_later: set[str] = set()  # points ``on_point`` sees when their scores are in
    # point -> the tighter limit its backward re-solve started from, its row, and why it was not kept (None: kept)
    tried: dict[int, tuple[float, dict, str | None]] = {}
    keys = [chain.point_key(i) for i in range(len(chain.limits))]
    rows: list[dict] = [{}] * len(chain.limits)
    warm_of: list[Solution | None] = [None] * len(chain.limits)  # each point's cycle, to warm-start a re-solve from
    started: list[Solution | None] = [None] * len(chain.limits)  # the cycle each forward solve started from
    last: Solution | None = None
    objective, tol, atol = objective_name(problem), problem.solver.mesh_tol, problem.solver.mesh_atol
    unit = LIMIT_UNITS[name]
    try:
        for i in chain.order():
            started[i] = last
            row, warm = point(i, keys[i], last, forward=True)
            last = warm or last
            rows[i], warm_of[i] = row, warm
            seen(i, keys[i])
            if on_point and keys[i] not in counted_later:
                on_point(row)

        targets = worth_re_solving(rows, objective, tol, atol)
        for i in reversed(range(len(rows) - 1)):  # the points after i are final
            j = targets[i]
            if j is None or warm_of[j] is None or warm_of[j] is started[i]:  # the same solve again: the same point
                continue
            key = cache_key({"point": keys[i], "restarted_from": keys[j]})
            row, warm = point(i, key, warm_of[j], restarted_from=float(chain.limits[j]))
            kept = _rank(row) <= _rank(rows[i]) and _beats(row, rows[i], objective, tol, atol)
            why = None if kept else _why_not_kept(row, rows[i])
            if kept:
                old = rows[i]  # what it cost counts too
                row.update({k: row[k] + old[k] for k in SUMMED if _finite(old[k])})
                rows[i], warm_of[i], keys[i] = row, warm, key
                seen(i, key)
                targets = worth_re_solving(rows, objective, tol, atol)  # a better point i: the ones before it
            tried[i] = (float(chain.limits[j]), row, why)
        finish(wait=True)
    except BaseException:
        with suppress(Exception):  # an interrupt: keep the points whose scores are in already
            finish(wait=False)
        raise
    resolved = {i: f"re-solved from the cycle at {limit:.6g} {unit}: {row['status']}" + (
                f", {objective} = {_value(row, objective):.6g}" if math.isfinite(_value(row, objective)) else "")
                + (f" (not kept, {why})" if why else "")
                for i, (limit, row, why) in tried.items()}  # fmt: skip
    flagged = flag_beaten(rows, objective, unit, tol, atol, notes=resolved)
    # A flagged point's message names its re-solve; so does an unflagged one's (the tighter point
    # beat it by more than one but not two tolerances, or was not mesh-checked), so that the table
    # shows every re-solve tried.
    return [_noted(r, resolved[i]) if i in tried and tried[i][2] and not _finite(r["beaten_by"]) else r
            for i, r in enumerate(flagged)]  # fmt: skip


def _why_not_kept(re_solved: dict, row: dict) -> str:
    """Why the backward pass's re-solve ``re_solved`` of a point does not replace its ``row``."""
    if _rank(re_solved) == 2:
        return f"no cycle: {re_solved['message']}" if re_solved.get("message") else "no cycle"
    if _rank(re_solved) > _rank(row):
        return f"{re_solved['status']} where this point is mesh-checked"
    return "not better by more than both points' mesh tolerances"


def _noted(row: dict, note: str) -> dict:
    """``row`` with ``note`` before its message."""
    return {**row, "message": f"{note}; {row['message']}" if row.get("message") else note}


@dataclass
class _Deferred:
    """A point of :func:`run_chain` whose panel scores a :class:`BackgroundPanel` computes."""

    i: int  # its index in the chain
    row: dict  # its row as cached, without the panel columns yet
    out: dict  # the same row with the chain's tags: the object the chain's tables hold
    arrays: dict  # its cycle's numbers, to cache
    scores: Pending
    forward: bool  # solved by the forward pass (``on_point`` counts it)


def _finite(x: Any) -> bool:
    return isinstance(x, int | float) and math.isfinite(x)


def _value(row: dict, objective: str) -> float:
    """The row's objective where its status reports numbers, else NaN."""
    return float(row[objective]) if row["status"] in WITH_NUMBERS else math.nan


def _rank(row: dict) -> int:
    """0 for a mesh-checked point (optimal, unverified, unconfirmed), 1 for one with numbers only, 2 for one without."""
    return 0 if row["status"] in MESH_CHECKED else 1 if row["status"] in WITH_NUMBERS else 2


def _beats(a: dict, b: dict, objective: str, mesh_tol: float, mesh_atol: float, margin: float = 1.0) -> bool:
    """Whether row ``a``'s objective is above row ``b``'s by more than ``margin`` times the two
    points' mesh tolerances together (each :func:`foilopt.ocp.quality.mesh_tolerance_abs`), or
    ``a`` has one and ``b`` none."""
    va, vb = _value(a, objective), _value(b, objective)
    if not math.isfinite(va):
        return False
    if not math.isfinite(vb):
        return True
    tol = mesh_tolerance_abs(va, mesh_tol, mesh_atol) + mesh_tolerance_abs(vb, mesh_tol, mesh_atol)
    return va - vb > margin * tol


def _best_tighter(rows: list[dict], objective: str, eligible: Callable[[dict], bool]) -> list[int | None]:
    """For each row (loose to tight), the ``eligible`` tighter row with the best objective (the
    loosest of equals), else None. The best is the one to test: :func:`_beats` is monotone in
    the beating row's objective, so if any tighter row beats a row, the best one does."""
    out: list[int | None] = [None] * len(rows)
    best: int | None = None
    for i in reversed(range(len(rows))):
        out[i] = best
        if eligible(rows[i]) and (best is None or _value(rows[i], objective) >= _value(rows[best], objective)):
            best = i
    return out


def worth_re_solving(rows: list[dict], objective: str, mesh_tol: float, mesh_atol: float) -> list[int | None]:
    """For each row of a chain (loose to tight), the tighter point to re-solve it from: the best
    one with numbers, where it beats it by more than both points' mesh tolerances (:func:`_beats`),
    else None.

    Every swept limit is an upper bound, so a tighter point's cycle meets the looser limit too,
    and the optimum can only grow as the limit loosens. Such a point is a local optimum the
    continuation did not leave (free-st04's point at 0.118 m/s^2: CT 0.064 on N = 400, below
    the tighter point's 0.071 on that mesh; re-solved from it, 0.086), or a failure where a
    cycle exists. The re-solve costs one solve and replaces the point only where it beats it,
    so any point with numbers may prompt it.
    """
    best = _best_tighter(rows, objective, lambda r: math.isfinite(_value(r, objective)))
    return [j if j is not None and _beats(rows[j], r, objective, mesh_tol, mesh_atol) else None
            for r, j in zip(rows, best, strict=True)]  # fmt: skip


def beaten_by(rows: list[dict], objective: str, mesh_tol: float, mesh_atol: float) -> list[int | None]:
    """For each row of a chain or front (loose to tight), the tighter point that shows it is not
    the best under its limits, else None: for a row with numbers, the best *mesh-checked* tighter
    point, where it beats it by more than twice both points' mesh tolerances; for a row without,
    the best tighter point with numbers (its cycle held every limit on the dense grid).

    Twice: each reported objective may differ from its optimum's by its mesh error and by the
    anti-chattering penalty's effect, each checked to be within the tolerance (and no mesh-checked
    point's error against a 4x finer solve exceeded it: ``benchmarks/mesh_bound.py``). An
    ``unconverged`` or ``acceptable`` point's objective may carry a larger mesh error, so it demotes
    nothing.
    """
    with_numbers = _best_tighter(rows, objective, lambda r: math.isfinite(_value(r, objective)))
    checked = _best_tighter(
        rows, objective, lambda r: r["status"] in MESH_CHECKED and math.isfinite(_value(r, objective))
    )
    out: list[int | None] = []
    for r, j_any, j in zip(rows, with_numbers, checked, strict=True):
        if not math.isfinite(_value(r, objective)):
            out.append(j_any)
        else:
            out.append(j if j is not None and _beats(rows[j], r, objective, mesh_tol, mesh_atol, margin=2.0) else None)
    return out


def flag_beaten_row(row: dict, by: dict, objective: str, unit: str, note: str = "") -> dict:
    """``row`` flagged as beaten by the tighter point ``by`` (limits in ``unit``): status
    :data:`BEATEN_STATUS`, ``beaten_by`` its limit, the message saying so (and ``note``) before
    the old one."""
    value, theirs = _value(row, objective), _value(by, objective)
    there = f"the point at the tighter limit {by['limit']:.6g} {unit}"
    if math.isfinite(value):
        text = (f"{there} reaches {objective} = {theirs:.6g}, above this point's {value:.6g} by more than twice both "
                "points' mesh tolerances: its cycle meets this limit too, so this is not the best cycle under it")  # fmt: skip
    else:
        text = f"{there} has a cycle ({objective} = {theirs:.6g}), and it meets this limit too"
    text += f"; {note}" if note else ""
    return _noted({**row, "status": BEATEN_STATUS.get(row["status"], row["status"]), "beaten_by": by["limit"]}, text)


def flag_beaten(
    rows: list[dict], objective: str, unit: str, mesh_tol: float, mesh_atol: float, notes: dict[int, str] | None = None
) -> list[dict]:
    """Every row :func:`beaten_by` names a point for, and not flagged yet, flagged
    (:func:`flag_beaten_row`, with ``notes[i]``): a chain after its backward pass, or the front of
    several chains, whose points could be re-solved only within their own chain."""
    by, notes = beaten_by(rows, objective, mesh_tol, mesh_atol), notes or {}
    return [flag_beaten_row(r, rows[j], objective, unit, notes.get(i, "")) if j is not None and not _finite(r["beaten_by"])
            else r for i, (r, j) in enumerate(zip(rows, by, strict=True))]  # fmt: skip


def run_chains(
    chains: list[Chain],
    jobs: int = 1,
    scheduler: str | None = None,
    cache_dir: str | None = None,
    show_progress: bool = False,
    label: str = "sweep",
    background_panel: bool | None = None,
    background_baselines: bool | None = None,
) -> list[dict]:
    """Run chains in-process (``jobs=1``), in ``jobs`` worker processes, or on the Dask cluster at
    ``scheduler`` (``tcp://host:port``). Rows come back in chain order.

    In-process, the panel check runs in one background process while the chains solve on
    (``background_panel``; default: where the chains re-score points and
    :func:`~foilopt.background.background_possible` says a second CPU is free); where it does
    not, the baselines are searched ahead in one (``background_baselines``; default: where
    ``background_possible``). The rows are the same either way."""
    if cache_dir:
        from pathlib import Path

        try:
            Path(cache_dir).mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # before any work: one line naming the argument, as for any bad value
            why = "a file of that name is in the way" if Path(cache_dir).exists() else exc.strerror
            raise ProblemError(
                bad_value("cache_dir", cache_dir, f"a folder that can be made and written ({why})")
            ) from exc
        remove_stale_temporaries(Path(cache_dir))
    progress = bar(total=sum(len(c.limits) for c in chains), desc=label, enabled=show_progress)
    # the points' statuses so far, each by name: in finished chains, and in the running one as its forward
    # pass left them (one count of "not optimal or unverified" read the other way round to a map user)
    finished: Counter = Counter()
    running: Counter = Counter()

    def show() -> None:
        counts = finished + running
        progress.set_postfix({status: counts[status] for status in sorted(counts)}, refresh=False)

    def point(row: dict) -> None:  # in-process: a point of the running chain, as its forward pass left it
        running[row["status"]] += 1
        show()
        progress.update(1)

    def chain_done(rows: list[dict], counted: bool = True) -> None:  # final rows, the backward pass's included
        finished.update(r["status"] for r in rows)
        running.clear()
        show()
        if not counted:  # a worker's chain: its points arrive all at once
            progress.update(len(rows))

    try:
        if jobs <= 1 and scheduler is None:  # in-process: progress per point, not per chain
            results = []
            with (
                _background_panel(chains, background_panel) as panel,
                _baseline_worker(panel is not None, background_baselines) as baseline_worker,
            ):
                for c in chains:
                    results.append(
                        run_chain(c, cache_dir, on_point=point, panel=panel, baseline_worker=baseline_worker)
                    )
                    chain_done(results[-1])
        else:
            tasks = [(c, cache_dir) for c in chains]
            results = run_tasks(
                run_chain, tasks, jobs, scheduler, on_done=lambda i, rows: chain_done(rows, counted=False)
            )
    finally:
        progress.close()
    return [row for chunk in results for row in chunk]


def _background_panel(chains: list[Chain], wanted: bool | None) -> AbstractContextManager[BackgroundPanel | None]:
    """A :class:`BackgroundPanel` for in-process chains, or None (``wanted``; None: where any chain
    re-scores a point and :func:`background_possible`)."""
    if wanted is None:
        rescores = any(any(c.rescore) if c.rescore else Problem.from_dict(c.spec).panel.rescore for c in chains)
        wanted = rescores and background_possible()
    return _started(BackgroundPanel) if wanted else nullcontext(None)


def _baseline_worker(panel_running: bool, wanted: bool | None) -> AbstractContextManager[BaselineWorker | None]:
    """A :class:`BaselineWorker` for in-process chains, or None (``wanted``; None: where
    :func:`background_possible`, but not where a background panel runs, ``panel_running``: the
    panel method is then most of the work, and that worker the bottleneck)."""
    if wanted is None:
        wanted = not panel_running and background_possible()
    return _started(BaselineWorker) if wanted else nullcontext(None)


def _started(worker: Callable[[], AbstractContextManager]) -> AbstractContextManager:
    """A new background worker, or ``nullcontext(None)`` where no process pool can be made here
    (no POSIX semaphores): its work is then done in this process."""
    try:
        return worker()
    except (NotImplementedError, OSError):
        return nullcontext(None)


def split(values: list[float], parts: int) -> list[list[float]]:
    """Contiguous chunks of ``values`` (for parallel sub-chains of one front)."""
    chunks = np.array_split(np.asarray(values, dtype=float), max(1, min(parts, len(values))))
    return [[float(v) for v in chunk] for chunk in chunks if chunk.size]
