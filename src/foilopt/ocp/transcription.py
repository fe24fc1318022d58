"""Collocation on one mesh interval (Legendre or Radau points), from CasADi's own coefficients.

The state on an interval is the Lagrange polynomial through its start and the ``d``
collocation points (``casadi.collocation_points``); ``casadi.collocation_coeff`` gives its
derivative at the collocation points, its value at the interval's end and the quadrature
weights. :meth:`Collocation.basis` evaluates it anywhere inside (the dense verification grid),
and :meth:`Collocation.condensed` solves the equations of a double integrator in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

Scheme = Literal["legendre", "radau"]


@dataclass(frozen=True)
class Collocation:
    """Interval coefficients for degree ``d`` collocation.

    Attributes
    ----------
    scheme : {"legendre", "radau"}
        The collocation points.
    degree : int
        The number of collocation points d (the polynomial degree).
    tau : ndarray, shape (d+1,)
        0 followed by the collocation points in (0, 1].
    C : ndarray, shape (d+1, d)
        ``C[r, j]`` = derivative of the r-th Lagrange basis polynomial at the j-th collocation
        point, per unit interval.
    D : ndarray, shape (d+1,)
        Basis values at the interval's end.
    B : ndarray, shape (d,)
        Quadrature weights on the collocation points over the unit interval (they sum to 1):
        Gauss-Legendre (exact to degree 2d-1) or Radau IIA (2d-2; for d = 1, the right-endpoint
        rule, exact to degree 0).
    """

    scheme: str
    degree: int
    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray
    B: np.ndarray

    @classmethod
    def make(cls, scheme: Scheme, degree: int) -> Collocation:
        """Coefficients for ``degree`` points of ``scheme``."""
        points = ca.collocation_points(degree, scheme)
        C, D, B = ca.collocation_coeff(points)
        B = np.array(B).ravel()
        # CasADi's weights integrate the polynomial through the start *and* the collocation points,
        # and drop the start's weight. That weight is zero wherever the rule on the collocation
        # points alone is exact to degree d (Gauss-Legendre: 2d-1; Radau: 2d-2 >= d for d >= 2),
        # but for Radau with d = 1 it is the trapezoid's 1/2: the NLP, which samples the collocation
        # points only, would integrate half of every mean. There the rule on the point itself.
        if abs(1.0 - B.sum()) > 1e-12:
            B = interpolatory_weights(np.asarray(points, dtype=float))
        return cls(scheme, degree, np.array([0.0, *points]), np.array(C), np.array(D).ravel(), B)

    def condensed(self) -> tuple[np.ndarray, np.ndarray]:
        """The collocation equations of a double integrator, solved on one interval.

        For ``p' = r, r' = u`` with ``u`` constant on the interval (primes per unit local time),
        the degree-d polynomials through the start values ``p0, r0`` that satisfy the equations at
        the collocation points take the node values ``p = p0 + a r0 + b u`` and ``r = r0 + a u``.
        Returns ``(a, b)``, each of shape (d+1,) with a zero at the start node. For d >= 2 the
        polynomials are exact, ``a = tau`` and ``b = tau**2 / 2``; for d = 1 ``b`` is the
        collocation (midpoint) value, not the exact one.
        """
        inv = np.linalg.inv(self.C[1:, :])  # X_inner @ C[1:] = rhs - X_0 * C[0]
        c0 = self.C[0, :]
        # r_inner = (u 1 - r0 c0) inv and, with it, p_inner = (r_inner - p0 c0) inv.
        a = np.ones(self.degree) @ inv
        b = a @ inv
        assert np.allclose(-c0 @ inv, 1.0)  # a constant has zero derivative
        return np.append(0.0, a), np.append(0.0, b)

    def condensed_linear(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`condensed`, for a double integrator driven by a linear ``u = u0 (1 - s) + u1 s``
        (``s`` the local time in [0, 1]): ``r = r0 + A0 u0 + A1 u1`` and ``p = p0 + a r0 + B0 u0 + B1 u1``.
        Returns ``(a, A0, A1, B0, B1)`` (each (d+1,), zero at the start). ``r`` is a parabola, exact for
        d >= 2 (``A0 = s - s**2/2``, ``A1 = s**2/2``); ``p`` a cubic, exact for d >= 3
        (``B0 = s**2/2 - s**3/6``, ``B1 = s**3/6``)."""
        inv = np.linalg.inv(self.C[1:, :])
        s = self.tau[1:]
        a, _ = self.condensed()
        by_u0, by_u1 = (1.0 - s) @ inv, s @ inv  # r_inner - r0 = (u at the collocation points) inv
        return a, *(np.append(0.0, c) for c in (by_u0, by_u1, by_u0 @ inv, by_u1 @ inv))

    def condensed_triple(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`condensed`, for a triple integrator ``p' = r, r' = a, a' = j`` with ``j``
        constant: ``a = a0 + A j``, ``r = r0 + A a0 + B j``, ``p = p0 + A r0 + B a0 + C j``.
        Returns ``(A, B, C)`` (each (d+1,), zero at the start); for d >= 3 they are exact,
        ``tau``, ``tau**2 / 2`` and ``tau**3 / 6``."""
        inv = np.linalg.inv(self.C[1:, :])
        a, b = self.condensed()
        return a, b, np.append(0.0, b[1:] @ inv)

    def basis(self, s: np.ndarray) -> np.ndarray:
        """Lagrange basis values at local positions ``s`` in [0, 1]: shape (len(s), d+1)."""
        s = np.asarray(s, dtype=float)
        out = np.ones((s.size, self.degree + 1))
        for r in range(self.degree + 1):
            for m in range(self.degree + 1):
                if m != r:
                    out[:, r] *= (s - self.tau[m]) / (self.tau[r] - self.tau[m])
        return out


def interpolatory_weights(points: np.ndarray) -> np.ndarray:
    """Weights ``w`` with ``sum(w * points**k) = 1 / (k + 1)`` for k < len(points): the rule on
    ``points`` in [0, 1] that integrates every polynomial of degree below their number exactly."""
    k = np.arange(points.size)
    return np.linalg.solve(points[None, :] ** k[:, None], 1.0 / (k + 1.0))
