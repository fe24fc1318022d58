"""Evaluate a prescribed profile on a uniform grid: cycle means, peaks, trajectory."""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from functools import lru_cache
from math import isfinite, pi, radians
from typing import Any

import numpy as np
import pandas as pd

from foilopt.io.arguments import check_problem_argument, keyword_hints
from foilopt.io.schema import Problem, ProblemError, bad_value, is_bool
from foilopt.model.actuators import ACTUATOR_UNITS, TRAJECTORY_UNITS, Drive, actuator_columns, load_peaks_of
from foilopt.model.forces import FoilConstants, Loads, loads, relative_flow
from foilopt.model.kinematics import SCALED_STATES, ProfileMotion, Reference, reference
from foilopt.model.profiles import FAMILIES, ProfileName, family, shape
from foilopt.model.theodorsen import lift_factor
from foilopt.model.unsteady import effective_downwash, lag_rates, periodic_lag, unsteady_loads

TRAJECTORY_COLUMNS = (
    "t", "h", "hdot", "hddot", "theta", "thetadot", "thetaddot", "alpha", "thrust", "lateral", "moment", "power",
    *ACTUATOR_UNITS,
)  # fmt: skip

# Three-point Gauss-Legendre rule on [0, 1], for integrating hdot into h.
_GL_X = 0.5 + 0.5 * np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_GL_W = np.array([5.0, 8.0, 5.0]) / 18.0


@lru_cache(maxsize=256)
def reference_of(problem: Problem) -> Reference:
    """The reference harmonic motion of a problem (theta0 solved, SI units; cached per problem)."""
    m = problem.motion
    return reference(
        speed=problem.flow.speed,
        h0=m.heave_amplitude * problem.foil.chord,
        strouhal=m.strouhal,
        alpha_max=radians(m.alpha_max_deg),
        phase=radians(m.phase_deg),
    )


def reduced_frequency(problem: Problem) -> float:
    """k = pi f c / U (-), with f from the nominal heave amplitude."""
    return pi * reference_of(problem).frequency * problem.foil.chord / problem.flow.speed


def constants_of(problem: Problem) -> FoilConstants:
    """The force model's constants for a problem (SI)."""
    return FoilConstants(
        speed=problem.flow.speed,
        density=problem.flow.density,
        chord=problem.foil.chord,
        pivot=problem.foil.pivot,
        cd_friction=problem.foil.cd_friction,
        cd_crossflow=problem.foil.cd_crossflow,
        lift_factor=lift_factor(reduced_frequency(problem), problem.model.theodorsen),  # type: ignore[arg-type]
    )


@dataclass
class Metrics:
    """Cycle-mean performance and peak actuation of one motion.

    Attributes
    ----------
    profile : str
        Profile name (``modified(beta)`` with its beta).
    scale : float
        The free channel's amplitude scale (1: the profile itself).
    ct, cp, efficiency : float
        Mean thrust coefficient, mean power coefficient, CT/CP (-).
    peak_heave_accel : float
        max |hddot| (m/s^2); inf where the profile makes it unbounded.
    peak_pitch_accel : float
        max |thetaddot| (rad/s^2); inf where unbounded.
    heave_amplitude : float
        max |h| / c (-).
    max_alpha_deg : float
        max |alpha| over the cycle, exact (deg).
    max_alpha_eff_deg : float
        max |alpha_eff|, the effective angle at the three-quarter chord, exact (deg).
    theta0_deg : float
        Pitch amplitude of the reference harmonic motion (deg).
    mean_lateral : float
        Cycle-mean lateral force coefficient mean(Fy)/(0.5 rho U^2 c) (-).
    notes : list of str
        Anything the user should know (theta0 at an end of its range, ...).
    unbounded : dict
        Trajectory column -> phases t/T where a jump of the profile makes it infinite (an
        impulse the sampled trajectory does not show); empty for smooth profiles.
    trajectory : pandas.DataFrame
        One cycle on the uniform midpoint grid, columns ``TRAJECTORY_COLUMNS`` (SI, rad).
    problem : Problem
        The case it was scored for (its limits are what :meth:`limit_check` judges against).
    motion : ProfileMotion or None
        A profile's exact kinematics (None for a sampled motion): its peaks are exact.

    A motion is scored whatever the limits: :meth:`broken_limits` says which it breaks.
    """

    profile: str
    scale: float
    ct: float
    cp: float
    efficiency: float
    peak_heave_accel: float
    peak_pitch_accel: float
    heave_amplitude: float
    max_alpha_deg: float
    max_alpha_eff_deg: float
    theta0_deg: float
    mean_lateral: float
    notes: list[str] = field(default_factory=list)
    unbounded: dict[str, tuple[float, ...]] = field(default_factory=dict)
    trajectory: pd.DataFrame = field(default=None, repr=False)  # type: ignore[assignment]
    problem: Problem | None = field(default=None, repr=False, compare=False)
    motion: ProfileMotion | None = field(default=None, repr=False, compare=False)

    def as_row(self) -> dict[str, float | str]:
        """The scalar metrics as a flat dict (for tables)."""
        skip = ("trajectory", "notes", "unbounded", "problem", "motion")
        return {k: v for k, v in self.__dict__.items() if k not in skip}

    def limit_check(self) -> pd.DataFrame:
        """The motion's peak of each quantity its problem limits, against the limit: one row per
        limit, ``limit, key, given, value, peak, unit, ratio, within, rtol, sampled`` (SI, rad for
        the angles; :func:`foilopt.model.limit_check.limit_check`). A profile's peaks are exact."""
        from foilopt.model.limit_check import limit_check

        if self.problem is None:
            raise ValueError("these metrics carry no problem to check limits against: score them with "
                             "foilopt.evaluate or foilopt.evaluate_motion")  # fmt: skip
        return pd.DataFrame(limit_check(self.problem, self, self.motion))

    def broken_limits(self) -> list[str]:
        """One line for each limit of the problem the motion breaks (empty: it meets them all), as
        ``foilopt evaluate`` prints them."""
        from foilopt.model.limit_check import broken_limits

        return broken_limits(self.limit_check().to_dict("records"))


