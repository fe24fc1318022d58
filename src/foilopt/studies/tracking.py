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
of a channel is not modelled. A drive that delivers less acceleration than the setpoints ask for
(``heave_accel_cap``, ``pitch_accel_cap``) is modelled by :mod:`foilopt.studies.drive`: each case
is then scored twice, with its channels as commanded (the lag and the stroke errors applied
first) and as a saturating PD loop with their acceleration fed forward delivers them.
A lag is applied by periodic linear interpolation of the pitch columns on
the trajectory's uniform grid (``[model] samples`` a cycle), so an acceleration step stays a step
one cell wide.
"""

from __future__ import annotations

import itertools
import math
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
from foilopt.studies.drive import MAX_CYCLES, DriveLoop, saturated

COLUMNS = ("case", "through_drive", "pitch_lag", "heave_gain", "pitch_gain", "ct_optimum", "ct_baseline", "gain",
           "efficiency_optimum", "efficiency_baseline", "max_alpha_eff_deg_optimum", "max_alpha_eff_deg_baseline",
           "max_alpha_deg_optimum", "max_alpha_deg_baseline", "at_cap_optimum", "at_cap_baseline",
           "drive_error_optimum", "drive_error_baseline", "drive_rate_error_optimum", "drive_rate_error_baseline",
           "periodic_change_optimum", "periodic_change_baseline", "lost")  # fmt: skip
#: A capped drive whose cycle strays this far from its commanded one (a share of the stroke) has
#: lost it: the delivered heave slips by about half a cycle (measured on paper-st04-unsteady-in-range:
#: the error jumps from 5% to over 95% between two caps 0.4% apart), and its thrust is that of
#: another motion.
LOST = 0.25
#: ... as has one whose cycle does not repeat to this share of the stroke within 200 cycles.
REPEATS = 0.01


@dataclass(frozen=True)
class Tracking:
    """The optimum against its baseline under a rig's tracking errors.

    Attributes
    ----------
    success : bool
        Whether the optimum makes thrust, and more than its baseline, at the setpoints and at every
        error of the box (by ``model``), and, with a capped drive, also through it, where the drive
        loses neither cycle.
    message : str
        One line: how many errors, the gain's range, the optimum's CT's range, the worst case.
    model : str
        The force model that scored them.
    loop : DriveLoop or None
        The capped drives the cases went through, their caps and bandwidth
        (:class:`foilopt.studies.drive.DriveLoop`); None where the channels follow their commands.
    drive : str
        The same in words ("a heave drive capped at 2.88 m/s^2 (10 Hz loop)"), empty without one.
    table : DataFrame
        One row per error: ``case`` (its name), ``through_drive`` (whether the row's cycles went
        through the capped drive: with one, every error has a row without it and one with it),
        ``pitch_lag`` (s, the pitch behind the heave), ``heave_gain`` and ``pitch_gain`` (the
        commanded stroke over the setpoints', -), CT and
        efficiency of the optimum and of the baseline (-), ``gain``, the optimum's CT over the
        baseline's minus 1 (NaN over a baseline in drag), and the largest effective angle at the
        three-quarter chord of each delivered cycle (deg: beyond the measured motions' no
        measurement checks ``model``, and ``message`` says so), the largest |alpha| of each (deg),
        and through a capped drive the share of each delivered cycle it spends at its cap (-), how
        far the delivered cycle strays from the commanded one (``drive_error``, the largest
        distance over the stroke; ``drive_rate_error``, the largest rate error over the peak
        rate; ``periodic_change``, how far the drive's cycle is from repeating: position over the
        stroke and rate over its peak, the larger),
        each the larger of the two channels' (NaN without the drive), and ``lost``: the
        drive lost the optimum's or the baseline's cycle (it strays by more than :data:`LOST` of
        the stroke, or its cycle does not repeat to :data:`REPEATS`). The first row is the
        setpoints.
    """

    success: bool
    message: str
    model: str
    table: pd.DataFrame = field(repr=False)
    loop: DriveLoop | None = None

    @property
    def drive(self) -> str:
        return self.loop.describe() if self.loop else ""


def tracked(
    problem: Problem,
    traj: pd.DataFrame,
    pitch_lag: float,
    heave_gain: float,
    pitch_gain: float,
    drive: DriveLoop | None = None,
) -> pd.DataFrame:
    """The cycle a rig delivers for the setpoints ``traj``: the pitch ``pitch_lag`` (s) behind the
    heave, the heave's and the pitch's strokes ``heave_gain`` and ``pitch_gain`` times the
    setpoints' about their means (with their rates and accelerations); then, with a ``drive``,
    each capped channel as that drive delivers it (the table's ``attrs``, each the larger of the
    two channels': ``at_cap``, the share of the cycle at the cap; ``drive_error``, the distance
    from the commanded cycle over its stroke; ``drive_rate_error``, the rate's error over its
    peak; ``periodic_change``, how far the drive's cycle is from repeating, as
    :class:`foilopt.studies.drive.Delivered` measures it).

    Parameters
    ----------
    problem : Problem
        The case (its period).
    traj : DataFrame
        One cycle on a uniform grid: ``t, h, hdot, hddot, theta, thetadot, thetaddot`` (SI, rad).
    pitch_lag : float
        The pitch's lag behind the heave (s).
    heave_gain, pitch_gain : float
        Each channel's commanded stroke over the setpoints' (-).
    drive : DriveLoop, optional
        The capped drives the commanded channels go through (None: delivered as commanded).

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
    quality = dict.fromkeys(("at_cap", "drive_error", "drive_rate_error", "periodic_change"), math.nan)
    if drive is not None:
        quality = dict.fromkeys(quality, 0.0)
        for channel, cap in drive.caps().items():
            name = "h" if channel == "heave" else "theta"
            got = saturated(t, cols[name], cols[f"{name}dot"], cols[f"{name}ddot"], period, cap, drive.bandwidth,
                            what=f"{channel} drive")  # fmt: skip
            stroke, rate = float(np.ptp(cols[name])), float(np.max(np.abs(cols[f"{name}dot"])))
            each = {"at_cap": got.at_cap, "periodic_change": got.periodic_change,
                    "drive_error": float(np.max(np.abs(got.x - cols[name]))) / stroke if stroke > 0 else 0.0,
                    "drive_rate_error": float(np.max(np.abs(got.xdot - cols[f"{name}dot"]))) / rate if rate > 0 else 0.0}  # fmt: skip
            # np.maximum keeps a NaN (max(0.0, nan) is 0.0), and a cycle that is not finite is lost
            quality = {key: float(np.maximum(quality[key], each[key])) for key in quality}
            quality = {key: v if np.isfinite(v) else math.inf for key, v in quality.items()}
            cols[name], cols[f"{name}dot"], cols[f"{name}ddot"] = got.x, got.xdot, got.xddot
    table = kinematics_table(problem, t, cols)
    table.attrs.update(quality)
    return table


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
    heave_accel_cap: float | None = None,
    pitch_accel_cap: float | None = None,
    drive_bandwidth: float | None = None,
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
    heave_accel_cap, pitch_accel_cap : float, optional
        The largest acceleration the heave drive (m/s^2) and the pitch drive (rad/s^2) deliver:
        each case is then scored again with its commanded channels (the lag and stroke errors
        applied first) as a saturating loop with feed-forward delivers them
        (:func:`foilopt.studies.drive.saturated`); None: the channel follows its commands.
    drive_bandwidth : float, optional
        The capped drives' loop natural frequency (Hz, critically damped; 10 where a cap is
        given; refused without one). A stiffer loop catches up harder after saturating: the
        result depends on it.

    Returns
    -------
    Tracking
        ``success`` (the optimum's CT above its baseline's at every error, through the drive too,
        which loses neither cycle), a one-line ``message``, the ``table`` and the ``drive``.

    Raises
    ------
    ValueError, TypeError
        One line: a solution without numbers or without a baseline, a tolerance out of range,
        an unknown model, a cap or bandwidth not a positive number, a bandwidth without a cap.
    """
    if not isinstance(solution, Solution):
        raise TypeError(f"tracking: solution = {solution!r:.60}: expected a foilopt.Solution")
    check_flags("tracking", show_progress=show_progress)
    if model not in MODELS:
        raise ValueError(f"model = {model!r}: expected one of {', '.join(MODELS)}")
    check_tolerances(solution.problem, pitch_lag=pitch_lag, heave_error=heave_error, pitch_error=pitch_error)
    drive = DriveLoop.checked(heave_accel_cap, pitch_accel_cap, drive_bandwidth)
    if not solution.has_numbers:
        raise ValueError(f"tracking: the solution is {solution.status}: no cycle to score ({solution.message})")
    if solution.baseline is None or not solution.baseline.exists:
        raise ValueError("tracking: the solution has no baseline to compare with (no admissible modified(beta))")
    from foilopt.progress import bar

    problem = solution.problem
    optimum, baseline = solution.trajectory, solution.baseline.metrics.trajectory
    rows = []
    cases = error_cases(float(pitch_lag), float(heave_error), float(pitch_error))
    # with a drive, every case twice: as commanded (what the limits were designed for), then through it
    runs = [(case, None) for case in cases] + ([(case, drive) for case in cases] if drive else [])
    for (name, lag, hg, pg), through in bar(runs, desc="tracking", enabled=show_progress):
        delivered = tracked(problem, optimum, lag, hg, pg, through), tracked(problem, baseline, lag, hg, pg, through)
        opt, base = (score_trajectory(problem, tr, model) for tr in delivered)
        lost = any(tr.attrs["drive_error"] > LOST or tr.attrs["periodic_change"] > REPEATS for tr in delivered)
        rows.append({"case": name + (", through the drive" if through else ""), "through_drive": through is not None,
                     "pitch_lag": lag, "heave_gain": hg, "pitch_gain": pg, "ct_optimum": opt.ct,
                     "ct_baseline": base.ct, "gain": gain_over(opt.ct, base.ct), "efficiency_optimum": opt.efficiency,
                     "efficiency_baseline": base.efficiency,
                     "max_alpha_eff_deg_optimum": peak_alpha_eff_deg(problem, delivered[0]),
                     "max_alpha_eff_deg_baseline": peak_alpha_eff_deg(problem, delivered[1]),
                     "max_alpha_deg_optimum": float(np.degrees(np.max(np.abs(delivered[0].alpha)))),
                     "max_alpha_deg_baseline": float(np.degrees(np.max(np.abs(delivered[1].alpha)))),
                     "at_cap_optimum": delivered[0].attrs["at_cap"], "at_cap_baseline": delivered[1].attrs["at_cap"],
                     "drive_error_optimum": delivered[0].attrs["drive_error"],
                     "drive_error_baseline": delivered[1].attrs["drive_error"],
                     "drive_rate_error_optimum": delivered[0].attrs["drive_rate_error"],
                     "drive_rate_error_baseline": delivered[1].attrs["drive_rate_error"],
                     "periodic_change_optimum": delivered[0].attrs["periodic_change"],
                     "periodic_change_baseline": delivered[1].attrs["periodic_change"], "lost": lost})  # fmt: skip
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    verdict = _verdict(table, model, solution.baseline.name, drive, problem.motion.alpha_max_deg)
    return Tracking(*verdict, model=model, table=table, loop=drive)


def _verdict(
    table: pd.DataFrame, model: str, baseline: str, drive: DriveLoop | None = None, alpha_max_deg: float | None = None
) -> tuple[bool, str]:
    """Whether the optimum makes thrust and more than its baseline in every case (the setpoints
    and each error; with a drive, each as commanded and through it, where it loses neither
    cycle), and one line saying so: the gain's range, the drive's effect at the setpoints, the
    cases over a baseline in drag (no relative gain), the optimum's CT's range, the worst case,
    and the delivered cycles that break the angle limit or leave the measured range."""
    none = pd.Series(False, index=table.index)
    lost = table["lost"].astype(bool) if "lost" in table else none
    through = table["through_drive"].astype(bool) if "through_drive" in table else none
    drive = drive if through.any() else None  # the rows, not the argument, say what was run
    n, per_set = len(table), int((~through).sum())
    kept = table[~lost]  # a lost cycle's thrust is another motion's: no comparison
    margin = kept.ct_optimum - kept.ct_baseline
    ahead, thrust = margin > 0, kept.ct_optimum > 0
    gains = kept.gain.dropna()
    if drive is None:
        cases = "at the setpoints (no tracking error given)" if n == 1 else (
            f"in all {n} cases (the setpoints and {n - 1} tracking error{'s' if n > 2 else ''})")  # fmt: skip
    elif per_set == 1:
        cases = "in both cases (the setpoints as commanded and through the drive)"
    else:
        cases = (f"in all {n} cases (the setpoints and {per_set - 1} tracking error{'s' if per_set > 2 else ''}, "
                 f"each as commanded and through the drive)")  # fmt: skip
    spread = f"gain {gains.min():+.2%} to {gains.max():+.2%}" if len(gains) else "no relative gain"
    if 0 < len(gains) < len(kept):
        spread += f"; {len(kept) - len(gains)} cases over a baseline in drag, without one"
    elif not len(gains):
        spread += ": the baseline in drag"
    by = "the panel method" if model == "panel" else f"the {model} model"
    effect = ""
    if drive is not None:
        at = table.index[through][0]  # the setpoints through the drive

        def gain(i) -> str:
            return (
                "no relative gain (the baseline in drag)" if table.gain[i] != table.gain[i] else f"{table.gain[i]:+.2%}"
            )

        drv = table[through]
        effect = (f": through {drive.describe()} the gain at the setpoints is {'lost' if lost[at] else gain(at)} "
                  f"against {gain(table.index[0])} as commanded; the drive is at its cap up to "
                  f"{drv.at_cap_optimum.max():.0%} of the optimum's cycle and {drv.at_cap_baseline.max():.0%} of the "
                  f"baseline's, and strays up to {drv.drive_error_optimum.max():.1%} and "
                  f"{drv.drive_error_baseline.max():.1%} of the stroke (the rate {drv.drive_rate_error_optimum.max():.1%} "
                  f"and {drv.drive_rate_error_baseline.max():.1%} of its peak)")  # fmt: skip
        worst = drv[~lost[through]]
        if alpha_max_deg is not None and len(worst):
            peak = max(worst.max_alpha_deg_optimum.max(), worst.max_alpha_deg_baseline.max())
            if peak > 1.01 * alpha_max_deg:
                effect += (f"; but the delivered cycles break alpha_max = {alpha_max_deg:g} deg, to "
                           f"{worst.max_alpha_deg_optimum.max():.1f} deg (the optimum's) and "
                           f"{worst.max_alpha_deg_baseline.max():.1f} deg (the baseline's): not the cycles the limits "
                           f"were designed for")  # fmt: skip
    ct = "no cycle kept" if kept.empty else (
        f"the optimum's CT {kept.ct_optimum.min():.4g} to {kept.ct_optimum.max():.4g} "
        f"(setpoints {table.ct_optimum.iloc[0]:.4g})")  # fmt: skip
    where = ""
    if n > 1 and len(kept):
        if len(gains) == len(kept):
            where = f"; the smallest gain: {kept.case[gains.idxmin()]}"
        else:
            where = f"; the smallest margin in CT: {kept.case[margin.idxmin()]} ({margin.min():+.4g})"
    for whose in ("optimum", "baseline") if drive is not None else ():
        strays, repeats = table[f"drive_error_{whose}"] > LOST, table[f"periodic_change_{whose}"] > REPEATS
        if (k := int((strays | repeats).sum())) > 0:
            why = [f"strays by more than {LOST:.0%} of the stroke in {int(strays.sum())}" if strays.any() else "",
                   f"does not repeat to {REPEATS:.0%} (of the stroke, or of the peak rate) in {MAX_CYCLES} cycles in "
                   f"{int(repeats.sum())}" if repeats.any() else ""]  # fmt: skip
            where += (f"; the drive loses the {whose}'s cycle in {k} of {per_set} cases (it "
                      f"{' and '.join(w for w in why if w)}): left out of the gains")  # fmt: skip
    if alpha_max_deg is not None and "max_alpha_deg_optimum" in table:
        cmd = table[~through]
        over = (cmd.max_alpha_deg_optimum > alpha_max_deg * 1.01) | (cmd.max_alpha_deg_baseline > alpha_max_deg * 1.01)
        if over.any():
            where += (f"; as commanded, |alpha| exceeds alpha_max = {alpha_max_deg:g} deg by over 1% in "
                      f"{int(over.sum())} of {len(cmd)} cases, up to {cmd.max_alpha_deg_optimum.max():.1f} deg (the "
                      f"optimum's) and {cmd.max_alpha_deg_baseline.max():.1f} deg (the baseline's)")  # fmt: skip
    # said, not a verdict: a cycle on an angle cap leaves the measured range at any overshoot (a tank user's 36 deg)
    beyond = beyond_measured_rows(kept.max_alpha_eff_deg_optimum)
    if beyond.any():
        k = int(kept.max_alpha_eff_deg_optimum.to_numpy().argmax())
        where += (f"; the optimum's effective angle goes beyond the measured motions' "
                  f"{largest_measured_alpha_eff_deg():.1f} deg in {int(beyond.sum())} of {len(kept)} cases, to "
                  f"{kept.max_alpha_eff_deg_optimum.iloc[k]:.1f} deg ({kept.case.iloc[k]}): no measurement checks "
                  f"{by} there")  # fmt: skip
    if len(kept) and bool(ahead.all() and thrust.all() and not lost.any()):
        return (
            True,
            f"the optimum makes thrust and beats its baseline {baseline} {cases} by {by} ({spread}){effect}; {ct}{where}",
        )
    failures = [f"loses {int(lost.sum())} of its {per_set} cases through the drive"] if lost.any() else []
    if not ahead.all():
        failures.append(f"falls to or below its baseline {baseline} in {int((~ahead).sum())} of {len(kept)} cases")
    if not thrust.all():
        failures.append(f"makes drag in {int((~thrust).sum())} of {len(kept)} cases")
    return False, f"the optimum {' and '.join(failures)} by {by} ({spread}){effect}; {ct}{where}"
