"""A log of several cycles phase-averaged into one: ``phase_averaged(period, t, h, theta)``.

A towing tank logs many cycles, not one. Folded on the problem's period ``T``, the samples of
every whole cycle are averaged phase by phase into one cycle, which :mod:`foilopt.model.motion`
then scores like any other. Every cycle is read at the first cycle's sample times (one period,
two, ... later) from a cubic spline through the whole log, so each phase averages exactly one
value of each cycle at any sampling rate (a rate that is not a whole multiple of ``1/T``
interleaves the cycles' samples; the spline's error between samples is fourth order, below 1e-9
of the amplitude at 500 samples a cycle). The average divides uncorrelated noise by the square
root of the number of cycles; what the cycles do not share (noise, a drift, a rig period other
than ``T``) is measured and said, not averaged away in silence. Before averaging, the rig's own
period is found from the cycles' drift in phase: within :data:`PERIOD_TOL` of ``T`` the cycles are
read on it (one rig period apart, the first cycle's times stretched to it) and the average scored
on ``T``; beyond it the log is refused. Each channel's mean, where it drifts, is made level (a
straight line in time through the cycles' means, removed). (Read between samples, the spline
smooths white noise a little: at 500 Hz on a 0.9375 s cycle the scatter said 7% less than the
noise's; at a whole number of samples a cycle each cycle is read at its own samples, exactly.)
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

#: The cycles' scatter about their average (rms), as a share of a channel's amplitude, above which
#: it is said as a doubt (the same share a smoothed fit may leave, ``motion.SMOOTH_RESIDUAL``); so is
#: a drift of a channel's mean over the log of this share of its amplitude (removed all the same).
SCATTER = 0.02
#: Two times this close (relative to the period) one period apart are one phase: a last sample this
#: near t[0] + T is the first of the next cycle (a rig's rounded speed leaves T a few 1e-10 off).
SAME_PHASE = 1e-9
#: A rig period (from the cycles' drift in phase) this far from the problem's, relatively, is
#: refused: the average of cycles that slide against T does not close (a rig at 0.998 T over 5
#: cycles scored CT 0.912 for 0.921 in a first version, without a word once smoothed). The
#: fundamental's phase gives the period to about 1e-5 with 20 um of noise on a 75 mm stroke.
PERIOD_TOL = 5e-4
#: The share of the cycles' lags' spread a straight line must explain for a drift to be steady
#: (three cycles or more).
STEADY = 0.9
#: The rig's period is estimated from a channel whose fundamental holds at least this share of its
#: first cycle's variance (a harmonic: 1; the optimum's heave: about 0.99; white noise: about 2/n).
CLEAR = 0.5
#: A cycle whose deviation from the cycles' median is this many times the median cycle's (and over
#: :data:`OUTLIER_FLOOR` of the amplitude) is said: a dropout or a disturbance in it.
OUTLIER, OUTLIER_FLOOR = 5.0, 1e-3
#: A step between samples this many times their median is a gap in the log (said: the spline
#: makes the motion up there in one cycle).
LOG_GAP = 5.0


def phase_averaged(
    period: float, t, h, theta, strouhal: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], list[str]]:
    """The log's whole cycles of ``period`` averaged into one cycle.

    Parameters
    ----------
    period : float
        The problem's period ``T`` (s): the cycles are folded on it.
    t : array
        Sample times (s), strictly increasing, spanning at least two whole periods from ``t[0]``.
    h, theta : array
        Heave (m) and pitch (rad) at ``t``.
    strouhal : float, optional
        The problem's Strouhal number, for the one a refused rig period needs.

    Returns
    -------
    t, h, theta : ndarray
        One cycle: the first cycle's number of samples, times within ``[t[0], t[0] + T)``.
    notes : list of str
        How many cycles were averaged, what was left out (a last part cycle), each channel's drift
        of its mean (removed: a straight line in time), the rig's period from the cycles' drift in
        phase, and the cycles' scatter about their average.
    doubts : list of str
        A scatter or a drift of the mean over :data:`SCATTER` of a channel's amplitude, a cycle
        that deviates from the others (:data:`OUTLIER`), a gap in the log.

    Raises
    ------
    ValueError
        One line: lengths differ, values not finite, times not increasing (or in milliseconds),
        fewer than two whole cycles, or cycles that slide in phase against ``period`` (a rig
        period more than :data:`PERIOD_TOL` from it: the message gives the rig's).
    """
    t, h, theta = (np.asarray(a, dtype=float).ravel() for a in (t, h, theta))
    if not (t.size == h.size == theta.size):
        raise ValueError(f"t, h and theta need the same length, got {t.size}, {h.size}, {theta.size}")
    if not np.all(np.isfinite(np.concatenate([t, h, theta]))):
        raise ValueError("t, h and theta must be finite")
    if t.size < 8 or np.any(np.diff(t) <= 0):
        raise ValueError("phase averaging needs at least 8 samples, at strictly increasing t")
    steps = np.diff(t)
    step, span = float(np.median(steps)), t[-1] - t[0]
    if period / step < 4:
        ms = " (t in milliseconds?)" if 1000 * period / step >= 4 else ""
        raise ValueError(f"the samples are {step:.4g} s apart, {period / step:.3g} a period of T = {period:.6g} s: "
                         f"phase averaging needs at least 4 a cycle{ms}")  # fmt: skip
    cycles = _whole_cycles(span, step, period)
    if cycles < 2:
        raise ValueError(f"t spans {span:.6g} s, {span / period:.3g} periods of T = {period:.6g} s: phase averaging "
                         "needs at least two whole cycles (one cycle is scored as it is)")  # fmt: skip
    # every cycle read at the first cycle's phases from a spline through the whole log: each phase
    # then averages exactly one value of each cycle, at any sampling rate
    phases = t[t - t[0] < period * (1 - SAME_PHASE)]  # (a sample one period on is the next cycle's: motion_of's cut)
    splines = {"h": CubicSpline(t, h), "theta": CubicSpline(t, theta)}
    # the rig's own period first: cycles that slide against T blur, and their average does not close
    mover = _clearest(t, phases, period, {"h": h, "theta": theta})
    rig = period if mover is None else _rig_period(splines[mover], t, phases, period, step, strouhal)
    cycles = _cycles_in(t, phases, period, rig, step)
    reads = _reads(t[0], phases, period, cycles, rig)
    left_out = int(np.sum(t - t[0] >= cycles * rig * (1 - SAME_PHASE)))  # past the whole cycles
    on = f"T = {period:.6g} s" if abs(rig / period - 1) < 1e-7 else (
        f"the rig's period {rig:.6g} s (from the cycles' drift in phase, {rig / period - 1:+.1e} of T = {period:.6g} s, "
        f"refused beyond {PERIOD_TOL:.0e}; the average is scored on T)")  # fmt: skip
    clear = "" if mover else " (neither channel has a clear fundamental to find the rig's period by: folded on T)"
    notes = [f"phase-averaged: {cycles} whole cycles of {on}, each read at the first one's {phases.size} sample times "
             f"(a spline through the log) and averaged{clear}"
             + (f"; the last {left_out} samples, a part cycle, left out" if left_out else "")]  # fmt: skip
    doubts = []
    later = np.flatnonzero(
        (steps > LOG_GAP * step) & (t[:-1] >= phases[-1])
    )  # (a gap in the first cycle is the average's)
    if later.size:
        k = later[np.argmax(steps[later])]
        doubts.append(f"the log leaves a gap of {steps[k]:.4g} s after t = {t[k]:.6g} s ({steps[k] / step:.0f} times the "
                      "median step): the spline makes the motion up there, in one of the cycles averaged")  # fmt: skip
    read = {}
    for name, unit in (("h", "m"), ("theta", "rad")):
        cycle_values = splines[name](reads)  # (cycles, phases); at most a step's extrapolation at the end
        read[name] = _detrended(name, unit, cycle_values, reads, span, notes, doubts)
    averaged = {}
    for (name, cycle_values), unit in zip(read.items(), ("m", "rad"), strict=True):
        averaged[name] = cycle_values.mean(axis=0)
        scatter = cycle_values - averaged[name]
        rms, by_cycle = float(np.sqrt(np.mean(scatter**2))), np.sqrt(np.mean(scatter**2, axis=1))
        amplitude = float(np.ptp(averaged[name])) / 2
        share = rms / amplitude if amplitude > 0 else 0.0
        notes.append(f"{name}: the cycles scatter about their average by {rms:.3g} {unit} rms ({share:.2%} of its "
                     f"amplitude; cycle {int(np.argmax(by_cycle)) + 1} of {cycles} the most, {by_cycle.max():.3g} {unit})")  # fmt: skip
        if share > SCATTER:
            doubts.append(f"{name}: the {cycles} cycles scatter about their average by {share:.1%} of its amplitude "
                          f"({rms:.3g} {unit} rms), which the average blurs: noise that large, or cycles that "
                          "differ?")  # fmt: skip
        doubts += _outliers(name, unit, cycle_values, amplitude)
    return phases, averaged["h"], averaged["theta"], notes, doubts


def _whole_cycles(span: float, step: float, period: float) -> int:
    """Whole cycles of ``period`` in a log of ``span`` (s): a cycle is whole up to its last step."""
    return int(math.floor((span + step * (1 + 1e-6)) / period))


def _cycles_in(t: np.ndarray, phases: np.ndarray, period: float, rig: float, step: float) -> int:
    """Whole cycles of the rig's period the log holds, read at the first cycle's phases: the last
    read at most a step past the last sample; two where that takes a little more (a rig slower than
    T by up to :data:`PERIOD_TOL`: at most twice its slide more)."""
    last = (phases[-1] - t[0]) * rig / period  # the last phase read, from the cycle's start

    def reach(extra: float) -> int:
        return int(math.floor((t[-1] - t[0] + step * (1 + 1e-6) + extra - last) / rig + 1e-9)) + 1

    cycles = reach(0.0)
    return 2 if cycles < 2 and reach(2 * abs(rig - period)) >= 2 else cycles


def _clearest(t: np.ndarray, phases: np.ndarray, period: float, channels: dict[str, np.ndarray]) -> str | None:
    """The channel whose first cycle is most nearly its fundamental (the share of its variance the
    fundamental holds), where that share is at least :data:`CLEAR`; None where neither channel has
    one (the rig's period is then not estimated: the phase of noise is no lag)."""
    first = t < phases[-1] + 1e-12 * period
    w, best, name = 2 * math.pi / period, CLEAR, None
    for key, values in channels.items():
        x = values[first] - np.mean(values[first])
        variance = float(np.mean(x**2))
        if variance <= 0:
            continue
        fundamental = 2 * abs(np.mean(x * np.exp(-1j * w * t[first]))) ** 2  # a1^2 / 2 of x ~ a1 cos(w t + phi)
        if fundamental / variance >= best:
            best, name = fundamental / variance, key
    return name


def _reads(t0: float, phases: np.ndarray, period: float, cycles: int, rig: float) -> np.ndarray:
    """Where each cycle of the rig's period is read: the first cycle's sample times, stretched from
    the problem's period to the rig's, one rig period apart (cycles x phases, s)."""
    return t0 + (phases - t0) * (rig / period) + rig * np.arange(cycles)[:, None]


def _detrended(name: str, unit: str, cycle_values: np.ndarray, reads: np.ndarray, span: float, notes: list[str],
               doubts: list[str]) -> np.ndarray:  # fmt: skip
    """The cycles with the drift of the channel's mean removed: a straight line in time through the
    cycles' means (a periodic average needs a periodic motion: a drifting mean leaves a step where
    the averaged cycle wraps round). Its size is noted, and doubted over :data:`SCATTER` of the
    amplitude over the log."""
    start = reads[:, 0]
    means = cycle_values.mean(axis=1)
    rate = float(np.polyfit(start, means, 1)[0])  # (unit)/s
    drifted = cycle_values - rate * (reads - reads.mean())
    amplitude = float(np.ptp(drifted.mean(axis=0))) / 2
    total = abs(rate) * span
    notes.append(f"{name}: its mean drifts by {rate:.3g} {unit}/s ({total:.3g} {unit} over the log), removed before "
                 "averaging")  # fmt: skip
    if amplitude > 0 and total > SCATTER * amplitude:
        doubts.append(f"{name}'s mean drifts by {rate:.3g} {unit}/s, {total:.3g} {unit} over the log "
                      f"({total / amplitude:.1%} of its amplitude), removed before averaging: a sensor's drift, or a "
                      "carriage that creeps?")  # fmt: skip
    return drifted


def _rig_period(spline, t: np.ndarray, phases: np.ndarray, period: float, step: float,
                strouhal: float | None) -> float:  # fmt: skip
    """The rig's period (s) from the cycles' drift in phase: a rig running at T' = T + d puts each
    cycle, read on T, d later. Each cycle's lag is its fundamental's phase (its mean taken out);
    with three cycles or more the drift is the slope of a line through them, taken where it
    explains :data:`STEADY` of their spread (else the rig's period is ``period``). Read again on
    the period found, until the drift left is below 1e-9 of it (the fold on T cuts the rig's
    cycles: one reading is off by 8e-4 at 0.98 T). Beyond :data:`PERIOD_TOL` of ``period`` it is
    refused: the rig ran another case."""
    rig = period
    for _ in range(6):
        cycles = _cycles_in(t, phases, period, rig, step)
        if cycles < 2:
            break
        values = spline(_reads(t[0], phases, period, cycles, rig))
        values = values - values.mean(axis=1, keepdims=True)
        w = 2 * math.pi / period  # (the read phases are the problem's, stretched to the rig's)
        lags = np.unwrap(np.arctan2(values @ np.sin(w * phases), values @ np.cos(w * phases))) / w * (rig / period)
        j = np.arange(cycles)
        slope, intercept = (float(v) for v in np.polyfit(j, lags, 1))
        spread = float(np.sum((lags - lags.mean()) ** 2))
        explained = 1 - float(np.sum((lags - slope * j - intercept) ** 2)) / spread if spread > 0 else 1.0
        if cycles > 2 and explained < STEADY:
            break
        rig += slope
        if abs(slope) < 1e-9 * period:
            break
    if abs(rig - period) > PERIOD_TOL * period:
        fix = (
            f"set [motion] strouhal = {strouhal * period / rig:.6g}, the rig's"
            if strouhal
            else "set [motion] strouhal to the rig's"
        )
        two = " (of two cycles: or two cycles that differ?)" if _whole_cycles(t[-1] - t[0], step, period) == 2 else ""
        later = "later" if rig > period else "earlier"
        raise ValueError(f"the cycles' fundamental comes {abs(rig - period):.3g} s {later} each cycle: a rig period of "
                         f"about {rig:.6g} s, not the problem's T = {period:.6g} s{two}: {fix} (a limit given as a "
                         "ratio scales with it: give it in SI to keep it)")  # fmt: skip
    return rig


def _outliers(name: str, unit: str, cycle_values: np.ndarray, amplitude: float) -> list[str]:
    """Doubts on cycles that deviate from the others' median by :data:`OUTLIER` times the median
    cycle's deviation (and over :data:`OUTLIER_FLOOR` of the amplitude): a dropout or a
    disturbance in one cycle, which the average keeps. Three cycles or more."""
    if cycle_values.shape[0] < 3 or amplitude <= 0:
        return []
    deviation = np.sqrt(np.mean((cycle_values - np.median(cycle_values, axis=0)) ** 2, axis=1))
    typical = float(np.median(deviation))
    bad = np.flatnonzero((deviation > OUTLIER * typical) & (deviation > OUTLIER_FLOOR * amplitude))

    def times(j: int) -> str:
        return f"{deviation[j] / typical:.3g} times the median cycle's ({typical:.3g} {unit})" if typical > 0 else (
            "where the others agree exactly")  # fmt: skip

    return [f"{name}: cycle {j + 1} of {cycle_values.shape[0]} deviates from the others by {deviation[j]:.3g} {unit} "
            f"rms, {times(j)}: a dropout or a disturbance in it? The average keeps it: cut the log to the cycles "
            "without it" for j in bad]  # fmt: skip
