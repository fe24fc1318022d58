"""Any measured or hand-made motion evaluated: ``evaluate_motion(problem, t, h, theta, model)``.

The motion is one period of samples of the pivot's heave ``h(t)`` (m) and the pitch
``theta(t)`` (rad), at any sampling, uniform or not, periodic with the problem's period
``T = 1/f``. Its derivatives come from a periodic cubic spline through the samples (of h and
of theta): exact for a motion that is cubic between samples, second-order accurate for a
smooth one, and noise in the samples is amplified twice over in the accelerations (smooth
measured data first). The splines are sampled on the problem's uniform midpoint grid
(``[model] samples``), and the cycle is scored by the chosen force model with the same
friction term (:mod:`foilopt.model.scoring`). Peaks are the largest values on that grid. A log
of several whole cycles is averaged into one first, on request (``phase_average=True``,
:mod:`foilopt.model.phase_average`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from foilopt.io.arguments import check_problem_argument, keyword_hints
from foilopt.io.schema import Problem
from foilopt.model.evaluate import Metrics, constants_of, reference_of, with_actuators
from foilopt.model.kinematics import angle_of_attack, effective_angle_of_attack
from foilopt.model.limit_check import SMOOTHED
from foilopt.model.measured import largest_measured_alpha_eff_deg
from foilopt.model.phase_average import SAME_PHASE, phase_averaged
from foilopt.model.scoring import MODELS, ForceModel, score_trajectory

#: The six kinematic columns of a motion (SI, rad).
KINEMATICS = ("h", "hdot", "hddot", "theta", "thetadot", "thetaddot")


def motion_trajectory(problem: Problem, t, h, theta) -> pd.DataFrame:
    """The motion on the problem's uniform midpoint grid with its derivatives (periodic splines).

    Parameters
    ----------
    problem : Problem
        The case: its period ``T`` and ``[model] samples``.
    t : array
        Sample times within one period, strictly increasing, ``t[-1] - t[0] < T`` (s).
    h, theta : array
        Heave of the pivot (m, +y up) and pitch (rad, nose-up positive) at ``t``.

    Returns
    -------
    DataFrame
        ``t, h, hdot, hddot, theta, thetadot, thetaddot, alpha`` on the uniform midpoint grid.

    Raises
    ------
    ValueError
        One line, for samples that are not one cycle of the problem in SI units: lengths, fewer
        than 4, not finite, not increasing, theta not in radians, a span of a period or more, a gap
        over :data:`MAX_GAP` of the period (and :data:`GAP_FACTOR` times the median spacing: an
        even coarse sampling is one cycle), a gap the spline bridges only by accelerations no sample
        shows (a cycle of another period), or a heave whose amplitude (half its stroke) gives a
        Strouhal number beyond :data:`MAX_STROUHAL` (millimetres or chords for metres).
    """
    t, h, theta = (np.asarray(a, dtype=float).ravel() for a in (t, h, theta))
    period = reference_of(problem).period
    if not (t.size == h.size == theta.size):
        raise ValueError(f"t, h and theta need the same length, got {t.size}, {h.size}, {theta.size}")
    if t.size < 4:
        raise ValueError(f"a motion needs at least 4 samples per period, got {t.size}")
    if not np.all(np.isfinite(np.concatenate([t, h, theta]))):
        raise ValueError("t, h and theta must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if (peak := float(np.max(np.abs(theta)))) >= math.pi / 2:  # the foil would face the flow edge-on or backwards
        raise ValueError(f"max |theta| = {peak:.6g} rad ({math.degrees(peak):.4g} deg): expected radians below pi/2 "
                         "(degrees typed as radians?)")  # fmt: skip
    if abs(t[-1] - t[0] - period) <= SAME_PHASE * period:
        raise ValueError(f"t spans exactly one period T = {period:.10g} s: its last sample repeats the first, one "
                         "period on: drop it (one cycle's samples, without the first of the next)")  # fmt: skip
    if t[-1] - t[0] >= period * (1 - 1e-12):
        span = t[-1] - t[0]
        ms = 500 < span / period < 1000 * (1 + 1e-9)  # one cycle's span, in ms
        ms = ms or (t.size - 1) * period / span < 4 <= 1000 * (t.size - 1) * period / span  # a log of cycles in ms
        several = not ms and span / period >= 2 - 1e-9
        raise ValueError(
            f"t spans {span:.6g} s: expected one period of the problem, less than T = {period:.6g} s "
            + ("(t in milliseconds?)" if ms else f"({span / period:.3g} cycles? phase-average them into one: "
               "evaluate_motion(..., phase_average=True), or --phase-average)" if several else
               "(the last sample of a cycle is not the first of the next)")
        )  # fmt: skip
    steps = sample_steps(t, period)
    if (gap := float(steps.max())) > MAX_GAP * period and gap > GAP_FACTOR * float(np.median(steps)):
        raise ValueError(f"the samples leave a gap of {gap:.4g} s, {gap / period:.0%} of the problem's period "
                         f"T = {period:.6g} s: expected one whole cycle of it (a motion of another period, or a "
                         f"part of a cycle?), no gap above {MAX_GAP:.0%} of T")  # fmt: skip
    amplitude = half_stroke(h)
    strouhal = 2.0 * amplitude / period / problem.flow.speed  # the motion's own St = 2 f h0 / U
    if strouhal > MAX_STROUHAL:
        peak, h0 = amplitude, problem.motion.heave_amplitude * problem.foil.chord
        raise ValueError(f"h's amplitude (half its stroke) = {peak:.4g} m, {peak / h0:.3g} times the problem's h0 = "
                         f"{h0:.4g} m: a Strouhal number 2 f h0 / U = {strouhal:.3g}, beyond the {MAX_STROUHAL:g} a problem allows: "
                         "expected h in metres" + (f" (given in {unit}?)" if (unit := heave_unit(problem, peak / h0)) else ""))  # fmt: skip
    closed = np.append(t, t[0] + period)
    grid = midpoint_grid(problem)
    cols: dict[str, np.ndarray] = {}
    for name, values in (("h", h), ("theta", theta)):
        spline = CubicSpline(closed, np.append(values, values[0]), bc_type="periodic")
        _check_bridge(name, spline(t, 2), largest_gap(t, period), period)
        tau = np.mod(grid - t[0], period) + t[0]
        cols[name], cols[f"{name}dot"], cols[f"{name}ddot"] = spline(tau), spline(tau, 1), spline(tau, 2)
    return kinematics_table(problem, grid, cols)


def largest_gap(t: np.ndarray, period: float) -> tuple[int, float, float] | None:
    """The samples' largest step where it is a gap: over :data:`BRIDGE_STEP` times their median,
    with at least :data:`BRIDGE_SAMPLES` samples (fewer are too few to tell a gap from the
    sampling). ``(k, step, own)``: the gap runs from sample k to the next (the wrap: the last to the
    first), ``step`` long (s), and ``own`` is the period (s) the samples would have if they were a
    whole cycle without it: their span plus a median step. None where there is no gap."""
    steps = sample_steps(t, period)
    k = int(np.argmax(steps))
    if t.size < BRIDGE_SAMPLES or steps[k] <= BRIDGE_STEP * float(np.median(steps)):
        return None
    return k, float(steps[k]), period - float(steps[k]) + float(np.median(steps))


def _check_bridge(name: str, accel: np.ndarray, gap: tuple[int, float, float] | None, period: float) -> None:
    """Refuse a spline that bridges the samples' largest gap with accelerations no sample shows.

    A whole cycle of another period placed on the problem's (a rig run at 0.95 T: its end meets
    its start, but 0.05 T early) leaves a gap that the periodic spline can bridge only by braking
    hard: 3.5 to 15 times the acceleration anywhere else for periods 0.8 to 0.99 T. A dropout of a
    real cycle (up to a quarter of it, of a harmonic, of a modified profile or of an optimum, or
    random sampling) gives at most 1.6 times. ``accel`` is the spline's at the samples (its
    second derivative is linear between them: its extremes are there)."""
    if gap is None:
        return
    k, step, own = gap
    n = accel.size
    border = {(k + j) % n for j in (-1, 0, 1, 2)}
    rest = np.abs(np.delete(accel, sorted(border)))
    if rest.size == 0 or not (rest.max() > 0):
        return
    ratio = float(np.max(np.abs(accel))) / float(rest.max())
    if ratio > BRIDGE_FACTOR:
        raise ValueError(f"the periodic spline bridges the samples' gap of {step:.4g} s ({step / period:.1%} of "
                         f"T = {period:.6g} s) with {ratio:.3g} times the acceleration of {name} anywhere else: not one "
                         f"cycle of the problem's period (a cycle of about {own:.4g} s? set [motion] strouhal to the "
                         "motion's own frequency)")  # fmt: skip


def midpoint_grid(problem: Problem) -> np.ndarray:
    """Times of the problem's uniform midpoint grid over one cycle (``[model] samples`` cells) (s)."""
    n = problem.model.samples
    return (np.arange(n) + 0.5) * reference_of(problem).period / n


