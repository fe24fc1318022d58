"""The panel method's check of an optimum (docs/model.md sections 6 and 8): its cycle and its baseline's
re-scored by the 2-D panel method, and what that means for the status. An optimum the panel
method finds worse than its baseline is ``unconfirmed``: the force model's optimum, not better
physics. So is one whose actuator loads, with the panel method's fluid loads, break a load limit
the NLP held by its own model's (a rig that could not drive it).

The check runs one of two ways, with the same numbers (the panel method is deterministic, and a
worker runs the same code on the same numbers):

- inline, right after a solve (:class:`PanelScores`, in :meth:`Optimizer.solve`);
- in one background worker (a forked process on Linux) while a chain solves its next points
  (:class:`BackgroundPanel`, in :func:`foilopt.studies.chains.run_chain`). The panel method is most of a re-scored front's
  time (0.09 s a cycle against 0.04 s a warm solve on paper-st04), and a chain's next solve
  needs only this point's cycle, not its score: on two cores the two overlap.

Either way :func:`confirm` turns the two scores into the point's panel columns, check and status.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import Executor, Future
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from foilopt.background import BackgroundWorker, Here, unbroken
from foilopt.io.schema import Problem
from foilopt.model.actuators import LOADS, Drive, actuator_columns, load_peaks_of
from foilopt.model.baseline import Baseline
from foilopt.model.evaluate import gain_over, reference_of
from foilopt.model.limits import LIMIT_UNITS
from foilopt.model.measured import beyond_measured, largest_measured_alpha_eff_deg
from foilopt.model.scoring import Score, score_trajectory
from foilopt.ocp.quality import Check
from foilopt.ocp.solution import CONVERGED, Solution

PANEL_DRAG_NOTE = (
    "the cycle's {what} minus the baseline's, both re-scored by the 2-D panel method (must be >= 0): the baseline's "
    "is not positive there, so no relative gain"
)
PANEL_NOTE = (
    "the gain over the baseline, both re-scored by the 2-D panel method (must be >= 0; over a baseline in "
    "drag no relative gain: the cycle's CT must be at least the baseline's)"
)


#: A panel verdict this close (the two cycles' panel CTs differ by less than this share of the
#: larger) is judged again with :data:`FINE_PANELS` times the panels, and must hold there too. The
#: body's panels, not the time steps, move the verdict: free-st04-unsteady's optimum gained +0.83% on
#: its baseline at 120 panels (100 or 200 steps) and -0.59% at 240 (100 steps), -1.49% at 480;
#: paper-st04-unsteady's +3.19%, +2.89% at 240, +2.78% at 480. 5% is twice the largest move.
CLOSE_VERDICT = 0.05
#: The finer panelling of a close verdict: this many times ``[panel] panels``.
FINE_PANELS = 2
#: A confirmed cycle whose CT by the panel method is further than this (relative) from the NLP
#: model's says so in its notes (a vehicle engineer's: 0.102 against 0.206).
THRUST_DISAGREE = 0.25


#: A load limit the panel method's loads break by more than this share of it is not confirmed. Its
#: peaks are resolved to about 0.5%: paper-st04-rig-unsteady's optimum at heave_force = 12 N (N = 100)
#: has a peak of 14.39 N by the panel method at 100 steps and 120 panels, 14.42 N at 200 steps, 14.45
#: N at 400, 14.39 N at 240 panels, 14.37 N at 400 steps and 240 panels (by the unsteady model,
#: which the NLP held: 12.00 N).
PANEL_LOAD_TOL = 0.01


def panel_load_peaks(problem: Problem, trajectory: pd.DataFrame, score: Score) -> dict[str, float]:
    """What each load limit bounds (N, N m, W: :func:`foilopt.model.actuators.load_peaks_of`) with
    the panel method's fluid loads: its lateral force and moment, a periodic spline through its
    time steps, on the cycle's own grid (the solution's dense grid: its own inertia terms there,
    not the NLP's closed intervals, whose peaks may be a little higher: within the tolerance)."""
    period = reference_of(problem).period
    t = trajectory.t.to_numpy(dtype=float)
    lt = score.loads.t.to_numpy(dtype=float)
    closed = np.append(lt, lt[0] + period)
    fluid = {
        name: CubicSpline(closed, np.append(v := score.loads[name].to_numpy(dtype=float), v[0]), bc_type="periodic")(
            np.mod(t - lt[0], period) + lt[0]
        )
        for name in ("lateral", "moment")
    }
    table = {key: trajectory[key].to_numpy(dtype=float) for key in ("hdot", "hddot", "theta", "thetadot", "thetaddot")}
    return load_peaks_of(actuator_columns(Drive.of(problem), {**table, **fluid}))


