"""``foilopt.optimize``: the solve strategy.

Start points (the beta baseline, the minimum-peak cycle, the harmonic motion), warm starts
from a neighbouring solution, retries, the back-off of path limits between nodes, and the
re-solves that the quality checks judge (2N mesh, penalty off). The NLP itself is
:mod:`foilopt.ocp.nlp`, Ipopt is :mod:`foilopt.ocp.ipopt`, the checks :mod:`foilopt.ocp.quality`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from foilopt import interrupt
from foilopt.io.arguments import check_flags, check_problem_argument, keyword_hints, unexpected_keyword
from foilopt.io.schema import Problem, ProblemError
from foilopt.model.actuators import Drive, actuator_summary
from foilopt.model.baseline import Baseline, Baselines
from foilopt.model.channels import CHANNELS, Channel, channel, free_channels
from foilopt.model.evaluate import efficiency, evaluate, gain_over, reference_of
from foilopt.model.limits import LIMIT_UNITS, SI_ALIASES, Limits, limit_label, resolve_limits, with_limits
from foilopt.model.preconditions import check_problem, ratio_scale
from foilopt.ocp.fatrop import FatropSolver, uses_fatrop
from foilopt.ocp.ipopt import CROSSED_BOUNDS, IpoptSolver, NLPResult, warm_iteration_limit
from foilopt.ocp.nlp import LOAD_LIMITS, MIN_STATE_GOALS, CycleNLP, peak_goal
from foilopt.ocp.panel_check import PanelScores
from foilopt.ocp.quality import (
    LIMIT_KEYS,
    LIMIT_TOL,
    Check,
    DenseGridCheck,
    continuous_excess,
    continuous_peak,
    dense_grid_check,
    limit_values,
    mesh_check,
    mesh_tolerance,
    mesh_tolerance_abs,
    regularization_check,
)  # fmt: skip
from foilopt.ocp.solution import WITH_NUMBERS, MeshSolve, Solution

#: Limits imposed at nodes and check points only, whose between-node excess is backed off.
PATH_LIMITS = ("alpha", "alpha_eff", "heave_rate", "pitch_rate", "heave_amplitude", "pitch_amplitude", *LOAD_LIMITS)
INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected", CROSSED_BOUNDS)
#: A solve whose achieved Strouhal number is further than this (relative) from the nominal one
#: says so in its notes.
STROUHAL_NOTE = 0.05


@dataclass
class Transcribed:
    """One NLP and its solvers (built together, used together): Ipopt, and fatrop where
    ``[solver] nlp_solver`` asks for it on this NLP (:func:`foilopt.ocp.fatrop.uses_fatrop`)."""

    nlp: CycleNLP
    ipopt: IpoptSolver
    fatrop: FatropSolver | None = None

    @classmethod
    def build(cls, problem: Problem, **kwargs: Any) -> Transcribed:
        """Transcribe ``problem`` (keyword arguments as :class:`CycleNLP`'s)."""
        nlp = CycleNLP(problem, **kwargs)
        ipopt = IpoptSolver(nlp)
        return cls(nlp, ipopt, FatropSolver(nlp, ipopt) if uses_fatrop(nlp) else None)

    def solve(self, *args: Any, **kwargs: Any) -> NLPResult:
        """:meth:`IpoptSolver.solve`, by fatrop first where this NLP uses it."""
        return (self.fatrop or self.ipopt).solve(*args, **kwargs)


def _solve_with_backoff(
    tr: Transcribed,
    limits: Limits,
    w0: np.ndarray,
    floor: float | None,
    lam: tuple[np.ndarray, np.ndarray] | None = None,
    backoff: dict[str, float] | None = None,
    regularization: float | None = None,
    rounds: int = 8,
    robust: bool = False,
    box: tuple[np.ndarray, np.ndarray] | None = None,
    correction: np.ndarray | None = None,
    from_optimum: bool = False,
) -> tuple[NLPResult, dict[str, float]]:
    """Solve, then tighten path limits by their continuous between-node excess and re-solve
    (warm; where that fails, from the same point without multipliers) until each holds; the
    acceleration limits are exact and need none."""
    nlp = tr.nlp
    backoff = dict(backoff or {})
    kw = {"floor": floor, "regularization": regularization, "robust": robust, "box": box, "correction": correction,
          "from_optimum": from_optimum}  # fmt: skip
    res = tr.solve(limits, w0, *(lam or (None, None)), backoff=backoff, **kw)
    values = limit_values(nlp, limits)
    per = 4 * nlp.problem.solver.verify_factor
    # Banded alpha (the prescribed modes) is backed off per interval, the rest by limit.
    path = [k for k in PATH_LIMITS if not (k == "alpha" and nlp.band is not None)]
    band_tol = 0.05 * LIMIT_TOL * nlp.ref.alpha_max  # rad: the dense check's tolerance, with a margin
    for _ in range(rounds):
        if not res.success:
            break
        _, st = nlp.dense(res.w, per, closed=True)  # one dense grid for both checks
        excess = continuous_excess(nlp, res.w, limits, per, st)
        over = {k: v for k, v in excess.items() if k in path and v > 0.05 * LIMIT_TOL * values[k]}
        band, band_alpha = nlp.band_excess(res.w, nlp.ref.alpha_max, per, st) if nlp.band is not None else (None, None)
        band_over = band is not None and bool((band_alpha > band_tol).any())
        if not over and not band_over:
            break
        for k, v in over.items():
            backoff[k] = backoff.get(k, 0.0) + 1.05 * v + 1e-3 * LIMIT_TOL * values[k]
        if band_over:  # narrow the band on the offending intervals only (scaled state units)
            local = np.asarray(backoff.get("alpha_band", np.zeros(nlp.N)), dtype=float)
            add = np.where(band_alpha > band_tol, 1.05 * np.maximum(band, 0.0) + 1e-9, 0.0)
            backoff["alpha_band"] = (local + add).tolist()
        t, it = res.solve_time, res.iterations
        last = res
        res = tr.solve(limits, last.w, last.lam_x, last.lam_g, backoff=backoff, **kw)
        if not res.success and not robust:  # e.g. stopped at warm_max_iter: the same start without multipliers
            t, it = t + res.solve_time, it + res.iterations
            res = tr.solve(limits, last.w, backoff=backoff, **kw)
        res.solve_time += t
        res.iterations += it
    return res, backoff


class MeshVerdict(NamedTuple):
    """What the mesh check decided: the mesh to report, its relative ``change`` from the mesh
    ``against``, the largest change that passes there (``tol``: :func:`mesh_tolerance`) and
    whether it passed (a pass by ``mesh_atol`` alone also needs the next pair: :meth:`Optimizer._passes`)."""

    mesh: MeshSolve
    change: float
    against: int
    tol: float
    passed: bool


def _ipopt_status(res: NLPResult) -> str:
    """The status an Ipopt result alone earns (before the quality checks)."""
    if res.return_status == "Solve_Succeeded":
        return "optimal"
    if res.return_status == "Solved_To_Acceptable_Level":
        return "acceptable"
    if res.return_status in INFEASIBLE_STATUSES:
        return "infeasible"
    return "failed"


def _why(res: NLPResult, problem: Problem) -> str:
    """Ipopt's status of a failed warm start, and where it ran out of iterations, the limit warm
    starts stop at."""
    if res.return_status == "Maximum_Iterations_Exceeded":
        return f"{res.return_status}; warm starts stop at warm_max_iter = {warm_iteration_limit(problem)}"
    return res.return_status


def _floor(problem: Problem) -> float | None:
    obj = problem.objective
    return obj.min_efficiency if obj.maximize == "thrust" else obj.min_ct


def _trajectory_start(nlp: CycleNLP, traj: pd.DataFrame) -> np.ndarray:
    return nlp.pack(traj.t.to_numpy(), {c: traj[c].to_numpy() for c in traj.columns})


def objective_name(problem: Problem) -> str:
    """What a problem maximises, as its figure's name: "ct" or "efficiency"."""
    return "ct" if problem.objective.maximize == "thrust" else "efficiency"


def baseline_floor(problem: Problem) -> float | None:
    """The CT floor a baseline must meet: an efficiency optimum's ``[objective] min_ct``, None for a
    thrust optimum."""
    return problem.objective.min_ct if objective_name(problem) == "efficiency" else None


def objective_of(nlp: CycleNLP, w: np.ndarray, objective: str) -> float:
    """The NLP's CT (``objective = "ct"``) or efficiency at ``w``."""
    ct, cp = nlp.ct_cp(w)
    return ct if objective == "ct" else efficiency(ct, cp)


def min_peak_cycle(
    problem: Problem, ch: Channel | str, limits: Limits | None = None, path_limits: tuple[str, ...] | None = None
) -> tuple[float, NLPResult, Transcribed]:
    """The smallest peak acceleration of channel ``ch`` (or, given a name of
    :data:`~foilopt.ocp.nlp.LOAD_LIMITS`, the smallest peak of that actuator load) that any
    admissible cycle can meet under the other limits (an NLP that minimises the peak itself),
    with that NLP and its solution.

    Returns
    -------
    peak : float
        The smallest peak (SI: m/s^2, rad/s^2, N, N m or W); NaN when the NLP fails.
    result : NLPResult
        That NLP's solution.
    transcribed : Transcribed
        The minimum-peak NLP.
    """
    limits = limits or resolve_limits(problem, reference_of(problem))
    if isinstance(ch, str) and (ch in LOAD_LIMITS or f"min-{ch}" in MIN_STATE_GOALS):
        goal, name = f"min-{ch}", ch
    else:
        ch = channel(ch) if isinstance(ch, str) else ch
        goal, name = peak_goal(ch), ch.accel_limit
    tr = Transcribed.build(problem, goal=goal, path_limits=path_limits)  # type: ignore[arg-type]
    free_limits = limits.with_(**{name: math.inf})
    w0 = _trajectory_start(tr.nlp, evaluate(problem, "harmonic").trajectory)
    res, _ = _solve_with_backoff(tr, free_limits, w0, floor=None)
    if not res.success:
        return math.nan, res, tr
    # The slack bounds the peak at the check points; between them a load (not an acceleration,
    # constant or linear on an interval) can rise above it, by 1e-3 at N = 24: the smallest limit
    # this cycle meets is the larger of the two.
    return max(tr.nlp.slack_value(res.w), continuous_peak(tr.nlp, res.w, name)), res, tr


@interrupt.clean
@keyword_hints
def smallest_limit(problem: Problem, channel_name: str) -> float:
    """The smallest acceleration limit any admissible cycle can meet under the problem's other limits.

    Parameters
    ----------
    problem : Problem
        The case; its other ``[limits]`` apply.
    channel_name : {"heave", "pitch"}
        Whose peak acceleration is minimised (it must be free in the problem's mode);
        ``heave_accel`` and ``pitch_accel``, the limits' names, are taken too.

    Returns
    -------
    float
        The smallest peak acceleration (m/s^2 for heave, rad/s^2 for pitch); NaN when the
        minimum-peak NLP finds no cycle (no admissible one exists, or the NLP failed).

    Raises
    ------
    TypeError
        ``channel_name`` is not a string.
    ProblemError
        A channel that is not ``heave`` or ``pitch``, or one the problem's mode prescribes.
    """
    check_problem_argument(problem, "smallest_limit")
    names = {name: ch for name, ch in CHANNELS.items()} | {ch.accel_limit: ch for ch in CHANNELS.values()}
    if not isinstance(channel_name, str):
        raise TypeError(f"smallest_limit: channel_name: expected 'heave' or 'pitch', got {type(channel_name).__name__}")
    if channel_name not in names:
        raise ProblemError(f"{problem.source}: smallest_limit: channel_name = {channel_name!r}: expected 'heave' or "
                           "'pitch' (foilopt.smallest_limit_for sizes the other limits)")  # fmt: skip
    ch = names[channel_name]
    if ch not in free_channels(problem.motion.kinematics):
        raise ProblemError(f"{problem.source}: smallest_limit: channel_name = {channel_name!r}: expected a channel the "
                           f"optimiser decides: the {ch.name} is prescribed in {problem.motion.kinematics} mode")  # fmt: skip
    value, _, _ = min_peak_cycle(problem, ch)
    return value


class Optimizer:
    """Build once, call many: the NLPs of one problem, solved for any limits.

    Holds the N-interval NLP, the finer ones of the mesh check (built on first use) and the
    beta families of the baseline. :meth:`solve` can warm-start from a neighbouring solution
    (primal and dual, on every mesh), which is how a front is traced. Holds CasADi objects:
    rebuild it from the problem in each worker process, never pickle it.

    Parameters
    ----------
    problem : Problem
        The case; its ``[limits]`` are the default limits of :meth:`solve` and decide which
        state limits the NLP checks between nodes.
    mesh_check : bool
        Check every optimum's mesh against N/2 (or 2N: ``[solver] mesh_estimate``), refining
        (up to ``[solver] max_intervals``) until the objective changes by less than ``[solver]
        mesh_tol`` (relative), or by less than ``mesh_atol`` (absolute) on two successive pairs of
        meshes (:meth:`_passes`), and once without the anti-chattering penalty. A pair failing at
        ``max_intervals`` is judged again with its worse mesh re-solved from the better one's
        cycle (:meth:`_same_optimum`). Without it ``converged`` is None (unknown).

    Raises
    ------
    ProblemError
        When the problem breaks a rule of :func:`foilopt.model.preconditions.check_problem`.
    """

    def __init__(self, problem: Problem, mesh_check: bool = True) -> None:
        check_problem(problem, studies=())  # the rules of every use (a solve's own correction is the CLI's)
        self.problem = problem
        self.ref = reference_of(problem)
        self.limits = resolve_limits(problem, self.ref)
        self.mesh_check = mesh_check
        self.objective = objective_name(problem)
        #: The CT floor of an efficiency optimum (None for a thrust optimum): the baselines' too.
        self.min_ct = baseline_floor(problem)
        self.main = Transcribed.build(problem)
        self._meshes: dict[int, Transcribed] = {self.main.nlp.N: self.main}
        #: Where each point's baseline comes from: its beta families (a chain may hand it
        #: :class:`foilopt.studies.ahead.BaselinesAhead` instead, the same searches done ahead).
        self.baselines = Baselines(problem)
        self._min_peak: dict[tuple, tuple[float, NLPResult, Transcribed]] = {}
        #: The panel check's scores, the baselines' kept: neighbouring points of a front often share one.
        self.panel_scores = PanelScores()
        self.floor = _floor(problem)

    def transcribed(self, intervals: int) -> Transcribed:
        """The NLP on ``intervals`` mesh intervals (the same state checks), built once."""
        if intervals not in self._meshes:
            self._meshes[intervals] = Transcribed.build(
                self.problem, intervals=intervals, path_limits=self.main.nlp.path_limits
            )
        return self._meshes[intervals]

    def min_peak_cycle(self, ch: Channel | str, limits: Limits | None = None) -> tuple[float, NLPResult, Transcribed]:
        """:func:`min_peak_cycle` under ``limits`` (default: the problem's), cached per limits:
        a channel's acceleration, or a named limit (a load, an amplitude, a jerk)."""
        limits = limits or self.limits
        name = ch.accel_limit if isinstance(ch, Channel) else ch
        key = (name, tuple(v for k, v in limits.as_dict().items() if k != name))
        if key not in self._min_peak:
            self._min_peak[key] = min_peak_cycle(self.problem, ch, limits, self.main.nlp.path_limits)
        return self._min_peak[key]

    def _limit_names(self) -> list[tuple[str, Channel | str]]:
        """Every limit a minimum-peak NLP exists for, with what :meth:`min_peak_cycle` takes: the
        free channels' accelerations, their jerks and amplitudes, and the actuators' loads."""
        free = {ch.name for ch in self.main.nlp.channels}
        names: list[tuple[str, Channel | str]] = [(ch.accel_limit, ch) for ch in self.main.nlp.channels]
        names += [(goal.removeprefix("min-"), goal.removeprefix("min-")) for goal, (ch, _) in MIN_STATE_GOALS.items()
                  if ch.name in free]  # fmt: skip
        return names + [(name, name) for name in LOAD_LIMITS]

    def _admissible_cycle(self, limits: Limits) -> tuple[str, float, np.ndarray] | None:
        """A cycle that meets every limit on the dense grid, and the floor where there is one
        (the efficiency floor of a thrust problem, the CT floor of an efficiency one), where Ipopt
        found none: a minimum-peak cycle (it keeps every limit but its own) whose peak is under
        that limit too. Its limit's name, its dense-grid peak, and the cycle packed as a start of
        the main NLP; None where there is none."""
        for name, what in self._limit_names():
            if not math.isfinite(getattr(limits, name)):
                continue
            _, res, tr = self.min_peak_cycle(what, limits)
            if not res.success:
                continue
            check = dense_grid_check(tr.nlp, res.w, limits)
            if check.limits_hold and self._meets_floor(check.ct_dense, efficiency(check.ct_dense, check.cp_dense)):
                t, st = tr.nlp.dense(res.w, self.problem.solver.verify_factor)
                return name, float(np.max(np.abs(st[LIMIT_KEYS[name]]))), self.main.nlp.pack(t, st)
        return None

    def _meets_floor(self, ct: float, eta: float) -> bool:
        """Whether a cycle of mean CT ``ct`` and efficiency ``eta`` meets the problem's floor (the
        efficiency floor of a thrust problem, the CT floor of an efficiency one; true without one)."""
        if self.floor is None:
            return True
        return bool((eta if self.objective == "ct" else ct) >= self.floor)  # NaN meets no floor

    def _solve_from_admissible(self, f: dict, limits: Limits, mesh: MeshSolve) -> tuple[MeshSolve, str]:
        """Where Ipopt calls the main NLP infeasible, look for a cycle that meets every limit
        (:meth:`_admissible_cycle`) and solve again from it. The mesh to go on with, and (where
        such a cycle exists but the re-solve fails too) why the problem is not infeasible."""
        if mesh.result.return_status not in INFEASIBLE_STATUSES:
            return mesh, ""
        found = self._admissible_cycle(limits)
        if found is None:
            return mesh, ""
        name, peak, w0 = found
        # The cold start may have been this very cycle: then another attempt, Ipopt's robust options.
        robust = f.get("warm_start") == _min_peak_start(name)
        res, backoff = _solve_with_backoff(self.main, limits, w0, self.floor, robust=robust)
        res.solve_time += mesh.result.solve_time
        res.iterations += mesh.result.iterations
        floor = "" if self.floor is None else (f" and min_efficiency = {self.floor:g}" if self.objective == "ct"
                                               else f" and min_ct = {self.floor:g}")  # fmt: skip
        what = (f"the minimum-peak cycle of {name} meets every limit{floor} ({limit_label(name, peak)} on the dense "
                "grid)")  # fmt: skip
        f["notes"].append(f"Ipopt found no cycle ({mesh.result.return_status}), but {what}: solved again from it"
                          f"{' (robust options)' if robust else ''}, {res.return_status}")  # fmt: skip
        if res.success:
            f["warm_start"] = f"minimum-peak cycle of {name} (Ipopt found no cycle from the first start)"
            return MeshSolve(self.main.nlp.N, res, backoff), ""
        return MeshSolve(self.main.nlp.N, res, backoff), (
            f"not infeasible: {what}, but the NLP on N = {self.main.nlp.N} intervals finds no cycle from it either "
            f"({res.return_status}): its back-off between nodes, or Ipopt, misses it (a limit this close to its "
            "smallest may need more [solver] intervals)"
        )

    def _start(self, f: dict, limits: Limits, baseline: Baseline) -> np.ndarray | None:
        """Initial point from the baseline, or from the minimum-peak cycle; None when infeasible
        (``f`` then carries the status and message)."""
        nlp = self.main.nlp
        if baseline.exists and baseline.scale == 1.0:
            f["warm_start"] = f"{baseline.name} baseline, {baseline.mode}"
            return _trajectory_start(nlp, baseline.metrics.trajectory)  # type: ignore[union-attr]
        f["notes"].append(
            "no modified(beta) profile at the nominal amplitude meets the limits"
            + (f"; baseline {baseline.name}" if baseline.exists else "; no baseline")
        )
        w0 = None
        for ch in nlp.channels:
            limit = limits.accel(ch)
            if not math.isfinite(limit):
                continue
            smallest, res_min, tr_min = self.min_peak_cycle(ch, limits)
            f["smallest_limit"][ch.accel_limit] = smallest
            if math.isnan(smallest) or limit < smallest * (1 - 1e-9):
                if baseline.exists:  # a reduced-amplitude baseline meets every limit: the NLP starts there
                    why = (f"found no cycle ({res_min.return_status})" if math.isnan(smallest) else
                           f"found none under the limit (its smallest peak {smallest:.6g}, the other limits backed "
                           "off between nodes)")  # fmt: skip
                    f["notes"].append(f"the minimum-peak NLP of {ch.accel_limit} {why}, but the baseline "
                                      f"{baseline.name} meets every limit")  # fmt: skip
                    del f["smallest_limit"][ch.accel_limit]  # the baseline refutes it
                    f["warm_start"] = f"{baseline.name} baseline, {baseline.mode}"
                    f["notes"].append(f"started from the {baseline.name} baseline")
                    return _trajectory_start(nlp, baseline.metrics.trajectory)  # type: ignore[union-attr]
                if math.isnan(smallest):
                    f["status"], f["ipopt_status"] = _ipopt_status(res_min), res_min.return_status
                    f["message"] = (("no admissible cycle under the other limits" if f["status"] == "infeasible" else
                                     f"the minimum-peak NLP of {ch.accel_limit} failed: the smallest limit is unknown")
                                    + f" (minimum-peak NLP: {res_min.return_status})")  # fmt: skip
                    if f["status"] == "infeasible":
                        f["message"] = self._infeasible_message(f, limits) or f["message"]
                else:
                    f["status"], f["ipopt_status"] = "infeasible", "not run"
                    f["message"] = _below_smallest(ch.accel_limit, limit, smallest, self.problem)
                return None
            if w0 is None:
                t, st = tr_min.nlp.dense(res_min.w, self.problem.solver.verify_factor)
                w0 = nlp.pack(t, st)
                f["warm_start"] = _min_peak_start(ch.accel_limit)
        if w0 is None:
            w0 = _trajectory_start(nlp, evaluate(self.problem, "harmonic").trajectory)
            f["warm_start"] = "reference harmonic motion (no feasible beta)"
        f["notes"].append(f"started from the {f['warm_start'].split(' (')[0]}")
        return w0

    def _solve_main(self, f: dict, limits: Limits, baseline: Baseline, warm: Solution | None) -> MeshSolve | None:
        """The N-interval solve with its retries: warm, cold (baseline or minimum-peak cycle),
        robust from the harmonic motion. None when no start exists (``f`` says why)."""
        main = self.main
        prev = warm.meshes.get(main.nlp.N) if warm is not None else None
        res, backoff = None, {}
        if prev is not None and prev.result.success:
            p = prev.result
            res, backoff = _solve_with_backoff(main, limits, p.w, self.floor, (p.lam_x, p.lam_g), prev.backoff)
            f["warm_start"] = "neighbouring solution (primal and dual)"
            if not res.success:  # the same point without its multipliers: the solver's cold barrier from there
                f["notes"].append(f"warm start failed ({_why(res, self.problem)}); restart from the neighbour's primal")
                stalled = res
                res, backoff = _solve_with_backoff(main, limits, p.w, self.floor, backoff=prev.backoff)
                res.solve_time += stalled.solve_time
                res.iterations += stalled.iterations
                f["warm_start"] = "neighbouring solution (primal only)"
            if not res.success:
                f["notes"].append(f"restart from the neighbour failed ({res.return_status}); cold start")
        if res is None or not res.success:
            w0 = self._start(f, limits, baseline)
            if w0 is None:
                return None
            tried = [res] if res is not None else []
            res, backoff = _solve_with_backoff(main, limits, w0, self.floor)
            if not res.success and res.return_status not in INFEASIBLE_STATUSES:
                # Last retry: another initial guess (the reference harmonic motion), adjusted barrier options.
                f["notes"].append(f"cold start failed ({res.return_status}); retry from the harmonic motion")
                tried.append(res)
                w_ref = _trajectory_start(main.nlp, evaluate(self.problem, "harmonic").trajectory)
                res, backoff = _solve_with_backoff(main, limits, w_ref, self.floor, robust=True)
                if res.success:
                    f["warm_start"] = "reference harmonic motion (robust retry: the cold start failed)"
            for t in tried:
                res.solve_time += t.solve_time
                res.iterations += t.iterations
        return MeshSolve(main.nlp.N, res, backoff)

    def _refine(self, f: dict, limits: Limits, coarse: MeshSolve, warm: Solution | None) -> MeshVerdict:
        """Re-solve on twice the intervals until the objective changes by less than ``mesh_tol``
        (or ``mesh_atol`` absolute: :meth:`_tolerance`).

        Reports the coarser mesh of the pair that passed (against twice its intervals), or,
        where ``max_intervals`` stops the refinement first, the finest mesh solved (against half).
        A pass by ``mesh_atol`` alone counts once the next doubling passes too (:meth:`_passes`).
        """
        finest = self.problem.solver.finest
        f["meshes"][coarse.intervals] = coarse
        if self.problem.solver.mesh_estimate == "half" and coarse.intervals % 2 == 0 and coarse.intervals >= 16:
            found = self._refine_from_half(f, limits, coarse, warm)
            if found is not None:
                return found
        change, against, pending = math.nan, 2 * coarse.intervals, False
        tol = self.problem.solver.mesh_tol
        while True:
            n_fine = 2 * coarse.intervals
            if n_fine > finest:
                failed = MeshVerdict(coarse, change, against, tol, False)
                if against < coarse.intervals and math.isfinite(change):  # the pair (N/2, N) failed
                    failed = self._same_optimum(f, limits, f["meshes"][against], failed)
                return self._at_finest(f, failed)
            fine = self._solve_on(n_fine, limits, coarse, warm)
            f["meshes"][n_fine] = fine
            if not fine.result.success:
                f["notes"].append(f"re-solve on {n_fine} intervals: {fine.result.return_status}")
                return MeshVerdict(coarse, math.nan, n_fine, self.problem.solver.mesh_tol, False)
            change, tol = self._mesh_change(coarse, fine)
            if self._passes(change, tol, pending):
                return MeshVerdict(coarse, change, n_fine, tol, True)
            pending = abs(change) < tol
            f["notes"].append(f"N = {coarse.intervals}: mesh change {change:.2e} "
                              f"{'within mesh_atol only' if pending else f'above {tol:g}'}; refined to {n_fine}")  # fmt: skip
            coarse, against = fine, coarse.intervals

    def _mesh_change(self, coarse: MeshSolve, fine: MeshSolve) -> tuple[float, float]:
        """The objective's relative change from the ``coarse`` mesh's solution to the ``fine`` one's,
        and the largest that passes (:func:`mesh_tolerance`: ``mesh_tol``, or ``mesh_atol`` in
        absolute terms). From a coarse objective of exactly zero no relative change exists: an
        infinite one (zero if the fine one is zero too), which fails, and the next pair decides."""
        fine_value = objective_of(self.transcribed(fine.intervals).nlp, fine.result.w, self.objective)
        coarse_value = objective_of(self.transcribed(coarse.intervals).nlp, coarse.result.w, self.objective)
        if coarse_value == 0:
            return (math.copysign(math.inf, fine_value) if fine_value else 0.0), math.inf
        return fine_value / coarse_value - 1, self._tolerance(coarse_value)

    def _baseline_check(self, value: float, baseline: Baseline) -> Check:
        """The objective against the baseline's: the baseline is an admissible cycle, so an optimum
        ends no lower than it, less the mesh tolerance (the NLP's piecewise controls cannot follow the
        profile exactly). The figure is the relative shortfall (negative: above the baseline)."""
        target = baseline.value(self.objective)
        if not math.isfinite(target):
            return Check("baseline", math.nan, math.nan, None, "-", "no baseline value to compare with")
        tol = self._tolerance(target)
        shortfall = (target - value) / abs(target) if target != 0 else target - value
        return Check("baseline", shortfall, tol, bool(shortfall <= tol), "-",
                     f"relative shortfall of the objective below the baseline's ({baseline.name})")  # fmt: skip

    def _not_below_baseline(
        self, f: dict, limits: Limits, baseline: Baseline, mesh: MeshSolve
    ) -> tuple[MeshSolve, bool]:
        """The main solve, or where it ends below its own admissible baseline by more than the mesh
        tolerance, the solve started from the baseline's motion instead, where that ends higher;
        and whether that re-solve ran.

        A start can sit at a stationary point that is not an optimum: where the reference pitch is
        zero, the minimum-peak cycle is no motion at all, and CT is even in the heave there."""
        tr = self.main
        value = objective_of(tr.nlp, mesh.result.w, self.objective)
        if self._baseline_check(value, baseline).passed is not False:
            return mesh, False
        w0 = _trajectory_start(tr.nlp, baseline.metrics.trajectory)  # type: ignore[union-attr]
        res, backoff = _solve_with_backoff(tr, limits, w0, self.floor)
        again = objective_of(tr.nlp, res.w, self.objective) if res.success else math.nan
        target = baseline.value(self.objective)
        ended = f"the solve ended at {self.objective} {value:.6g}, below its baseline's {target:.6g}"
        f["notes"].append(f"{ended}; re-solved from the baseline: "
                          + (f"{again:.6g}" if res.success else res.return_status))  # fmt: skip
        if not again > value:
            mesh.result.solve_time += res.solve_time
            mesh.result.iterations += res.iterations
            return mesh, True
        res.solve_time += mesh.result.solve_time
        res.iterations += mesh.result.iterations
        f["warm_start"] = f"{baseline.name} baseline, {baseline.mode} (the first solve ended below it)"
        return MeshSolve(tr.nlp.N, res, backoff), True

    def _tolerance(self, reference: float) -> float:
        """The largest relative change of the objective from ``reference`` that passes."""
        return mesh_tolerance(reference, self.problem.solver.mesh_tol, self.problem.solver.mesh_atol)

    def _passes(self, change: float, tol: float, confirming: bool) -> bool:
        """Whether a pair of meshes ends the refinement: its change is below ``mesh_tol``, or below
        ``tol`` (``mesh_atol`` in absolute terms) with the pair before it (``confirming``) below
        ``tol`` too. A change that passes by ``mesh_atol`` alone is large against the objective, so
        the error's regular fall with N that makes the half-mesh change an estimate of it is least
        sure there, and one more doubling checks it: free-st04's tightest point agreed to 9e-5 in
        CT from N = 100 to 200 and then gained 44% on N = 400."""
        return abs(change) < tol and (confirming or abs(change) < self.problem.solver.mesh_tol)

    def _refine_from_half(self, f: dict, limits: Limits, mesh: MeshSolve, warm: Solution | None) -> MeshVerdict | None:
        """``[solver] mesh_estimate = "half"``: judge each mesh by the objective's change from half
        its intervals (a solve on N/2 costs about a fifth of one on 2N), doubling until a mesh
        passes, and report that mesh: the finer of the pair. Where the error falls as 1/N^p with
        p >= 1 the change from N/2 exceeds N's own error; the convergence is not that regular
        everywhere (the switches of the controls move from mesh to mesh), and against a solve on
        4N (2N above N = 400) the change understated the error at 13 of the 279 verified points
        of the shipped fronts, by up to 1.52x in the prescribed modes and 2.42x in free mode
        (``benchmarks/mesh_bound.py``). A pass by ``mesh_atol`` alone counts once the next
        doubling passes too (:meth:`_passes`).
        None where the half-mesh solve fails (the doubling check takes over)."""
        finest = self.problem.solver.finest
        half = self._solve_on(mesh.intervals // 2, limits, mesh, warm)
        if not half.result.success:
            f["notes"].append(f"solve on {half.intervals} intervals: {half.result.return_status}; checked on 2N")
            return None
        f["meshes"][half.intervals] = half
        coarse, fine, pending = half, mesh, False
        while True:
            change, tol = self._mesh_change(coarse, fine)
            n_next = 2 * fine.intervals
            if self._passes(change, tol, pending):
                return MeshVerdict(fine, change, coarse.intervals, tol, True)
            if n_next > finest:
                failed = MeshVerdict(fine, change, coarse.intervals, tol, False)
                return self._at_finest(
                    f, self._same_optimum(f, limits, coarse, failed) if math.isfinite(change) else failed
                )
            pending = abs(change) < tol
            f["notes"].append(f"N = {fine.intervals}: change {change:.2e} from N = {coarse.intervals} "
                              f"{'within mesh_atol only' if pending else f'above {tol:g}'}; refined to {n_next}")  # fmt: skip
            nxt = self._solve_on(n_next, limits, fine, warm)
            f["meshes"][n_next] = nxt
            if not nxt.result.success:
                f["notes"].append(f"re-solve on {n_next} intervals: {nxt.result.return_status}")
                return MeshVerdict(fine, math.nan, n_next, self.problem.solver.mesh_tol, False)
            coarse, fine = fine, nxt

    def _at_finest(self, f: dict, verdict: MeshVerdict) -> MeshVerdict:
        """The verdict where ``max_intervals`` stops the refinement, noted if it failed."""
        if not verdict.passed:
            f["notes"].append(f"mesh not refined beyond N = {verdict.mesh.intervals} "
                              f"([solver] max_intervals = {self.problem.solver.finest})")  # fmt: skip
        return verdict

    def _same_optimum(self, f: dict, limits: Limits, coarse: MeshSolve, failed: MeshVerdict) -> MeshVerdict:
        """The pair ``coarse``, ``failed.mesh`` that failed the mesh check at ``max_intervals``,
        judged again with the worse of the two re-solved from the better one's cycle, where that
        beats it by more than the mesh tolerance (:func:`mesh_tolerance_abs`); else ``failed``.

        The two meshes can hold different local optima, each started from its own neighbour's:
        the change between them then measures the gap between the optima, not the mesh's error.
        free-st04's point at 0.118 m/s^2 has CT 0.064 on N = 200 and 0.086 on N = 400; N = 200
        solved from the N = 400 cycle finds 0.0856 too. The pair then passes only by ``mesh_tol``,
        relative: a pass by ``mesh_atol`` needs a confirming pair before it (:meth:`_passes`), and
        that pair judged the other optimum. Every solve of the reported mesh (``failed.mesh``, the
        finer of the pair) counts in its iterations and time."""
        fine = failed.mesh
        value = lambda m: objective_of(self.transcribed(m.intervals).nlp, m.result.w, self.objective)  # noqa: E731
        v_coarse, v_fine = value(coarse), value(fine)
        worse, better, v_worse = (coarse, fine, v_coarse) if v_fine > v_coarse else (fine, coarse, v_fine)
        again = self.solve_from_coarse(worse.intervals, limits, better)
        solver = self.problem.solver
        v_again = value(again) if again.result.success else math.nan
        kept = v_again - v_worse > mesh_tolerance_abs(v_worse, solver.mesh_tol, solver.mesh_atol)
        if worse is fine:  # the reported mesh: every solve of it counts
            counted = again if kept else fine
            counted.result.iterations += (fine if kept else again).result.iterations
            counted.result.solve_time += (fine if kept else again).result.solve_time
        if not kept:
            return failed
        f["meshes"][again.intervals] = again
        f["notes"].append(f"N = {worse.intervals} re-solved from the N = {better.intervals} cycle: "
                          f"{self.objective} {v_worse:.6g} -> {v_again:.6g}")  # fmt: skip
        coarse, fine = (again, fine) if worse is coarse else (coarse, again)
        change, tol = self._mesh_change(coarse, fine)
        return MeshVerdict(fine, change, coarse.intervals, tol, self._passes(change, tol, confirming=False))

    def _solve_on(self, intervals: int, limits: Limits, coarse: MeshSolve, warm: Solution | None) -> MeshSolve:
        """Solve on ``intervals`` intervals: warm from the neighbouring point's solution on that
        mesh when there is one, else from another mesh's solution (``coarse``, finer or coarser)
        interpolated."""
        tr = self.transcribed(intervals)
        prev = warm.meshes.get(intervals) if warm is not None else None
        res = None
        if prev is not None and prev.result.success:
            p = prev.result
            res, backoff = _solve_with_backoff(tr, limits, p.w, self.floor, (p.lam_x, p.lam_g), prev.backoff)
        if res is None or not res.success:
            return self.solve_from_coarse(intervals, limits, coarse)
        return MeshSolve(intervals, res, backoff)

    def solve_from_coarse(self, intervals: int, limits: Limits, coarse: MeshSolve, robust: bool = False) -> MeshSolve:
        """Solve on ``intervals`` (twice or half ``coarse``'s) from ``coarse``'s cycle, interpolated,
        without multipliers (Ipopt's cold barrier, or its ``robust`` options)."""
        tr, nlp_c = self.transcribed(intervals), self.transcribed(coarse.intervals).nlp
        t, st = nlp_c.dense(coarse.result.w, self.problem.solver.verify_factor)
        ratio = intervals / coarse.intervals
        res, backoff = _solve_with_backoff(tr, limits, tr.nlp.pack(t, st), self.floor, robust=robust,
                                           backoff=_rescaled_backoff(coarse.backoff, ratio))  # fmt: skip
        return MeshSolve(intervals, res, backoff)

    def solve(
        self,
        limits: Limits | None = None,
        warm: Solution | None = None,
        on_step: Callable[[str], None] | None = None,
        rescore: bool | None = None,
        settle: bool = True,
    ) -> Solution:
        """Solve for ``limits`` (default: the problem's), warm-starting from ``warm`` if given.

        A failed warm start falls back to a cold start from the baseline (or the minimum-peak
        cycle), and the notes say so. A solve that ends below its own admissible baseline (by more
        than the mesh tolerance) is solved again from the baseline's motion, and the ``baseline``
        check makes a reported optimum still below it ``unconverged``. ``on_step`` is called with
        the name of each step as it starts (baseline, solve, verify, panel). ``rescore`` (default
        ``[panel] rescore``) re-scores the optimum and its baseline by the panel method.

        The status is the one its checks earned (:meth:`~foilopt.ocp.solution.Solution.settled`):
        ``optimal`` only where verified, ``unverified`` (its message saying what was not) where a
        check did not run or did not reach (``mesh_check=False``, ``rescore=False``, a confirmation
        by the inviscid panel method alone beyond the measured angles). ``settle=False`` leaves such
        an optimum ``optimal`` with its :attr:`caveat`, for a caller that completes the checks later
        and settles then (a front's background panel check).
        """
        check_flags("Optimizer.solve", ("rescore",), rescore=rescore, settle=settle)
        rescore = self.problem.panel.rescore if rescore is None else rescore
        t_start = time.perf_counter()
        step = on_step or (lambda name: None)
        limits = limits or self.limits
        f: dict[str, Any] = {"status": "failed", "message": "", "problem": self.problem, "limits": limits,
                             "objective": self.objective, "forces": self.problem.model.forces, "notes": [],
                             "smallest_limit": {}, "meshes": {}}  # fmt: skip

        step("baseline")
        baseline = self.baselines.best(limits, self.objective, self.min_ct)
        if baseline.exists:
            f.update(baseline=baseline, baseline_profile=baseline.profile, baseline_beta=baseline.beta or math.nan,
                     baseline_scale=baseline.scale, baseline_ct=baseline.ct,
                     baseline_efficiency=baseline.efficiency, baseline_mode=baseline.mode or "")  # fmt: skip

        step("solve")
        mesh = self._solve_main(f, limits, baseline, warm)
        if mesh is None:
            self._not_infeasible(f, baseline)
            return _finish(f, t_start)
        mesh, not_infeasible = self._solve_from_admissible(f, limits, mesh)
        re_solved = False  # from the baseline, where the solve ended below it
        if mesh.result.success and baseline.exists:
            mesh, re_solved = self._not_below_baseline(f, limits, baseline, mesh)
        f["meshes"][mesh.intervals] = mesh
        status = _ipopt_status(mesh.result)
        if status != "optimal":
            f["message"] = f"Ipopt: {mesh.result.return_status}"
            if status == "infeasible" and self.objective == "ct" and self.floor is not None:
                f["message"] = self._floor_message(limits, baseline)
            elif status == "infeasible":
                f["message"] = (self._infeasible_message(f, limits)
                                or (self._ct_floor_message(limits) if self.floor is not None else None)
                                or f["message"])  # fmt: skip

        step("verify")
        change, against, tol, passed = math.nan, 2 * mesh.intervals, self.problem.solver.mesh_tol, False
        if status == "optimal" and self.mesh_check:
            mesh, change, against, tol, passed = self._refine(f, limits, mesh, warm)
        tr = self.transcribed(mesh.intervals)
        res = mesh.result
        f.update(intervals=mesh.intervals, ipopt_status=res.return_status, iterations=res.iterations,
                 solve_time=res.solve_time, solver=res.solver)  # fmt: skip
        dense = dense_grid_check(tr.nlp, res.w, limits)
        checks = [Check("ipopt", float(res.iterations), float(self.problem.solver.max_iter),
                        res.return_status == "Solve_Succeeded", "iterations", res.return_status)]  # fmt: skip
        checks += dense.checks
        _fill_metrics(f, tr.nlp, res, dense, self.objective)
        if status in ("optimal", "acceptable") and not dense.passed:
            status, f["message"] = "failed", f"verification failed: {dense.reason()}"
        if status == "optimal":
            f["sensitivity"] = _sensitivity(tr.nlp, res, limits)
            if self.mesh_check:
                f["mesh_change"] = change
                pair = sorted((mesh.intervals, against))
                f["converged"] = bool(passed)
                checks.append(mesh_check(change, tol, mesh.intervals, against, passed))
                reg_tol = self._tolerance(objective_of(tr.nlp, res.w, self.objective))
                reg, reg_note = _regularization_change(tr, mesh, limits, self.floor, self.objective, reg_tol)
                if reg_note:
                    f["notes"].append(reg_note)
                f["regularization_change"] = reg
                checks.append(regularization_check(reg, reg_tol))
                if not f["converged"]:
                    status = "unconverged"
                    within = (f"within mesh_atol = {self.problem.solver.mesh_atol:g} only, not confirmed on twice the "
                              "intervals" if abs(change) < tol else f"tolerance {tol:g}")  # fmt: skip
                    f["message"] = (f"the objective changes by {change:+.2e} from N = {pair[0]} to {pair[1]} ({within})"
                                    if math.isfinite(change) else f"mesh check failed: {f['notes'][-1]}")  # fmt: skip
                elif not math.isfinite(reg):  # an unchecked penalty is a hidden caveat, not a pass
                    status = "unconverged"
                    f["message"] = f"the penalty check failed: {reg_note}"
                elif abs(reg) >= reg_tol:
                    status = "unconverged"
                    f["message"] = (f"the anti-chattering penalty changes the objective by {reg:+.2e}" if not reg_note
                                    # a restart's cold barrier may leave the basin: the change may not be the penalty's
                                    else f"{reg_note} and ends {reg:+.2e} from the penalised optimum: the penalty's "
                                    "effect, or another local optimum")  # fmt: skip
        if status in WITH_NUMBERS and baseline.exists:
            value = objective_of(tr.nlp, res.w, self.objective)
            check = self._baseline_check(value, baseline)
            checks.append(check)
            if check.passed is False and status in ("optimal", "unconverged"):
                reason = (f"{self.objective} {value:.6g} is below its own admissible baseline's, "
                          f"{baseline.value(self.objective):.6g} ({baseline.name})"
                          + (", also re-solved from it" if re_solved else "")
                          + ": a stationary point or local optimum of the NLP, or a mesh too coarse to follow the "
                          "baseline")  # fmt: skip
                # an earlier reason (the mesh, the penalty) stays first
                f["message"] = reason if status == "optimal" else f"{f['message']}; and {reason}"
                status = "unconverged"
        f["status"], f["checks"] = status, tuple(checks)
        self._not_infeasible(f, baseline, not_infeasible)
        sol = _finish(f, t_start)
        if rescore and sol.status in WITH_NUMBERS:
            step("panel")
            sol = self.panel_scores.submit(sol).result()
        return sol.settled() if settle else sol

    def _not_infeasible(self, f: dict, baseline: Baseline, why: str = "") -> None:
        """An admissible baseline that meets the floor (where there is one) is a cycle that meets
        everything, as is a minimum-peak cycle under its own limit (``why`` then says so): where the
        NLP finds none, the problem is not infeasible, the solve failed. (At |alpha| bands below
        about 1 deg the NLP's margins between nodes can take the whole band.)"""
        if f["status"] != "infeasible":
            return
        if why:
            f["status"], f["message"] = "failed", why
            return
        if not baseline.exists:
            return
        if not self._meets_floor(baseline.ct, baseline.efficiency):
            return  # the baseline need not meet an efficiency floor: the floor may exclude every cycle
        f["status"] = "failed"
        f["message"] = (f"not infeasible: the baseline {baseline.name} meets every limit ({self.objective} "
                        f"{baseline.value(self.objective):.6g}), but the NLP on N = {f.get('intervals') or self.main.nlp.N} "
                        f"intervals finds no cycle ({f.get('ipopt_status', 'not run')}): its margins between nodes (a "
                        "narrow |alpha| band needs more [solver] intervals), or Ipopt, miss the admissible cycles")  # fmt: skip

    def _infeasible_message(self, f: dict, limits: Limits) -> str | None:
        """Which finite limit is below the smallest peak any admissible cycle needs under the
        others (:func:`min_peak_cycle`: the free channels' accelerations, jerks and amplitudes, and
        the actuators' loads), each smallest peak noted in ``f["smallest_limit"]``; where every
        minimum-peak NLP fails too, that (at least two limits, or one they all keep, exclude every
        cycle); None where every one alone admits a cycle (the limits exclude every cycle only
        together)."""
        below, failed, tried = [], [], 0
        for name, what in self._limit_names():
            limit = getattr(limits, name)
            if not math.isfinite(limit):
                continue
            smallest, res, _ = self.min_peak_cycle(what, limits)
            tried += 1
            if math.isnan(smallest):
                failed.append(res.return_status)
                continue
            f["smallest_limit"][name] = smallest
            if limit < smallest * (1 - 1e-9):
                below.append(_below_smallest(name, limit, smallest, self.problem))
        if tried and len(failed) == tried:  # each keeps every limit but its own peak
            kept = [f"|alpha| <= {math.degrees(self.main.nlp.ref.alpha_max):.4g} deg"]
            kept += [limit_label(k, getattr(limits, k)) for k in ("alpha_eff", "heave_rate", "pitch_rate")
                     if math.isfinite(getattr(limits, k))]  # fmt: skip
            return (f"no admissible cycle, and no minimum-peak NLP finds one ({', '.join(sorted(set(failed)))}): "
                    f"at least two of the limits, or one they all keep ({', '.join(kept)}), exclude every cycle on "
                    f"N = {self.main.nlp.N} intervals (a very narrow |alpha| band needs more intervals)")  # fmt: skip
        return "; ".join(below) or None

    def _ct_floor_message(self, limits: Limits) -> str | None:
        """Why an efficiency problem is infeasible where each limit alone admits a cycle: its CT floor
        ``min_ct`` is above the largest CT any admissible cycle reaches (the thrust NLP's optimum);
        None where that CT meets the floor, or the thrust NLP does not converge."""
        tr = Transcribed.build(self.problem, goal="thrust", path_limits=self.main.nlp.path_limits)
        start = _trajectory_start(tr.nlp, evaluate(self.problem, "harmonic").trajectory)
        res, _ = _solve_with_backoff(tr, limits, start, None)
        floor = self.problem.objective.min_ct
        if not res.success or floor is None or (best := objective_of(tr.nlp, res.w, "ct")) >= floor:
            return None
        return (f"min_ct = {floor:g} is above the largest CT any admissible cycle reaches under the limits, "
                f"{best:.4g}")  # fmt: skip

    def _floor_message(self, limits: Limits, baseline: Baseline) -> str:
        """Why a thrust problem with an efficiency floor is infeasible: the best efficiency any
        admissible cycle reaches under the other limits (at CT >= 0.001)."""
        tr = Transcribed.build(self.problem, goal="efficiency", path_limits=self.main.nlp.path_limits)
        start = baseline.metrics.trajectory if baseline.exists and baseline.scale == 1.0 else None
        start = start if start is not None else evaluate(self.problem, "harmonic").trajectory
        res, _ = _solve_with_backoff(tr, limits, _trajectory_start(tr.nlp, start), 1e-3)
        floor = self.problem.objective.min_efficiency
        if not res.success:
            return f"Ipopt: infeasible with min_efficiency = {floor:g} (the best-efficiency NLP: {res.return_status})"
        best = objective_of(tr.nlp, res.w, "efficiency")
        return (f"min_efficiency = {floor:g} is above the best efficiency any admissible cycle reaches under the "
                f"other limits, {best:.4g} (at CT >= 0.001)")  # fmt: skip


def _below_smallest(name: str, limit: float, smallest: float, problem: Problem) -> str:
    """Why a limit admits no cycle: it is below the smallest peak any cycle needs under the others
    (by how much, relative, where the two print alike: a limit at the minimum to round-off; and as
    a ratio where the problem gave this limit as one)."""
    gap = (
        f" ({(smallest - limit) / smallest:.2g} above the limit, relative)"
        if f"{limit:.6g}" == f"{smallest:.6g}"
        else ""
    )
    ratio_key = next((ch.ratio_key for ch in CHANNELS.values() if ch.accel_limit == name), None)
    given = getattr(problem.limits, ratio_key) if ratio_key else None
    if given is not None and (peak := ratio_scale(problem, name)) and math.isclose(limit, given * peak, rel_tol=1e-9):
        gap += f" ({ratio_key} = {given:g} given: the smallest is {smallest / peak:.4g})"
    return (f"{limit_label(name, limit)} is below the smallest peak any admissible cycle needs under the other "
            f"limits, {smallest:.6g} {LIMIT_UNITS[name]}{gap}")  # fmt: skip


def _rescaled_backoff(backoff: dict, ratio: float) -> dict:
    """A back-off for ``ratio`` times the intervals (2 or 1/2), from another mesh's: what a check
    point misses between nodes scales with the square of the spacing, and a per-interval back-off
    goes to both halves of its interval (or the larger of two goes to their union)."""
    out = {}
    for key, value in backoff.items():
        if isinstance(value, list):
            arr = np.asarray(value, dtype=float)
            out[key] = (np.repeat(arr / 4, 2) if ratio > 1 else 4 * arr.reshape(-1, 2).max(axis=1)).tolist()
        else:
            out[key] = value / 4 if ratio > 1 else 4 * value
    return out


def _min_peak_start(name: str) -> str:
    """The ``warm_start`` of a solve started from the minimum-peak cycle of limit ``name``."""
    return f"minimum-peak cycle of {name} (no feasible beta)"


def _finish(f: dict, t_start: float) -> Solution:
    f["notes"] = tuple(f["notes"])
    f["total_time"] = time.perf_counter() - t_start
    if f.get("status") not in WITH_NUMBERS:  # no cycle to report: no figures either
        for key in ("ct", "cp", "efficiency", "gain", "achieved_strouhal"):
            f.pop(key, None)
    sol = Solution(**f)
    nominal = sol.problem.motion.strouhal
    if sol.has_numbers and abs(sol.achieved_strouhal / nominal - 1) > STROUHAL_NOTE:
        # the free heave's stroke is the optimiser's: a cruise point asked for is not the one solved (every
        # solve's, a front's and a sweep's points too: a map's St axis is the nominal one)
        note = (f"the optimum's heave stroke gives St {sol.achieved_strouhal:.3g}, not the nominal {nominal:g} "
                f"({sol.achieved_strouhal / nominal - 1:+.0%}): its heave amplitude is {sol.heave_amplitude:.3g} c, "
                f"not {sol.problem.motion.heave_amplitude:g} c")  # fmt: skip
        sol = dataclasses.replace(sol, notes=(*sol.notes, note))
    return sol


@interrupt.clean
def optimize(
    problem: Problem,
    *,
    mesh_check: bool = True,
    rescore: bool | None = None,
    on_step: Callable[[str], None] | None = None,
    **limit_overrides: Any,
) -> Solution:
    """Maximise the cycle's mean thrust (or efficiency) under the actuation limits.

    Parameters
    ----------
    problem : Problem
        The case; ``[limits]``, ``[objective]`` and ``[solver]`` set up the NLP.
    mesh_check : bool
        Check the mesh against N/2 or 2N intervals (``[solver] mesh_estimate``; refining while
        the objective still changes by more than ``[solver] mesh_tol``, relative, unless by less
        than ``mesh_atol``, absolute, on two successive pairs of meshes) and without the
        anti-chattering penalty. The dense-grid check always runs.
    rescore : bool, optional
        Re-score the optimum and its baseline by the 2-D panel method (``ct_panel``,
        ``gain_panel``, ``confirmed``); default ``[panel] rescore`` (true).
    on_step : callable, optional
        Called with the name of each step as it starts (build, baseline, solve, verify).
    **limit_overrides : float or None
        Any ``[limits]`` key, e.g. ``heave_accel=3.0`` (m/s^2) or ``heave_accel_ratio=0.9``;
        None removes a limit. An SI value replaces the problem's ratio of the same axis and vice
        versa (``Problem.replace``, stricter, refuses a ratio beside its SI value).

    Returns
    -------
    Solution
        Never raises on a solver failure: the status says what happened. A verified local
        optimum has status "optimal".

    Raises
    ------
    ProblemError
        Bad input (one line): a limit on a prescribed channel, both an SI limit and its ratio in
        this call, ...
    TypeError
        ``problem`` is not a :class:`Problem`, a flag is not True or False, or a keyword is neither
        an option nor a ``[limits]`` key.

    Examples
    --------
    >>> sol = foilopt.optimize(foilopt.Problem(), heave_accel_ratio=0.9)  # doctest: +SKIP
    >>> sol.status, round(sol.ct, 3), round(sol.gain, 3)  # doctest: +SKIP
    ('unconfirmed', 1.103, 0.176)

    The paper case's optimum gains 17.6% over its baseline in the quasi-steady model, but the
    panel method does not confirm it (``sol.message``; docs/model.md section 8).
    """
    check_problem_argument(problem, "optimize")
    check_flags("optimize", ("rescore",), mesh_check=mesh_check, rescore=rescore)
    limit_keys = [f.name for f in dataclasses.fields(problem.limits)]
    for key in limit_overrides:
        if key in SI_ALIASES:  # the Limits field, in rad: a file's key is in degrees
            raise TypeError(f"optimize: unexpected keyword {key!r}: the [limits] key is {SI_ALIASES[key]!r}, in deg")
        if key not in limit_keys:
            raise unexpected_keyword("optimize", key, ["mesh_check", "rescore", "on_step", *limit_keys],
                                     f"mesh_check, rescore, on_step or a [limits] key ({', '.join(limit_keys)})")  # fmt: skip
    if on_step is not None and not callable(on_step):
        raise TypeError(f"optimize: on_step = {on_step!r}: expected a function of the step's name (or None)")
    t_start = time.perf_counter()
    if on_step:
        on_step("build")
    opt = Optimizer(with_limits(problem, **limit_overrides), mesh_check=bool(mesh_check))
    rescore = opt.problem.panel.rescore if rescore is None else bool(rescore)
    sol = opt.solve(on_step=on_step, rescore=rescore)
    notes = []  # what was not checked is said, not left to an empty field (fronts have their columns)
    for ch in CHANNELS.values():  # a limit given here replaces the file's other form of it (with_limits): said
        peak = ch.reference_peak(opt.ref)
        for given, other in ((ch.accel_limit, ch.ratio_key), (ch.ratio_key, ch.accel_limit)):
            if given not in limit_overrides or (was := getattr(problem.limits, other)) is None:
                continue
            si = was * peak if other == ch.ratio_key else was
            what = "removes" if limit_overrides[given] is None else "replaces"
            notes.append(f"{given} = {limit_overrides[given]!r} (given to optimize) {what} the problem's {other} = "
                         f"{was!r} ({si:.6g} {ch.accel_unit})")  # fmt: skip
    if sol.has_numbers and not mesh_check:
        notes.append(f"no mesh check (mesh_check = False): the objective carries the N = {sol.intervals} mesh's "
                       "error, not estimated")  # fmt: skip
    if sol.has_numbers and not rescore:
        notes.append(f"not re-scored by the panel method (rescore = False): the gain is the "
                       f"{opt.problem.model.forces} model's alone, not confirmed")  # fmt: skip
    # settled: an optimum a check left unverified is "unverified", its message saying which
    return dataclasses.replace(sol.settled(), notes=(*sol.notes, *notes), total_time=time.perf_counter() - t_start)


def _fill_metrics(f: dict, nlp: CycleNLP, res: NLPResult, dense: DenseGridCheck, objective: str) -> None:
    ct, cp = nlp.ct_cp(res.w)
    f.update(ct=ct, cp=cp, efficiency=efficiency(ct, cp))
    baseline = f.get("baseline_ct" if objective == "ct" else "baseline_efficiency", math.nan)
    value = ct if objective == "ct" else f["efficiency"]
    if math.isfinite(gain := gain_over(value, baseline)):
        f["gain"] = gain
    peaks = nlp.peak_accels(res.w)
    f.update(peak_heave_accel=peaks["heave"], peak_pitch_accel=peaks["pitch"])
    f.update(max_violation=dense.max_violation, limits_hold=dense.limits_hold, trajectory=dense.trajectory,
             objective_dense=dense.ct_dense if objective == "ct" else efficiency(dense.ct_dense, dense.cp_dense),
             max_alpha_deg=math.degrees(dense.peaks["alpha"]),
             max_alpha_eff_deg=math.degrees(dense.peaks["alpha_eff"]),
             heave_amplitude=dense.peaks["heave_amplitude"] / nlp.problem.foil.chord,
             achieved_strouhal=2 * dense.peaks["heave_amplitude"] * nlp.ref.frequency / nlp.fc.speed,
             actuators=actuator_summary(Drive.of(nlp.problem), dense.trajectory))  # fmt: skip


def _sensitivity(nlp: CycleNLP, res: NLPResult, limits: Limits) -> dict[str, float]:
    """d(objective)/d(limit) from the multipliers: the objective is minimised as -CT (or
    -eta), and a bound's multiplier is minus the derivative of the optimum with respect to it."""
    out = {}
    for ch in nlp.channels:
        scales = nlp.scales[ch.name]
        if math.isfinite(limits.accel(ch)):
            out[ch.accel_limit] = nlp.control_multipliers(res.lam_x, res.w, ch) / scales[2]
        if math.isfinite(limits.rate(ch)):
            out[ch.rate_limit] = nlp.state_multipliers(res.w, res.lam_x, res.lam_g, ch.rate_limit) / scales[1]
        if nlp.jerk and math.isfinite(limits.jerk(ch)):
            out[ch.jerk_limit] = nlp.control_multipliers(res.lam_x, res.w, ch, jerk=True) / (scales[2] * nlp.ref.omega)
        position = getattr(limits, ch.position_limit)
        if math.isfinite(position):
            lam = nlp.state_multipliers(res.w, res.lam_x, res.lam_g, ch.position_limit, position / scales[0])
            out[ch.position_limit] = lam / scales[0]
    for name in nlp.load_limits:
        out[name] = nlp.row_multipliers(res.w, res.lam_g, f"{name}_load") / nlp.load_scales[name]
    if nlp.has_alpha_eff and math.isfinite(limits.alpha_eff):  # its rows are in rad, unscaled
        out["alpha_eff"] = sum(nlp.row_multipliers(res.w, res.lam_g, rows) for rows in ("alpha_eff", "alpha_eff_mid"))
    return out


def _regularization_change(
    tr: Transcribed, mesh: MeshSolve, limits: Limits, floor: float | None, objective: str, tol: float
) -> tuple[float, str]:
    """The objective's relative change without the anti-chattering penalty, and a note ('' where
    a warm re-solve measured it).

    Re-solved from the penalised optimum: with its multipliers and a barrier starting at 1e-9,
    else a plain warm start (both stop at ``[solver] warm_max_iter``), else without multipliers.
    The penalised optimum is open to the problem without the penalty, so a re-solve that ends more
    than ``tol`` (relative) below it found another local optimum and measured nothing: NaN then,
    and NaN where no re-solve converges (the check could not be made)."""
    if tr.nlp.regularization == 0:
        return 0.0, ""
    res = mesh.result
    lam = (res.lam_x, res.lam_g)
    failed: list[str] = []
    for start, from_optimum in ((lam, True), (lam, False), (None, False)):
        r0, _ = _solve_with_backoff(tr, limits, res.w, floor, start, mesh.backoff, regularization=0.0,
                                    from_optimum=from_optimum)  # fmt: skip
        if r0.success:
            break
        failed.append(r0.return_status)
    else:
        return math.nan, f"no re-solve without the anti-chattering penalty converged ({', '.join(failed)})"
    penalised, free = objective_of(tr.nlp, res.w, objective), objective_of(tr.nlp, r0.w, objective)
    if start is not None:
        return free / penalised - 1, ""
    note = f"the penalty check re-solved without multipliers (the warm re-solves: {', '.join(failed)})"
    if free < penalised - tol * abs(penalised):
        return math.nan, f"{note} and found another local optimum ({objective} {penalised:.6g} -> {free:.6g})"
    return free / penalised - 1, note