def kinematics_table(problem: Problem, t: np.ndarray, cols: dict[str, np.ndarray]) -> pd.DataFrame:
    """``t, h, hdot, hddot, theta, thetadot, thetaddot, alpha`` from the six kinematic columns (SI)."""
    table = pd.DataFrame({"t": t, **{k: np.asarray(cols[k], dtype=float) for k in KINEMATICS}})
    table["alpha"] = angle_of_attack(table.theta, table.hdot, problem.flow.speed)
    return table


@keyword_hints
def evaluate_motion(
    problem: Problem,
    t,
    h,
    theta,
    model: ForceModel | None = None,
    harmonics: int | None = None,
    phase_average: bool = False,
) -> Metrics:
    """CT, CP, efficiency and peaks of any periodic heave and pitch motion, by any force model.

    Parameters
    ----------
    problem : Problem
        The case (flow, foil, its period, ``[panel]`` settings).
    t : array
        Sample times within one period (s), any sampling, strictly increasing.
    h : array
        Heave of the pivot (m, +y up) at ``t``.
    theta : array
        Pitch (rad, nose-up positive) at ``t``.
    model : {"quasi-steady", "unsteady", "panel"}, optional
        The force model; default ``[model] forces``.
    harmonics : int, optional
        Score the least-squares fit of the first ``harmonics`` harmonics of the period to the
        samples instead of their splines (:func:`smooth_motion`): a measured log's noise, which
        the splines' second derivatives amplify, left out. Without it, a spline acceleration more
        than :data:`NOISE_FACTOR` times that of the samples' first :data:`NOISE_HARMONICS`
        harmonics is warned of.
    phase_average : bool, default False
        The samples are a log of two or more whole cycles (``t`` any span): average them phase by
        phase into one cycle first (:func:`foilopt.model.phase_average.phase_averaged`), and say
        how much the cycles scatter about it. A last part cycle is left out.

    Returns
    -------
    Metrics
        As :func:`foilopt.evaluate`: ``ct, cp, efficiency``, peaks from the grid samples
        (m/s^2, rad/s^2), heave amplitude (h/c), max |alpha| and |alpha_eff| (deg), and the
        trajectory with the chosen model's loads.
    """
    check_problem_argument(problem, "evaluate_motion")
    _check_model(model)  # before any work: a typo is one error, not warnings about the samples first
    traj, notes, doubts = checked_motion(problem, t, h, theta, harmonics, phase_average)
    for doubt in doubts:  # scored all the same (each can be a real motion), but not silently
        warnings.warn(f"evaluate_motion: {doubt}", UserWarning, stacklevel=3)
    return evaluate_trajectory(problem, traj, model, notes + doubts)


