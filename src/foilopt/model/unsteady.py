"""An unsteady thin-airfoil force model that carries the circulatory lag of any motion
(docs/model.md section 5).

The quasi-steady model (:mod:`foilopt.model.forces`) applies one lift factor F(k), taken at
the fundamental frequency, to every harmonic of a motion and has no lag at all: an optimiser
exploits exactly that with late, fast alpha transitions. Here the circulation follows the
motion through Wagner's indicial response, in R. T. Jones' two-state approximation
(NACA Report 681, 1940),

    phi(s) = 1 - A1 exp(-b1 s) - A2 exp(-b2 s),  A1 = 0.165, b1 = 0.0455, A2 = 0.335, b2 = 0.3,

with s = U t / b the distance travelled in semichords b = c/2. As a state-space model driven by
the three-quarter-chord normal velocity ``w = vn(3/4)`` of the actual motion,

    z_i' = -lambda_i z_i + w,   lambda_i = b_i U / b,
    w_eff = (1 - A1 - A2) w + A1 lambda_1 z_1 + A2 lambda_2 z_2,

(steady state: w_eff = w; harmonic motion: w_eff = C_J(k) w, Jones' fit of Theodorsen's C(k)).
With it, per unit span (the linear theory of Theodorsen 1935 and Garrick 1936, written with
the large-angle kinematics of docs/model.md section 4):

- circulatory normal force ``N_c = pi rho c vt w_eff`` at the quarter chord, along the chord
  normal e_n (``2 pi rho U b C(k) Q`` in Theodorsen's notation);
- leading-edge suction ``S = pi rho c (w_eff - c thetadot / 4)^2`` along the chord towards the
  leading edge: Garrick's ``(pi rho b / 2)(2 C(k) Q - b alphadot)^2`` with w_eff in place of
  C(k) Q (the leading-edge singularity of thin-airfoil theory, ``pi rho c U^2 A0^2``);
- the non-circulatory forces of the same theory: the added-mass normal force of section 4 at
  mid-chord, its moment, and Theodorsen's non-circulatory pitch-damping moment
  ``-(pi/2) rho b^3 vt thetadot``, which section 4 leaves out;
- the drag of section 4 (friction and cross-flow), unchanged.

Written over :mod:`foilopt.model.backend`, so the same functions serve NumPy and the CasADi NLP.
Its limits: linear lift and full leading-edge suction at any angle (no leading-edge separation:
keep the effective angle moderate, ``[limits] alpha_eff_max_deg``), a planar wake (no wake
deflection), Jones' fit of C(k) (within 2.1% in magnitude and 1.3 deg in phase of Theodorsen's
function for k <= 3: the thrust, which goes with the square of its modulus, up to 4% low). The panel method
(:mod:`foilopt.model.panel`) is the arbiter; the experiments are the judge.
"""

from __future__ import annotations

from math import pi

import numpy as np

from foilopt.model.forces import FoilConstants, Loads, added_mass_force, drag, relative_flow

#: R. T. Jones' approximation of Wagner's function: amplitudes and exponents (per semichord).
JONES_A = (0.165, 0.335)
JONES_B = (0.0455, 0.3)


def lag_rates(fc: FoilConstants) -> tuple[float, float]:
    """The decay rates lambda_i = b_i U / b of the two lag states (1/s)."""
    b = fc.chord / 2
    return tuple(bi * fc.speed / b for bi in JONES_B)  # type: ignore[return-value]


def effective_downwash(w, zeta1, zeta2, w_scale: float):
    """``w_eff`` from the three-quarter-chord normal velocity ``w`` (m/s) and the scaled lag
    states ``zeta_i = lambda_i z_i / w_scale`` (-): ``(1 - A1 - A2) w + w_scale (A1 zeta1 + A2 zeta2)``."""
    a1, a2 = JONES_A
    return (1 - a1 - a2) * w + w_scale * (a1 * zeta1 + a2 * zeta2)


