"""Would the gain survive the rig? The optimum and its baseline scored under the same tracking errors.

A motion controller does not deliver its setpoints exactly: the pitch runs a little behind or ahead
of the heave, and each channel's stroke comes out a few percent short or long. :func:`tracking`
applies the same error to the optimum and to its baseline, scores both by one force model (the
panel method by default: the check the optimum's status rests on), and says whether the optimum
still makes more thrust than its baseline at every error of a tolerance box: each error alone,
both ways, and every corner.

Only the pitch's lag behind the heave is an error here: a lag of both channels alike shifts the
cycle in time, which no cycle mean sees. A stroke error scales a channel about its cycle's mean,
with its rates and accelerations (a servo's gain error scales about its commanded zero: the same
for a motion of zero mean, as the prescribed pitch and the optimum's heave are); an offset error
of a channel is not modelled. A lag is applied by periodic linear interpolation of the pitch columns on
the trajectory's uniform grid (``[model] samples`` a cycle), so an acceleration step stays a step
one cell wide.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from foilopt import interrupt
from foilopt.io.arguments import check_flags, keyword_hints
from foilopt.io.schema import Problem
from foilopt.model.evaluate import gain_over, reference_of
from foilopt.model.measured import beyond_measured_rows, largest_measured_alpha_eff_deg
from foilopt.model.motion import kinematics_table, peak_alpha_eff_deg
from foilopt.model.scoring import MODELS, ForceModel, score_trajectory
from foilopt.ocp.solution import Solution

COLUMNS = ("case", "pitch_lag", "heave_gain", "pitch_gain", "ct_optimum", "ct_baseline", "gain",
           "efficiency_optimum", "efficiency_baseline", "max_alpha_eff_deg_optimum", "max_alpha_eff_deg_baseline")  # fmt: skip


@dataclass(frozen=True)
class Tracking:
    """The optimum against its baseline under a rig's tracking errors.

    Attributes
    ----------
    success : bool
        Whether the optimum makes thrust, and more than its baseline, at the setpoints and at every
        error of the box (by ``model``).
    message : str
        One line: how many errors, the gain's range, the optimum's CT's range, the worst case.
    model : str
        The force model that scored them.
    table : DataFrame
        One row per error: ``case`` (its name), ``pitch_lag`` (s, the pitch behind the heave),
        ``heave_gain`` and ``pitch_gain`` (the delivered stroke over the setpoints', -), CT and
        efficiency of the optimum and of the baseline (-), ``gain``, the optimum's CT over the
        baseline's minus 1 (NaN over a baseline in drag), and the largest effective angle at the
        three-quarter chord of each delivered cycle (deg: beyond the measured motions' no
        measurement checks ``model``, and ``message`` says so). The first row is the setpoints.
    """

    success: bool
    message: str
    model: str
    table: pd.DataFrame = field(repr=False)


def tracked(
    problem: Problem, traj: pd.DataFrame, pitch_lag: float, heave_gain: float, pitch_gain: float
) -> pd.DataFrame:
    """The cycle a rig delivers for the setpoints ``traj``: the pitch ``pitch_lag`` (s) behind the
    heave, the heave's and the pitch's strokes ``heave_gain`` and ``pitch_gain`` times the
    setpoints' about their means (with their rates and accelerations).

    Parameters
    ----------
    problem : Problem
        The case (its period).
    traj : DataFrame
        One cycle on a uniform grid: ``t, h, hdot, hddot, theta, thetadot, thetaddot`` (SI, rad).

    Returns
    -------
    DataFrame
        ``t, h, hdot, hddot, theta, thetadot, thetaddot, alpha`` on the same grid.
    """
    period = reference_of(problem).period
    t = traj.t.to_numpy(dtype=float)
    cols = {}
    for name, gain, lag in (("h", heave_gain, 0.0), ("theta", pitch_gain, pitch_lag)):
        values = {key: traj[key].to_numpy(dtype=float) for key in (name, f"{name}dot", f"{name}ddot")}
        if lag:  # the rig delivers at t what the setpoints held at t - lag
            values = {key: np.interp(t - lag, t, v, period=period) for key, v in values.items()}
        mean = float(np.mean(values[name]))
        cols[name] = mean + gain * (values[name] - mean)
        cols[f"{name}dot"], cols[f"{name}ddot"] = gain * values[f"{name}dot"], gain * values[f"{name}ddot"]
    return kinematics_table(problem, t, cols)


def check_tolerances(problem: Problem, **tolerances: float) -> None:
    """A ``ValueError`` naming the first tolerance out of range: ``pitch_lag`` from 0 to below half
    the period (s), ``heave_error`` and ``pitch_error`` from 0 to below 0.5 (relative)."""
    period = reference_of(problem).period
    for key, value in tolerances.items():
        top, unit = (
            (period / 2, f" s, half the period T = {period:.6g} s") if key == "pitch_lag" else (0.5, " (relative)")
        )
        if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value < top:
            raise ValueError(f"{key} = {value!r}: expected a number from 0 to below {top:.6g}{unit}")


def error_cases(pitch_lag: float, heave_error: float, pitch_error: float) -> list[tuple[str, float, float, float]]:
    """The setpoints, each error alone both ways, and every corner of the box: ``(name, lag (s),
    heave gain, pitch gain)``, without repeats (a zero tolerance adds none)."""
    axes = [(pitch_lag, "pitch lag", "s"), (heave_error, "heave stroke", ""), (pitch_error, "pitch stroke", "")]
    cases = [("setpoints", 0.0, 1.0, 1.0)]

    def values(i: int, sign: int) -> tuple[float, float, float]:
        v = [0.0, 1.0, 1.0]
        v[i] = sign * axes[i][0] if i == 0 else 1.0 + sign * axes[i][0]
        return v[0], v[1], v[2]

    active = [i for i, (size, _, _) in enumerate(axes) if size > 0]
    for i in active:
        for sign in (-1, 1):
            cases.append((_name(*values(i, sign)), *values(i, sign)))
    if len(active) > 1:
        for signs in itertools.product((-1, 1), repeat=len(active)):
            v = [0.0, 1.0, 1.0]
            for i, sign in zip(active, signs, strict=True):
                v[i] = values(i, sign)[i]
            cases.append((_name(*v), v[0], v[1], v[2]))
    return cases


def _name(lag: float, heave_gain: float, pitch_gain: float) -> str:
    parts = [f"pitch {abs(lag) * 1e3:.3g} ms {'behind' if lag > 0 else 'ahead'}" if lag else "",
             f"heave x {heave_gain:.4g}" if heave_gain != 1 else "", f"pitch x {pitch_gain:.4g}" if pitch_gain != 1 else ""]  # fmt: skip
    return ", ".join(p for p in parts if p) or "setpoints"


@interrupt.clean
@keyword_hints
def tracking(
    solution: Solution,
    pitch_lag: float = 0.0,
    heave_error: float = 0.0,
    pitch_error: float = 0.0,
    model: ForceModel = "panel",
    show_progress: bool = False,
) -> Tracking:
    """Score the optimum and its baseline under the same tracking errors of a rig.

    Parameters
    ----------
    solution : Solution
        An optimum with numbers and a baseline (``Solution.baseline``).
    pitch_lag : float
        The largest lag of the pitch behind the heave (s); both signs are scored (a pitch ahead
        of the heave, or the heave behind the pitch, is a negative lag). Below half a period.
    heave_error, pitch_error : float
        The largest relative stroke error of the heave and of the pitch (-, 0.02 for 2%); both
        signs are scored. Below 0.5.
    model : {"panel", "unsteady", "quasi-steady"}
        The force model that scores them (the panel method takes about a second a cycle).
    show_progress : bool
        A progress bar on stderr.

    Returns
    -------
    Tracking
        ``success`` (the optimum's CT above its baseline's at every error), a one-line
        ``message`` and the ``table``.

    Raises
    ------
    ValueError, TypeError
        One line: a solution without numbers or without a baseline, a tolerance out of range,
        an unknown model.
    """
    if not isinstance(solution, Solution):
        raise TypeError(f"tracking: solution = {solution!r:.60}: expected a foilopt.Solution")
    check_flags("tracking", show_progress=show_progress)
    if model not in MODELS:
        raise ValueError(f"model = {model!r}: expected one of {', '.join(MODELS)}")
    check_tolerances(solution.problem, pitch_lag=pitch_lag, heave_error=heave_error, pitch_error=pitch_error)
    if not solution.has_numbers:
        raise ValueError(f"tracking: the solution is {solution.status}: no cycle to score ({solution.message})")
    if solution.baseline is None or not solution.baseline.exists:
        raise ValueError("tracking: the solution has no baseline to compare with (no admissible modified(beta))")
    from foilopt.progress import bar

    problem = solution.problem
    optimum, baseline = solution.trajectory, solution.baseline.metrics.trajectory
    rows = []
    for name, lag, hg, pg in bar(error_cases(float(pitch_lag), float(heave_error), float(pitch_error)),
                                 desc="tracking", enabled=show_progress):  # fmt: skip
        delivered = tracked(problem, optimum, lag, hg, pg), tracked(problem, baseline, lag, hg, pg)
        opt, base = (score_trajectory(problem, tr, model) for tr in delivered)
        rows.append({"case": name, "pitch_lag": lag, "heave_gain": hg, "pitch_gain": pg, "ct_optimum": opt.ct,
                     "ct_baseline": base.ct, "gain": gain_over(opt.ct, base.ct), "efficiency_optimum": opt.efficiency,
                     "efficiency_baseline": base.efficiency,
                     "max_alpha_eff_deg_optimum": peak_alpha_eff_deg(problem, delivered[0]),
                     "max_alpha_eff_deg_baseline": peak_alpha_eff_deg(problem, delivered[1])})  # fmt: skip
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    return Tracking(*_verdict(table, model, solution.baseline.name), model=model, table=table)


def _verdict(table: pd.DataFrame, model: str, baseline: str) -> tuple[bool, str]:
    """Whether the optimum makes thrust and more than its baseline in every case (the setpoints
    and each error), and one line saying so: the gain's range, the cases over a baseline in drag
    (no relative gain), the optimum's CT's range, and the worst case."""
    n, margin = len(table), table.ct_optimum - table.ct_baseline
    ahead, thrust = margin > 0, table.ct_optimum > 0
    gains = table.gain.dropna()
    cases = "at the setpoints (no tracking error given)" if n == 1 else (
        f"in all {n} cases (the setpoints and {n - 1} tracking error{'s' if n > 2 else ''})")  # fmt: skip
    spread = f"gain {gains.min():+.2%} to {gains.max():+.2%}" if len(gains) else "no relative gain"
    if 0 < len(gains) < n:
        spread += f"; {n - len(gains)} cases over a baseline in drag, without one"
    elif not len(gains):
        spread += ": the baseline in drag"
    ct = f"the optimum's CT {table.ct_optimum.min():.4g} to {table.ct_optimum.max():.4g} (setpoints {table.ct_optimum.iloc[0]:.4g})"
    if len(gains) == n:
        where = f"; the smallest gain: {table.case[gains.idxmin()]}"
    else:
        where = f"; the smallest margin in CT: {table.case[margin.idxmin()]} ({margin.min():+.4g})"
    where = where if n > 1 else ""
    by = "the panel method" if model == "panel" else f"the {model} model"
    # said, not a verdict: a cycle on an angle cap leaves the measured range at any overshoot (a tank user's 36 deg)
    beyond = beyond_measured_rows(table.max_alpha_eff_deg_optimum)
    if beyond.any():
        k = int(table.max_alpha_eff_deg_optimum.to_numpy().argmax())
        where += (f"; the optimum's effective angle goes beyond the measured motions' "
                  f"{largest_measured_alpha_eff_deg():.1f} deg in {int(beyond.sum())} of {n} cases, to "
                  f"{table.max_alpha_eff_deg_optimum.iloc[k]:.1f} deg ({table.case.iloc[k]}): no measurement checks "
                  f"{by} there")  # fmt: skip
    if bool(ahead.all() and thrust.all()):
        return (
            True,
            f"the optimum makes thrust and beats its baseline {baseline} {cases} by {by} ({spread}); {ct}{where}",
        )
    failures = []
    if not ahead.all():
        failures.append(f"falls to or below its baseline {baseline} in {int((~ahead).sum())} of {n} cases")
    if not thrust.all():
        failures.append(f"makes drag in {int((~thrust).sum())} of {n} cases")
    return False, f"the optimum {' and '.join(failures)} by {by} ({spread}); {ct}{where}"
