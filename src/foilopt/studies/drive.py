"""What a drive with too little acceleration delivers: a saturating servo following one channel.

An optimum at an acceleration limit rides it for much of its cycle (``solve`` prints how long).
A drive that can give a little less than the limit cannot follow it there: it falls behind, and
its loop pulls it back once the setpoints ask for less. :func:`saturated` gives the periodic
cycle such a drive settles to:

    x'' = clip(xr'' + wn^2 (xr - x) + 2 zeta wn (xr' - x'), -cap, cap)

the setpoints' acceleration fed forward, a PD loop of natural frequency ``wn`` (rad/s) and
damping ``zeta`` on the tracking error, and the total acceleration clipped at the drive's
``cap``. Below the cap the error obeys a stable homogeneous equation and decays: the drive then
delivers the setpoints. The loop is a model of a typical motion controller, not of any one rig:
a drive that scales or slows its trajectory to fit its cap behaves otherwise, and the result
depends on the loop's bandwidth (a stiffer loop catches up harder after saturating).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

#: Sub-steps per sample of the cycle, and at least this many per loop time constant 1/wn.
_SUBSTEPS, _PER_TIME_CONSTANT = 8, 20
#: Cycles run at most to settle, and the change of the start state that is settled (position
#: over the stroke, rate over its peak). A loop that never settles costs the most: about 10 s a
#: channel and a cycle at 100 Hz.
MAX_CYCLES, _SETTLED = 200, 1e-10
#: A capped drive's loop natural frequency where none is given (Hz).
DEFAULT_BANDWIDTH = 10.0
_UNITS = {"heave": "m/s^2", "pitch": "rad/s^2"}


@dataclass(frozen=True)
class DriveLoop:
    """The heave and pitch drives' acceleration caps and their loop (one bandwidth for both).

    Attributes
    ----------
    heave_accel_cap : float or None
        The largest heave acceleration the heave drive delivers (m/s^2); None: the heave follows
        its commands.
    pitch_accel_cap : float or None
        The same for the pitch drive (rad/s^2).
    bandwidth : float
        The loops' natural frequency (Hz), critically damped.
    """

    heave_accel_cap: float | None = None
    pitch_accel_cap: float | None = None
    bandwidth: float = DEFAULT_BANDWIDTH

    @classmethod
    def checked(
        cls,
        heave_accel_cap: float | None = None,
        pitch_accel_cap: float | None = None,
        drive_bandwidth: float | None = None,
    ) -> DriveLoop | None:
        """The drives as given (None where neither channel is capped), or one ``ValueError``
        naming a cap or a bandwidth that is not a positive number, or a bandwidth without a cap."""
        given = {"heave_accel_cap": heave_accel_cap, "pitch_accel_cap": pitch_accel_cap,
                 "drive_bandwidth": drive_bandwidth}  # fmt: skip
        for key, value in given.items():
            if value is not None and not _positive(value):
                raise ValueError(f"{key} = {value!r}: expected a positive number ({UNITS[key]})")
        if heave_accel_cap is None and pitch_accel_cap is None:
            if drive_bandwidth is not None:
                raise ValueError(f"drive_bandwidth = {drive_bandwidth!r}: expected with heave_accel_cap or "
                                 "pitch_accel_cap (it is the capped drives' loop)")  # fmt: skip
            return None
        caps = [None if v is None else float(v) for v in (heave_accel_cap, pitch_accel_cap)]
        return cls(*caps, DEFAULT_BANDWIDTH if drive_bandwidth is None else float(drive_bandwidth))

    def caps(self) -> dict[str, float]:
        """The capped channels' caps by channel name (``"heave"``, ``"pitch"``)."""
        return {k: v for k, v in (("heave", self.heave_accel_cap), ("pitch", self.pitch_accel_cap)) if v is not None}

    def describe(self) -> str:
        """The drives in words: ``a heave drive capped at 2.88 m/s^2 (10 Hz loop)``."""
        caps = [f"a {name} drive capped at {cap:.4g} {_UNITS[name]}" for name, cap in self.caps().items()]
        return f"{' and '.join(caps)} ({self.bandwidth:.3g} Hz loop{'s' if len(caps) > 1 else ''})"

    def as_dict(self) -> dict[str, float | None]:
        """The caps and the bandwidth used, for a results file (with :data:`UNITS`)."""
        return {"heave_accel_cap": self.heave_accel_cap, "pitch_accel_cap": self.pitch_accel_cap,
                "drive_bandwidth": self.bandwidth}  # fmt: skip


