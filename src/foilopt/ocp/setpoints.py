"""The optimum as a motion controller takes it: setpoints at a fixed rate, and its Fourier series.

:func:`setpoints` samples the solution's own collocation polynomials (not an interpolation of
the dense trajectory) from t = 0 at a fixed rate over K cycles. A cycle holds a whole number of
samples, so the samples repeat exactly from one cycle to the next and the last sample of a
cycle is not the first of the next: the rate is rounded to the nearest rate that does so (by
less than half a sample per cycle), and the rate used is reported.

:func:`fourier` fits the first M harmonics of h(t) and theta(t) and re-evaluates the truncated
motion like any other: its CT by the problem's force model, its peaks against the solve's
limits, so that a user who drives a rig by a few harmonics knows what truncation costs.
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from foilopt.io.schema import Problem
from foilopt.model.actuators import TRAJECTORY_UNITS
from foilopt.model.evaluate import cycle_means, reference_of
from foilopt.model.fourier import SERIES_FORM, FourierSeries, truncated_motion
from foilopt.model.limit_check import motion_peaks
from foilopt.model.motion import evaluate_trajectory
from foilopt.ocp.nlp import CycleNLP

#: The columns of a setpoint table.
SETPOINT_COLUMNS = ("t", "h", "hdot", "hddot", "theta", "thetadot", "thetaddot", "heave_force", "pitch_torque")
SETPOINT_UNITS = {k: TRAJECTORY_UNITS[k] for k in SETPOINT_COLUMNS}
#: The most samples a setpoint table holds (cycles times samples per cycle): 10 million, ten
#: cycles at 1 MHz for a one-second period.
MAX_ROWS = 10_000_000


@dataclass(frozen=True)
class Setpoints:
    """Samples of the optimal motion for a controller.

    Attributes
    ----------
    table : DataFrame
        Columns ``SETPOINT_COLUMNS`` (units ``SETPOINT_UNITS``), from t = 0, ``samples_per_cycle``
        rows per cycle.
    rate : float
        The sampling rate used (Hz): the requested one, rounded so that a cycle holds a whole
        number of samples.
    requested_rate : float
        The rate asked for (Hz).
    samples_per_cycle : int
        Samples in one cycle.
    cycles : int
        Cycles in the table.
    period : float
        The cycle's period T (s).
    """

    table: pd.DataFrame
    rate: float
    requested_rate: float
    samples_per_cycle: int
    cycles: int
    period: float
    units: dict[str, str] = field(default_factory=lambda: dict(SETPOINT_UNITS))


def solution_nlp(sol) -> tuple[CycleNLP, np.ndarray]:
    """The solution's NLP rebuilt (CasADi objects are not kept in a Solution) and its variables."""
    res = sol.nlp_result
    if res is None or not sol.has_numbers:
        raise ValueError(f"the solution is {sol.status} and has no cycle to export ({sol.message})")
    nlp = CycleNLP(sol.problem, intervals=sol.intervals)
    if nlp.n_w != res.w.size:
        raise ValueError("the solution's variables do not fit its problem's NLP (was it made by another version?)")
    return nlp, res.w


