"""Exact classical results of linear unsteady thin-airfoil theory.

Reference values for the panel method (:mod:`foilopt.model.panel`) and for the rest of the
project: Wagner's indicial lift function computed exactly from Theodorsen's function,
Theodorsen's complex lift and moment for harmonic heave and pitch about a pivot, and Garrick's
mean thrust and power for harmonic plunge.

Conventions are those of docs/model.md section 1: heave ``h`` of the pivot +y up, pitch ``theta``
nose-up positive, pivot at ``x0*c`` behind the leading edge, lift +y, moment about the pivot
nose-up positive, thrust upstream positive. Linear theory: a flat plate, small amplitudes, a
flat wake convected at the free stream ``U``. The classical texts use the semichord ``b = c/2``,
the pivot position ``a = 2*x0 - 1`` in semichords aft of mid-chord, a heave ``h_T`` positive
*down*, and the reduced frequency ``k = omega*b/U`` (= ``pi*f*c/U``); here ``h = -h_T``.

Sources
-------
- T. Theodorsen (1935), *General theory of aerodynamic instability and the mechanism of
  flutter*, NACA Report 496: the force ``P`` and moment ``M_alpha`` (the two closing results of
  the report), in the form of Bisplinghoff, Ashley & Halfman (1955), *Aeroelasticity*,
  eqs. (5-308) and (5-309).
- I. E. Garrick (1936), *Propulsion of a flapping and oscillating airfoil*, NACA Report 567:
  mean propulsive force and mean power of an oscillating airfoil, specialised to pure plunge.
- H. Wagner (1925); the relation between Wagner's function and Theodorsen's function is
  Garrick (1938), *On some reciprocal relations in the theory of nonstationary flows*,
  NACA Report 629; the real-integral (Laplace-inversion) form used here follows from the
  continuation ``C(p) = K1(p)/(K0(p) + K1(p))`` of Theodorsen's function to ``p = i k``.
"""

from __future__ import annotations

from math import pi

import numpy as np
from scipy import integrate, special

from foilopt.model.theodorsen import theodorsen

__all__ = [
    "garrick_plunge_power",
    "garrick_plunge_thrust",
    "theodorsen",
    "theodorsen_lift",
    "theodorsen_moment",
    "wagner",
    "wagner_fourier",
]


def _wagner_kernel(x: np.ndarray) -> np.ndarray:
    """``1 / (x^2 [(K1(x) - K0(x))^2 + pi^2 (I0(x) + I1(x))^2])`` without overflow."""
    x = np.asarray(x, dtype=float)
    # scaled Bessel functions: K_n = e^{-x} kve, I_n = e^{x} ive
    kd = special.k1e(x) - special.k0e(x)
    isum = special.i0e(x) + special.i1e(x)
    # x^2 [e^{-2x} kd^2 + pi^2 e^{2x} isum^2]; multiply numerator and denominator by e^{-2x}
    e2 = np.exp(-2.0 * x)
    return e2 / (x**2 * (e2 * e2 * kd**2 + pi**2 * isum**2))


def wagner(s: float | np.ndarray) -> float | np.ndarray:
    """Wagner's function ``phi(s)``, exact (not R. T. Jones' approximation).

    The circulatory lift after an impulsive start, as a fraction of its steady value, with
    ``s = U t / b`` the semichords travelled since the start.

    Computed from the Laplace-inversion form

        ``phi(s) = 1 - int_0^inf exp(-x s) / (x^2 [(K1(x) - K0(x))^2 + pi^2 (I0(x) + I1(x))^2]) dx``,

    obtained by deforming the Bromwich contour of ``phi(s) = L^{-1}[C(p)/p]``, with
    ``C(p) = K1(p)/(K0(p) + K1(p))`` (Theodorsen's function continued to ``p = i k``), around
    the branch cut of the modified Bessel functions on the negative real axis: on the cut,
    ``Im C(x e^{+i pi}) = -pi / (x [(K1 - K0)^2 + pi^2 (I0 + I1)^2])`` by the Wronskian
    ``I0 K1 + I1 K0 = 1/x``, and the pole at p = 0 gives the 1. The integrand is positive and
    smooth and decays like ``exp(-(2 + s) x)``, so the quadrature is well conditioned for every
    ``s >= 0``. It equals the Fourier form of Garrick (1938),
    ``phi(s) = 1 + (2/pi) int_0^inf G(k)/k cos(k s) dk`` (:func:`wagner_fourier`), which the
    tests check to 1e-8 (measured 2e-11), with the limits ``phi(0) = 1/2`` (the kernel integrates to 1/2) and
    ``phi(inf) = 1``. R. T. Jones' approximation ``1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s}``
    differs from it by up to about 1% (e.g. 0.5942 against 0.6006 at s = 1).

    Parameters
    ----------
    s : float or array
        Semichords travelled since the start, ``s >= 0`` (-).

    Returns
    -------
    float or array
        ``phi(s)`` (-).
    """
    s_arr = np.atleast_1d(np.asarray(s, dtype=float))
    if np.any(s_arr < 0) or not np.all(np.isfinite(s_arr)):
        raise ValueError("wagner(s) needs finite s >= 0")
    out = np.empty_like(s_arr)
    for i, si in enumerate(s_arr):
        f = lambda x, si=si: np.exp(-x * si) * _wagner_kernel(x)
        # the kernel tends to 1 at x -> 0 (x K1 -> 1) and falls like exp(-2x); split at 1
        v1, _ = integrate.quad(f, 0.0, 1.0, limit=200, epsabs=1e-13, epsrel=1e-12)
        v2, _ = integrate.quad(f, 1.0, np.inf, limit=200, epsabs=1e-13, epsrel=1e-12)
        out[i] = 1.0 - (v1 + v2)
    return float(out[0]) if np.ndim(s) == 0 else out.reshape(np.shape(s))