def checked_motion(
    problem: Problem, t, h, theta, harmonics: int | None = None, phase_average: bool = False
) -> tuple[pd.DataFrame, list[str], list[str]]:
    """The samples checked (:func:`motion_trajectory` raises on what cannot be one cycle) and put
    on the problem's grid, by splines or, with ``harmonics``, smoothed (:func:`smooth_motion`),
    with ``phase_average`` after averaging a log's cycles into one; notes on how, and doubts: what
    scores but may not be meant (:func:`suspicious_motion`, :func:`noisy_motion`,
    :func:`implausible_angle`, the cycles' scatter)."""
    if not isinstance(phase_average, bool | np.bool_):
        raise ValueError(f"phase_average = {phase_average!r}: expected True or False")
    averaging: tuple[list[str], list[str]] = ([], [])
    if phase_average:
        t, h, theta, *averaging = phase_averaged(reference_of(problem).period, t, h, theta, problem.motion.strouhal)
    traj, notes, doubts = _on_the_grid(problem, t, h, theta, harmonics)
    return traj, averaging[0] + notes, averaging[1] + doubts


def _on_the_grid(problem: Problem, t, h, theta, harmonics: int | None) -> tuple[pd.DataFrame, list[str], list[str]]:
    traj = motion_trajectory(problem, t, h, theta)
    if harmonics is not None:
        traj, notes, doubts = smooth_motion(problem, t, h, theta, harmonics)
    else:
        notes = [f"derivatives from periodic cubic splines through {len(np.atleast_1d(t))} samples (where the "
                 "acceleration steps, as an optimum's does, its spline peak overshoots the step: an exported "
                 "table's hddot and thetaddot columns hold the exact ones)"]  # fmt: skip
        doubts = noisy_motion(problem, t, h, theta, traj)
    return traj, notes, suspicious_motion(problem, t, h, theta) + doubts + implausible_angle(traj)