def motion_of(problem: Problem, profile: ProfileName, beta: float | None = None, scale: float = 1.0) -> ProfileMotion:
    """The exact kinematics of ``profile`` in the problem's mode (the free channel scaled by ``scale``)."""
    fam = family(profile)
    fam.check(beta)
    shp = None if fam.pieces is None else shape(profile, beta)
    arm = (0.75 - problem.foil.pivot) * problem.foil.chord
    return ProfileMotion(reference_of(problem), problem.motion.kinematics, shp, scale, arm)  # type: ignore[arg-type]


def _heave_from_rate(motion: ProfileMotion, tau_edges: np.ndarray, period: float) -> tuple[np.ndarray, float]:
    """h at the cell midpoints and max |h|, from a cumulative Gauss integral of hdot.

    hdot is integrated over half cells, so h is known at the cell edges too: a
    jump of hdot (square profile) falls on an edge, where |h| peaks.
    """
    n = tau_edges.size - 1
    halves = np.empty(2 * n + 1)
    halves[0::2] = tau_edges
    halves[1::2] = 0.5 * (tau_edges[:-1] + tau_edges[1:])
    a, b = halves[:-1], halves[1:]
    nodes = a[:, None] + (b - a)[:, None] * _GL_X[None, :]
    hdot = motion.states(nodes.ravel())["hdot"].reshape(nodes.shape)
    incr = (hdot @ _GL_W) * (b - a) * period
    h_all = np.concatenate([[0.0], np.cumsum(incr)])
    h_all -= h_all[1::2].mean()  # zero mean over the midpoint grid
    return h_all[1::2], float(np.max(np.abs(h_all)))


def _sampled(motion: ProfileMotion, n: int) -> tuple[np.ndarray, dict[str, np.ndarray], float]:
    """Midpoints of the uniform n-cell grid over one cycle (tau), the states there with h, and max |h| (m)."""
    edges = np.linspace(0.0, 1.0, n + 1)
    tau = 0.5 * (edges[:-1] + edges[1:])
    st = motion.states(tau)
    if "h" in st:  # prescribed heave
        if motion.shape is not None:
            h_peak = float(np.max(np.abs(st["h"])))
        else:  # the reference motion's exact amplitude, scaled where its heave is (pitch-harmonic mode)
            h_peak = motion.ref.h0 * (motion.scale if "h" in SCALED_STATES[motion.mode] else 1.0)
    else:
        st["h"], h_peak = _heave_from_rate(motion, edges, motion.ref.period)
    return tau, st, h_peak


