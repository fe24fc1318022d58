"""Quasi-steady forces on a heaving and pitching foil (docs/model.md section 4).

Written once over :mod:`foilopt.model.backend`, so every function here takes
NumPy arrays or CasADi symbols alike. All quantities are per unit span, SI.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import pi
from typing import Any

from foilopt.model import backend as bk


@dataclass(frozen=True)
class FoilConstants:
    """The numbers the force model needs, in SI units.

    Attributes
    ----------
    speed : float
        Free-stream speed U (m/s).
    density : float
        Fluid density rho (kg/m^3).
    chord : float
        Chord c (m).
    pivot : float
        Pivot position x0 as a fraction of the chord from the leading edge (-).
    cd_friction : float
        Friction drag coefficient CDF (-).
    cd_crossflow : float
        Cross-flow drag coefficient CDP (-).
    lift_factor : float
        Real Theodorsen factor F(k) applied to the circulatory lift (-).
    """

    speed: float
    density: float
    chord: float
    pivot: float
    cd_friction: float
    cd_crossflow: float
    lift_factor: float

    @property
    def force_scale(self) -> float:
        """0.5 rho U^2 c (N/m): a force per unit span over this is a force coefficient."""
        return 0.5 * self.density * self.speed**2 * self.chord


@dataclass(frozen=True)
class Loads:
    """Instantaneous loads per unit span (N/m, N m/m, W/m)."""

    thrust: Any
    lateral: Any
    moment: Any
    power: Any


@dataclass(frozen=True)
class RelativeFlow:
    """The flow seen by the moving chord (docs/model.md section 4), per instant.

    Attributes
    ----------
    sin_t, cos_t : array or CasADi symbol
        sin(theta), cos(theta) (-).
    vt : array or CasADi symbol
        Chordwise relative velocity (m/s), towards the trailing edge.
    vn_quarter, vn_three_quarter : array or CasADi symbol
        Chord-normal relative velocity at the quarter and three-quarter chord (m/s).
    wx, wy : array or CasADi symbol
        The relative velocity at the quarter chord in the lab frame (m/s).
    v2, w_abs : array or CasADi symbol
        Its squared magnitude (m^2/s^2) and magnitude (m/s).
    """

    sin_t: Any
    cos_t: Any
    vt: Any
    vn_quarter: Any
    vn_three_quarter: Any
    wx: Any
    wy: Any
    v2: Any
    w_abs: Any


def relative_flow(fc: FoilConstants, theta, thetadot, hdot) -> RelativeFlow:
    """The relative flow at the quarter and three-quarter chord of the moving foil.

    Parameters
    ----------
    fc : FoilConstants
        Flow and foil constants (SI).
    theta, thetadot : array or CasADi symbol
        Pitch angle (rad) and rate (rad/s); nose-up positive.
    hdot : array or CasADi symbol
        Heave velocity of the pivot (m/s); +y up.
    """
    U, c, x0 = fc.speed, fc.chord, fc.pivot
    sin_t, cos_t = bk.sin(theta), bk.cos(theta)
    vt = U * cos_t + hdot * sin_t
    vn_base = U * sin_t - hdot * cos_t
    vn_quarter = vn_base + (0.25 - x0) * c * thetadot
    vn_three_quarter = vn_base + (0.75 - x0) * c * thetadot
    wx = vt * cos_t + vn_quarter * sin_t
    wy = -vt * sin_t + vn_quarter * cos_t
    v2 = vt**2 + vn_quarter**2
    return RelativeFlow(sin_t, cos_t, vt, vn_quarter, vn_three_quarter, wx, wy, v2, bk.sqrt(v2))


def effective_angle(flow: RelativeFlow):
    """The effective angle of attack at the three-quarter chord, pitch-rate downwash included (rad)."""
    return bk.arctan2(flow.vn_three_quarter, flow.vt)


def drag(fc: FoilConstants, flow: RelativeFlow):
    """Friction and cross-flow drag along the relative flow at the quarter chord (N/m): the
    drag term every force model of foilopt shares."""
    return 0.5 * fc.density * fc.chord * (fc.cd_friction * flow.vt**2 + fc.cd_crossflow * flow.vn_quarter**2)


def added_mass_force(fc: FoilConstants, flow: RelativeFlow, thetadot, thetaddot, hdot, hddot):
    """The added-mass force normal to the chord, at mid-chord (N/m): (rho pi c^2 / 4) times the
    rate of change of the mid-chord normal velocity."""
    U, c, x0 = fc.speed, fc.chord, fc.pivot
    m_a = fc.density * pi * c**2 / 4
    return m_a * (
        U * thetadot * flow.cos_t - hddot * flow.cos_t + hdot * thetadot * flow.sin_t + (0.5 - x0) * c * thetaddot
    )


def loads(fc: FoilConstants, theta, thetadot, thetaddot, hdot, hddot) -> Loads:
    """Quasi-steady thrust, lateral force, pitching moment and input power at one instant.

    Parameters
    ----------
    fc : FoilConstants
        Flow and foil constants (SI).
    theta, thetadot, thetaddot : array or CasADi symbol
        Pitch angle (rad), rate (rad/s), acceleration (rad/s^2); nose-up positive.
    hdot, hddot : array or CasADi symbol
        Heave velocity (m/s) and acceleration (m/s^2) of the pivot; +y up.

    Returns
    -------
    Loads
        ``thrust`` (N/m, upstream positive), ``lateral`` (N/m, +y),
        ``moment`` about the pivot (N m/m, nose-up positive) and ``power``
        delivered by the actuators (W/m).
    """
    rho, c, x0 = fc.density, fc.chord, fc.pivot
    flow = relative_flow(fc, theta, thetadot, hdot)
    lift = 0.5 * rho * c * flow.v2 * pi * bk.sin(2 * effective_angle(flow)) * fc.lift_factor
    d = drag(fc, flow)
    n_added = added_mass_force(fc, flow, thetadot, thetaddot, hdot, hddot)
    w_abs, wx, wy, vt, vn_q = flow.w_abs, flow.wx, flow.wy, flow.vt, flow.vn_quarter
    thrust = -(lift * (-wy) / w_abs + d * wx / w_abs + n_added * flow.sin_t)
    lateral = lift * wx / w_abs + d * wy / w_abs + n_added * flow.cos_t
    moment = (
        (x0 - 0.25) * c * (lift * vt + d * vn_q) / w_abs
        + (x0 - 0.5) * c * n_added
        - (rho * pi * c**4 / 128) * thetaddot
    )
    power = -(lateral * hdot + moment * thetadot)
    return Loads(thrust=thrust, lateral=lateral, moment=moment, power=power)
