"""What the actuators see: force, torque and power of the heave and pitch drives, whole span, SI.

The fluid loads of :mod:`foilopt.model.forces` are per unit span; the drives move the whole
foil (span ``s``) and their own moving parts. Newton and Euler for the heaving mass ``m`` (foil
plus carriage, ``[foil] mass``) and the pitching parts, of inertia ``I`` about the pivot
(``[foil] inertia``) and static moment ``S = m_p x_cg`` (``[foil] static_moment``: their mass
times their centre of mass's distance aft of the pivot along the chord), the pivot at height h:

    F_h = m hddot - S (thetaddot cos(theta) - thetadot^2 sin(theta)) - s L + W
    Q   = I thetaddot - S hddot cos(theta)                           - s M - G cos(theta)

with ``L`` the fluid's lateral force (+y) and ``M`` its moment about the pivot (nose-up
positive), per unit span. ``W`` (``[foil] heave_weight``, N) is the static load along -y the
heave drive holds and ``G`` (``[foil] weight_moment``, N m) the weight's moment about the pivot
at theta = 0, nose-up: on a vertical heave axis with +y up, (m - rho V) g and
(m_p x_cg - rho V_p x_b) g (weight less buoyancy; x_b the pitching parts' centre of buoyancy aft
of the pivot); 0 on a horizontal axis or where a counterweight carries them (a counterweight adds to m,
and to I and S if it pitches). The centre of mass
aft of the pivot (S > 0) lags behind a heave acceleration: an upward hddot turns the foil
nose-up, and the pitch drive holds ``-S hddot cos(theta)``; a nose-up thetaddot lowers it, and
the heave drive holds that too. ``F_h`` (N, +y) and ``Q`` (N m, nose-up) are what the actuators
apply to the foil. Their powers are ``F_h hdot`` and ``Q thetadot`` (W): positive when the drive
does work on the foil, negative when the foil drives it back (a drive absorbs that in a braking
resistor or regenerates it; the power limits bound the positive side only). Everything but the
fluid's parts is the time derivative of the moving parts' kinetic and potential energy, periodic
over a cycle: so the two drives' mean powers add up to the power the foil puts into the fluid,
``s * power``, whatever m, I, S, W and G are. They move the loads' and powers' peaks, and S moves
mean power from one drive to the other (only the sum of its two terms is a derivative).

Assumptions: the pitching parts' centre of mass is on the chord line (an offset normal to it
would add terms in thetaddot sin(theta) and thetadot^2 cos(theta)), and W and G are constant (a
spring's force varies with h: it is not a weight).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from foilopt.model.backend import cos, sin

#: The ``[foil]`` keys of the moving parts, which :class:`Drive` takes by the same names (with the span).
DRIVE_KEYS: tuple[str, ...] = ("mass", "inertia", "static_moment", "heave_weight", "weight_moment")
#: Trajectory columns added by :func:`actuator_columns`, with their units.
ACTUATOR_UNITS: dict[str, str] = {
    "heave_force": "N",
    "pitch_torque": "N m",
    "heave_power": "W",
    "pitch_power": "W",
}
#: The actuator loads a problem may limit (``[limits]`` keys of the same names), in this order.
LOADS: tuple[str, ...] = tuple(ACTUATOR_UNITS)
#: Units of every trajectory column (the fluid loads per unit span).
TRAJECTORY_UNITS: dict[str, str] = {
    "t": "s", "h": "m", "hdot": "m/s", "hddot": "m/s^2", "theta": "rad", "thetadot": "rad/s",
    "thetaddot": "rad/s^2", "alpha": "rad", "thrust": "N/m", "lateral": "N/m", "moment": "N m/m", "power": "W/m",
    **ACTUATOR_UNITS,
}  # fmt: skip


@dataclass(frozen=True)
class Drive:
    """The moving parts the actuators carry, and the span they move.

    Attributes
    ----------
    mass : float
        Heaving mass m: foil plus carriage (kg).
    inertia : float
        Pitching inertia I about the pivot (kg m^2).
    span : float
        Span s of the foil (m).
    static_moment : float
        Static moment S = m_p x_cg of the pitching parts about the pivot, aft positive (kg m).
    heave_weight : float
        Static load W along -y the heave drive holds (N; 0: none).
    weight_moment : float
        The weight's moment G about the pivot at theta = 0, nose-up (N m; 0: none).
    """

    mass: float
    inertia: float
    span: float
    static_moment: float = 0.0
    heave_weight: float = 0.0
    weight_moment: float = 0.0

    @classmethod
    def of(cls, problem) -> Drive:
        """The drive of a problem's ``[foil]`` section."""
        f = problem.foil
        return cls(span=f.span, **{k: getattr(f, k) for k in DRIVE_KEYS})

    def heave_force(self, lateral, *, hddot, theta, thetadot, thetaddot):
        """Force of the heave actuator on the foil, +y (N); ``lateral`` per unit span (N/m), the
        states SI. Every state by name: the pitch's matter with a static moment, and a call that
        left one out would drop the coupling silently. NumPy arrays or CasADi symbols."""
        force = self.mass * hddot - self.span * lateral + self.heave_weight
        if self.static_moment:  # the pitching parts' centre of mass off the pivot: its own heave
            force = force - self.static_moment * (thetaddot * cos(theta) - thetadot**2 * sin(theta))
        return force

    def pitch_torque(self, moment, *, hddot, theta, thetaddot):
        """Torque of the pitch actuator on the foil, nose-up (N m); ``moment`` per unit span (N m/m),
        the states SI and by name (theta and hddot matter with a static or a weight moment)."""
        torque = self.inertia * thetaddot - self.span * moment
        if self.static_moment:
            torque = torque - self.static_moment * hddot * cos(theta)
        if self.weight_moment:
            torque = torque - self.weight_moment * cos(theta)
        return torque


