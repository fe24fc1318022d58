"""The cross-check: the optimum, its baseline and the paper's profiles, each scored by the three
force models (quasi-steady, unsteady, panel) with the same friction term, side by side."""

from __future__ import annotations

import math

import pandas as pd

from foilopt import interrupt
from foilopt.io.arguments import check_flags, check_problem_argument, check_same_case, keyword_hints
from foilopt.io.schema import Problem
from foilopt.model.baseline import baseline_label
from foilopt.model.evaluate import evaluate, gain_over, reference_of
from foilopt.model.limit_check import limit_check
from foilopt.model.limits import resolve_limits
from foilopt.model.profiles import PAPER_PROFILES, parameter_of
from foilopt.model.scoring import MODELS, score_trajectory
from foilopt.ocp.solution import Solution
from foilopt.ocp.solve import optimize

COLUMNS = ("motion", "kind", "model", "ct", "cp", "efficiency", "gain", "periodic_change", "within_limits")


def _within(problem: Problem, metrics) -> bool:
    """Whether a profile's exact peaks meet every limit of ``problem`` (``[motion] alpha_max_deg``
    and ``[limits]``), its loads by the profile's own force model."""
    return all(row["within"] for row in limit_check(problem, metrics, metrics.motion))


def has_limits(problem: Problem) -> bool:
    """Whether the problem sets a limit (an optimiser problem: a crosscheck adds its optimum)."""
    return bool(resolve_limits(problem, reference_of(problem)).active())


@interrupt.clean
@keyword_hints
def crosscheck(problem: Problem, solution: Solution | None = None, show_progress: bool = False) -> pd.DataFrame:
    """Score the optimum (solved here unless given), its baseline and the named profiles by every
    force model.

    Parameters
    ----------
    problem : Problem
        The case; an optimiser problem (with ``[limits]``) adds its optimum and baseline.
    solution : Solution, optional
        An optimum of ``problem`` already at hand.
    show_progress : bool
        A progress bar on stderr.

    Returns
    -------
    DataFrame
        One row per (motion, model): ``motion, kind`` ("optimum", "baseline" or "profile"),
        ``model, ct, cp, efficiency``, ``gain`` (the optimum's CT over the baseline's by the same
        model, minus 1; on the optimum's rows), ``periodic_change`` (panel rows) and
        ``within_limits``: whether the motion meets every limit of the problem (the optimum's on its
        dense grid, a profile's exact peaks; square's accelerations are unbounded).
    """
    check_problem_argument(problem, "crosscheck")
    check_flags("crosscheck", show_progress=show_progress)
    if solution is not None:
        if not isinstance(solution, Solution):
            raise TypeError(f"crosscheck: solution = {solution!r:.60}: expected a foilopt.Solution or None")
        check_same_case(problem, solution.problem, "crosscheck")
    from foilopt.progress import bar

    mode = problem.motion.kinematics
    family = problem.replace(kinematics="pitch-harmonic") if mode == "free" else problem
    motions: list[tuple[str, str, pd.DataFrame, bool]] = []  # (label, kind, cycle, within the problem's limits)
    if solution is None and has_limits(problem):
        solution = optimize(problem)
    if solution is not None and solution.has_numbers:
        motions.append((f"optimum [{solution.status}, {solution.forces}]", "optimum", solution.trajectory,
                        solution.limits_hold))  # fmt: skip
        if solution.baseline_profile:
            base_mode = problem.replace(kinematics=solution.baseline_mode) if solution.baseline_mode else family
            beta = parameter_of(solution.baseline_profile, solution.baseline_beta)
            m = evaluate(base_mode, solution.baseline_profile, beta, solution.baseline_scale)
            name = baseline_label(solution.baseline_profile, beta, solution.baseline_scale)
            motions.append((f"baseline {name}", "baseline", m.trajectory, _within(problem, m)))
    # a profile that breaks a limit (square's unbounded accelerations) ranks beside the optimum
    for name in PAPER_PROFILES:
        m = evaluate(family, name)
        motions.append((name, "profile", m.trajectory, _within(problem, m)))
    rows = []
    for label, kind, traj, within in bar(motions, desc="crosscheck", enabled=show_progress):
        for model in MODELS:
            s = score_trajectory(problem, traj, model)  # type: ignore[arg-type]
            rows.append({"motion": label, "kind": kind, "model": model, "ct": s.ct, "cp": s.cp,
                         "efficiency": s.efficiency, "gain": math.nan, "periodic_change": s.periodic_change,
                         "within_limits": bool(within)})  # fmt: skip
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    base = table[table.kind == "baseline"].set_index("model").ct
    for i in table.index[table.kind == "optimum"]:
        table.loc[i, "gain"] = gain_over(table.ct[i], base.get(table.model[i], math.nan))
    return table