def sampled_load_peaks(
    problem: Problem, motion: ProfileMotion, scales: np.ndarray | None = None
) -> dict[str, np.ndarray | float]:
    """The actuators' load peaks of a profile on :func:`evaluate`'s sample grid: what
    :func:`foilopt.model.actuators.load_peaks_of` finds in its trajectory, to the bit, without
    the rest of the evaluation (the baseline search's hot path where loads are limited).

    Parameters
    ----------
    problem : Problem
        The case (its ``[model] samples`` set the grid).
    motion : ProfileMotion
        The profile's motion.
    scales : array, optional
        Evaluate the motion with its free channel scaled by each of these, in (0, 1], instead
        of the motion's own scale (one peak per scale, in one vectorised pass).

    Returns
    -------
    dict
        ``heave_force`` (N), ``pitch_torque`` (N m): largest magnitudes; ``heave_power``,
        ``pitch_power`` (W): largest delivered powers (0 if never positive). Floats, or arrays
        over ``scales``. A profile whose acceleration is impulsive is not flagged here (see
        :func:`foilopt.model.baseline.load_peaks`).
    """
    n = problem.model.samples
    edges = np.linspace(0.0, 1.0, n + 1)
    tau = 0.5 * (edges[:-1] + edges[1:])
    if scales is None:
        st = motion.states(tau)
    else:
        col = np.atleast_1d(np.asarray(scales, dtype=float))[:, None]
        if not np.all((col > 0) & (col <= 1)):
            raise ValueError(f"scales: expected numbers in (0, 1], got {np.ravel(scales)!r}")
        # the unscaled states, each free-channel state times each scale (as ProfileMotion.states
        # does; alpha and alpha_eff are left unscaled: the loads do not use them)
        st = motion.with_scale(1.0).states(tau)
        free = SCALED_STATES[motion.mode]
        st = {k: (col * v if k in free else np.broadcast_to(v, (col.size, v.size))) for k, v in st.items()}
    ld = model_loads(problem, st, lag=_lag(problem, st))
    cols = actuator_columns(Drive.of(problem), {**st, "lateral": ld.lateral, "moment": ld.moment})
    return load_peaks_of(cols, axis=None if scales is None else 1)


def profile_ct_cp(problem: Problem, profile: str, beta: float | None = None, scale: float = 1.0) -> tuple[float, float]:
    """The mean thrust and power coefficients of a profile alone: :func:`evaluate`'s, to the bit,
    without the trajectory and the peaks (the baseline search's hot path).

    Parameters
    ----------
    problem, profile, beta
        As for :func:`evaluate`.

    Returns
    -------
    ct, cp : float
        CT and CP (-).
    """
    ct, cp, _ = piecewise_means(problem, motion_of(problem, profile, beta, scale), problem.model.samples)
    return ct, cp


def profile_heave_amplitude(problem: Problem, profile: str, beta: float | None = None, scale: float = 1.0) -> float:
    """The heave amplitude of a profile, as :func:`evaluate` gives it.

    Parameters
    ----------
    problem, profile, beta
        As for :func:`evaluate`.

    Returns
    -------
    float
        max |h| / c (-).
    """
    _, _, h_peak = _sampled(motion_of(problem, profile, beta, scale), problem.model.samples)
    return h_peak / problem.foil.chord


def efficiency(ct: float, cp: float) -> float:
    """Propulsive efficiency eta = CT / CP (-), defined only where the foil makes thrust (CT > 0)
    from power put in (CP > 0); NaN elsewhere (a drag-making or power-extracting cycle has no
    propulsive efficiency, and a ratio of two negatives is not one)."""
    return ct / cp if ct > 0 and cp > 0 else float("nan")


def gain_over(value: float, baseline: float) -> float:
    """The relative gain ``value / baseline - 1`` (-), only over a positive baseline: NaN over a
    baseline in drag (or without efficiency), where a ratio says nothing of which is better."""
    return value / baseline - 1 if isfinite(baseline) and baseline > 0 else float("nan")


def cycle_means(problem: Problem, t: np.ndarray, st: dict[str, np.ndarray]) -> tuple[float, float, float, pd.DataFrame]:
    """Loads, cycle means and the trajectory table from states on a uniform midpoint grid.

    The one NumPy evaluation path: :func:`evaluate` and the optimiser's dense-grid
    verification both come through here.

    Parameters
    ----------
    problem : Problem
        The case (flow, foil, model options).
    t : array
        Times of the uniform midpoint grid over one cycle (s).
    st : dict
        ``h, hdot, hddot, theta, thetadot, thetaddot, alpha`` on that grid (SI, rad).

    Returns
    -------
    ct, cp, mean_lateral : float
        Mean thrust, power and lateral-force coefficients (-).
    trajectory : DataFrame
        Columns ``TRAJECTORY_COLUMNS``.
    """
    ld, ct, cp, lateral = _loads_and_means(problem, st, lag=_lag(problem, st))
    return ct, cp, lateral, _table(problem, t, st, ld)


