"""Which of a problem's limits a scored motion keeps: its peak of each limited quantity against the
limit, for ``foilopt evaluate`` (a measured or hand-made motion, or a profile, is scored whatever
its peaks; this says where it would break the actuators the optimiser is held to).

The optimiser's own cycles are held to their limits between nodes (``ocp/quality.py``); a
motion scored here is known only at its samples, so its peaks are those of the samples (exact
where the profile's are known: the accelerations, jerks and angles of attack of a profile).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from foilopt.io.schema import Problem
from foilopt.model.actuators import load_peaks_of
from foilopt.model.baseline import jerk_peak
from foilopt.model.channels import CHANNELS
from foilopt.model.evaluate import Metrics, reference_of
from foilopt.model.kinematics import ProfileMotion
from foilopt.model.limits import LIMIT_UNITS, resolve_limits

#: A peak counts as within its limit up to this relative excess: the limits a profile meets by
#: construction (its angle of attack, a baseline scaled onto a limit) are met to rounding.
RTOL = 1e-9

#: The problem-file key of each :class:`~foilopt.model.limits.Limits` field, as messages name it.
FILE_KEY = {"heave_amplitude": "[limits] heave_stroke", "pitch_amplitude": "[limits] pitch_amplitude_deg",
            "alpha_eff": "[limits] alpha_eff_max_deg", "alpha": "[motion] alpha_max_deg"}  # fmt: skip


def _sampled_jerk(t: np.ndarray, accel: np.ndarray, period: float) -> float:
    """max |d(accel)/dt| from one periodic cycle of samples (the step back to the first sample too)."""
    dt = np.diff(np.append(t, t[0] + period))
    return float(np.max(np.abs(np.diff(np.append(accel, accel[0])) / dt)))


def motion_peaks(problem: Problem, metrics: Metrics, motion: ProfileMotion | None = None) -> dict[str, float]:
    """Every peak a problem can limit, of one scored motion (SI; rad for the angles).

    Parameters
    ----------
    problem : Problem
        The case the motion was scored for.
    metrics : Metrics
        The motion's scores (:func:`foilopt.evaluate`, :func:`foilopt.evaluate_motion`): its
        exact acceleration and angle peaks, and its sampled trajectory with the actuator loads.
    motion : ProfileMotion, optional
        The profile's exact kinematics, for its jerks (infinite where an acceleration jumps);
        without it the jerks are differenced from the samples.

    Returns
    -------
    dict
        ``heave_accel`` (m/s^2), ``pitch_accel`` (rad/s^2), rates (m/s, rad/s), jerks (m/s^3,
        rad/s^3), ``heave_amplitude`` (max |h|, m), ``pitch_amplitude`` (max |theta|, rad),
        ``alpha`` and ``alpha_eff`` (rad), the loads (N, N m, W: delivered power).
    """
    traj = metrics.trajectory
    t = traj.t.to_numpy()
    period = reference_of(problem).period
    peaks: dict[str, float] = {"heave_accel": metrics.peak_heave_accel, "pitch_accel": metrics.peak_pitch_accel}
    for ch in CHANNELS.values():
        peaks[ch.rate_limit] = float(np.max(np.abs(traj[ch.rate])))
        if motion is not None:
            peaks[ch.jerk_limit] = jerk_peak(motion, ch)
        elif math.isinf(peaks[ch.accel_limit]):
            peaks[ch.jerk_limit] = math.inf
        else:
            peaks[ch.jerk_limit] = _sampled_jerk(t, traj[ch.accel].to_numpy(), period)
    peaks["heave_amplitude"] = metrics.heave_amplitude * problem.foil.chord
    peaks["pitch_amplitude"] = float(np.max(np.abs(traj.theta)))
    peaks["alpha"] = math.radians(metrics.max_alpha_deg)
    peaks["alpha_eff"] = math.radians(metrics.max_alpha_eff_deg)
    peaks.update(load_peaks_of(traj))
    return peaks


def limit_check(problem: Problem, metrics: Metrics, motion: ProfileMotion | None = None) -> list[dict[str, Any]]:
    """The motion's peak of each quantity the problem limits, against the limit.

    The angle of attack is always limited, by ``[motion] alpha_max_deg``; the others where
    ``[limits]`` sets them (in free mode the nominal heave amplitude bounds max |h| too).

    Returns
    -------
    list of dict
        One per limit: ``limit`` (the :class:`~foilopt.model.limits.Limits` name, or ``alpha``),
        ``key`` (the problem file's key), ``value`` and ``peak`` (SI, ``unit``), ``ratio``
        (peak over value, -) and ``within`` (the peak at most the value, to :data:`RTOL`).
    """
    ref = reference_of(problem)
    limits = {"alpha": ref.alpha_max, **resolve_limits(problem, ref).active()}
    peaks = motion_peaks(problem, metrics, motion)
    keys = dict(FILE_KEY)
    stroke = problem.limits.heave_stroke
    if problem.motion.kinematics == "free" and (stroke is None or ref.h0 <= stroke):
        keys["heave_amplitude"] = "[motion] heave_amplitude (free mode: max |h|)"
    rows = []
    for name, value in limits.items():
        peak = peaks[name]
        rows.append({"limit": name, "key": keys.get(name, f"[limits] {name}"), "value": float(value),
                     "peak": float(peak), "unit": "rad" if name == "alpha" else LIMIT_UNITS[name],
                     "ratio": float(peak / value) if value > 0 else math.inf,
                     "within": bool(peak <= value * (1 + RTOL))})  # fmt: skip
    return rows


def broken_limits(rows: list[dict[str, Any]]) -> list[str]:
    """One line for each limit of :func:`limit_check` the motion breaks, its excess in % (or 'unbounded')."""

    def shown(value: float, unit: str) -> str:
        return f"{math.degrees(value):.4g} deg" if unit == "rad" else f"{value:.4g} {unit}"

    lines = []
    for r in rows:
        if r["within"]:
            continue
        u = r["unit"]
        excess = "unbounded" if math.isinf(r["peak"]) else f"{shown(r['peak'], u)}, {r['ratio'] - 1:.1%} above"
        lines.append(f"breaks {r['key']} = {shown(r['value'], u)}: its peak is {excess}")
    return lines