def _load_verdict(sol: Solution, own: Score, base: Score | None) -> tuple[list[Check], str]:
    """The ``panel <limit>`` checks of the load limits ``sol`` holds, and what the panel method's
    loads break ('' where none: "heave_force = 12 N: its peak 14.7 N (+22.9%, the baseline's ...),
    which the unsteady model's meet")."""
    # the load limits only: the others are kinematic, the same by every model
    limits = {} if sol.limits is None else {name: v for name, v in sol.limits.active().items() if name in LOADS}
    if not limits or own.loads is None:
        return [], ""
    peaks = panel_load_peaks(sol.problem, sol.trajectory, own)
    theirs = {}
    if base is not None and base.loads is not None and sol.baseline is not None and sol.baseline.metrics is not None:
        theirs = panel_load_peaks(sol.problem, sol.baseline.metrics.trajectory, base)
    checks, broken = [], []
    for name, value in limits.items():
        unit, excess = LIMIT_UNITS[name], peaks[name] - value
        ok = excess <= PANEL_LOAD_TOL * value
        checks.append(Check(f"panel {name}", excess, PANEL_LOAD_TOL * value, ok, unit,
                            f"the largest excess over {value:.6g} with the panel method's fluid loads (the "
                            f"{sol.forces} model's were held)"))  # fmt: skip
        if not ok:
            base_text = f", the baseline's {theirs[name]:.4g} {unit}" if name in theirs else ""
            broken.append(f"{name} = {value:.4g} {unit}: its peak {peaks[name]:.4g} {unit} ({peaks[name] / value - 1:+.1%}"
                          f"{base_text})")  # fmt: skip
    return checks, f"{', '.join(broken)}, which the {sol.forces} model's meet" if broken else ""


def fine_problem(problem: Problem) -> Problem:
    """``problem`` with :data:`FINE_PANELS` times its panels (the finer check of a close verdict)."""
    return problem.replace(panels=min(FINE_PANELS * problem.panel.panels, 2000))


def is_close(mine: float, theirs: float) -> bool:
    """Whether two panel scores are close enough for the finer check (:data:`CLOSE_VERDICT`)."""
    return (
        math.isfinite(mine)
        and math.isfinite(theirs)
        and abs(mine - theirs) < CLOSE_VERDICT * max(abs(mine), abs(theirs))
    )


def judged(score: Score, objective: str) -> float:
    """What the panel verdict compares of a score: its CT (``objective = "ct"``) or efficiency."""
    return score.ct if objective == "ct" else score.efficiency


def score_cycle(problem: Problem, trajectory: pd.DataFrame) -> Score:
    """``trajectory`` (a cycle on the dense grid) scored by the panel method, with ``problem``'s
    flow, foil and ``[panel]`` settings."""
    return score_trajectory(problem, trajectory, "panel")


def score_baseline(problem: Problem, baseline: Baseline) -> Score:
    """The baseline's cycle (evaluated by the caller: :attr:`Baseline.metrics`) scored by the panel
    method."""
    return score_cycle(problem, baseline.metrics.trajectory)  # type: ignore[union-attr]


def baseline_key(problem: Problem, baseline: Baseline) -> tuple:
    """What identifies a baseline's score: neighbouring points of a front often share it, and the
    chains of a sweep each have their own problem (a harmonic baseline's numbers are the same at
    every Strouhal number)."""
    return (problem, baseline.mode, baseline.profile, baseline.beta, baseline.scale)