def _lag(problem: Problem, st: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray] | None:
    """The unsteady model's lag states ``lambda_i z_i`` (m/s), solved periodically on the uniform
    midpoint grid ``st`` is sampled on (None for the quasi-steady model, which has none); for
    states of shape (cycles, samples), one periodic solution per cycle."""
    if problem.model.forces != "unsteady":
        return None
    fc = constants_of(problem)
    w = np.asarray(relative_flow(fc, st["theta"], st["thetadot"], st["hdot"]).vn_three_quarter, dtype=float)
    period = reference_of(problem).period
    n = w.shape[-1]
    t = (np.arange(n) + 0.5) * period / n
    if w.ndim == 1:
        return tuple(periodic_lag(t, w, period, rate) for rate in lag_rates(fc))  # type: ignore[return-value]
    return tuple(np.array([periodic_lag(t, row, period, rate) for row in w]) for rate in lag_rates(fc))  # type: ignore[return-value]


def model_loads(problem: Problem, st: dict[str, np.ndarray], lag: tuple | None = None) -> Loads:
    """Loads at the samples ``st`` by the problem's force model (``[model] forces``): quasi-steady
    (docs/model.md section 4) or unsteady (:mod:`foilopt.model.unsteady`, whose lag states ``lag`` at
    the same samples come from :func:`_lag`)."""
    args = (st["theta"], st["thetadot"], st["thetaddot"], st["hdot"], st["hddot"])
    return loads_by_model(constants_of(problem), problem.model.forces, *args, lag=lag)


def loads_by_model(
    fc: FoilConstants, forces: str, theta, thetadot, thetaddot, hdot, hddot, lag=None, lag_scale: float = 1.0
) -> Loads:
    """The one switch between the force models, over NumPy arrays or CasADi symbols alike:
    quasi-steady (:func:`foilopt.model.forces.loads`) or unsteady
    (:func:`foilopt.model.unsteady.unsteady_loads`, whose lag states ``lag`` are in m/s, or
    scaled by ``lag_scale``)."""
    if forces != "unsteady":
        return loads(fc, theta, thetadot, thetaddot, hdot, hddot)
    w = relative_flow(fc, theta, thetadot, hdot).vn_three_quarter
    return unsteady_loads(fc, theta, thetadot, thetaddot, hdot, hddot,
                          effective_downwash(w, lag[0], lag[1], lag_scale))  # fmt: skip


def _loads_and_means(
    problem: Problem, st: dict[str, np.ndarray], weights: np.ndarray | None = None, lag: tuple | None = None
):
    """Loads at the samples, and CT, CP, lateral coefficient as weighted means (weights sum to 1)."""
    fc = constants_of(problem)
    ld = model_loads(problem, st, lag)
    q = fc.force_scale
    mean = (lambda v: float(np.mean(v))) if weights is None else (lambda v: float(np.dot(v, weights)))
    return ld, mean(ld.thrust) / q, mean(ld.power) / (q * fc.speed), mean(ld.lateral) / q


def _table(problem: Problem, t: np.ndarray, st: dict[str, np.ndarray], ld) -> pd.DataFrame:
    traj = pd.DataFrame(
        {
            "t": t,
            **{k: st[k] for k in ("h", "hdot", "hddot", "theta", "thetadot", "thetaddot", "alpha")},
            "thrust": ld.thrust,
            "lateral": ld.lateral,
            "moment": ld.moment,
            "power": ld.power,
        }
    )
    return with_actuators(problem, traj)


def with_actuators(problem: Problem, traj: pd.DataFrame) -> pd.DataFrame:
    """The trajectory with the actuator columns (force, torque, powers: whole span, SI) computed
    from its motion and fluid loads (:mod:`foilopt.model.actuators`), in ``TRAJECTORY_COLUMNS`` order,
    each column's unit in ``attrs["units"]``."""
    traj = traj.assign(**actuator_columns(Drive.of(problem), traj))[list(TRAJECTORY_COLUMNS)]
    traj.attrs["units"] = {c: TRAJECTORY_UNITS[c] for c in traj.columns}  # the table says its own units
    return traj


