"""Quality checks run on every solution (awebox-style): limits between the nodes, CT by the
NumPy path, on a uniform grid at least 20 times finer than the mesh."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from foilopt.model.evaluate import cycle_means
from foilopt.ocp.build import CycleNLP
from foilopt.ocp.limits import Limits

#: A path limit holds when its largest excess on the dense grid is below this, relative to the limit.
LIMIT_TOL = 1e-7
#: The NLP's CT and the NumPy recomputation must agree to this, relative to the mean |CT(t)|.
CT_TOL = 1e-4

# Which sampled quantity each limit bounds.
LIMIT_KEYS = {
    "alpha": "alpha",
    "heave_accel": "hddot",
    "pitch_accel": "thetaddot",
    "heave_rate": "hdot",
    "pitch_rate": "thetadot",
    "heave_amplitude": "h",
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


def continuous_excess(nlp: CycleNLP, w: np.ndarray, limits: Limits, per_interval: int) -> dict[str, float]:
    """Excess of each path limit over its value (SI; <= 0 when it holds), from the continuous
    peak on each mesh interval (closed intervals sampled at ``per_interval + 1`` points)."""
    _, st = nlp.dense(w, per_interval, closed=True)
    out = {}
    for name, value in limit_values(nlp, limits).items():
        key = LIMIT_KEYS[name]
        out[name] = refined_peaks(st[key].reshape(nlp.N, -1)) - value
    return out


@dataclass
class Verification:
    """What the dense-grid check found.

    Attributes
    ----------
    max_violation : dict
        Largest excess of each limit over its value on the dense grid (SI, rad for alpha;
        0 where it holds everywhere).
    limits_hold : bool
        Every excess below ``LIMIT_TOL`` times its limit.
    ct_dense, cp_dense : float
        CT and CP recomputed by the NumPy evaluation path on the dense grid (-).
    ct_nlp : float
        CT of the NLP's own quadrature (-).
    ct_agrees : bool
        ``|ct_dense - ct_nlp| < CT_TOL`` times the cycle mean of the instantaneous |CT(t)|
        (which is ``|ct_nlp|`` where the thrust keeps its sign).
    trajectory : DataFrame
        The dense-grid trajectory (columns of :data:`foilopt.model.evaluate.TRAJECTORY_COLUMNS`).
    """

    max_violation: dict[str, float]
    limits_hold: bool
    ct_dense: float
    cp_dense: float
    ct_nlp: float
    ct_agrees: bool
    peaks: dict[str, float]
    trajectory: pd.DataFrame

    @property
    def passed(self) -> bool:
        return self.limits_hold and self.ct_agrees

    def reason(self) -> str:
        """Why the check failed (empty when it passed)."""
        bad = [f"{k} exceeded by {v:.3g}" for k, v in self.max_violation.items() if v > 0 and not self.limits_hold]
        if not self.ct_agrees:
            bad.append(f"dense-grid CT {self.ct_dense:.6g} differs from the NLP's {self.ct_nlp:.6g}")
        return "; ".join(bad)


def verify(nlp: CycleNLP, w: np.ndarray, limits: Limits) -> Verification:
    """Check a solution on the uniform midpoint grid of ``verify_factor`` cells per interval."""
    problem = nlp.problem
    t, st = nlp.dense(w, problem.solver.verify_factor)
    ct, cp, _, traj = cycle_means(problem, t, st)
    ct_nlp, _ = nlp.ct_cp(w)
    values = limit_values(nlp, limits)
    violation, hold = {}, True
    for name, value in values.items():
        excess = float(np.max(np.abs(st[LIMIT_KEYS[name]]))) - value
        violation[name] = max(excess, 0.0)
        hold &= excess <= LIMIT_TOL * value
    peaks = {
        "heave_accel": float(np.max(np.abs(st["hddot"]))),
        "pitch_accel": float(np.max(np.abs(st["thetaddot"]))),
        "heave_amplitude": float(np.max(np.abs(st["h"]))),
        "alpha": float(np.max(np.abs(st["alpha"]))),
    }
    # Relative to the cycle mean of |CT(t)|, the size of what the quadratures integrate: a
    # quadrature error is a fraction of that, and a mean CT near zero would make a plain
    # relative difference meaningless. Where the thrust keeps its sign this is |CT| itself.
    scale = float(np.mean(np.abs(traj.thrust))) / nlp.fc.force_scale
    agrees = abs(ct - ct_nlp) < CT_TOL * scale if scale > 0 else ct == ct_nlp
    return Verification(violation, hold, ct, cp, ct_nlp, agrees, peaks, traj)


__all__ = ["CT_TOL", "LIMIT_TOL", "Verification", "continuous_excess", "verify"]