def actuator_columns(drive: Drive, traj: pd.DataFrame | dict) -> dict[str, np.ndarray]:
    """``heave_force, pitch_torque, heave_power, pitch_power`` (N, N m, W, W) at the trajectory's samples."""
    theta, thetadot, thetaddot, hddot = (np.asarray(traj[k]) for k in ("theta", "thetadot", "thetaddot", "hddot"))
    force = drive.heave_force(np.asarray(traj["lateral"]), hddot=hddot, theta=theta, thetadot=thetadot,
                              thetaddot=thetaddot)  # fmt: skip
    torque = drive.pitch_torque(np.asarray(traj["moment"]), hddot=hddot, theta=theta, thetaddot=thetaddot)
    return {
        "heave_force": force,
        "pitch_torque": torque,
        "heave_power": force * np.asarray(traj["hdot"]),
        "pitch_power": torque * np.asarray(traj["thetadot"]),
    }


def actuator_summary(drive: Drive, traj: pd.DataFrame) -> dict[str, float]:
    """Peaks and cycle means of the actuator loads of one cycle on a uniform grid (a trajectory
    with the actuator columns, as every trajectory of foilopt has).

    Returns
    -------
    dict
        ``peak_heave_force`` (N), ``peak_pitch_torque`` (N m): largest magnitudes;
        ``peak_heave_power``, ``peak_pitch_power`` (W): largest positive power (0 if never
        positive); ``mean_heave_power``, ``mean_pitch_power``, ``mean_power`` (W): cycle means
        (their sum the power into the fluid); ``mean_thrust`` (N): the whole span's mean thrust.
        Peaks are the largest samples of the grid (the NLP's limits are checked on a finer,
        closed grid).
    """
    heave, pitch = np.asarray(traj["heave_power"]), np.asarray(traj["pitch_power"])
    return {
        **{f"peak_{name}": value for name, value in load_peaks_of(traj).items()},
        "mean_heave_power": float(np.mean(heave)),
        "mean_pitch_power": float(np.mean(pitch)),
        "mean_power": float(np.mean(heave + pitch)),
        "mean_thrust": float(np.mean(traj["thrust"]) * drive.span),
    }


def load_peaks_of(traj: pd.DataFrame | dict, axis: int | None = None) -> dict[str, Any]:
    """What each load limit bounds, at its largest over a trajectory's samples: |force| (N),
    |torque| (N m) and the delivered powers (W; 0 if never positive). Floats; with ``axis``,
    arrays of the peaks along that axis of 2-D columns (one cycle per row)."""
    peaks = {
        "heave_force": np.max(np.abs(traj["heave_force"]), axis=axis),
        "pitch_torque": np.max(np.abs(traj["pitch_torque"]), axis=axis),
        "heave_power": np.maximum(np.max(traj["heave_power"], axis=axis), 0.0),
        "pitch_power": np.maximum(np.max(traj["pitch_power"], axis=axis), 0.0),
    }
    return {k: (float(v) if axis is None else v) for k, v in peaks.items()}


#: Units of :func:`actuator_summary`'s figures.
SUMMARY_UNITS: dict[str, str] = {
    "peak_heave_force": "N", "peak_pitch_torque": "N m", "peak_heave_power": "W", "peak_pitch_power": "W",
    "mean_heave_power": "W", "mean_pitch_power": "W", "mean_power": "W", "mean_thrust": "N",
}  # fmt: skip