#: A gap between samples (the wrap from the last to the first included) this many times their median
#: spacing, or a step between the last and the first sample this many times the largest other step, is noted.
GAP_FACTOR, WRAP_FACTOR = 5.0, 3.0
#: Such a gap over more than this share of the period is refused: the spline would make up that much of
#: the cycle (over a quarter period a cubic still follows a harmonic to about 1%).
MAX_GAP = 0.25
#: A largest step between samples this many times their median is a gap whose spline is checked;
#: its accelerations this many times the largest elsewhere are refused (:func:`_check_bridge`); with
#: fewer samples than this none is checked (a reviewer: 5 random samples of a harmonic cycle were
#: refused 79 times in 200, 7 samples 3 times, 8 or more never).
BRIDGE_STEP, BRIDGE_FACTOR, BRIDGE_SAMPLES = 1.5, 3.0, 8
#: A spline acceleration this many times that of the samples' first so many harmonics is noted
#: (:func:`noisy_motion`): an optimum's steps, sampled, give about 1.
NOISE_FACTOR, NOISE_HARMONICS = 2.0, 20
#: A smoothed motion whose fit leaves more than this share of a channel's amplitude (rms) is noted;
#: one that swings beyond the samples' range by more than this share of it is refused.
SMOOTH_RESIDUAL, SWING = 0.02, 0.1
#: A smoothed motion whose whole-cycle fit at a shorter period (its span) leaves this many times less
#: residual than at the problem's is noted (:func:`_own_period`).
OWN_PERIOD_GAIN = 1.5
#: A motion whose angle of attack reaches beyond this (deg) is noted (:func:`implausible_angle`).
LARGE_ALPHA_DEG = 45.0
#: A heave amplitude above this many times the problem's own (h0 = heave_amplitude x chord) is noted:
#: h given in chords where metres are expected?
LARGE_HEAVE = 3.0
#: A motion whose own Strouhal number 2 f h0 / U (h0 its amplitude, half its stroke) exceeds the
#: schema's bound on ``[motion] strouhal`` is refused: no problem the tool takes flaps that hard (h in
#: millimetres or chords?).
MAX_STROUHAL = 2.0