def one_cycle(sol, samples: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The solution's states at ``samples`` uniform times from t = 0 over one cycle (s; SI, rad)."""
    nlp, w = solution_nlp(sol)
    tau = np.arange(samples) / samples
    k = np.minimum((tau * nlp.N).astype(int), nlp.N - 1)
    _, st = nlp.states_at(w, k, tau * nlp.N - k)
    return tau * nlp.ref.period, st


def samples_per_cycle(problem: Problem, rate: float, cycles: int) -> int:
    """Samples per cycle of a setpoint table at ``rate`` (Hz) over ``cycles`` cycles: the rate times
    the period, rounded, at least 8; a ``ValueError`` (the expectation) for a rate or cycles that
    are not positive, or more than :data:`MAX_ROWS` samples in all (checked before any work)."""
    if not (isinstance(rate, numbers.Real) and math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate = {rate!r}: expected a positive number (Hz)")
    if not (isinstance(cycles, numbers.Integral) and cycles >= 1):
        raise ValueError(f"cycles = {cycles!r}: expected an integer >= 1")
    period = reference_of(problem).period
    n = max(int(round(rate * period)), 8)
    if n * cycles > MAX_ROWS:  # a rate in Hz typed as kHz, say: refused now, not after minutes of sampling
        raise ValueError(f"rate = {rate:g} Hz over {cycles} cycle(s) of {period:.6g} s is {n * cycles} samples: "
                         f"expected at most {MAX_ROWS}")  # fmt: skip
    return n


def setpoints(sol, rate: float = 1000.0, cycles: int = 1) -> Setpoints:
    """Setpoints of the solution's motion from t = 0 at ``rate`` (Hz) over ``cycles`` cycles.

    Parameters
    ----------
    sol : Solution
        A solution with numbers (any status but infeasible and failed).
    rate : float
        Sampling rate (Hz), rounded so that one cycle holds a whole number of samples (at least 8:
        a lower rate is raised to 8 samples per cycle, and ``Setpoints.rate`` says so).
    cycles : int
        Cycles (>= 1); the table repeats the first cycle exactly. At most :data:`MAX_ROWS`
        samples in all.

    Returns
    -------
    Setpoints
        Positions, rates and accelerations of both channels, and the actuator force and torque
        (whole span, by the problem's force model, ``[foil] mass``, ``inertia``, ``static_moment``,
        ``heave_weight`` and ``weight_moment`` included: :mod:`foilopt.model.actuators`).
    """
    n, cycles = samples_per_cycle(sol.problem, rate, cycles), int(cycles)
    period = reference_of(sol.problem).period
    if rate * period < n - 0.5:  # raised to the fewest samples, not rounded (a rate in kHz typed as Hz?)
        warnings.warn(f"setpoints: rate = {rate:g} Hz gives {rate * period:.3g} samples a cycle of {period:.6g} s: "
                      f"raised to {n / period:.6g} Hz, {n} samples a cycle (Setpoints.rate); peaks between them are "
                      "not sampled", UserWarning, stacklevel=3)  # fmt: skip
    t, st = one_cycle(sol, n)
    _, _, _, loads = cycle_means(sol.problem, t, st)  # any uniform grid over one cycle
    table = loads[list(SETPOINT_COLUMNS)]
    table = pd.concat([table.assign(t=table.t + i * period) for i in range(cycles)], ignore_index=True)
    return Setpoints(table, n / period, float(rate), n, cycles, period)


#: Samples per mesh interval at which :func:`acceleration_steps` looks for steps.
STEP_SAMPLES = 64


def acceleration_steps(sol) -> dict[str, dict[str, float]]:
    """The largest step of each decided channel's acceleration, with its peak (SI), whatever the
    export's rate: the largest change between samples :data:`STEP_SAMPLES` to a mesh interval
    apart (the wrap-round included). Piecewise-constant controls step the acceleration at
    every interval where no jerk limit smooths it, and a drive sees the step at any rate; a
    smooth acceleration changes by ``|jerk| T / (64 N)`` at most between such samples."""
    from foilopt.model.channels import free_channels

    _, st = one_cycle(sol, STEP_SAMPLES * sol.intervals)  # (its NLP has sol.intervals intervals)
    out = {}
    for ch in free_channels(sol.problem.motion.kinematics):
        a = np.asarray(st[ch.accel], float)
        out[ch.accel] = {"largest_step": float(np.max(np.abs(np.diff(a, append=a[0])))),
                         "peak": float(np.max(np.abs(a)))}  # fmt: skip
    return out


@dataclass(frozen=True)
class Truncation:
    """What a motion truncated to M harmonics does, against the full optimum.

    Attributes
    ----------
    heave, pitch : FourierSeries
        The series of h(t) (m) and theta(t) (rad).
    ct, efficiency : float
        The truncated motion's CT and efficiency by the problem's force model (-).
    ct_change : float
        Its CT over the optimum's, minus 1 (-).
    peaks : dict
        Peaks of the truncated motion, by the names of the limits (SI): accelerations, jerks,
        rates, ``heave_amplitude`` (m) and ``pitch_amplitude`` (rad), ``alpha`` and
        ``alpha_eff`` (rad), the actuators' force and torque and delivered powers.
    excess : dict
        For each limit of the solve (and alpha_max): peak over limit, minus 1 (> 0: violated).
    """

    heave: FourierSeries
    pitch: FourierSeries
    ct: float
    efficiency: float
    ct_change: float
    peaks: dict[str, float]
    excess: dict[str, float]

    def coefficients(self) -> pd.DataFrame:
        """One row per harmonic (0 = the mean): frequency (Hz) and the cos/sin coefficients of h and theta."""
        h, th = self.heave.table("h", "m"), self.pitch.table("theta", "rad")
        return pd.concat([h, th.drop(columns=["harmonic", "frequency [Hz]"])], axis=1)

    def summary(self) -> dict:
        return {"series": SERIES_FORM, "harmonics": self.heave.harmonics, "ct": self.ct, "efficiency": self.efficiency,
                "ct_change": self.ct_change, "peaks": self.peaks, "excess_over_limit": self.excess}  # fmt: skip


def fourier(sol, harmonics: int, samples: int = 4096) -> Truncation:
    """The first ``harmonics`` harmonics of the solution's h(t) and theta(t), and the truncated
    motion re-evaluated (its CT by the problem's force model; its peaks against the limits).

    The series come from ``samples`` uniform samples of the collocation polynomials over one
    cycle; the truncated motion is evaluated with exact derivatives on the ``[model] samples``
    grid.
    """
    if not (isinstance(harmonics, int) and harmonics >= 1):
        raise ValueError(f"harmonics = {harmonics!r}: expected an integer >= 1")
    period = reference_of(sol.problem).period
    _, st = one_cycle(sol, samples)
    heave = FourierSeries.fit(st["h"], period, harmonics)
    pitch = FourierSeries.fit(st["theta"], period, harmonics)
    truncated = truncated_motion(sol.problem, heave, pitch)
    m = evaluate_trajectory(sol.problem, truncated, sol.problem.model.forces)
    peaks = {  # the series' jerks are exact: its third derivative, not the samples' differences
        **motion_peaks(sol.problem, m),
        "heave_jerk": float(np.max(np.abs(heave(truncated.t, 3)))),
        "pitch_jerk": float(np.max(np.abs(pitch(truncated.t, 3)))),
    }
    limits = {"alpha": math.radians(sol.problem.motion.alpha_max_deg), **sol.limits.active()}
    excess = {k: peaks[k] / v - 1 for k, v in limits.items() if k in peaks}
    return Truncation(heave, pitch, m.ct, m.efficiency, m.ct / sol.ct - 1, peaks, excess)
