"""Quality checks of a solution (awebox-style): each named, with its threshold, reported whether
it passes or not.

Here are the checks that judge a solution without solving anything: every limit on a uniform
grid at least 20 times finer than the mesh (between the nodes, where the NLP does not look),
and CT recomputed by the NumPy evaluation path. The checks that need a re-solve (the 2N mesh,
the penalty switched off) are run by :mod:`foilopt.ocp.solve` and judged by the thresholds here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from foilopt.model.channels import CHANNELS
from foilopt.model.evaluate import cycle_means
from foilopt.model.limits import LIMIT_UNITS, Limits
from foilopt.ocp.nlp import CycleNLP

#: A path limit holds when its largest excess on the dense grid is below this, relative to the limit.
LIMIT_TOL = 1e-7
#: The NLP's CT and the NumPy recomputation must agree to this, relative to the mean |CT(t)|.
CT_TOL = 1e-4
#: Above this share of ``CT_TOL`` the agreement is judged again against a more accurate
#: recomputation (see :func:`dense_grid_check`).
REFINE_SHARE = 0.25

#: Which sampled quantity each limit bounds.
LIMIT_KEYS = {
    "alpha": "alpha",
    **{ch.accel_limit: ch.accel for ch in CHANNELS.values()},
    **{ch.rate_limit: ch.rate for ch in CHANNELS.values()},
    **{ch.jerk_limit: ch.jerk for ch in CHANNELS.values()},
    "heave_amplitude": "h",
    "pitch_amplitude": "theta",
    "alpha_eff": "alpha_eff",
    "heave_force": "heave_force",
    "pitch_torque": "pitch_torque",
    "heave_power": "heave_power_delivered",
    "pitch_power": "pitch_power_delivered",
}


def limit_values(nlp: CycleNLP, limits: Limits) -> dict[str, float]:
    """Every finite limit of a solve, with alpha_max (rad), in SI."""
    return {"alpha": nlp.ref.alpha_max, **limits.active()}


def refined_peaks(values: np.ndarray) -> float:
    """Largest |v| of samples laid out (interval, point), refined by a parabola through the
    largest interior sample of each interval and its neighbours (the continuous peak)."""
    a = np.abs(values)
    j = np.argmax(a, axis=1)
    best = a[np.arange(a.shape[0]), j]
    inner = (j > 0) & (j < a.shape[1] - 1)
    rows = np.nonzero(inner)[0]
    if rows.size:
        jj = j[rows]
        y0, y1, y2 = a[rows, jj - 1], a[rows, jj], a[rows, jj + 1]
        den = y0 - 2 * y1 + y2
        with np.errstate(divide="ignore", invalid="ignore"):
            peak = np.where(den < 0, y1 - 0.125 * (y2 - y0) ** 2 / den, y1)
        best[rows] = np.maximum(best[rows], peak)
    return float(best.max())


def continuous_excess(
    nlp: CycleNLP, w: np.ndarray, limits: Limits, per_interval: int, states: dict[str, np.ndarray] | None = None
) -> dict[str, float]:
    """Excess of each path limit over its value (SI; <= 0 when it holds), from the continuous
    peak on each mesh interval (closed intervals sampled at ``per_interval + 1`` points; ``states``:
    ``nlp.dense(w, per_interval, closed=True)``'s, where the caller has them already)."""
    st = nlp.dense(w, per_interval, closed=True)[1] if states is None else states
    if st["alpha"].size != nlp.N * (per_interval + 1):
        raise ValueError(
            f"states on {st['alpha'].size} samples: expected the closed grid of {per_interval} cells per interval"
        )
    out = {}
    for name, value in limit_values(nlp, limits).items():
        key = LIMIT_KEYS[name]
        out[name] = refined_peaks(st[key].reshape(nlp.N, -1)) - value
    return out


@dataclass(frozen=True)
class Check:
    """One named quality check: its value, its threshold, and whether it passed.

    Attributes
    ----------
    name : str
        What was checked (``limit alpha``, ``ct agreement``, ``mesh``, ...).
    value : float
        The measured figure (in ``unit``).
    threshold : float
        The bound ``value`` is judged against: the largest value that passes, but for the
        ``panel`` and ``panel thrust`` checks, where it is the smallest (a gain, a CT: must be >=
        0, > 0), and ``panel resolution``, whose value (the gain with finer panels) passes where its
        verdict is the default panelling's. ``note`` says which, in words.
    passed : bool or None
        The verdict; None where the check ran but had nothing to judge against (no baseline).
        A check that did not run (the mesh check with ``mesh_check=False``, the panel checks
        without a re-score) is not in a solution's ``checks``.
    unit : str
        Unit of ``value`` and ``threshold``.
    note : str
        What the figure is, in words.
    """

    name: str
    value: float
    threshold: float
    passed: bool | None
    unit: str = "-"
    note: str = ""

    def as_dict(self) -> dict:
        return {"name": self.name, "value": self.value, "threshold": self.threshold, "passed": self.passed,
                "unit": self.unit, "note": self.note}  # fmt: skip


@dataclass
class DenseGridCheck:
    """What the dense-grid check found.

    Attributes
    ----------
    max_violation : dict
        Largest excess of each limit over its value on the dense grid (SI, rad for alpha;
        0 where it holds everywhere).
    limits_hold : bool
        Every excess below ``LIMIT_TOL`` times its limit.
    ct_dense, cp_dense : float
        CT and CP recomputed by the NumPy evaluation path on the dense grid (-); where the
        agreement was judged again (see :func:`dense_grid_check`), the extrapolated values.
    ct_nlp, cp_nlp : float
        CT and CP of the NLP's own quadrature (-).
    checks : list of Check
        One per limit, and the CT and CP agreement (relative to the cycle means of the
        instantaneous |CT(t)| and |CP(t)|).
    trajectory : DataFrame
        The dense-grid trajectory (columns of :data:`foilopt.model.evaluate.TRAJECTORY_COLUMNS`).
    """

    max_violation: dict[str, float]
    limits_hold: bool
    ct_dense: float
    cp_dense: float
    ct_nlp: float
    cp_nlp: float
    checks: list[Check]
    peaks: dict[str, float]
    trajectory: pd.DataFrame

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def reason(self) -> str:
        """Why the check failed (empty when it passed), with what to change where the NLP's
        quadrature disagrees with the dense grid."""
        failed = [c for c in self.checks if not c.passed]
        text = "; ".join(
            f"{c.name}: {c.value:.3g} above {c.threshold:.3g} (relative)"
            if c.unit == "-"
            else f"{c.name}: {c.value:.3g} {c.unit} above {c.threshold:.3g}"
            for c in failed
        )
        if any(c.name.endswith(" agreement") for c in failed):
            text += (" (the NLP's quadrature on this mesh is too coarse for the cycle: more [solver] intervals "
                     "or a higher degree)")  # fmt: skip
        return text


def continuous_peak(nlp: CycleNLP, w: np.ndarray, limit: str, per_interval: int = 80) -> float:
    """The peak of a limited quantity between nodes (SI): a minimum-peak NLP bounds it at its
    check points only, and a limit below the continuous peak is tighter than the cycle meets."""
    _, st = nlp.dense(w, per_interval, closed=True)
    return refined_peaks(st[LIMIT_KEYS[limit]].reshape(nlp.N, -1))


def dense_grid_check(nlp: CycleNLP, w: np.ndarray, limits: Limits) -> DenseGridCheck:
    """Check a solution on the uniform midpoint grid of ``verify_factor`` cells per interval:
    every limit, and CT and CP recomputed by the NumPy path against the NLP's quadrature (where
    they differ by more than a quarter of ``CT_TOL``, recomputed on twice the cells too and
    Richardson-extrapolated)."""
    problem = nlp.problem
    t, st = nlp.dense(w, problem.solver.verify_factor)
    ct, cp, _, traj = cycle_means(problem, t, st)
    ct_nlp, cp_nlp = nlp.ct_cp(w)
    values = limit_values(nlp, limits)
    violation, checks = {}, []
    units = {"alpha": "rad", **LIMIT_UNITS}
    for name, value in values.items():
        excess = float(np.max(np.abs(st[LIMIT_KEYS[name]]))) - value
        violation[name] = max(excess, 0.0)
        checks.append(Check(f"limit {name}", excess, LIMIT_TOL * value, excess <= LIMIT_TOL * value, units[name],
                            f"largest excess over {value:.6g} on the dense grid"))  # fmt: skip
    peaks = {
        **{ch.accel_limit: float(np.max(np.abs(st[ch.accel]))) for ch in CHANNELS.values()},
        "heave_amplitude": float(np.max(np.abs(st["h"]))),
        "pitch_amplitude": float(np.max(np.abs(st["theta"]))),
        "alpha": float(np.max(np.abs(st["alpha"]))),
        "alpha_eff": float(np.max(np.abs(st["alpha_eff"]))),
    }
    # Relative to the cycle mean of |CT(t)| (|CP(t)|), the size of what the quadratures
    # integrate: a quadrature error is a fraction of that, and a mean near zero would make a
    # plain relative difference meaningless. Where the sign is kept this is |CT| itself.
    #
    # The midpoint rule's own error is the cell width squared over 24 times the integrand's mean
    # curvature. Where the accelerations are large and vary inside intervals (linear controls at
    # loose limits) it reaches 1.6e-4 at 20 cells per interval, while the NLP's quadrature is good
    # to 1e-5-3e-5 (as 100 and 400 cells show). So an agreement not clearly inside the tolerance is
    # judged again against the midpoint rule on twice the cells, Richardson-extrapolated. The
    # cells never straddle an interval's end, where the controls jump, so the error is even in the
    # cell width (the unsteady model's lag states are solved across those ends, but doubling the
    # cells cuts its error 4.0x too: measured with either model, in every mode).
    q = nlp.fc.force_scale
    recomputed = {"ct": ct, "cp": cp}
    fine: dict[str, float] | None = None
    for name, own, inst in (("ct", ct_nlp, traj.thrust / q), ("cp", cp_nlp, traj.power / (q * nlp.fc.speed))):
        scale = float(np.mean(np.abs(inst)))
        diff, how = _agreement(recomputed[name], own, scale), ""
        if math.isfinite(diff) and diff >= REFINE_SHARE * CT_TOL:
            if fine is None:
                ct2, cp2, _, _ = cycle_means(problem, *nlp.dense(w, 2 * problem.solver.verify_factor))
                fine = {"ct": ct2, "cp": cp2}
            recomputed[name] = fine[name] + (fine[name] - recomputed[name]) / 3
            diff, how = (
                _agreement(recomputed[name], own, scale),
                " (the midpoint rule on twice the cells too, extrapolated)",
            )
        checks.append(Check(f"{name} agreement", diff, CT_TOL, diff < CT_TOL, "-",
                            f"NumPy path {recomputed[name]:.8g} against the NLP's {own:.8g}, relative to mean "
                            f"|{name}(t)|{how}"))  # fmt: skip
    hold = all(c.passed for c in checks if c.name.startswith("limit "))
    return DenseGridCheck(violation, hold, recomputed["ct"], recomputed["cp"], ct_nlp, cp_nlp, checks, peaks, traj)


def _agreement(value: float, own: float, scale: float) -> float:
    """|value - own| relative to ``scale`` (mean |CT(t)| or |CP(t)|)."""
    return abs(value - own) / scale if scale > 0 else (0.0 if value == own else math.inf)


def mesh_tolerance(reference: float, tol: float, atol: float) -> float:
    """The largest relative change of the objective that passes the mesh check (and the
    penalty check): ``tol``, or where the objective is near zero the relative change that
    ``atol`` allows in absolute terms, ``atol / |reference|``, whichever is larger.

    ``reference`` is the objective the change is relative to (the coarser mesh's, or the
    penalised optimum's). A relative change alone is ill-conditioned where the objective
    crosses zero: a front's point at CT = -0.0036 needed N = 800 to move by less than 1e-3 of
    itself, 4e-6 in CT, where the points at CT = 1 pass with changes of 1e-3 in CT. A reference
    of exactly zero allows any change (inf): no relative change from it exists.
    """
    if atol <= 0:
        return tol
    return max(tol, atol / abs(reference)) if reference != 0 else math.inf


def mesh_tolerance_abs(value: float, tol: float, atol: float) -> float:
    """:func:`mesh_tolerance` in the objective's own units at ``value``: ``max(tol |value|, atol)``."""
    return max(tol * abs(value), atol)


def mesh_check(change: float, tol: float, intervals: int, against: int, passed: bool) -> Check:
    """The mesh check: the objective's relative change between ``intervals`` and ``against``
    (half as many with ``[solver] mesh_estimate = "half"``; twice as many with ``"double"``, or
    half where the refinement stopped at ``max_intervals``), against ``tol``, the relative
    tolerance of :func:`mesh_tolerance`, with the refinement's verdict ``passed``: False also
    where the change is below ``tol`` by ``mesh_atol`` alone and the next doubling could not
    confirm it."""
    ran = math.isfinite(change)
    lo, hi = sorted((intervals, against))
    note = f"relative change of the objective from N = {lo} to {hi}"
    if ran and abs(change) < tol and not passed:
        note += " (within mesh_atol only, not confirmed on twice the intervals)"
    return Check("mesh", abs(change) if ran else math.nan, tol, bool(passed), "-", note)


def regularization_check(change: float, tol: float) -> Check:
    """The penalty check: the objective's relative change with the anti-chattering penalty off,
    against ``tol`` (:func:`mesh_tolerance`). A penalty that moves the optimum by more than the
    mesh tolerance is not negligible; a change that could not be measured (NaN: no re-solve
    converged, or one found another local optimum) fails too."""
    measured = math.isfinite(change)
    return Check("regularization", abs(change) if measured else math.nan, tol, measured and abs(change) < tol, "-",
                 "relative change of the objective with the control-jump penalty switched off")  # fmt: skip


__all__ = [
    "CT_TOL", "LIMIT_TOL", "Check", "DenseGridCheck", "continuous_excess", "dense_grid_check", "mesh_check",
    "mesh_tolerance", "regularization_check",
]  # fmt: skip
