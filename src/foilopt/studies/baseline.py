"""The modified(beta) baseline: the beta profile that respects the limits with the largest CT.

Peak accelerations and rates are the exact ones of :meth:`Motion.peak`. The
search scans beta, locates each feasibility boundary with Brent's method and
maximises CT on every feasible interval with a bounded scalar search, so the
answer is not a grid value. In ``free`` mode both prescribed families are
candidates (each must also keep |h| <= h0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from foilopt.io.schema import Problem
from foilopt.model.evaluate import Metrics, evaluate, motion_of
from foilopt.ocp.limits import Limits

BETA_MIN = 1e-3
#: Feasibility slack on the limits (relative): peaks are exact, this only absorbs round-off.
_REL = 1e-12


@dataclass
class Baseline:
    """The best feasible modified(beta) profile, or none.

    Attributes
    ----------
    beta : float or None
        Slope factor (-); None when no beta in (0, 1] meets the limits.
    mode : str or None
        Kinematic mode of the family it was found in.
    metrics : Metrics or None
        Its evaluation (CT, peaks, trajectory).
    """

    beta: float | None
    mode: str | None
    metrics: Metrics | None

    @property
    def ct(self) -> float:
        return self.metrics.ct if self.metrics is not None else math.nan


def _margins(problem: Problem, beta: float, limits: Limits) -> dict[str, float]:
    """limit - peak for every finite limit (>= 0 when feasible), relative to the limit."""
    motion = motion_of(problem, "modified", beta)
    checks = {
        "heave_accel": ("hddot", limits.heave_accel),
        "pitch_accel": ("thetaddot", limits.pitch_accel),
        "heave_rate": ("hdot", limits.heave_rate),
        "pitch_rate": ("thetadot", limits.pitch_rate),
    }
    out = {}
    for name, (key, lim) in checks.items():
        if math.isfinite(lim):
            out[name] = 1.0 - motion.peak(key) / lim
    if math.isfinite(limits.heave_amplitude):
        amp = evaluate(problem, "modified", beta).heave_amplitude * problem.foil.chord
        out["heave_amplitude"] = 1.0 - amp / limits.heave_amplitude
    return out


def _feasible(m: dict[str, float]) -> bool:
    return all(v >= -_REL for v in m.values())


def best_beta_in_mode(problem: Problem, limits: Limits, grid: int = 41) -> Baseline:
    """Best feasible modified(beta) in the problem's (prescribed) kinematic mode."""
    betas = np.linspace(BETA_MIN, 1.0, grid)
    margins = [_margins(problem, float(b), limits) for b in betas]
    ok = np.array([_feasible(m) for m in margins])
    if not ok.any():
        return Baseline(None, None, None)

    def worst(beta: float) -> float:
        return min(_margins(problem, beta, limits).values(), default=1.0)

    # Feasible intervals of the grid, each end refined to the exact boundary.
    intervals = []
    i = 0
    while i < grid:
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < grid and ok[j + 1]:
            j += 1
        lo = float(betas[i]) if i == 0 else brentq(worst, betas[i - 1], betas[i], xtol=1e-12)
        hi = float(betas[j]) if j == grid - 1 else brentq(worst, betas[j], betas[j + 1], xtol=1e-12)
        intervals.append((lo, hi))
        i = j + 1

    ct = lambda b: evaluate(problem, "modified", b).ct
    best_beta, best_ct = None, -math.inf
    for lo, hi in intervals:
        candidates = [lo, hi]
        if hi > lo:
            res = minimize_scalar(lambda b: -ct(b), bounds=(lo, hi), method="bounded", options={"xatol": 1e-7})
            candidates.append(float(res.x))
        for b in candidates:
            if not _feasible(_margins(problem, b, limits)):
                continue  # a refined boundary can fall a hair outside
            value = ct(b)
            if value > best_ct:
                best_beta, best_ct = b, value
    if best_beta is None:
        return Baseline(None, None, None)
    return Baseline(best_beta, problem.motion.kinematics, evaluate(problem, "modified", best_beta))


def best_beta(problem: Problem, limits: Limits) -> Baseline:
    """Best feasible modified(beta) profile for ``limits`` in the problem's mode.

    In ``free`` mode the pitch-harmonic and heave-harmonic families are both searched
    (with |h| <= h0) and the better one is returned.
    """
    if problem.motion.kinematics != "free":
        return best_beta_in_mode(problem, limits)
    found = [best_beta_in_mode(problem.replace(kinematics=m), limits) for m in ("pitch-harmonic", "heave-harmonic")]
    found = [b for b in found if b.beta is not None]
    return max(found, key=lambda b: b.ct) if found else Baseline(None, None, None)