def _percent(x: float) -> str:
    """``-25.0%``; a change below 0.1% with two significant digits (``-0.0035%``, not ``-0.0%``)."""
    return f"{x:+.1%}" if x == 0 or abs(x) >= 1e-3 else f"{100 * x:+.2g}%"


def confirm(
    sol: Solution, own: Score, base: Score | None, seconds: float = 0.0, fine: tuple[Score, Score] | None = None
) -> Solution:
    """``sol`` with the panel method's scores of its cycle (``own``) and of its baseline's
    (``base``; None without a baseline): the panel columns, the ``panel`` check, and status
    ``unconfirmed`` where an ``optimal`` point's gain is not confirmed (a point with another
    status keeps it; the notes say what the panel method found). ``fine``, the two scores with
    finer panels where the verdict is close (:func:`is_close`), must agree: a verdict that changes
    with the panelling is not a confirmation (the ``panel resolution`` check). A confirmed cycle
    whose effective angle goes beyond the measured motions' (:mod:`foilopt.model.measured`) keeps
    its status, and its notes say that the inviscid panel method is the only check there. A cycle
    whose actuator loads with the panel method's fluid loads break a load limit of the solve by
    more than :data:`PANEL_LOAD_TOL` (the ``panel <limit>`` checks) is ``unconfirmed`` too: the NLP
    held them by its own model's loads.
    ``seconds``, the time the scores took, is added to ``total_time``."""
    new: dict = {"ct_panel": own.ct, "efficiency_panel": own.efficiency}
    gain, confirmed, mine, theirs = math.nan, None, math.nan, math.nan
    if base is not None:
        new.update(baseline_ct_panel=base.ct, baseline_efficiency_panel=base.efficiency)
        mine, theirs = judged(own, sol.objective), judged(base, sol.objective)
        if math.isfinite(mine) and math.isfinite(theirs):
            # Better or not is a comparison at any sign; a relative gain only over a positive baseline
            # (the panel's friction can make both cycles' CT negative where the model's are not).
            confirmed = bool(mine >= theirs)
            gain = gain_over(mine, theirs)
            new.update(gain_panel=gain, confirmed=confirmed)
    if math.isfinite(gain) or confirmed is None:
        checks = [Check("panel", gain, 0.0, confirmed, "-", PANEL_NOTE)]
    else:  # over a baseline in drag: the figure the verdict rests on, not a NaN beside a pass
        what = "CT" if sol.objective == "ct" else "efficiency"
        checks = [Check("panel", mine - theirs, 0.0, confirmed, "-", PANEL_DRAG_NOTE.format(what=what))]
    turned = ""  # where a close verdict for the cycle does not hold with finer panels: what it became
    if fine is not None and confirmed is not None:
        f_mine, f_theirs = judged(fine[0], sol.objective), judged(fine[1], sol.objective)
        f_ok = bool(f_mine >= f_theirs) if math.isfinite(f_mine) and math.isfinite(f_theirs) else None
        f_gain = gain_over(f_mine, f_theirs)
        coarse, finer = sol.problem.panel.panels, fine_problem(sol.problem).panel.panels
        checks.append(Check("panel resolution", f_gain, 0.0, f_ok is confirmed, "-",
                            f"the gain over the baseline with {finer} panels, not {coarse}: a verdict closer than "
                            f"{CLOSE_VERDICT:.0%} must not change with the panelling"))  # fmt: skip
        if confirmed and not f_ok:
            confirmed = False
            new["confirmed"] = False
            at_fine = _percent(f_gain) if math.isfinite(f_gain) else f"CT {f_mine:.5g} against {f_theirs:.5g}"
            turned = (f"{_percent(gain) if math.isfinite(gain) else 'better'} over the baseline at {coarse} panels, "
                      f"{at_fine} at {finer}: the verdict changes with the panelling")  # fmt: skip
    if sol.objective == "ct" and math.isfinite(sol.ct) and sol.ct > 0 and math.isfinite(own.ct):
        # better than the baseline is not enough: a thrust optimum must make thrust by the panel method too
        checks.append(Check("panel thrust", own.ct, 0.0, bool(own.ct > 0), "-",
                            "the cycle's CT by the panel method, where the model's is positive: must be > 0"))  # fmt: skip
        if confirmed is not False and own.ct <= 0:  # with no baseline too: the thrust itself does not survive
            confirmed = False
            new["confirmed"] = False
            against = f"the baseline's {theirs:.4g}" if math.isfinite(theirs) else "no baseline"
            turned = f"drag, CT {own.ct:.4g} ({against}), where the model finds thrust"
    status, message, notes = sol.status, sol.message, sol.notes
    if confirmed is False:
        what = "CT" if sol.objective == "ct" else "efficiency"
        scores = f"{what} {mine:.5g} against the baseline's {theirs:.5g}"
        # the model's side as a relative gain only over a positive baseline too (no '+nan%')
        own_value, base_value = ((sol.ct, sol.baseline_ct) if sol.objective == "ct"
                                 else (sol.efficiency, sol.baseline_efficiency))  # fmt: skip
        model = f"{what} {own_value:.5g}" + (
            f" against the baseline's {base_value:.5g}" if math.isfinite(base_value) else ""
        )
        if status in CONVERGED:  # (unverified: a settled solution, re-scored)
            status = "unconfirmed"
            if turned:  # better than the baseline at the default panelling, yet not confirmed
                model_gain = f"gain {sol.gain:+.1%}" if math.isfinite(sol.gain) else model
                message = (
                    f"the panel method does not confirm the gain: {turned} (the {sol.forces} model's {model_gain})"
                )
            else:
                found = f"{_percent(gain)} over the baseline" if math.isfinite(gain) else scores
                model_side = (f"against {sol.gain:+.1%} under the {sol.forces} model" if math.isfinite(sol.gain)
                              else f"where the {sol.forces} model gives {model}")  # fmt: skip
                message = f"the panel method does not confirm the gain: {found} there, {model_side}"
        if turned:
            found = turned
        elif math.isfinite(gain):
            found = f"gain {gain:+.2%} against the model's " + (
                f"{sol.gain:+.2%}" if math.isfinite(sol.gain) else model
            )
        else:
            found = f"{scores} (the model's " + (f"gain {sol.gain:+.2%})" if math.isfinite(sol.gain) else f"{model})")
        notes = (*notes, f"panel method: {found}")
    load_checks, broken = _load_verdict(sol, own, base)
    checks += load_checks
    if broken:  # the cycle may not be one the rig can drive: not confirmed, whatever the gain
        new["confirmed"] = confirmed = False
        if status in CONVERGED:
            status, message = "unconfirmed", f"the panel method's loads break {broken}"
        elif status == "unconfirmed":  # (by the gain, above)
            message = f"{message}; and the panel method's loads break {broken}"
        notes = (*notes, f"panel method: loads break {broken}")
    if confirmed and sol.ct > 0 and math.isfinite(own.ct) and abs(own.ct / sol.ct - 1) > THRUST_DISAGREE:
        # said, not a status: the confirmation is of the ranking over the baseline, not of the thrust
        notes = (*notes, f"the panel method's CT {own.ct:.4g} is {own.ct / sol.ct - 1:+.0%} on the {sol.forces} "
                         f"model's {sol.ct:.4g}: the models rank the cycle alike and disagree on its thrust")  # fmt: skip
    if confirmed and sol.objective == "ct" and sol.ct <= 0 and own.ct <= 0 and status == "optimal" and not message:
        # better than the baseline, and still no thrust by either model: said, so that no one cites it as a thruster
        message = (f"drag: CT {sol.ct:.4g} by the {sol.forces} model, {own.ct:.4g} by the panel method: the least "
                   "drag found under these limits (a local optimum), no thrust")  # fmt: skip
    if confirmed and beyond_measured(sol.max_alpha_eff_deg):
        # said, not a status: nothing measures the flow there, the verdict stands as the best check we have
        notes = (*notes, f"the effective angle reaches {sol.max_alpha_eff_deg:.1f} deg, beyond the "
                         f"{largest_measured_alpha_eff_deg():.1f} deg of the shipped measurements' (harmonic) motions: "
                         f"the inviscid panel method is the only check there")  # fmt: skip
    return dataclasses.replace(
        sol, **new, status=status, message=message, notes=notes, total_time=sol.total_time + seconds,
        checks=(*sol.checks, *checks),
    )  # fmt: skip