#: The units of :meth:`DriveLoop.as_dict`'s keys.
UNITS = {**{f"{name}_accel_cap": unit for name, unit in _UNITS.items()}, "drive_bandwidth": "Hz"}


def _positive(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, numbers.Real) and 0 < value < math.inf


@dataclass(frozen=True)
class Delivered:
    """One channel's cycle as a capped drive delivers it, on the setpoints' sample times.

    Attributes
    ----------
    x, xdot, xddot : ndarray
        Position (m or rad), rate (/s) and acceleration (/s^2; the drive's at each sample).
    at_cap : float
        The share of the cycle the drive spends at its cap (-).
    periodic_change : float
        How far the last cycle run is from repeating: the change of its start state, position
        over the stroke and rate over its peak, the larger (-; under 1e-10 where it settled,
        larger for an orbit that alternates between cycles or drifts).
    """

    x: np.ndarray
    xdot: np.ndarray
    xddot: np.ndarray
    at_cap: float
    periodic_change: float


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
) -> Delivered:
    """The cycle a saturating drive settles to for one channel's setpoints.

    Parameters
    ----------
    t : ndarray
        Sample times of one cycle, uniform (s).
    x, xdot, xddot : ndarray
        The setpoints at ``t``: position (m or rad), rate (/s), acceleration (/s^2). The
        acceleration between samples is read by periodic linear interpolation.
    period : float
        The cycle's period (s).
    cap : float
        The largest acceleration the drive delivers (the channel's unit /s^2), > 0.
    bandwidth : float
        The loop's natural frequency (Hz), > 0.
    damping : float
        The loop's damping ratio (-), 1 for critical damping.
    what : str
        The drive's name, as an error names it.

    Returns
    -------
    Delivered
        The last of up to :data:`MAX_CYCLES` cycles run from the setpoints' start (the first,
        where the drive never reaches its cap), and how far it is from repeating.

    Raises
    ------
    ValueError
        A cap, bandwidth or damping not a positive number, or a grid that is not uniform.
    """
    for name, value in (("cap", cap), ("bandwidth", bandwidth), ("damping", damping)):
        if not _positive(value):
            raise ValueError(f"{what}: {name} = {value!r}: expected a positive number")
    t = np.asarray(t, dtype=float)
    if t.size < 2 or not np.allclose(np.diff(t), period / t.size, rtol=1e-9, atol=0.0):
        raise ValueError(f"the setpoints' times are not {t.size} uniform samples of a {period:.6g} s cycle")
    dt_sample = period / t.size
    wn = 2 * math.pi * float(bandwidth)
    k = max(_SUBSTEPS, math.ceil(dt_sample * wn * _PER_TIME_CONSTANT))
    dt = dt_sample / k
    # The loop is integrated in its tracking error e = x - xr, so that a drive below its cap keeps
    # e = 0 exactly (its setpoints, however they are sampled); only the feed-forward acceleration
    # is needed between samples.
    fine = t[0] + dt * np.arange(t.size * k)
    ar = np.interp(fine, t, np.asarray(xddot, dtype=float), period=period)
    kp, kd = wn * wn, 2.0 * float(damping) * wn
    stroke, rate = max(float(np.ptp(x)), 1e-300), max(float(np.max(np.abs(xdot))), 1e-300)
    e = edot = 0.0
    for _ in range(MAX_CYCLES):
        start = (e, edot)
        e, edot, (es, edots, eddots), at_cap = _one_cycle(e, edot, ar, kp, kd, float(cap), dt)
        change = max(abs(e - start[0]) / stroke, abs(edot - start[1]) / rate)
        if change <= _SETTLED:
            break
    return Delivered(x + es[::k], xdot + edots[::k], xddot + eddots[::k], at_cap, change)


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