def periodic_lag(t: np.ndarray, w: np.ndarray, period: float, rate: float) -> np.ndarray:
    """The periodic solution of ``z' = -rate z + w`` on a uniform grid, as ``rate z`` (m/s).

    ``w`` is taken piecewise linear between the samples (the grid ``t`` is uniform and covers one
    period, ``t[k+1] - t[k] = period / len(t)``, wrapping round); each step is integrated
    exactly, and the periodic start follows in closed form, so no transient is left.
    """
    w = np.asarray(w, dtype=float)
    n = w.size
    dt = period / n
    e = np.exp(-rate * dt)
    # z_{k+1} = e z_k + p w_k + q w_{k+1}: the exact step for w linear on [t_k, t_k + dt]
    x = rate * dt
    p = (1 - (1 + x) * e) / (rate * x)
    q = (1 - e) / rate - p
    forcing = p * w + q * np.roll(w, -1)
    # from z_0 = 0: y_k = e y_(k-1) + f_k is z_(k+1); then add the periodic start z_0 e^k
    from scipy.signal import lfilter  # here, not at the top: scipy.signal is a third of foilopt's import time

    y = lfilter([1.0], [1.0, -e], forcing)
    z = np.concatenate(([0.0], y[:-1]))
    z0 = y[-1] / (1 - e**n)  # z(T) = z(0)
    return rate * (z + z0 * e ** np.arange(n))


def unsteady_loads(fc: FoilConstants, theta, thetadot, thetaddot, hdot, hddot, w_eff) -> Loads:
    """Thrust, lateral force, pitching moment and input power of the unsteady model at one instant.

    Parameters
    ----------
    fc : FoilConstants
        Flow and foil constants (SI); its ``lift_factor`` is not used (the lag replaces it).
    theta, thetadot, thetaddot : array or CasADi symbol
        Pitch angle (rad), rate (rad/s), acceleration (rad/s^2); nose-up positive.
    hdot, hddot : array or CasADi symbol
        Heave velocity (m/s) and acceleration (m/s^2) of the pivot; +y up.
    w_eff : array or CasADi symbol
        The lagged three-quarter-chord normal velocity (m/s), from :func:`effective_downwash`.

    Returns
    -------
    Loads
        As :func:`foilopt.model.forces.loads`: thrust (N/m, upstream positive), lateral force
        (N/m, +y), moment about the pivot (N m/m, nose-up positive), actuator power (W/m).
    """
    rho, c, x0 = fc.density, fc.chord, fc.pivot
    flow = relative_flow(fc, theta, thetadot, hdot)
    n_circ = pi * rho * c * flow.vt * w_eff
    suction = pi * rho * c * (w_eff - 0.25 * c * thetadot) ** 2
    n_added = added_mass_force(fc, flow, thetadot, thetaddot, hdot, hddot)
    d = drag(fc, flow)
    normal = n_circ + n_added
    thrust = -(normal * flow.sin_t - suction * flow.cos_t + d * flow.wx / flow.w_abs)
    lateral = normal * flow.cos_t + suction * flow.sin_t + d * flow.wy / flow.w_abs
    b = c / 2
    moment = (
        (x0 - 0.25) * c * (n_circ + d * flow.vn_quarter / flow.w_abs)
        + (x0 - 0.5) * c * n_added
        - (rho * pi * c**4 / 128) * thetaddot
        - 0.5 * pi * rho * b**3 * flow.vt * thetadot
    )
    power = -(lateral * hdot + moment * thetadot)
    return Loads(thrust=thrust, lateral=lateral, moment=moment, power=power)


def unsteady_cycle_loads(fc: FoilConstants, t: np.ndarray, st: dict[str, np.ndarray], period: float) -> Loads:
    """The unsteady model's loads over one periodic cycle sampled on a uniform grid (NumPy): the
    lag states solved periodically from the samples' own three-quarter-chord normal velocity."""
    flow = relative_flow(fc, st["theta"], st["thetadot"], st["hdot"])
    w = np.asarray(flow.vn_three_quarter, dtype=float)
    lam1, lam2 = lag_rates(fc)
    w_eff = effective_downwash(w, periodic_lag(t, w, period, lam1), periodic_lag(t, w, period, lam2), 1.0)
    return unsteady_loads(fc, st["theta"], st["thetadot"], st["thetaddot"], st["hdot"], st["hddot"], w_eff)
