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
from foilopt.model.actuators import LOADS, load_peaks_of
from foilopt.model.baseline import jerk_peak
from foilopt.model.channels import CHANNELS
from foilopt.model.evaluate import Metrics, reference_of
from foilopt.model.kinematics import ProfileMotion
from foilopt.model.limits import LIMIT_UNITS, SI_ALIASES, resolve_limits

#: A profile's peaks are exact: within a limit to the optimiser's own tolerance on its cycles
#: (``ocp/quality.py``'s ``LIMIT_TOL``; the limits a profile meets by construction, its angle of
#: attack or a baseline scaled onto a limit, hold to rounding).
EXACT_RTOL = 1e-7
#: How a smoothed motion's notes begin (:func:`foilopt.model.motion.smooth_motion`): its peaks are a
#: Fourier series', not splines'.
SMOOTHED = "smoothed:"
#: A motion file's peaks are its splines': a cycle sampled 50 times at its limit of alpha comes
#: out 2e-5 above it, so an excess below 0.1% is not called a break.
SAMPLED_RTOL = 1e-3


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


def _given(problem: Problem, name: str, value: float) -> tuple[str, str]:
    """The problem-file key that sets limit ``name`` and its value as the file gives it (with the SI
    value where the file gives a ratio, and degrees for angles)."""
    deg = f"{math.degrees(value):.4g} deg"
    if name == "alpha":
        return "[motion] alpha_max_deg", deg
    ch = next((c for c in CHANNELS.values() if c.accel_limit == name), None)
    if ch is not None and getattr(problem.limits, ch.ratio_key) is not None:
        return (
            f"[limits] {ch.ratio_key}",
            f"{getattr(problem.limits, ch.ratio_key):g} ({value:.4g} {LIMIT_UNITS[name]})",
        )
    if name == "heave_amplitude":
        stroke = problem.limits.heave_stroke
        if stroke is None or value < stroke:  # free mode: the nominal amplitude bounds max |h|
            return (
                "[motion] heave_amplitude",
                f"{problem.motion.heave_amplitude:g} (h0 = {value:.4g} m, max |h| in free mode)",
            )
        return "[limits] heave_stroke", f"{value:.4g} m"
    if name in SI_ALIASES:  # an angle the file gives in degrees
        return f"[limits] {SI_ALIASES[name]}", deg
    return f"[limits] {name}", f"{value:.4g} {LIMIT_UNITS[name]}"


def limit_check(problem: Problem, metrics: Metrics, motion: ProfileMotion | None = None) -> list[dict[str, Any]]:
    """The motion's peak of each quantity the problem limits, against the limit.

    The angle of attack is always limited, by ``[motion] alpha_max_deg``; the others where
    ``[limits]`` sets them (in free mode the nominal heave amplitude bounds max |h| too). The loads
    are those of ``metrics``' force model: score the motion with the problem's own
    (``[model] forces``), as the optimiser holds them.

    Parameters
    ----------
    problem, metrics : Problem, Metrics
        The case and the motion's scores (:func:`foilopt.evaluate`, :func:`foilopt.evaluate_motion`).
    motion : ProfileMotion, optional
        A profile's exact kinematics: its peaks are exact and judged to :data:`EXACT_RTOL`.
        Without it the motion is a sampled one (a motion file), judged to :data:`SAMPLED_RTOL`.

    Returns
    -------
    list of dict
        One per limit: ``limit`` (the :class:`~foilopt.model.limits.Limits` name, or ``alpha``),
        ``key`` and ``given`` (the problem file's key and its value as the file gives it),
        ``value`` and ``peak`` (SI, ``unit``: rad for the angles), ``ratio`` (peak over value,
        -), ``within`` (the peak at most the value, to ``rtol``), ``sampled`` (the peaks are a
        motion file's, on the problem's grid) and ``splines`` (its splines', not a smoothed fit's).
    """
    ref = reference_of(problem)
    limits = {"alpha": ref.alpha_max, **resolve_limits(problem, ref).active()}
    peaks = motion_peaks(problem, metrics, motion)
    sampled = motion is None
    splines = sampled and not any(n.startswith(SMOOTHED) for n in metrics.notes)  # a smoothed log's are a series'
    rtol = SAMPLED_RTOL if sampled else EXACT_RTOL
    rows = []
    for name, value in limits.items():
        peak = peaks[name]
        key, given = _given(problem, name, value)
        rows.append({"limit": name, "key": key, "given": given, "value": float(value), "peak": float(peak),
                     "unit": "rad" if name == "alpha" else LIMIT_UNITS[name],
                     "ratio": float(peak / value) if value > 0 else math.inf,
                     "within": bool(peak <= value * (1 + rtol)), "rtol": rtol, "sampled": sampled,
                     "splines": splines})  # fmt: skip
    return rows


