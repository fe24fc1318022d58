"""A correction loop with the panel method: the best cycle the panel method confirms.

A force model's optimum is the model's, not the flow's: where the panel method disagrees with
the model, the model optimum can be worse than the baseline. This loop is a trust-region method
with the panel method as the judge (Alexandrov et al. 1998, "A trust-region framework for
managing the use of approximation models"): from the best cycle so far (by the panel method),
maximise the corrected model ``CT_model(w) + g . (w - w_k)`` inside a box of half-width
``radius`` (scaled variables) around it, re-score the candidate by the panel method, accept it
only where the panel method confirms an improvement, and widen the box where the corrected model
predicted that improvement well (ratio above 3/4) or shrink it where the panel method did not
confirm it (to half the rejected step's size, where that is smaller than the box). ``g``
estimates the gradient of the panel-minus-model difference in the variables that set the motion
(the panel method sees nothing else) from the candidates scored so far (Broyden's rank-one update
along each step taken): zero at the start, so the first
candidate is the model's own, and where the model's optimum is already the start, the
correction is what moves it. Where the corrected model sees no improvement inside the box, the
box shrinks. It stops when the box is smaller than ``min_radius`` or after ``iterations``
candidates. Every accepted cycle meets the limits on the dense grid.

The result is a :class:`Corrected` record, not a :class:`Solution`: its cycle is not an optimum
of the NLP (it is the best the panel method confirmed along the path), so it carries no status
of the NLP, only what the panel method measured.
"""

from __future__ import annotations

import math
import numbers
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from foilopt import interrupt
from foilopt.io.arguments import check_problem_argument, check_same_case, checked_count, keyword_hints
from foilopt.io.schema import Problem, ProblemError, is_bool
from foilopt.model.evaluate import gain_over
from foilopt.model.limits import Limits
from foilopt.model.motion import peak_alpha_eff_deg
from foilopt.model.scoring import score_trajectory
from foilopt.ocp.panel_check import fine_problem
from foilopt.ocp.quality import dense_grid_check
from foilopt.ocp.solution import Solution
from foilopt.ocp.solve import Optimizer, _solve_with_backoff, _trajectory_start, objective_of


@dataclass(frozen=True)
class Corrected:
    """The best cycle the panel method confirmed along the trust-region path.

    Attributes
    ----------
    start : str
        What the loop started from (the baseline), or "the model optimum (kept)" where no
        candidate on the path beat the model's own optimum by the panel method.
    ct, efficiency : float
        The cycle's CT and efficiency by the NLP's force model (-).
    ct_panel, efficiency_panel : float
        By the panel method (-).
    baseline_ct_panel : float
        The baseline's CT by the panel method (-).
    gain_panel : float
        ``ct_panel / baseline_ct_panel - 1`` (-): the gain the panel method confirms (NaN where the baseline's
        panel CT is not positive).
    model_ct_panel : float
        The model optimum's CT by the panel method (-), for comparison.
    ct_panel_fine, baseline_ct_panel_fine, gain_panel_fine : float
        The cycle's and the baseline's CT by the panel method with twice the panels
        (:func:`foilopt.ocp.panel_check.fine_problem`), and the gain there: the loop judged every
        candidate at the default panelling, so this says whether its gain survives a finer one.
    max_alpha_eff_deg : float
        The cycle's largest effective angle at the three-quarter chord (deg): beyond the measured
        motions' (:mod:`foilopt.model.measured`), the panel method is the only check.
    iterations : int
        Candidates the loop proposed (the rows of ``history``), out of its budget of trust-region
        steps (a step where the corrected model sees no gain proposes none).
    history : DataFrame
        One row per candidate: ``radius, step`` (the box's half-width and the candidate's largest move
        in the motion's scaled variables), ``ct_model, ct_panel, predicted, actual, ratio`` (actual over
        predicted), ``accepted``, NaN where the candidate broke a limit on the dense grid (it is not
        scored, and the region shrinks);
        ``accepted``: the candidate beat the best cycle so far on the path, which starts at the
        baseline (not at the model optimum, which is kept at the end where nothing beat it).
    stop : str
        Why the loop stopped.
    trajectory : DataFrame
        The cycle on the dense grid (columns as :func:`foilopt.evaluate`'s).
    """

    start: str
    ct: float
    efficiency: float
    ct_panel: float
    efficiency_panel: float
    baseline_ct_panel: float
    gain_panel: float
    model_ct_panel: float
    ct_panel_fine: float
    baseline_ct_panel_fine: float
    gain_panel_fine: float
    max_alpha_eff_deg: float
    iterations: int
    history: pd.DataFrame
    stop: str
    run_time: float
    trajectory: pd.DataFrame = field(repr=False)

    def to_dict(self) -> dict:
        """The figures, JSON-ready (without the trajectory)."""
        out = {k: v for k, v in self.__dict__.items() if k not in ("history", "trajectory")}
        out["history"] = self.history.to_dict(orient="records")
        return out


