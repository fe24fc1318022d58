"""What a drive with too little acceleration delivers: a saturating servo following one channel.

An optimum at an acceleration limit rides it for much of its cycle (``solve`` prints how long).
A drive that can give a little less than the limit cannot follow it there: it falls behind, and
its loop pulls it back once the setpoints ask for less. :func:`saturated` gives the periodic
cycle such a drive settles to:

    x'' = clip(xr'' + wn^2 (xr - x) + 2 zeta wn (xr' - x'), -cap, cap)

the setpoints' acceleration fed forward, a PD loop of natural frequency ``wn`` (rad/s) and
damping ``zeta`` on the tracking error, and the total acceleration clipped at the drive's
``cap``. Below the cap the error obeys a stable homogeneous equation and decays: the drive then
delivers the setpoints. The loop is a model of a typical motion controller, not of any one rig.
"""

from __future__ import annotations

import math

import numpy as np

#: Sub-steps per sample of the cycle, and at least this many per loop time constant 1/wn.
_SUBSTEPS, _PER_TIME_CONSTANT = 8, 20
_MAX_CYCLES, _SETTLED = 200, 1e-10


class DriveLost(ValueError):
    """A capped drive that does not settle to a periodic cycle: it cannot follow the setpoints."""


def saturated(
    t: np.ndarray,
    x: np.ndarray,
    xdot: np.ndarray,
    xddot: np.ndarray,
    period: float,
    cap: float,
    bandwidth: float,
    damping: float = 1.0,
    what: str = "drive",
    unit: str = "/s^2",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The periodic cycle a saturating drive delivers for one channel's setpoints.

    Parameters
    ----------
    t : ndarray
        Sample times of one cycle, uniform (s).
    x, xdot, xddot : ndarray
        The setpoints at ``t``: position (m or rad), rate (/s), acceleration (/s^2).
    period : float
        The cycle's period (s).
    cap : float
        The largest acceleration the drive delivers (the channel's unit /s^2), > 0.
    bandwidth : float
        The loop's natural frequency (Hz), > 0.
    damping : float
        The loop's damping ratio (-), 1 for critical damping.
    what, unit : str
        The drive's name and the cap's unit, as an error names them.

    Returns
    -------
    x, xdot, xddot : ndarray
        The delivered cycle at ``t``.
    saturated_share : float
        The share of the cycle (-) the drive spends at its cap.

    Raises
    ------
    ValueError
        A cap or bandwidth not a positive number, a grid that is not uniform, or a drive that does
        not settle to a periodic cycle within 200 cycles (:class:`DriveLost`).
    """
    for name, value in (("cap", cap), ("bandwidth", bandwidth), ("damping", damping)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not (0 < value < math.inf):
            raise ValueError(f"{what}: {name} = {value!r}: expected a positive number")
    t = np.asarray(t, dtype=float)
    dt_sample = period / t.size
    if t.size < 2 or not np.allclose(np.diff(t), dt_sample, rtol=1e-9, atol=0.0):
        raise ValueError(f"the setpoints' times are not {t.size} uniform samples of a {period:.6g} s cycle")
    wn = 2 * math.pi * bandwidth
    k = max(_SUBSTEPS, math.ceil(dt_sample * wn * _PER_TIME_CONSTANT))
    dt = dt_sample / k
    # The loop is integrated in its tracking error e = x - xr, so that a drive below its cap keeps
    # e = 0 exactly (its setpoints, however they are sampled); only the feed-forward acceleration
    # is needed between samples: periodic linear interpolation.
    fine = t[0] + dt * np.arange(t.size * k)
    ar = np.interp(fine, t, np.asarray(xddot, dtype=float), period=period)
    kp, kd = wn * wn, 2.0 * damping * wn
    e, edot = 0.0, 0.0
    scale = max(float(np.ptp(x)), float(np.ptp(xdot)) * period, 1e-300)
    for _ in range(_MAX_CYCLES):
        start = (e, edot)
        e, edot, (es, edots, eddots), at_cap = _one_cycle(e, edot, ar, kp, kd, cap, dt)
        if abs(e - start[0]) <= _SETTLED * scale and abs(edot - start[1]) * period <= _SETTLED * scale:
            return x + es[::k], xdot + edots[::k], xddot + eddots[::k], at_cap
    raise DriveLost(f"a {what} capped at {cap:.6g} {unit} with a {bandwidth:.6g} Hz loop does not settle to a "
                     f"periodic cycle within {_MAX_CYCLES} cycles: it loses the setpoints (their peak "
                     f"{float(np.max(np.abs(xddot))):.6g} {unit})")  # fmt: skip


def _one_cycle(e, edot, ar, kp, kd, cap, dt):
    """One cycle of the loop's tracking error by semi-implicit Euler, from ``(e, edot)``: the end
    state; the error, its rate and its acceleration at each sub-step's start; the share at the cap."""
    n = ar.size
    es, edots, eddots = np.empty(n), np.empty(n), np.empty(n)
    hits = 0
    for i in range(n):
        a = ar[i] - kp * e - kd * edot  # the drive's acceleration command
        if a > cap:
            a, hits = cap, hits + 1
        elif a < -cap:
            a, hits = -cap, hits + 1
        es[i], edots[i], eddots[i] = e, edot, a - ar[i]
        edot += eddots[i] * dt
        e += edot * dt
    return e, edot, (es, edots, eddots), hits / n