def sample_steps(t: np.ndarray, period: float) -> np.ndarray:
    """The steps between samples (s), the last one wrapping round to the first of the next cycle."""
    return np.append(np.diff(t), t[0] + period - t[-1])


def half_stroke(values: np.ndarray) -> float:
    """Half the stroke of a channel's samples (m for h, rad for theta): a log about another origin
    is the same motion."""
    return float(np.ptp(values)) / 2.0


def heave_unit(problem: Problem, ratio: float) -> str:
    """The unit h was probably given in where its amplitude is ``ratio`` times h0: "millimetres",
    "centimetres" or "chords" (about 1000, 100 or 1/chord times), else ''."""
    for factor, unit in ((1000.0, "millimetres"), (100.0, "centimetres"), (1.0 / problem.foil.chord, "chords")):
        if abs(math.log(ratio / factor)) < math.log(1.5):
            return unit
    return ""


def suspicious_motion(problem: Problem, t, h, theta) -> list[str]:
    """Notes on a measured motion that scores, but perhaps not as meant: samples that leave a part
    of the period out (up to :data:`MAX_GAP` of it: a larger gap is refused by
    :func:`motion_trajectory`), a log that does not close on itself (a drift, a part of a cycle),
    and a heave of more than :data:`LARGE_HEAVE` times the problem's own (given in chords?). Notes,
    not errors: each can be a real motion."""
    t, h, theta = (np.asarray(a, dtype=float).ravel() for a in (t, h, theta))
    period = reference_of(problem).period
    steps = sample_steps(t, period)
    notes = []
    if steps.max() > GAP_FACTOR * np.median(steps):
        notes.append(f"the samples leave a gap of {steps.max():.4g} s ({steps.max() / period:.0%} of the period "
                     f"T = {period:.4g} s, {steps.max() / np.median(steps):.0f} times their median spacing): the "
                     "spline (or the smoothed fit) makes the motion up there")  # fmt: skip
    for name, values, unit in (("h", h, "m"), ("theta", theta, "rad")):
        wrap, inner = abs(values[0] - values[-1]), float(np.max(np.abs(np.diff(values))))
        if inner > 0 and wrap > WRAP_FACTOR * inner * max(1.0, steps[-1] / np.median(steps[:-1])):
            notes.append(f"{name} at the last sample differs from the first by {wrap:.4g} {unit}, {wrap / inner:.0f} "
                         f"times the largest step between samples: not one periodic cycle (a drift, or part of a "
                         "cycle)? The periodic spline joins the ends")  # fmt: skip
    h0 = problem.motion.heave_amplitude * problem.foil.chord
    if (peak := half_stroke(h)) > LARGE_HEAVE * h0:
        notes.append(f"h's amplitude (half its stroke) = {peak:.4g} m, {peak / h0:.3g} times the problem's heave "
                     f"amplitude h0 = {h0:.4g} m"
                     + (f": h given in {unit}, not metres?" if (unit := heave_unit(problem, peak / h0)) else ""))  # fmt: skip
    return notes


def _arrays(values) -> np.ndarray:
    return np.asarray(values, dtype=float).ravel()


def _series(t, values, period: float, harmonics: int):
    """The least-squares fit of ``harmonics`` harmonics of ``period`` to the samples."""
    from foilopt.model.fourier import FourierSeries  # (fourier builds on this module's tables)

    return FourierSeries.fit_samples(_arrays(t), _arrays(values), period, harmonics)


def _fit_residual(t, values, period: float, harmonics: int) -> float:
    """The rms of the samples about their least-squares fit of ``harmonics`` harmonics of ``period``."""
    values = _arrays(values)
    return float(np.sqrt(np.mean((values - _series(t, values, period, harmonics)(t)) ** 2)))