def piecewise_means(problem: Problem, motion: ProfileMotion, n: int) -> tuple[float, float, float]:
    """CT, CP and the lateral-force coefficient by the midpoint rule on the uniform grid of
    ``n`` cells, with every cell that holds a breakpoint of the profile split there.

    The grid of docs/model.md section 3 (n divisible by 4) keeps samples off the breakpoints at multiples of
    T/4; modified(beta) also breaks at (1 +- beta)/4 and (3 +- beta)/4, where in
    heave-harmonic mode thetaddot jumps: an unsplit cell there would make the mean first-order
    in 1/n and jagged in beta (~1e-4 in CT at n = 4000). Split, it stays second-order.
    """
    uniform = np.linspace(0.0, 1.0, n + 1)
    edges = uniform
    if motion.shape is not None:
        breaks = motion.shape.breakpoints
        edges = np.union1d(edges, breaks[(breaks > 0) & (breaks < 1)])
    mids = 0.5 * (edges[:-1] + edges[1:])
    # Only the unsteady model's lag states need the unsplit grid (the quasi-steady model has none).
    centres = 0.5 * (uniform[:-1] + uniform[1:])
    lag = _lag(problem, motion.states(centres)) if problem.model.forces == "unsteady" else None
    if lag is not None and mids.size != n:  # the lag states are continuous: interpolate them to the split cells
        lag = tuple(np.interp(mids, centres, z, period=1.0) for z in lag)
    _, ct, cp, lateral = _loads_and_means(problem, motion.states(mids), np.diff(edges), lag)
    return ct, cp, lateral


def check_profile(problem: Problem, call: str, profile: Any, beta: Any) -> None:
    """A profile name and its slope factor, or one ProblemError line naming the bad one."""
    where = f"{problem.source}: {call}: "
    if not isinstance(profile, str) or profile not in FAMILIES:
        raise ProblemError(where + bad_value("profile", profile, f"one of {', '.join(FAMILIES)}"))
    if not (fam := FAMILIES[profile]).admits(beta):
        raise ProblemError(where + bad_value("beta", beta, fam.expectation()))


@keyword_hints
def evaluate(problem: Problem, profile: ProfileName, beta: float | None = None, scale: float = 1.0) -> Metrics:
    """Evaluate one alpha profile in the problem's kinematic mode.

    Parameters
    ----------
    problem : Problem
        The case (flow, foil, motion, model options).
    profile : {"harmonic", "square", "sawtooth", "cosine", "modified"}
        The angle-of-attack profile: a name in :data:`foilopt.model.profiles.FAMILIES`.
    beta : float, optional
        The parameter of a family that has one (``modified``: its slope factor, in (0, 1]);
        unset for the others.
    scale : float
        The free channel's motion (heave in pitch-harmonic mode, pitch in heave-harmonic
        mode) times this, in (0, 1]: the profile at a reduced amplitude (its alpha is then
        recomputed, and no longer the profile's).

    Returns
    -------
    Metrics
        CT, CP, efficiency, exact peak accelerations (inf where unbounded), heave
        amplitude (h/c), max |alpha| (deg), theta0 (deg) and the trajectory.
    """
    check_problem_argument(problem, "evaluate")
    check_profile(problem, "evaluate", profile, beta)
    if is_bool(scale) or not isinstance(scale, numbers.Real) or not 0 < scale <= 1:
        raise ProblemError(f"{problem.source}: evaluate: " + bad_value("scale", scale, "a number in (0, 1], the free "
                                                                       "channel's amplitude relative to the profile's"))  # fmt: skip
    motion = motion_of(problem, profile, beta, scale)
    ref = motion.ref
    n = problem.model.samples
    tau, st, h_peak = _sampled(motion, n)
    _, _, _, traj = cycle_means(problem, tau * ref.period, st)
    ct, cp, mean_lateral = piecewise_means(problem, motion, n)
    notes = [ref.note] if ref.note else []
    return Metrics(
        profile="harmonic" if motion.shape is None else motion.shape.name,
        scale=scale,
        ct=ct,
        cp=cp,
        efficiency=efficiency(ct, cp),
        peak_heave_accel=motion.peak("hddot"),
        peak_pitch_accel=motion.peak("thetaddot"),
        heave_amplitude=h_peak / problem.foil.chord,
        max_alpha_deg=float(np.degrees(motion.peak("alpha"))),
        max_alpha_eff_deg=float(np.degrees(motion.peak("alpha_eff"))),
        theta0_deg=float(np.degrees(ref.theta0)),
        mean_lateral=mean_lateral,
        notes=notes,
        unbounded={key: motion.unbounded_at(key) for key in sorted(motion.infinite_peaks())},
        trajectory=traj,
        problem=problem,
        motion=motion,
    )