@dataclass(frozen=True)
class Pending:
    """A solution whose panel scores a :class:`BackgroundPanel` is computing."""

    sol: Solution
    panel: BackgroundPanel
    own: Future
    base: Future | None
    #: This point's submission started its baseline's score (so that score's time is its own).
    base_is_new: bool = False

    def done(self) -> bool:
        """Whether both scores are in."""
        return unbroken(lambda: self.own.done() and (self.base is None or self.base.done()))

    def result(self) -> Solution:
        """The solution :func:`confirm` makes of the scores (waiting for them)."""
        sol, panel = self.sol, self.panel
        mine = panel.result_of(self.own, score_cycle, sol.problem, sol.trajectory)
        theirs = None if self.base is None else panel.result_of(self.base, score_baseline, sol.problem, sol.baseline)
        seconds = mine.run_time + (theirs.run_time if theirs is not None and self.base_is_new else 0.0)
        fine = None
        if theirs is not None:
            if is_close(
                judged(mine, sol.objective), judged(theirs, sol.objective)
            ):  # here, not in the worker: few points are this close
                fine = panel.fine_scores(sol)
                seconds += fine[0].run_time
        return confirm(sol, mine, theirs, seconds, fine)


class BackgroundPanel(BackgroundWorker):
    """The panel scores of solutions, computed in one worker while the caller goes on: a forked
    process on Linux (a thread elsewhere, where only asked for: :class:`foilopt.background.BackgroundWorker`).

    :meth:`submit` returns at once, a :class:`Pending` whose result is the solution
    :func:`confirm` makes of the scores. Baselines are scored once each (by
    :func:`baseline_key`). The inline check, :class:`PanelScores`, is this class with an executor
    that computes each score as it is submitted. Where the worker dies (killed, out of
    memory), the scores are computed in this process from then on, with a warning: the same
    numbers, later. Use as a context manager: the worker stops on leaving it (on an interrupt at
    once, :func:`foilopt.background.stop_processes`: nothing unfinished is reported or cached).

    Parameters
    ----------
    executor : concurrent.futures.Executor, optional
        Where the scores are computed, in the order submitted (default: one worker, as above).
        It is shut down on leaving the context.
    """

    lost_message = "the panel check's background worker stopped: the panel method now runs in this process (the same numbers, later)"

    def __init__(self, executor: Executor | None = None) -> None:
        # In a thread the panel method's Python loop holds the GIL against the solves' (on paper-st04,
        # a 20-point front without the mesh check: 1.2x faster in a process, no faster in a thread).
        super().__init__(executor)
        self._baselines: dict[tuple, Future] = {}
        self._fine: dict[tuple, Score] = {}  # the baselines' finer scores (close verdicts only)

    def submit(self, sol: Solution) -> Pending:
        """Start scoring ``sol`` (one with numbers)."""
        own = self._submit(score_cycle, sol.problem, sol.trajectory)
        base, new = None, False
        if sol.baseline is not None:
            key = baseline_key(sol.problem, sol.baseline)
            new = key not in self._baselines
            if new:
                self._baselines[key] = self._submit(score_baseline, sol.problem, sol.baseline)
            base = self._baselines[key]
        return Pending(sol, self, own, base, new)

    def fine_scores(self, sol: Solution) -> tuple[Score, Score]:
        """The cycle's and its baseline's scores with finer panels (:func:`fine_problem`), computed
        in this process; the baseline's kept, as the coarse ones are."""
        fine = fine_problem(sol.problem)
        key = ("fine", *baseline_key(sol.problem, sol.baseline))  # type: ignore[arg-type]
        if key not in self._fine:
            self._fine[key] = score_baseline(fine, sol.baseline)  # type: ignore[arg-type]
        return score_cycle(fine, sol.trajectory), self._fine[key]


class PanelScores(BackgroundPanel):
    """The panel scores of solutions computed here, as each is submitted, the baselines' cached:
    the inline check of :meth:`Optimizer.solve`."""

    def __init__(self) -> None:
        super().__init__(Here())