def wagner_fourier(s: float, k_max: float = 2000.0) -> float:
    """Wagner's function from Garrick's (1938) Fourier form (a check on :func:`wagner`).

    ``phi(s) = 1 + (2/pi) int_0^inf G(k)/k cos(k s) dk`` for ``s > 0``, with ``G = Im C(k)``.
    The integrand has an integrable ``log k`` singularity at 0 and decays like ``k^-2``; the
    integral is taken with QUADPACK's Fourier-weight routine (``weight='cos'``) on
    ``[0, k_max]`` plus the tail estimate ``G ~ -1/(8k)`` beyond. Slower and less accurate
    than :func:`wagner`, which is the one to use.

    Parameters
    ----------
    s : float
        Semichords travelled, ``s > 0`` (-).
    k_max : float
        Upper limit of the numerical part of the integral (-).
    """
    if not s > 0:
        raise ValueError("wagner_fourier needs s > 0")
    g = lambda k: np.imag(theodorsen(k)) / k if k > 0 else 0.0
    val = 0.0
    edges = [0.0, 1e-6, 1e-3, 0.1, 1.0, 10.0, 100.0, k_max]
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        v, _ = integrate.quad(g, lo, hi, weight="cos", wvar=s, limit=400)
        val += v
    # tail: G(k)/k ~ -1/(8 k^2) and int_K^inf cos(ks)/k^2 dk = cos(Ks)/K - s (pi/2 - Si(Ks))
    val += -0.125 * (np.cos(k_max * s) / k_max - s * (pi / 2 - special.sici(k_max * s)[0]))
    return 1.0 + 2.0 / pi * val


def _complex_amplitudes(omega: float, speed: float, chord: float, pivot: float):
    b = 0.5 * chord
    k = omega * b / speed
    a = 2.0 * pivot - 1.0
    return b, k, a, theodorsen(k)


def theodorsen_lift(
    omega: float,
    heave: complex,
    pitch: complex,
    *,
    speed: float,
    chord: float,
    pivot: float,
    density: float,
) -> complex:
    """Theodorsen's complex lift amplitude for harmonic heave and pitch about a pivot.

    With ``h(t) = Re(heave e^{i omega t})`` and ``theta(t) = Re(pitch e^{i omega t})``, returns
    ``L`` such that the lift (force along +y, per unit span) is ``Re(L e^{i omega t})``:

        ``L = pi rho b^2 (-hddot + U thetadot - b a thetaddot)``
        ``  + 2 pi rho U b C(k) [-hdot + U theta + b (1/2 - a) thetadot]``

    (non-circulatory + circulatory). This is Theodorsen (1935, NACA Report 496) ``P`` in the
    form of Bisplinghoff, Ashley & Halfman (1955) eq. (5-308), ``L = pi rho b^2 (hddot_T + U
    alphadot - b a alphaddot) + 2 pi rho U b C(k) [hdot_T + U alpha + b (1/2 - a) alphadot]``,
    with their downward heave ``h_T = -h``. Quasi-steady limit (k -> 0): ``2 pi rho U b (U theta
    - hdot)``, i.e. ``CL = 2 pi alpha`` with ``alpha = theta - hdot/U``.

    Parameters
    ----------
    omega : float
        Angular frequency (rad/s).
    heave : complex
        Complex amplitude of the pivot heave, +y up (m).
    pitch : complex
        Complex amplitude of the pitch angle, nose-up positive (rad).
    speed, chord, pivot, density : float
        ``U`` (m/s), ``c`` (m), ``x0`` (fraction of chord behind the leading edge), ``rho``
        (kg/m^3).

    Returns
    -------
    complex
        Complex lift amplitude (N/m).
    """
    b, k, a, ck = _complex_amplitudes(omega, speed, chord, pivot)
    iw = 1j * omega
    h, th = complex(heave), complex(pitch)
    noncirc = pi * density * b**2 * (-(iw**2) * h + speed * iw * th - b * a * iw**2 * th)
    q = -iw * h + speed * th + b * (0.5 - a) * iw * th
    return noncirc + 2.0 * pi * density * speed * b * ck * q


