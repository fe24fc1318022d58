"""A log of several cycles phase-averaged into one: ``phase_averaged(period, t, h, theta)``.

A towing tank logs many cycles, not one. Folded on the problem's period ``T``, the samples of
every whole cycle are averaged phase by phase into one cycle, which :mod:`foilopt.model.motion`
then scores like any other. Every cycle is read at the first cycle's sample times (one period,
two, ... later) from a cubic spline through the whole log, so each phase averages exactly one
value of each cycle at any sampling rate (a rate that is not a whole multiple of ``1/T``
interleaves the cycles' samples; the spline's error between samples is fourth order, below 1e-9
of the amplitude at 500 samples a cycle). The average divides uncorrelated noise by the square
root of the number of cycles; what the cycles do not share (noise, a drift, a rig period other
than ``T``) is measured and said, not averaged away in silence. (Read between samples, the spline
smooths white noise a little: at 500 Hz on a 0.9375 s cycle the scatter said 7% less than the
noise's; at a whole number of samples a cycle each cycle is read at its own samples, exactly.)
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

#: The cycles' scatter about their average (rms), as a share of a channel's amplitude, above which
#: it is said as a doubt (the same share a smoothed fit may leave, ``motion.SMOOTH_RESIDUAL``), and
#: refused where the cycles' drift in phase explains it: a rig period other than the problem's.
SCATTER = 0.02
#: The share of the cycles' lags' spread a straight line must explain for a drift to be steady.
STEADY = 0.9


def phase_averaged(period: float, t, h, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], list[str]]:
    """The log's whole cycles of ``period`` averaged into one cycle.

    Parameters
    ----------
    period : float
        The problem's period ``T`` (s): the cycles are folded on it.
    t : array
        Sample times (s), strictly increasing, spanning at least two whole periods from ``t[0]``.
    h, theta : array
        Heave (m) and pitch (rad) at ``t``.

    Returns
    -------
    t, h, theta : ndarray
        One cycle: the first cycle's number of samples, times within ``[t[0], t[0] + T)``.
    notes : list of str
        How many cycles were averaged, what was left out (a last part cycle), and the cycles'
        scatter about their average in each channel.
    doubts : list of str
        A scatter over :data:`SCATTER` of a channel's amplitude (noise, a drift).

    Raises
    ------
    ValueError
        One line: lengths differ, values not finite, times not increasing, fewer than two whole
        cycles, or cycles whose scatter a steady drift in phase explains (a rig period other than
        ``period``: the message gives the rig's).
    """
    t, h, theta = (np.asarray(a, dtype=float).ravel() for a in (t, h, theta))
    if not (t.size == h.size == theta.size):
        raise ValueError(f"t, h and theta need the same length, got {t.size}, {h.size}, {theta.size}")
    if not np.all(np.isfinite(np.concatenate([t, h, theta]))):
        raise ValueError("t, h and theta must be finite")
    if t.size < 8 or np.any(np.diff(t) <= 0):
        raise ValueError("phase averaging needs at least 8 samples, at strictly increasing t")
    step = float(np.median(np.diff(t)))
    span = t[-1] - t[0]
    cycles = int(math.floor((span + step * (1 + 1e-6)) / period))  # a cycle is whole up to its last step
    if cycles < 2:
        raise ValueError(f"t spans {span:.6g} s, {span / period:.3g} periods of T = {period:.6g} s: phase averaging "
                         "needs at least two whole cycles (one cycle is scored as it is)")  # fmt: skip
    first = t - t[0] < period * (1 - 1e-12)
    if first.sum() < 4:
        raise ValueError(f"the first cycle holds {first.sum()} samples: phase averaging needs at least 4 a cycle")
    # every cycle read at the first cycle's phases from a spline through the whole log: each phase
    # then averages exactly one value of each cycle, at any sampling rate
    phases = t[first]
    reads = phases[None, :] + period * np.arange(cycles)[:, None]
    left_out = int(np.sum(t - t[0] >= cycles * period * (1 - 1e-12)))
    notes = [f"phase-averaged: {cycles} whole cycles of T = {period:.6g} s, each read at the first one's "
             f"{phases.size} sample times (a spline through the log) and averaged"
             + (f"; the last {left_out} samples, a part cycle, left out" if left_out else "")]  # fmt: skip
    doubts, averaged = [], {}
    for (name, values), unit in zip((("h", h), ("theta", theta)), ("m", "rad"), strict=True):
        cycle_values = CubicSpline(t, values)(reads)  # (cycles, phases); at most a step's extrapolation at the end
        averaged[name] = cycle_values.mean(axis=0)
        scatter = cycle_values - averaged[name]
        rms, by_cycle = float(np.sqrt(np.mean(scatter**2))), np.sqrt(np.mean(scatter**2, axis=1))
        amplitude = float(np.ptp(averaged[name])) / 2
        share = rms / amplitude if amplitude > 0 else 0.0
        notes.append(f"{name}: the cycles scatter about their average by {rms:.3g} {unit} rms ({share:.2%} of its "
                     f"amplitude; cycle {int(np.argmax(by_cycle)) + 1} of {cycles} the most, {by_cycle.max():.3g} {unit})")  # fmt: skip
        if share > SCATTER:
            if (slope := _drift(phases, cycle_values, period, share)) is not None:
                raise ValueError(f"{name}: the {cycles} cycles scatter about their average by {share:.1%} of its "
                                 f"amplitude, and their fundamental comes {abs(slope):.3g} s "
                                 f"{'later' if slope > 0 else 'earlier'} each cycle: a rig period of about "
                                 f"{period + slope:.6g} s, not the problem's T = {period:.6g} s (set [motion] strouhal "
                                 f"{period / (period + slope):.6g} times the problem's)")  # fmt: skip
            doubts.append(f"{name}: the {cycles} cycles scatter about their average by {share:.1%} of its amplitude "
                          f"({rms:.3g} {unit} rms), which the average blurs: noise that large, a drift, or cycles "
                          "that differ?")  # fmt: skip
    return phases, averaged["h"], averaged["theta"], notes, doubts


def _drift(phases: np.ndarray, cycle_values: np.ndarray, period: float, share: float) -> float | None:
    """The steady drift of the cycles' fundamental in phase from cycle to cycle (s a cycle) where it
    explains their scatter (a rig running at T' = T + d puts each cycle d later), else None: fewer
    than 3 cycles, lags a line explains under :data:`STEADY` of, or a drift that accounts for
    under half the scatter ``share`` (of the amplitude: noise, whose lags a line may fit by chance)."""
    cycles, w = cycle_values.shape[0], 2 * math.pi / period
    c, s = cycle_values @ np.cos(w * phases), cycle_values @ np.sin(w * phases)
    lags = np.unwrap(np.arctan2(s, c)) / w  # each cycle's fundamental's peak time (s)
    j = np.arange(cycles)
    slope, intercept = np.polyfit(j, lags, 1)
    spread = float(np.sum((lags - lags.mean()) ** 2))
    explained = 1 - float(np.sum((lags - slope * j - intercept) ** 2)) / spread if spread > 0 else 0.0
    # a harmonic shifted by tau scatters by w tau / sqrt(2) of its amplitude, rms
    accounted = w * abs(slope) * float(np.std(j)) / math.sqrt(2)
    return float(slope) if cycles >= 3 and explained >= STEADY and accounted >= 0.5 * share else None