def smooth_motion(problem: Problem, t, h, theta, harmonics: int) -> tuple[pd.DataFrame, list[str], list[str]]:
    """The least-squares fit of the first ``harmonics`` harmonics to the samples, on the problem's
    grid with its exact derivatives; notes (what was fitted, the residual left), and doubts (a
    residual over :data:`SMOOTH_RESIDUAL` of the amplitude: noise that large, or a motion that is
    not of the problem's period)."""
    from foilopt.model.fourier import truncated_motion

    if isinstance(harmonics, bool) or not isinstance(harmonics, int | np.integer):
        raise ValueError(f"harmonics = {harmonics!r}: expected a whole number of harmonics (or None)")
    period = reference_of(problem).period
    t, samples = _arrays(t), {"h": _arrays(h), "theta": _arrays(theta)}
    series = {name: _series(t, values, period, int(harmonics)) for name, values in samples.items()}
    _check_swing(problem, t, samples, series, int(harmonics))
    notes = [f"{SMOOTHED} the least-squares fit of the first {harmonics} harmonics to the {len(np.atleast_1d(t))} "
             "samples, with their exact derivatives"]  # fmt: skip
    doubts, residual = [], {}
    for (name, values), unit in zip(samples.items(), ("m", "rad"), strict=True):
        rms = float(np.sqrt(np.mean((values - series[name](t)) ** 2)))
        amplitude = half_stroke(values)
        share = rms / amplitude if amplitude > 0 else 0.0
        residual[name] = rms
        notes.append(f"{name}: the fit leaves {rms:.3g} {unit} rms of the samples ({share:.2%} of its amplitude)")
        if share > SMOOTH_RESIDUAL:
            doubts.append(f"the first {harmonics} harmonics leave {share:.1%} of {name}'s amplitude unexplained "
                          f"({rms:.3g} {unit} rms): noise that large, a dropout logged as values, or a motion of "
                          "another period than the problem's?")  # fmt: skip
    doubts += _own_period(problem, t, samples, int(harmonics), residual)
    return truncated_motion(problem, series["h"], series["theta"]), notes, doubts


def _check_swing(problem: Problem, t: np.ndarray, values: dict, series: dict, harmonics: int) -> None:
    """Refuse a smoothed fit that swings beyond the samples' range by over :data:`SWING` of a
    channel's amplitude: nothing holds a series inside a gap in the samples (a reviewer's 10%
    dropout fitted by 40 harmonics scored CT 31.9 for 0.916)."""
    grid, period = midpoint_grid(problem), reference_of(problem).period
    # sparse samples miss a harmonic's crest by up to 1 - cos(pi step / T) of its amplitude: allowed
    sparse = 1 - math.cos(math.pi * min(float(np.median(sample_steps(t, period))) / period, 0.5))
    for name, unit in (("h", "m"), ("theta", "rad")):
        v = values[name]
        fit = series[name](grid)
        over = max(float(fit.max() - v.max()), float(v.min() - fit.min()))
        if over > (SWING + sparse) * max(half_stroke(v), 1e-300):
            gap = largest_gap(t, period)
            where = f" across the samples' gap of {gap[1]:.4g} s" if gap else ""
            raise ValueError(f"the fit of {harmonics} harmonics swings {over:.3g} {unit} beyond the samples' range of "
                             f"{name}{where}: fewer harmonics, or samples without the gap")  # fmt: skip


def _own_period(problem: Problem, t: np.ndarray, values: dict, harmonics: int, rms: dict) -> list[str]:
    """A doubt where the samples are a whole cycle of a shorter period than the problem's: their
    span plus one step (where the largest step is a gap), as the splines' bridge check
    (:func:`_check_bridge`) finds it, which noise defeats. A fit of that period leaving
    :data:`OWN_PERIOD_GAIN` times less residual than the problem's period, or less, says so (a log
    of a 0.95 T cycle: 8 times less with 20 um of noise, 2.2 times with 200 um; a harmonic cycle with
    its last fifth lost: over 10 times more residual at the shorter period)."""
    period = reference_of(problem).period
    if (gap := largest_gap(t, period)) is None:
        return []
    own = gap[2]
    doubts = []
    for name, unit in (("h", "m"), ("theta", "rad")):
        left = _fit_residual(t, values[name], own, harmonics)
        if rms[name] > SMOOTH_RESIDUAL / 20 * half_stroke(values[name]) and left < rms[name] / OWN_PERIOD_GAIN:
            doubts.append(f"{name}: a fit of period {own:.4g} s leaves {left:.3g} {unit} rms of the samples, against "
                          f"{rms[name]:.3g} {unit} for the problem's T = {period:.6g} s: a whole cycle of {own:.4g} s? (set [motion] strouhal "
                          "to the motion's own frequency)")  # fmt: skip
    return doubts


