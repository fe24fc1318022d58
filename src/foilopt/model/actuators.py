"""What the actuators see: force, torque and power of the heave and pitch drives, whole span, SI.

The fluid loads of :mod:`foilopt.model.forces` are per unit span; the drives move the whole
foil (span ``s``) and their own moving parts. Newton for the heaving mass ``m`` (foil plus
carriage, ``[foil] mass``) and the pitching inertia ``I`` about the pivot (``[foil] inertia``):

    m hddot     = F_h + s L - W    ->  F_h = m hddot     - s L + W
    I thetaddot = Q   + s M        ->  Q   = I thetaddot - s M

with ``L`` the fluid's lateral force (+y) and ``M`` its moment about the pivot (nose-up
positive), per unit span, and ``W`` the static load along -y the heave drive holds
(``[foil] heave_weight``: the moving parts' weight less their buoyancy, (m - rho V) g, on a
vertical heave axis with +y up; 0 on a horizontal one or where a counterweight or spring carries
it). ``F_h`` (N, +y) and ``Q`` (N m, nose-up) are what the actuators apply to the foil. Their
powers are ``F_h hdot`` and ``Q thetadot`` (W): positive when the drive does work on the foil,
negative when the foil drives it back (a drive absorbs that in a braking resistor or regenerates
it; the power limits bound the positive side only). Over a cycle the inertial parts and the
weight's (``W hdot``, h periodic) average to zero, so the mean powers add up to the power the
foil puts into the fluid, ``s * power``; the weight moves the force's and the powers' peaks.

Assumption: the pitching parts' centre of mass is on the pivot (no coupling of the heave
acceleration into the torque, m_p x_cg hddot, nor of the weight).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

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
    weight : float
        Static load W along -y the heave drive holds (N; 0: none).
    """

    mass: float
    inertia: float
    span: float
    weight: float = 0.0

    @classmethod
    def of(cls, problem) -> Drive:
        """The drive of a problem's ``[foil]`` section."""
        f = problem.foil
        return cls(mass=f.mass, inertia=f.inertia, span=f.span, weight=f.heave_weight)

    def heave_force(self, hddot, lateral):
        """Force of the heave actuator on the foil, +y (N); ``lateral`` per unit span (N/m)."""
        return self.mass * hddot - self.span * lateral + self.weight

    def pitch_torque(self, thetaddot, moment):
        """Torque of the pitch actuator on the foil, nose-up (N m); ``moment`` per unit span (N m/m)."""
        return self.inertia * thetaddot - self.span * moment


def actuator_columns(drive: Drive, traj: pd.DataFrame | dict) -> dict[str, np.ndarray]:
    """``heave_force, pitch_torque, heave_power, pitch_power`` (N, N m, W, W) at the trajectory's samples."""
    force = drive.heave_force(np.asarray(traj["hddot"]), np.asarray(traj["lateral"]))
    torque = drive.pitch_torque(np.asarray(traj["thetaddot"]), np.asarray(traj["moment"]))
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
