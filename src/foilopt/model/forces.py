"""Quasi-steady forces on a heaving and pitching foil (MODEL.md section 4).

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


def loads(fc: FoilConstants, theta, thetadot, thetaddot, hdot, hddot) -> Loads:
    """Thrust, lateral force, pitching moment and input power at one instant.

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
    U, rho, c, x0 = fc.speed, fc.density, fc.chord, fc.pivot
    st, ct = bk.sin(theta), bk.cos(theta)

    vt = U * ct + hdot * st
    vn_base = U * st - hdot * ct
    vn_quarter = vn_base + (0.25 - x0) * c * thetadot
    vn_three_quarter = vn_base + (0.75 - x0) * c * thetadot

    alpha_e = bk.arctan2(vn_three_quarter, vt)
    v2 = vt**2 + vn_quarter**2
    w_abs = bk.sqrt(v2)
    lift = 0.5 * rho * c * v2 * pi * bk.sin(2 * alpha_e) * fc.lift_factor
    drag = 0.5 * rho * c * (fc.cd_friction * vt**2 + fc.cd_crossflow * vn_quarter**2)
    # Added mass: (rho pi c^2/4) times d/dt of the mid-chord normal velocity.
    m_a = rho * pi * c**2 / 4
    n_added = m_a * (U * thetadot * ct - hddot * ct + hdot * thetadot * st + (0.5 - x0) * c * thetaddot)

    # Relative flow at the quarter chord in the lab frame.
    wx = vt * ct + vn_quarter * st
    wy = -vt * st + vn_quarter * ct

    thrust = -(lift * (-wy) / w_abs + drag * wx / w_abs + n_added * st)
    lateral = lift * wx / w_abs + drag * wy / w_abs + n_added * ct
    moment = (
        (x0 - 0.25) * c * (lift * vt + drag * vn_quarter) / w_abs
        + (x0 - 0.5) * c * n_added
        - (rho * pi * c**4 / 128) * thetaddot
    )
    power = -(lateral * hdot + moment * thetadot)
    return Loads(thrust=thrust, lateral=lateral, moment=moment, power=power)
