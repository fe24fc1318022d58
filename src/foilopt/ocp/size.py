"""The inverse question: the smallest actuator that still gives a thrust target.

``smallest_limit_for(problem, ct=TARGET, limit="heave_accel")`` solves one NLP: minimise the
peak of the limited quantity subject to CT >= TARGET and the problem's other limits (the
minimum-peak NLP of :mod:`foilopt.ocp.nlp` with a CT floor), started from the optimum without
that limit. Its answer is verified by a forward :func:`~foilopt.ocp.solve.optimize` at that
limit, which must reach the target (to ``[solver] mesh_tol``: it refines its mesh, the sizing
NLP does not). Where even the optimum without that limit falls short of the target, the answer
is "unreachable", with the largest CT that is reachable.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Literal

from foilopt import interrupt
from foilopt.io.arguments import check_problem_argument, keyword_hints
from foilopt.io.schema import Problem, ProblemError, is_bool
from foilopt.model.channels import CHANNELS, Channel, free_channels
from foilopt.model.evaluate import evaluate, reference_of
from foilopt.model.limits import LIMIT_UNITS, resolve_limits, with_limits
from foilopt.model.preconditions import check_problem, ratio_scale
from foilopt.ocp.nlp import LOAD_LIMITS, peak_goal
from foilopt.ocp.quality import continuous_peak
from foilopt.ocp.solution import MESH_CHECKED
from foilopt.ocp.solve import Transcribed, _solve_with_backoff, _trajectory_start, optimize
from foilopt.progress import bar

#: Sizing NLPs solved at most, each re-started from the forward optimum at the previous answer.
MAX_ROUNDS = 5
#: Where the sizing NLP's answer is below the forward solve's own smallest admissible peak, the
#: forward solve is re-run this far (relative) above that peak: at it exactly Ipopt finds no cycle
#: (paper-st04-rig with a 15 N heave weight: infeasible at 1e-6 above, solved at 1e-4).
FLOOR_MARGIN = 1e-4
#: The limits :func:`smallest_limit_for` can size.
SIZABLE = ("heave_accel", "pitch_accel", *LOAD_LIMITS)


@dataclass(frozen=True)
class Sizing:
    """The smallest limit that admits a thrust target.

    Attributes
    ----------
    status : {"optimal", "unverified", "unreachable", "failed"}
        ``optimal``: the sizing NLP converged and a forward optimize at its answer reaches the
        target. ``unverified``: the forward solve fell short (a local optimum of either NLP).
        ``unreachable``: the target is above the best CT under the other limits.
        ``failed``: the sizing NLP did not converge (see ``message``).
    message : str
        What went wrong, or a note on an optimal answer (a CT target that does not bind).
    limit : str
        The sized limit (``heave_accel``, ``heave_force``, ...).
    unit : str
        Its SI unit.
    target_ct : float
        The thrust target (-).
    value : float
        The smallest limit (SI); NaN unless optimal or unverified.
    ratio : float
        ``value`` over the reference harmonic motion's peak of the same quantity (-); NaN where
        that peak is no scale (:func:`foilopt.model.preconditions.ratio_scale`: zero, as every
        pitch peak in heave-harmonic mode with theta0 = 0, or a load's, tiny against the flow's).
    forward_ct, forward_status, forward_message : float, str, str
        CT, status and message of the forward optimize at ``value`` (not re-scored by the panel
        method: ``unverified`` at best, its message says so; the CT and the loads are the
        ``[model] forces`` model's).
    best_ct : float
        CT of the optimum without this limit (the most any value of it can give).
    intervals : int
        Mesh intervals of the sizing NLP.
    """

    status: Literal["optimal", "unverified", "unreachable", "failed"]
    message: str
    limit: str
    unit: str
    target_ct: float
    value: float = math.nan
    ratio: float = math.nan
    forward_ct: float = math.nan
    forward_status: str = ""
    best_ct: float = math.nan
    intervals: int = 0
    forward_message: str = ""

    @property
    def success(self) -> bool:
        """True when the status is "optimal" (the sized limit found and verified by a forward solve)."""
        return self.status == "optimal"


def check_size_arguments(problem: Problem, ct: Any, limit: Any) -> tuple[str, Any]:
    """Refuse (:class:`ProblemError`, one line) what :func:`smallest_limit_for` cannot size,
    before any work or file: returns the limit's name (the accelerations' aliases resolved) and
    its channel (None for a load)."""
    check_problem_argument(problem, "smallest_limit_for")
    given = limit  # messages name what the caller wrote
    if isinstance(limit, str) and limit in CHANNELS:  # "heave" as a front names it: heave_accel
        limit = CHANNELS[limit].accel_limit
    if limit not in SIZABLE:
        raise ProblemError(
            f"{problem.source}: limit = {given!r}: expected one of {', '.join(SIZABLE)} (or heave, pitch)"
        )
    if is_bool(ct) or not (isinstance(ct, numbers.Real) and math.isfinite(ct)):
        raise ProblemError(f"{problem.source}: ct = {ct!r}: expected a finite thrust coefficient")
    ch = next((c for c in CHANNELS.values() if c.accel_limit == limit), None)
    if ch is not None and problem.motion.kinematics == "free":  # its best CT would be without that limit
        raise ProblemError(f"{problem.source}: limit = {given!r}: expected an "
                           'actuator load: kinematics = "free" needs both acceleration limits, so neither can be '
                           "dropped to size it")  # fmt: skip
    if ch is not None and ch not in free_channels(problem.motion.kinematics):
        raise ProblemError(f"{problem.source}: limit = {given!r}: expected a limit the optimiser decides: the "
                           f"{ch.name} is prescribed in {problem.motion.kinematics} mode")  # fmt: skip
    if problem.objective.maximize != "thrust":
        raise ProblemError(f'{problem.source}: [objective] maximize = "efficiency": expected "thrust" to size for CT')
    if problem.objective.min_efficiency is not None:
        raise ProblemError(f"{problem.source}: [objective] min_efficiency = {problem.objective.min_efficiency!r}: "
                           "expected none to size for CT (the sizing NLP has a CT floor only)")  # fmt: skip
    return limit, ch


@interrupt.clean
@keyword_hints
def smallest_limit_for(problem: Problem, ct: float, limit: str = "heave_accel", show_progress: bool = False) -> Sizing:
    """The smallest value of one limit that still admits CT >= ``ct`` under the problem's other limits.

    Parameters
    ----------
    problem : Problem
        The case; its other ``[limits]`` apply (its own value of ``limit``, if any, is replaced).
    ct : float
        The thrust target (-).
    limit : {"heave_accel", "pitch_accel", "heave_force", "pitch_torque", "heave_power", "pitch_power"}
        (or "heave", "pitch": the accelerations, as a front names them)
        What to size (SI: m/s^2, rad/s^2, N, N m, W).
    show_progress : bool
        A progress line on stderr, one step per solve: the optimum without the limit, then each
        round's sizing NLP and forward solve (at most 1 + 2 x 5 solves; a load's take minutes).

    Returns
    -------
    Sizing
        The smallest limit, verified by a forward solve, or why there is none.

    Raises
    ------
    ProblemError
        A limit name it cannot size, a channel the mode prescribes, an acceleration in free mode
        (which needs both), a target that is not a number.
    """
    given = limit  # the progress line names what the caller wrote
    limit, ch = check_size_arguments(problem, ct, limit)
    check_problem(problem, studies=())
    with bar(total=None, desc=f"size {given}", enabled=show_progress, unit="solve") as steps:
        sizing = _size(problem, ct, limit, ch, steps)
        steps.set_postfix_str(sizing.status, refresh=False)
        steps.update()  # the last solve; closing draws the line
        return sizing


def _size(problem: Problem, ct: float, limit: str, ch: Channel | None, steps: Any) -> Sizing:
    """:func:`smallest_limit_for` on checked arguments; ``steps`` is told each solve's start and end."""

    started = False

    def step(what: str) -> None:  # the count is of the solves done, the text names the one now running
        nonlocal started
        if steps.disable:
            return
        steps.set_postfix_str(what, refresh=False)
        steps.update(1 if started else 0)  # draws if it is time to
        if steps.last_print_n != steps.n or not started:
            steps.refresh()  # a new solve is always shown as it starts
        started = True

    unit = LIMIT_UNITS[limit]
    free = with_limits(problem, **{limit: None})
    step(f"the optimum without {limit}")
    best = optimize(free, rescore=False)
    if not best.has_numbers:
        return Sizing("failed", f"the optimum without {limit}: {best.status}: {best.message}", limit, unit, ct)
    if best.ct < ct:
        return Sizing("unreachable", f"CT = {ct:g} is above the best CT {best.ct:.6g} under the other limits",
                      limit, unit, ct, best_ct=best.ct, intervals=best.intervals)  # fmt: skip
    sizing_problem = free.replace(intervals=best.intervals)
    goal = peak_goal(ch) if ch is not None else f"min-{limit}"
    tr = Transcribed.build(sizing_problem, goal=goal, ct_floor=True)
    limits = resolve_limits(sizing_problem, reference_of(sizing_problem))
    start = best.trajectory if best.trajectory is not None else evaluate(problem, "harmonic").trajectory
    tol = problem.solver.mesh_tol * max(abs(ct), 1e-12)
    value, forward, sizing_ct = math.nan, None, math.nan
    # Both NLPs are nonconvex: where the forward optimum at the answer beats the target by more
    # than the tolerance, the sizing NLP stopped in a local optimum; it is re-solved from that
    # forward optimum (feasible for it, in another basin) until the two agree.
    for round_ in range(1, MAX_ROUNDS + 1):
        step(f"round {round_}: the sizing NLP")
        res, _ = _solve_with_backoff(tr, limits, _trajectory_start(tr.nlp, start), floor=ct)
        if not res.success:
            if forward is not None:
                break  # keep the last verified answer
            return Sizing("failed", f"the sizing NLP: Ipopt: {res.return_status}", limit, unit, ct,
                          best_ct=best.ct, intervals=best.intervals)  # fmt: skip
        candidate = max(tr.nlp.slack_value(res.w), continuous_peak(tr.nlp, res.w, limit))
        if forward is not None and not candidate < value:
            break
        value, sizing_ct = candidate, tr.nlp.ct_cp(res.w)[0]
        step(f"round {round_}: the forward solve at {value:.4g} {unit}")
        forward = optimize(with_limits(sizing_problem, **{limit: value}), rescore=False)
        if not (forward.has_numbers and forward.ct > ct + tol) or forward.trajectory is None:
            break
        start = forward.trajectory
    lifted = ""
    floor = (
        forward.smallest_limit.get(limit, math.nan)
        if forward is not None and forward.status == "infeasible"
        else math.nan
    )
    if math.isfinite(floor) and floor > value:
        # The forward solve holds the peak on its own (finer) mesh and dense grid: the sizing NLP's
        # answer is below the smallest peak any cycle needs there. At that floor exactly the only
        # admissible cycle is a point, which Ipopt does not find: a hair above it, it does.
        above = floor * (1 + FLOOR_MARGIN)
        step(f"the forward solve at {above:.4g} {unit}, just above its smallest peak")
        retry = optimize(with_limits(sizing_problem, **{limit: above}), rescore=False)
        if retry.has_numbers:
            lifted = (f"{above:.6g} {unit}, {FLOOR_MARGIN:g} (relative) above the smallest peak any admissible cycle needs under "
                      f"the other limits, {floor:.8g} {unit} (the forward solve's minimum-peak NLP, at which exactly "
                      f"Ipopt finds no cycle; the sizing NLP's answer was {value:.8g})")  # fmt: skip
            value, forward = above, retry
    reached = forward.has_numbers and forward.ct >= ct - tol and forward.status in MESH_CHECKED
    if reached and lifted:  # no smaller limit admits a cycle at all
        status, message = "optimal", (f"CT >= {ct:g} does not bind: {lifted}; its CT {forward.ct:.6g}"
                                      if forward.ct > ct + tol else f"{lifted}; its CT {forward.ct:.6g}")  # fmt: skip
    elif reached and forward.ct <= ct + tol:
        below = (f"the forward CT {forward.ct:.6g} is below the target by less than its tolerance "
                 f"({problem.solver.mesh_tol:g} relative)")  # fmt: skip
        status, message = "optimal", below if forward.ct < ct else ""
    elif reached and sizing_ct > ct + max(tol, problem.solver.mesh_atol):  # the floor does not bind (by far)
        status, message = "optimal", (f"CT >= {ct:g} does not bind: {value:.6g} {unit} is the smallest peak any "
                                      f"admissible cycle needs under the other limits (its CT {sizing_ct:.6g})")  # fmt: skip
    elif reached:
        status, message = "unverified", (f"the forward optimum at {value:.6g} {unit} gives CT = {forward.ct:.6g}, "
                                         f"above the target: a smaller limit may reach it (local optima)")  # fmt: skip
    else:
        status, message = "unverified", (f"the forward solve at {value:.6g} {unit} gives {forward.status}, "
                                         f"CT = {forward.ct:.6g} against the target {ct:g}")  # fmt: skip
    peak = ratio_scale(problem, limit)  # None where the reference has no usable peak of it: no ratio then
    return Sizing(status, message, limit, unit, ct, value, value / peak if peak else math.nan, forward.ct,
                  forward.status, best.ct, best.intervals, forward.message)  # fmt: skip