def noisy_motion(problem: Problem, t, h, theta, traj: pd.DataFrame) -> list[str]:
    """A doubt where a channel's spline acceleration peaks over :data:`NOISE_FACTOR` times that of
    the samples' first :data:`NOISE_HARMONICS` harmonics: noise in the samples (the spline's
    second derivative amplifies it: 5 um of noise in a 500 Hz log of paper-st04's harmonic heave
    gave 19.5 m/s^2 for 3.37), a dropout logged as values, or a motion sharper than the harmonics."""
    n = np.asarray(t).size
    m = min(NOISE_HARMONICS, (n - 2) // 2)
    if m < 5:  # too few samples to tell noise from the motion
        return []
    period, t = reference_of(problem).period, _arrays(t)
    doubts, fired = [], None  # (fired: the first channel whose spline looks noisy)
    for name, values, unit in (("h", h, "m/s^2"), ("theta", theta, "rad/s^2")):
        spline = float(np.max(np.abs(traj[f"{name}ddot"])))
        # the fit at the samples only: inside a gap it is free to swing, which would hide the noise
        smooth = float(np.max(np.abs(_series(t, values, period, m)(t, 2))))
        if spline > NOISE_FACTOR * smooth:
            doubts.append(f"{name}'s spline acceleration peaks at {spline:.4g} {unit}, {spline / smooth:.3g} times that "
                          f"of the samples' first {m} harmonics: noise in the samples, a dropout logged as values, or "
                          f"a motion sharper than {m} harmonics? (harmonics = {m}, or --smooth {m}, scores their "
                          "smooth fit)")  # fmt: skip
            fired = values if fired is None else fired
    if fired is not None and (hint := _clock_hint(problem, t, fired, period, m)):
        doubts.append(hint)
    return doubts


def _clock_hint(problem: Problem, t: np.ndarray, values, period: float, harmonics: int) -> str:
    """Where evenly spaced samples end a step off one period (the wrap from the last to the first
    sample more than :data:`CLOCK_WRAP` of a step from the others) and a fit of their own period,
    span plus a step, leaves :data:`OWN_PERIOD_GAIN` times less residual than T's: a whole cycle
    of that period, which the spline closes on T with a jump (a tank user's 938 samples at 1 kHz,
    a 0.938 s cycle, on T = 0.9375 s: the cause named; a noisy T-periodic log at 500 Hz, whose
    wrap is 0.75 of a step too, is not one). '' elsewhere."""
    steps = sample_steps(t, period)
    step = float(np.median(steps[:-1]))
    if np.ptp(steps[:-1]) > 1e-3 * step or abs(steps[-1] / step - 1) <= CLOCK_WRAP:
        return ""
    own = float(t[-1] - t[0]) + step
    if _fit_residual(t, values, own, harmonics) >= _fit_residual(t, values, period, harmonics) / OWN_PERIOD_GAIN:
        return ""
    return (
        f"the samples may be a whole cycle of {own:.6g} s, not the problem's T = {period:.6g} s, closed by the "
        f"spline with a jump: they are {step:.4g} s apart, and the last is {steps[-1]:.4g} s before the first one "
        f"period on (a rig's clock? its St is "
        f"{problem.motion.strouhal * period / own:.6g}: set [motion] strouhal to it, or resample on T)"
    )


#: Evenly spaced samples whose wrap step differs from the others by more than this share of a step
#: are named as a possible cycle of their own period where the spline's acceleration looks noisy.
CLOCK_WRAP = 0.1


def implausible_angle(traj: pd.DataFrame) -> list[str]:
    """A note where the motion's angle of attack exceeds :data:`LARGE_ALPHA_DEG`: no force model here
    holds there (attached flow), and a sign flipped against the conventions gives such angles."""
    peak = float(np.degrees(np.max(np.abs(traj["alpha"]))))
    if peak <= LARGE_ALPHA_DEG:
        return []
    return [f"max |alpha| = {peak:.3g} deg, beyond {LARGE_ALPHA_DEG:g} deg: no force model here holds there (the "
            f"measurements' effective angles reach {largest_measured_alpha_eff_deg():.3g} deg); theta or h of the other sign (theta "
            "nose-up positive, h +y up: alpha = theta - atan(hdot/U)), or noise or a dropout in the samples?"]  # fmt: skip


def peak_alpha_eff_deg(problem: Problem, traj: pd.DataFrame) -> float:
    """Largest |alpha_eff| (deg) of a trajectory (columns ``theta, thetadot, hdot``, SI): the
    effective angle at the three-quarter chord, docs/model.md section 4's ``alpha_e``."""
    fc = constants_of(problem)
    alpha_eff = effective_angle_of_attack(np.asarray(traj["theta"]), np.asarray(traj["thetadot"]),
                                          np.asarray(traj["hdot"]), fc.speed, (0.75 - fc.pivot) * fc.chord)  # fmt: skip
    return float(np.degrees(np.max(np.abs(alpha_eff))))


def _check_model(model) -> None:
    """None (the problem's ``[model] forces``) or one of :data:`MODELS`."""
    if model is not None and model not in MODELS:
        raise ValueError(f"model = {model!r}: expected one of {', '.join(MODELS)} (or None: the problem's)")


def evaluate_trajectory(
    problem: Problem, traj: pd.DataFrame, model: ForceModel | None = None, notes: list[str] | None = None
) -> Metrics:
    """:func:`evaluate_motion` for a motion already on the problem's midpoint grid (the columns of
    :func:`kinematics_table`): scored by ``model`` (default ``[model] forces``), peaks from the samples."""
    _check_model(model)
    model = model or problem.model.forces  # type: ignore[assignment]
    traj = traj.copy()
    score = score_trajectory(problem, traj, model)  # type: ignore[arg-type]
    loads = score.loads
    period = reference_of(problem).period
    for col in ("thrust", "lateral", "moment", "power"):  # the panel's own time steps, onto the grid
        traj[col] = loads[col].to_numpy() if len(loads) == len(traj) else np.interp(
            traj.t, loads.t, loads[col], period=period)  # fmt: skip
    fc = constants_of(problem)
    notes = [f"scored by the {model} model", *(notes or [])]
    if model == "panel" and math.isfinite(score.periodic_change) and score.periodic_change > 5e-3:
        notes.append(f"panel method: the last two cycles' mean thrust differ by {score.periodic_change:.2%}")
    return Metrics(
        profile="motion",
        scale=1.0,
        ct=score.ct,
        cp=score.cp,
        efficiency=score.efficiency,
        peak_heave_accel=float(np.max(np.abs(traj.hddot))),
        peak_pitch_accel=float(np.max(np.abs(traj.thetaddot))),
        heave_amplitude=float(np.max(np.abs(traj.h))) / problem.foil.chord,
        max_alpha_deg=float(np.degrees(np.max(np.abs(traj.alpha)))),
        max_alpha_eff_deg=peak_alpha_eff_deg(problem, traj),
        theta0_deg=float(np.degrees(reference_of(problem).theta0)),
        mean_lateral=float(traj.lateral.mean() / fc.force_scale),
        notes=notes,
        trajectory=with_actuators(problem, traj),
        problem=problem,
    )