def theodorsen_moment(
    omega: float,
    heave: complex,
    pitch: complex,
    *,
    speed: float,
    chord: float,
    pivot: float,
    density: float,
) -> complex:
    """Theodorsen's complex pitching-moment amplitude about the pivot (nose-up positive).

        ``M = pi rho b^2 (-b a hddot - U b (1/2 - a) thetadot - b^2 (1/8 + a^2) thetaddot)``
        ``  + 2 pi rho U b^2 (a + 1/2) C(k) [-hdot + U theta + b (1/2 - a) thetadot]``

    Theodorsen (1935) ``M_alpha`` in the form of Bisplinghoff, Ashley & Halfman (1955)
    eq. (5-309), with ``h_T = -h``. The circulatory lift acts at the quarter chord, ``(a + 1/2)
    b`` ahead of the pivot. Same arguments and convention as :func:`theodorsen_lift`; returns
    N m/m.
    """
    b, k, a, ck = _complex_amplitudes(omega, speed, chord, pivot)
    iw = 1j * omega
    h, th = complex(heave), complex(pitch)
    noncirc = (
        pi
        * density
        * b**2
        * (-b * a * iw**2 * h - speed * b * (0.5 - a) * iw * th - b**2 * (0.125 + a**2) * iw**2 * th)
    )
    q = -iw * h + speed * th + b * (0.5 - a) * iw * th
    return noncirc + 2.0 * pi * density * speed * b**2 * (a + 0.5) * ck * q


def garrick_plunge_thrust(k: float | np.ndarray, amplitude: float) -> float | np.ndarray:
    """Garrick's (1936) mean thrust coefficient of a flat plate in harmonic plunge.

    ``CT = mean(Tx)/(0.5 rho U^2 c) = 4 pi k^2 (h0/c)^2 (F^2 + G^2)``, ``C(k) = F + i G``.

    Garrick (1936, NACA Report 567) gives, for pure plunge of amplitude ``h0``, the mean
    propulsive force ``Px = pi rho b omega^2 h0^2 (F^2 + G^2)``; it is all leading-edge
    suction (the pressure force on the plate is normal to it), instantaneous
    ``S = 2 pi rho b [Re(C(k) hdot_hat e^{i omega t})]^2`` (the ``C(k) Q`` singular coefficient
    of the leading edge). Dividing by ``0.5 rho U^2 c`` with ``omega = k U / b`` gives the form
    above; the instantaneous form is the one restated by Simpson, Palacios & Murua (2013,
    *Induced-drag calculations in the unsteady vortex lattice method*, AIAA J. 51(7), eq. 8),
    ``CD(t) = -2 pi k^2 (h0/b)^2 (G cos ks + F sin ks)^2`` for ``h = -h0 cos(ks)``, whose mean is
    ``-pi k^2 (h0/b)^2 (F^2 + G^2)``, the same. Limit k -> 0 (derivable without Theodorsen): the quasi-steady suction of a flat plate
    at ``alpha = -hdot/U`` is ``2 pi rho b U^2 alpha^2 = 2 pi rho b hdot^2``, whose mean is
    ``pi rho b omega^2 h0^2``, i.e. ``CT -> 4 pi k^2 (h0/c)^2`` (F -> 1, G -> 0).

    Parameters
    ----------
    k : float or array
        Reduced frequency ``pi f c / U`` (-).
    amplitude : float
        Heave amplitude over chord ``h0/c`` (-).

    Returns
    -------
    float or array
        Mean thrust coefficient (-), suction included, no friction.
    """
    ck = theodorsen(k)
    k = np.asarray(k, dtype=float)
    out = 4.0 * pi * k**2 * amplitude**2 * np.abs(ck) ** 2
    return float(out) if out.ndim == 0 else out


def garrick_plunge_power(k: float | np.ndarray, amplitude: float) -> float | np.ndarray:
    """Garrick's (1936) mean input-power coefficient of a flat plate in harmonic plunge.

    ``CP = mean(P)/(0.5 rho U^3 c) = 4 pi k^2 (h0/c)^2 F``: Garrick's mean work per unit time
    for pure plunge, ``pi rho b U omega^2 h0^2 F``. It follows directly from
    :func:`theodorsen_lift`: ``P = -L hdot``; the added-mass part does no mean work and the
    circulatory part ``-2 pi rho U b C(k) hdot`` gives ``2 pi rho U b F mean(hdot^2)``. The
    propulsive efficiency is then
    ``CT/CP = (F^2 + G^2)/F``, Garrick's result, which tends to 1 as k -> 0 and to 1/2 as
    k -> infinity. Same arguments as :func:`garrick_plunge_thrust`.
    """
    ck = theodorsen(k)
    k = np.asarray(k, dtype=float)
    out = 4.0 * pi * k**2 * amplitude**2 * np.real(ck)
    return float(out) if out.ndim == 0 else out