def broken_limits(rows: list[dict[str, Any]]) -> list[str]:
    """One line for each limit of :func:`limit_check` the motion breaks: its peak and excess (or
    'unbounded'); a sampled motion's acceleration and jerk lines say that a spline overshoots a step."""

    def shown(value: float, unit: str) -> str:
        return f"{math.degrees(value):.4g} deg" if unit == "rad" else f"{value:.4g} {unit}"

    lines = []
    for r in rows:
        if r["within"]:
            continue
        if math.isinf(r["peak"]):
            peak = "unbounded"
        else:
            excess = r["ratio"] - 1
            peak = (
                f"{shown(r['peak'], r['unit'])}, " + (f"{excess:.1%}" if excess >= 1e-3 else f"{excess:.2g}") + " above"
            )
        stepped = r["sampled"] and r["limit"].endswith(("_accel", "_jerk"))  # an optimum's acceleration steps
        fit = "a spline's peak" if r["splines"] else "a truncated series' peak"
        near = r["sampled"] and not stepped and math.isfinite(r["peak"]) and r["ratio"] - 1 < 1e-2
        lines.append(f"breaks {r['key']} = {r['given']}: its peak is {peak}"
                     + (f" ({fit}: if the motion's acceleration steps, as an optimum's does, it overshoots the step)"
                        if stepped else f" ({fit}: a motion at its limit, sampled, can read this little over it)"
                        if near else ""))  # fmt: skip
    return lines


#: The trajectory column whose magnitude each limit bounds (a power limit bounds the power a drive
#: delivers, its signed value): the channels' accelerations and rates, and the loads (each its own
#: column, as :func:`~foilopt.model.actuators.load_peaks_of` reads them).
LIMITED_COLUMNS: dict[str, str] = {
    **{ch.accel_limit: ch.accel for ch in CHANNELS.values()},
    **{ch.rate_limit: ch.rate for ch in CHANNELS.values()},
    **{name: name for name in LOADS},
}
#: How close to a limit counts as on it, as shares of the limit: 1% (on it) and 10% (a drive that
#: much weaker saturates there).
NEAR_LIMIT = (0.01, 0.10)


def time_at_limits(trajectory, limits, near: tuple[float, ...] = NEAR_LIMIT) -> dict[str, tuple[float, ...]]:
    """Share of the cycle each finite limit's quantity spends within ``near`` of the limit.

    An optimum under an acceleration limit rides it: the paper case's optimum has
    |hddot| within 1% of its limit over about half the cycle, where a harmonic motion with the
    same peak is within 1% over 9% of it. A drive with less than the limit cannot follow the
    cycle there: this is the headroom a controller does not have.

    Parameters
    ----------
    trajectory : DataFrame
        One cycle on a uniform grid in t (an optimum's or a profile's ``trajectory``), with the
        columns of :data:`LIMITED_COLUMNS` that the limits need.
    limits : Limits
        The limits (SI, ``inf`` where none).
    near : tuple of float
        Shares of each limit (-): a sample counts where its value is at least ``(1 - near)`` times
        the limit.

    Returns
    -------
    dict
        ``{limit name: (share of the cycle, -) for each of near}``, for each finite limit whose
        column the trajectory has: the accelerations, rates, loads and powers (not the jerks,
        amplitudes or angles, which a trajectory holds no column of or which peak at an instant).
    """
    t = np.asarray(trajectory["t"], dtype=float)
    steps = np.diff(t)
    if t.size < 2 or not np.isfinite(t).all() or np.ptp(steps) > 1e-6 * steps.mean():
        raise ValueError("time_at_limits: expected a trajectory on a uniform grid in t (an optimum's or a profile's)")
    out = {}
    for name, column in LIMITED_COLUMNS.items():
        value = getattr(limits, name)
        if not math.isfinite(value) or column not in trajectory:
            continue
        x = np.asarray(trajectory[column], dtype=float)
        x = x if name.endswith("_power") else np.abs(x)
        out[name] = tuple(float(np.mean(x >= (1.0 - f) * value)) for f in near)
    return out
