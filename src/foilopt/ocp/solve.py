"""``foilopt.optimize``: baseline, warm start, solve, back-off, verification, mesh check."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from foilopt.io.results import jsonable, provenance
from foilopt.io.schema import Problem
from foilopt.model.evaluate import efficiency, evaluate, reference_of
from foilopt.ocp.build import CycleNLP, NLPResult
from foilopt.ocp.limits import LIMIT_UNITS, Limits, resolve_limits, with_limits
from foilopt.ocp.verify import LIMIT_TOL, Verification, continuous_excess, limit_values, verify
from foilopt.studies.baseline import Baseline, Baselines

MESH_TOL = 1e-3
#: Limits imposed at nodes and check points only, whose between-node excess is backed off.
PATH_LIMITS = ("alpha", "heave_rate", "pitch_rate", "heave_amplitude")
INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected",)


@dataclass
class Solution:
    """One verified (or flagged) optimum of a foil cycle.

    All accelerations in m/s^2 (heave) and rad/s^2 (pitch); coefficients dimensionless.

    Attributes
    ----------
    status : str
        "optimal" (Ipopt converged and the dense-grid checks passed), "infeasible"
        (no admissible cycle meets the limits) or "failed" (anything else: see ``reason``).
    ipopt_status : str
        Ipopt's own return status of the main solve.
    reason : str
        Why the status is not "optimal" (empty otherwise).
    ct, cp, efficiency : float
        Mean thrust and power coefficients and their ratio, of the NLP (-).
    baseline_beta, baseline_ct : float
        The best feasible modified(beta) profile and its CT (NaN when none is feasible).
    gain : float
        ``ct / baseline_ct - 1`` (NaN without a baseline).
    peak_heave_accel, peak_pitch_accel : float
        Peak accelerations of the optimum (exact: the controls are piecewise constant).
    max_alpha_deg : float
        Largest |alpha| (deg).
    heave_amplitude : float
        max |h| / c (-).
    max_violation : dict
        Largest excess of each limit on the dense grid (SI; 0 where it holds).
    ct_dense : float
        CT recomputed by the NumPy evaluation path on the dense grid (-).
    mesh_change : float
        Relative CT change of a re-solve on 2N intervals (NaN if not run).
    converged : bool
        ``|mesh_change| < 1e-3``.
    regularization_change : float
        Relative CT change when the anti-chattering penalty is switched off (0 without one).
    sensitivity : dict
        d(objective)/d(limit) for each active limit, from the Lagrange multipliers
        (per unit of the limit, SI).
    iterations : int
        Ipopt iterations of the main solve (with its back-off re-solves).
    solve_time : float
        Wall time of the main solve and its back-off re-solves, in Ipopt (s).
    warm_start : str
        What the solver started from. A failed warm start is retried cold (baseline or
        minimum-peak cycle), and a failed cold start once more from the harmonic motion
        with adjusted barrier options; ``notes`` records each retry.
    trajectory : DataFrame
        The dense-grid trajectory, columns as :func:`foilopt.evaluate`'s.
    """

    status: str
    ipopt_status: str
    reason: str
    problem: Problem
    limits: Limits
    ct: float = math.nan
    cp: float = math.nan
    efficiency: float = math.nan
    baseline_beta: float = math.nan
    baseline_ct: float = math.nan
    baseline_mode: str = ""
    gain: float = math.nan
    peak_heave_accel: float = math.nan
    peak_pitch_accel: float = math.nan
    max_alpha_deg: float = math.nan
    heave_amplitude: float = math.nan
    max_violation: dict[str, float] = field(default_factory=dict)
    limits_hold: bool = False
    ct_dense: float = math.nan
    mesh_change: float = math.nan
    converged: bool = False
    regularization_change: float = math.nan
    sensitivity: dict[str, float] = field(default_factory=dict)
    smallest_limit: dict[str, float] = field(default_factory=dict)
    iterations: int = 0
    solve_time: float = 0.0
    total_time: float = 0.0
    warm_start: str = ""
    backoff: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    trajectory: pd.DataFrame | None = field(default=None, repr=False)
    nlp_result: NLPResult | None = field(default=None, repr=False)
    fine_result: NLPResult | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status == "optimal"

    def to_dict(self) -> dict[str, Any]:
        """Everything but the trajectory and the raw NLP vectors, JSON-ready."""
        out: dict[str, Any] = provenance(
            self.problem,
            limits_si={k: v for k, v in self.limits.as_dict().items() if math.isfinite(v)},
            limit_units={**LIMIT_UNITS, "heave_amplitude": "m"},
        )
        skip = {"problem", "limits", "trajectory", "nlp_result", "fine_result"}
        for key, value in self.__dict__.items():
            if key not in skip:
                out[key] = value
        return out

    def to_json(self) -> str:
        """The solution as JSON (problem echoed, versions, status, metrics, verification)."""
        return json.dumps(jsonable(self.to_dict()), indent=2)


def _solve_with_backoff(
    nlp: CycleNLP,
    limits: Limits,
    w0: np.ndarray,
    floor: float | None,
    lam: tuple[np.ndarray, np.ndarray] | None = None,
    backoff: dict[str, float] | None = None,
    regularization: float | None = None,
    rounds: int = 4,
    robust: bool = False,
) -> tuple[NLPResult, dict[str, float]]:
    """Solve, then tighten path limits by their continuous between-node excess and re-solve
    (warm) until each holds; the acceleration limits are exact and need none."""
    backoff = dict(backoff or {})
    kw = {"floor": floor, "regularization": regularization, "robust": robust}
    res = nlp.solve(limits, w0, *(lam or (None, None)), backoff=backoff, **kw)
    values = limit_values(nlp, limits)
    per = 4 * nlp.problem.solver.verify_factor
    for _ in range(rounds):
        if not res.success:
            break
        excess = continuous_excess(nlp, res.w, limits, per)
        over = {k: v for k, v in excess.items() if k in PATH_LIMITS and v > 0.05 * LIMIT_TOL * values[k]}
        if not over:
            break
        for k, v in over.items():
            backoff[k] = backoff.get(k, 0.0) + 1.05 * v + 1e-3 * LIMIT_TOL * values[k]
        t, it = res.solve_time, res.iterations
        res = nlp.solve(limits, res.w, res.lam_x, res.lam_g, backoff=backoff, **kw)
        res.solve_time += t
        res.iterations += it
    return res, backoff


def _status(res: NLPResult) -> str:
    if res.success:
        return "optimal"
    if res.return_status in INFEASIBLE_STATUSES:
        return "infeasible"
    return "failed"


def _floor(problem: Problem) -> float | None:
    obj = problem.objective
    return obj.min_efficiency if obj.maximize == "thrust" else obj.min_ct


def _trajectory_start(nlp: CycleNLP, traj: pd.DataFrame) -> np.ndarray:
    return nlp.pack(traj.t.to_numpy(), {c: traj[c].to_numpy() for c in traj.columns})


def smallest_accel(
    problem: Problem, channel: str, limits: Limits | None = None, path_limits: tuple[str, ...] | None = None
) -> tuple[float, NLPResult, CycleNLP]:
    """The smallest peak acceleration of ``channel`` ("heave" or "pitch") that any admissible
    cycle can meet under the other limits: an NLP that minimises the peak itself.

    Parameters
    ----------
    problem : Problem
        The case.
    channel : {"heave", "pitch"}
        Whose peak acceleration is minimised (it must be free in the problem's mode).
    limits : Limits, optional
        The other limits (default: the problem's); this channel's acceleration limit is ignored.
    path_limits : tuple of str, optional
        State limits checked between nodes (default: those the problem limits).

    Returns
    -------
    peak : float
        The smallest peak (m/s^2 or rad/s^2); NaN when the NLP fails.
    result : NLPResult
        That NLP's solution.
    nlp : CycleNLP
        The minimum-peak NLP.
    """
    limits = limits or resolve_limits(problem, reference_of(problem))
    goal = "min-heave-accel" if channel == "heave" else "min-pitch-accel"
    nlp = CycleNLP(problem, goal=goal, path_limits=path_limits)  # type: ignore[arg-type]
    free_limits = limits.with_(**{f"{channel}_accel": math.inf})
    w0 = _trajectory_start(nlp, evaluate(problem, "harmonic").trajectory)
    res, _ = _solve_with_backoff(nlp, free_limits, w0, floor=None)
    return (nlp.slack_value(res.w) if res.success else math.nan), res, nlp


class Optimizer:
    """Build once, call many: the NLPs of one problem, solved for any limits.

    Holds the N-interval NLP, the 2N one for the mesh check (built on first use) and
    the beta families of the baseline. :meth:`solve` can warm-start from a neighbouring
    solution (primal and dual), which is how a front is traced. Holds CasADi objects:
    rebuild it from the problem in each worker process, never pickle it.

    Parameters
    ----------
    problem : Problem
        The case; its ``[limits]`` are the default limits of :meth:`solve` and decide
        which state limits the NLP checks between nodes.
    verify_solution : bool
        Run the mesh (2N) and regularization re-solves on every optimum.
    """

    def __init__(self, problem: Problem, verify_solution: bool = True) -> None:
        self.problem = problem
        self.ref = reference_of(problem)
        self.limits = resolve_limits(problem, self.ref)
        self.verify_solution = verify_solution
        self.nlp = CycleNLP(problem)
        self.baselines = Baselines(problem)
        self._fine: CycleNLP | None = None
        self._min_peak: dict[str, tuple[float, NLPResult, CycleNLP]] = {}
        self.floor = _floor(problem)

    def smallest_accel(self, channel: str, limits: Limits | None = None) -> tuple[float, NLPResult, CycleNLP]:
        """:func:`smallest_accel` under ``limits`` (default: the problem's), cached per limits."""
        limits = limits or self.limits
        key = (channel, tuple(v for k, v in limits.as_dict().items() if k != f"{channel}_accel"))
        if key not in self._min_peak:
            self._min_peak[key] = smallest_accel(self.problem, channel, limits, self.nlp.path_limits)
        return self._min_peak[key]

    def _start(self, sol: Solution, limits: Limits, baseline: Baseline) -> np.ndarray | None:
        """Initial point from the baseline, or from the minimum-peak cycle; None when infeasible
        (``sol`` then carries the status and reason)."""
        nlp = self.nlp
        if baseline.beta is not None:
            sol.warm_start = f"modified({baseline.beta:.6g}) baseline, {baseline.mode}"
            return _trajectory_start(nlp, baseline.metrics.trajectory)  # type: ignore[union-attr]
        sol.notes.append("no modified(beta) profile meets the limits")
        w0 = None
        for channel in nlp.channels:
            limit = getattr(limits, f"{channel}_accel")
            if not math.isfinite(limit):
                continue
            smallest, res_min, nlp_min = self.smallest_accel(channel, limits)
            sol.smallest_limit[f"{channel}_accel"] = smallest
            if math.isnan(smallest):
                sol.status, sol.ipopt_status = _status(res_min), res_min.return_status
                sol.reason = f"no admissible cycle under the other limits (minimum-peak NLP: {res_min.return_status})"
                return None
            if limit < smallest * (1 - 1e-9):
                unit = LIMIT_UNITS[f"{channel}_accel"]
                sol.status, sol.ipopt_status = "infeasible", "not run"
                sol.reason = (
                    f"{channel}_accel = {limit:.6g} {unit} is below the smallest peak {channel} acceleration "
                    f"any admissible cycle needs, {smallest:.6g} {unit}"
                )
                return None
            if w0 is None:
                t, st = nlp_min.dense(res_min.w, self.problem.solver.verify_factor)
                w0 = nlp.pack(t, st)
                sol.warm_start = f"minimum-peak-{channel}-acceleration cycle (no feasible beta)"
        if w0 is None:
            w0 = _trajectory_start(nlp, evaluate(self.problem, "harmonic").trajectory)
            sol.warm_start = "reference harmonic motion (no feasible beta)"
        sol.notes.append(f"started from the {sol.warm_start.split(' (')[0]}")
        return w0

    def solve(
        self,
        limits: Limits | None = None,
        warm: Solution | None = None,
        on_phase: Callable[[str], None] | None = None,
    ) -> Solution:
        """Solve for ``limits`` (default: the problem's), warm-starting from ``warm`` if given.

        A failed warm start falls back to a cold start from the baseline (or the
        minimum-peak cycle), and the notes say so.
        """
        t_start = time.perf_counter()
        phase = on_phase or (lambda name: None)
        limits = limits or self.limits
        nlp = self.nlp
        sol = Solution(status="failed", ipopt_status="not run", reason="", problem=self.problem, limits=limits)

        phase("baseline")
        baseline = self.baselines.best(limits)
        if baseline.beta is not None:
            sol.baseline_beta, sol.baseline_ct, sol.baseline_mode = baseline.beta, baseline.ct, baseline.mode or ""

        phase("solve")
        res = None
        backoff: dict[str, float] = {}
        prev = warm.nlp_result if warm is not None else None
        if prev is not None and prev.success:
            res, backoff = _solve_with_backoff(nlp, limits, prev.w, self.floor, (prev.lam_x, prev.lam_g), warm.backoff)
            sol.warm_start = "neighbouring solution (primal and dual)"
            if not res.success:
                sol.notes.append(f"warm start failed ({res.return_status}); cold start")
        if res is None or not res.success:
            w0 = self._start(sol, limits, baseline)
            if w0 is None:
                sol.total_time = time.perf_counter() - t_start
                return sol
            tried = [res] if res is not None else []
            res, backoff = _solve_with_backoff(nlp, limits, w0, self.floor)
            if not res.success and res.return_status not in INFEASIBLE_STATUSES:
                # Last retry: another initial guess (the reference harmonic motion) and
                # adjusted barrier options.
                sol.notes.append(f"cold start failed ({res.return_status}); retry from the harmonic motion")
                tried.append(res)
                w_ref = _trajectory_start(nlp, evaluate(self.problem, "harmonic").trajectory)
                res, backoff = _solve_with_backoff(nlp, limits, w_ref, self.floor, robust=True)
            for t in tried:
                res.solve_time += t.solve_time
                res.iterations += t.iterations
        sol.nlp_result, sol.backoff = res, backoff
        sol.ipopt_status, sol.iterations, sol.solve_time = res.return_status, res.iterations, res.solve_time
        sol.status = _status(res)
        if sol.status != "optimal":
            sol.reason = f"Ipopt: {res.return_status}"
        _fill_metrics(sol, nlp, res)

        phase("verify")
        ver = verify(nlp, res.w, limits)
        _fill_verification(sol, ver)
        if sol.status == "optimal" and not ver.passed:
            sol.status, sol.reason = "failed", f"verification failed: {ver.reason()}"
        if sol.status == "optimal":
            sol.sensitivity = _sensitivity(nlp, res, limits)
            if self.verify_solution:
                _regularization_check(sol, nlp, res, limits, self.floor, backoff)
                if self._fine is None:
                    self._fine = CycleNLP(self.problem, intervals=2 * nlp.N, path_limits=nlp.path_limits)
                _mesh_check(sol, self._fine, ver, limits, self.floor, backoff, warm.fine_result if warm else None)
        sol.total_time = time.perf_counter() - t_start
        return sol


def optimize(
    problem: Problem,
    *,
    verify_solution: bool = True,
    on_phase: Callable[[str], None] | None = None,
    **limit_overrides: Any,
) -> Solution:
    """Maximise the cycle's mean thrust (or efficiency) under the actuation limits.

    Parameters
    ----------
    problem : Problem
        The case; ``[limits]``, ``[objective]`` and ``[solver]`` set up the NLP.
    verify_solution : bool
        Run the mesh (2N) and regularization re-solves (the dense-grid check always runs).
    on_phase : callable, optional
        Called with the name of each phase as it starts (build, baseline, solve, verify).
    **limit_overrides : float or None
        Any ``[limits]`` key, e.g. ``heave_accel=3.0`` (m/s^2) or ``heave_accel_ratio=0.9``;
        None removes a limit.

    Returns
    -------
    Solution
        Never raises on a solver failure: the status says what happened, and a failed
        solve carries its last iterate, flagged.

    Examples
    --------
    >>> sol = foilopt.optimize(foilopt.Problem(), heave_accel_ratio=0.9)  # doctest: +SKIP
    >>> sol.status, round(sol.ct, 3), round(sol.gain, 3)  # doctest: +SKIP
    ('optimal', 1.102, 0.175)
    """
    t_start = time.perf_counter()
    if on_phase:
        on_phase("build")
    opt = Optimizer(with_limits(problem, **limit_overrides), verify_solution=verify_solution)
    sol = opt.solve(on_phase=on_phase)
    sol.total_time = time.perf_counter() - t_start
    return sol


def _fill_metrics(sol: Solution, nlp: CycleNLP, res: NLPResult) -> None:
    ct, cp = nlp.ct_cp(res.w)
    sol.ct, sol.cp, sol.efficiency = ct, cp, efficiency(ct, cp)
    if math.isfinite(sol.baseline_ct):
        sol.gain = ct / sol.baseline_ct - 1
    u = res.w[nlp._u_index]
    peak = {c: float(np.max(np.abs(u[i]))) * nlp.scales[c][2] for i, c in enumerate(nlp.channels)}
    sol.peak_heave_accel = peak.get("heave", nlp.ref.heave_accel)
    sol.peak_pitch_accel = peak.get("pitch", nlp.ref.pitch_accel)


def _fill_verification(sol: Solution, ver: Verification) -> None:
    sol.max_violation, sol.limits_hold, sol.ct_dense = ver.max_violation, ver.limits_hold, ver.ct_dense
    sol.max_alpha_deg = math.degrees(ver.peaks["alpha"])
    sol.heave_amplitude = ver.peaks["heave_amplitude"] / sol.problem.foil.chord
    sol.trajectory = ver.trajectory


def _sensitivity(nlp: CycleNLP, res: NLPResult, limits: Limits) -> dict[str, float]:
    """d(objective)/d(limit) from the multipliers: the objective is minimised as -CT (or
    -eta), and a bound's multiplier is minus the derivative of the optimum with respect to it."""
    out = {}
    for c in nlp.channels:
        if math.isfinite(getattr(limits, f"{c}_accel")):
            out[f"{c}_accel"] = nlp.control_multipliers(res.lam_x, res.w, c) / nlp.scales[c][2]
        if math.isfinite(getattr(limits, f"{c}_rate")):
            out[f"{c}_rate"] = nlp.state_multipliers(res, f"{c}_rate") / nlp.scales[c][1]
    if "heave" in nlp.channels and math.isfinite(limits.heave_amplitude):
        out["heave_amplitude"] = nlp.state_multipliers(res, "heave_amplitude") / nlp.scales["heave"][0]
    return out


def _regularization_check(
    sol: Solution, nlp: CycleNLP, res: NLPResult, limits: Limits, floor: float | None, backoff: dict[str, float]
) -> None:
    """CT without the anti-chattering penalty, warm-started from the solution."""
    if nlp.regularization == 0:
        sol.regularization_change = 0.0
        return
    r0, _ = _solve_with_backoff(nlp, limits, res.w, floor, (res.lam_x, res.lam_g), backoff, regularization=0.0)
    if r0.success:
        sol.regularization_change = nlp.ct_cp(r0.w)[0] / sol.ct - 1
    else:
        sol.notes.append(f"re-solve without regularization: {r0.return_status}")


def _mesh_check(
    sol: Solution,
    fine: CycleNLP,
    ver: Verification,
    limits: Limits,
    floor: float | None,
    backoff: dict[str, float],
    warm: NLPResult | None = None,
) -> None:
    """Re-solve on the 2N-interval NLP ``fine`` and report the relative CT change: warm from the
    neighbouring point's fine solution when there is one, else from this solution interpolated."""
    r2 = None
    if warm is not None and warm.success:
        r2, _ = _solve_with_backoff(fine, limits, warm.w, floor, (warm.lam_x, warm.lam_g), backoff)
    if r2 is None or not r2.success:
        w0 = _trajectory_start(fine, ver.trajectory)
        r2, _ = _solve_with_backoff(fine, limits, w0, floor, backoff={k: v / 4 for k, v in backoff.items()})
    sol.fine_result = r2
    if r2.success:
        sol.mesh_change = fine.ct_cp(r2.w)[0] / sol.ct - 1
        sol.converged = abs(sol.mesh_change) < MESH_TOL
    else:
        sol.notes.append(f"re-solve on {fine.N} intervals: {r2.return_status}")