@interrupt.clean
@keyword_hints
def panel_corrected(
    problem: Problem,
    limits: Limits | None = None,
    iterations: int = 12,
    radius: float = 0.2,
    min_radius: float = 2e-3,
    model_optimum: Solution | None = None,
) -> Corrected:
    """Improve a cycle with the panel method as the judge (a trust-region correction loop).

    Parameters
    ----------
    problem : Problem
        The case; its force model (``[model] forces``) proposes, the panel method decides.
    limits : Limits, optional
        The limits (default: the problem's).
    iterations : int
        At most this many trust-region steps, each scoring at most one candidate by the panel method.
    radius, min_radius : float
        Initial and smallest half-width of the trust region, in the NLP's scaled variables
        (positions, rates and accelerations over the reference motion's: O(1)).
    model_optimum : Solution, optional
        The model's optimum for these limits, already re-scored (solved here otherwise).

    Returns
    -------
    Corrected
        The best cycle the panel method confirmed, with the path that led to it.
    """
    check_problem_argument(problem, "panel_corrected")
    if limits is not None and not isinstance(limits, Limits):
        raise TypeError(f"panel_corrected: limits = {limits!r:.60}: expected a solution's .limits or None (set limits "
                        "on the problem instead: problem.replace(heave_accel=...))")  # fmt: skip
    if model_optimum is not None and not isinstance(model_optimum, Solution):
        raise TypeError(f"panel_corrected: model_optimum = {model_optimum!r:.60}: expected a foilopt.Solution or None")
    # 0: no step, the better of the baseline and the model optimum by the panel method
    iterations = checked_count(problem, "panel_corrected", "iterations", iterations, lo=0)
    for name, value in (("radius", radius), ("min_radius", min_radius)):
        if is_bool(value) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
            raise ProblemError(f"{problem.source}: panel_corrected: {name} = {value!r}: expected a finite number > 0 "
                               "(a half-width in the NLP's scaled variables, O(1))")  # fmt: skip
    radius, min_radius = float(radius), float(min_radius)
    if min_radius > radius:
        raise ProblemError(f"{problem.source}: panel_corrected: min_radius = {min_radius!r}: expected at most "
                           f"radius = {radius!r}")  # fmt: skip
    t0 = time.perf_counter()
    opt = Optimizer(problem, mesh_check=False)
    limits = limits or opt.limits
    if model_optimum is not None:  # it must be this loop's own start: the same case, model and limits
        check_same_case(problem, model_optimum.problem, "panel_corrected")
        if model_optimum.forces != problem.model.forces or model_optimum.limits != limits:
            what = (f"[model] forces = {model_optimum.forces!r} there, {problem.model.forces!r} here"
                    if model_optimum.forces != problem.model.forces else "other limits than these")  # fmt: skip
            raise ProblemError(f"{problem.source}: panel_corrected: model_optimum is solved with {what}: expected the "
                               "model's optimum for these limits (or None: solved here)")  # fmt: skip
        if model_optimum.has_numbers and not math.isfinite(model_optimum.ct_panel):
            raise ProblemError(f"{problem.source}: panel_corrected: model_optimum is not re-scored by the panel method: "
                               "expected one solved with rescore=True (or None: solved here)")  # fmt: skip
        judge = ("panels", "steps", "cycles", "free_wake")  # its panel scores must be this loop's judge's
        for key in judge:
            here, there = getattr(problem.panel, key), getattr(model_optimum.problem.panel, key)
            if here != there:
                raise ProblemError(f"{problem.source}: panel_corrected: model_optimum is re-scored with [panel] {key} = "
                                   f"{there!r} there, {here!r} here: expected this problem's panel method")  # fmt: skip
    sol = model_optimum or opt.solve(limits, rescore=True)
    if not sol.has_numbers or not math.isfinite(sol.baseline_ct_panel):
        raise ValueError(f"no admissible model optimum and baseline to start from ({sol.status}: {sol.message})")
    from foilopt.ocp.solve import Transcribed

    tr = Transcribed.build(problem, path_limits=opt.main.nlp.path_limits, correction=True)
    nlp = tr.nlp
    # From the baseline: the model's first proposal is its own way towards its optimum, and each
    # candidate the panel method scores teaches the correction g something.
    baseline = opt.baselines.best(limits, opt.objective, opt.min_ct)
    w = _trajectory_start(nlp, baseline.metrics.trajectory)  # type: ignore[union-attr]
    start, p_best, traj_best = f"the baseline {baseline.name}", sol.baseline_ct_panel, baseline.metrics.trajectory  # type: ignore[union-attr]
    rows, stop = [], f"its {iterations} trust-region steps taken"
    g = np.zeros(nlp.n_w)  # gradient of (panel CT - model CT) in the scaled variables
    # The panel method scores the motion only: a gradient along the limits' own variables (the
    # band's tangent points, free where their row is slack) would predict a gain for moving them,
    # and each candidate would be the same cycle scored again (a user's St 0.3 loop: 8 of 11).
    motion = np.zeros(nlp.n_w)
    motion[nlp.motion_index] = 1.0
    diff = p_best - objective_of(nlp, w, "ct")
    for _ in range(iterations):
        box = (w - radius, w + radius)
        res, _ = _solve_with_backoff(tr, limits, w, opt.floor, box=box, correction=g)
        dense = dense_grid_check(nlp, res.w, limits) if res.success else None
        if dense is None or not dense.limits_hold:
            rows.append({"radius": radius, "step": math.nan, "ct_model": math.nan, "ct_panel": math.nan,
                         "predicted": math.nan, "actual": math.nan, "ratio": math.nan, "accepted": False})  # fmt: skip
            radius /= 2
            if radius < min_radius:
                stop = "the trust region shrank below its smallest radius"
                break
            continue
        m_new, m_old = objective_of(nlp, res.w, "ct"), objective_of(nlp, w, "ct")
        step = (res.w - w) * motion
        predicted = m_new - m_old + float(g @ step)
        if predicted <= 1e-6 * abs(m_old):  # nothing to propose at this radius: look closer
            radius /= 2
            if radius < min_radius:
                stop = "the corrected model sees no improvement in any trust region down to its smallest radius"
                break
            continue
        p_new = score_trajectory(problem, dense.trajectory, "panel").ct
        actual = p_new - p_best
        # Broyden: the new sample of the difference, along the step just taken
        diff_new = p_new - m_new
        if (size := float(step @ step)) > 0:  # (a candidate that is the start again teaches nothing)
            g = g + ((diff_new - diff) - float(g @ step)) * step / size
        ratio = actual / predicted
        accepted = actual > 0
        rows.append({"radius": radius, "step": float(np.abs(step).max()), "ct_model": m_new, "ct_panel": p_new,
                     "predicted": predicted, "actual": actual, "ratio": ratio, "accepted": accepted})  # fmt: skip
        if accepted:
            w, p_best, traj_best, diff = res.w, p_new, dense.trajectory, diff_new
            if ratio > 0.75:
                radius *= 2
        else:  # below the step's own size: a box it did not fill would give the same candidate again
            radius = min(radius, float(np.abs(step).max())) / 2
        if radius < min_radius:
            stop = "the trust region shrank below its smallest radius"
            break
    kept = sol.ct_panel > p_best  # the model optimum itself, if the path never beat it
    if kept:
        w, traj_best, start = _trajectory_start(nlp, sol.trajectory), sol.trajectory, "the model optimum (kept)"
    final = score_trajectory(problem, traj_best, "panel")
    fine, fine_base = (score_trajectory(fine_problem(problem), t, "panel").ct
                       for t in (traj_best, baseline.metrics.trajectory))  # type: ignore[union-attr]  # fmt: skip
    ct, cp = nlp.ct_cp(w)
    # a kept optimum is the model's own numbers (its mesh may be finer than this NLP's, which would re-pack it)
    efficiency = sol.efficiency if kept else (ct / cp if ct > 0 and cp > 0 else math.nan)
    ct = sol.ct if kept else ct
    return Corrected(
        start=start,
        ct=ct,
        efficiency=efficiency,
        ct_panel=final.ct,
        efficiency_panel=final.efficiency,
        baseline_ct_panel=sol.baseline_ct_panel,
        gain_panel=gain_over(final.ct, sol.baseline_ct_panel),
        model_ct_panel=sol.ct_panel,
        ct_panel_fine=fine,
        baseline_ct_panel_fine=fine_base,
        gain_panel_fine=gain_over(fine, fine_base),
        max_alpha_eff_deg=peak_alpha_eff_deg(problem, traj_best),
        iterations=len(rows),
        history=pd.DataFrame(
            rows, columns=["radius", "step", "ct_model", "ct_panel", "predicted", "actual", "ratio", "accepted"]
        ),
        stop=stop,
        run_time=time.perf_counter() - t0,
        trajectory=traj_best,
    )


__all__ = ["Corrected", "panel_corrected"]
