"""Angle-of-attack profile shapes ``S(tau)`` (docs/model.md section 3).

``alpha(t) = -alpha_max * S(tau)`` with ``tau = t/T`` in [0, 1). A profile is a
list of smooth :class:`Piece` objects on closed sub-intervals of [0, 1]; each
piece evaluates ``S`` and its exact tau-derivatives, so one-sided limits at a
breakpoint are the neighbouring pieces evaluated at their own ends.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from math import pi
from typing import Literal

import numpy as np

#: The profile names, as the type hints of :func:`shape` and :func:`foilopt.evaluate` spell them
#: (a test keeps them the same as ``PROFILES``).
ProfileName = Literal["harmonic", "square", "sawtooth", "cosine", "modified"]
SHAPED_PROFILES: tuple[str, ...] = ("square", "sawtooth", "cosine", "modified")
PROFILES: tuple[str, ...] = ("harmonic", *SHAPED_PROFILES)

ShapeFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Piece:
    """One smooth piece of ``S`` on ``[start, end]`` (fractions of the period)."""

    start: float
    end: float
    fn: ShapeFn  # tau -> (S, dS/dtau, d2S/dtau2)


def _const(value: float) -> ShapeFn:
    def fn(tau):
        z = np.zeros_like(tau, dtype=float)
        return z + value, z, z

    return fn


def _linear(offset: float, slope: float) -> ShapeFn:
    def fn(tau):
        z = np.zeros_like(tau, dtype=float)
        return offset + slope * tau, z + slope, z

    return fn


def _cosine(scale: float, omega: float, shift: float) -> ShapeFn:
    """``scale * cos(omega*tau - shift)`` and its derivatives."""

    def fn(tau):
        arg = omega * tau - shift
        return (
            scale * np.cos(arg),
            -scale * omega * np.sin(arg),
            -scale * omega**2 * np.cos(arg),
        )

    return fn


@dataclass(frozen=True)
class Shape:
    """A piecewise-smooth, 1-periodic profile shape ``S(tau)``.

    Attributes
    ----------
    name : str
        Profile name, with beta for ``modified``.
    pieces : tuple of Piece
        Smooth pieces covering [0, 1] in order, without gaps.
    """

    name: str
    pieces: tuple[Piece, ...]

    @property
    def breakpoints(self) -> np.ndarray:
        """Starts of the pieces (tau), which include 0."""
        return np.array([p.start for p in self.pieces])

    def piece_index(self, tau: np.ndarray) -> np.ndarray:
        """Index of the piece holding each tau (taken mod 1, right-continuous)."""
        tau = np.mod(tau, 1.0)
        return np.searchsorted(self.breakpoints, tau, side="right") - 1

    def __call__(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``S``, ``dS/dtau``, ``d2S/dtau2`` at each tau.

        A tau exactly on a breakpoint gets the mean of the two one-sided values: a grid
        sample can land on a breakpoint of modified(beta) for some beta, and a one-sided
        value of a jumping derivative would then bias a cycle mean by a whole sample.
        """
        tau = np.mod(np.atleast_1d(np.asarray(tau, dtype=float)), 1.0)
        idx = self.piece_index(tau)
        out = [np.empty_like(tau) for _ in range(3)]
        for i, piece in enumerate(self.pieces):
            sel = idx == i
            if np.any(sel):
                for arr, val in zip(out, piece.fn(tau[sel]), strict=True):
                    arr[sel] = val
        on_break = np.abs(tau - self.breakpoints[idx]) < 1e-13
        for i in np.unique(idx[on_break]):
            sel = on_break & (idx == i)
            left = self.pieces[i - 1]  # i = 0 wraps to the last piece, which ends at 1
            t_left = tau[sel] + (1.0 if i == 0 else 0.0)
            for arr, val in zip(out, left.fn(t_left), strict=True):
                arr[sel] = 0.5 * (arr[sel] + val)
        return out[0], out[1], out[2]

    def jumps(self) -> list[tuple[float, np.ndarray]]:
        """Jumps at each breakpoint (periodic): ``(tau, [dS, dS', dS''])`` right minus left."""
        result = []
        n = len(self.pieces)
        for i, right in enumerate(self.pieces):
            left = self.pieces[i - 1] if i > 0 else self.pieces[n - 1]
            t_left = left.end if i > 0 else 1.0
            lv = np.array([v[0] for v in left.fn(np.array([t_left]))])
            rv = np.array([v[0] for v in right.fn(np.array([right.start]))])
            result.append((right.start, rv - lv))
        return result

    def discontinuous_order(self) -> int | None:
        """Lowest derivative order of S (0, 1 or 2) that jumps somewhere; None if smooth to 2."""
        worst = None
        for _, jump in self.jumps():
            for order in range(3):
                if abs(jump[order]) > 1e-9 * max(1.0, 2 * pi) ** order:
                    worst = order if worst is None else min(worst, order)
                    break
        return worst


def shape(name: ProfileName, beta: float | None = None) -> Shape:
    """The shape ``S(tau)`` of a named profile.

    Parameters
    ----------
    name : {"square", "sawtooth", "cosine", "modified"}
        Profile name. ``harmonic`` has no shape (it is a motion, not a profile).
    beta : float, optional
        Slope factor of ``modified``, in (0, 1] (required for it, refused for others).
    """
    if name == "harmonic":
        raise ValueError("the harmonic profile has no shape S(tau): it is the reference motion")
    if name not in SHAPED_PROFILES:
        raise ValueError(f"unknown profile {name!r}: expected one of {', '.join(PROFILES)}")
    if name != "modified" and beta is not None:
        raise ValueError(f"beta applies to the 'modified' profile only, not {name!r}")
    if name == "square":
        pieces = [Piece(0.0, 0.25, _const(1.0)), Piece(0.25, 0.75, _const(-1.0)), Piece(0.75, 1.0, _const(1.0))]
        return Shape("square", tuple(pieces))
    if name == "sawtooth":
        return Shape("sawtooth", (Piece(0.0, 0.5, _linear(1.0, -4.0)), Piece(0.5, 1.0, _linear(-3.0, 4.0))))
    if name == "cosine":
        return Shape("cosine", (Piece(0.0, 1.0, _cosine(1.0, 2 * pi, 0.0)),))
    if name != "modified":  # a name listed in SHAPED_PROFILES needs its own branch above
        raise NotImplementedError(f"profile {name!r} is listed in SHAPED_PROFILES but has no shape")
    if beta is None or not np.isfinite(beta) or not (0.0 < beta <= 1.0):
        raise ValueError(f"the modified profile needs its slope factor beta in (0, 1], got {beta!r}")
    b = float(beta)
    zone1 = _cosine(1.0, 2 * pi / b, pi * (1 - b) / (2 * b))
    zone2 = _cosine(-1.0, 2 * pi / b, pi * (3 - b) / (2 * b))
    edges = [0.0, (1 - b) / 4, (1 + b) / 4, (3 - b) / 4, (3 + b) / 4, 1.0]
    fns = [_const(1.0), zone1, _const(-1.0), zone2, _const(1.0)]
    # At beta = 1 the flat pieces have zero length: drop them.
    pieces = [Piece(a, e, f) for a, e, f in zip(edges[:-1], edges[1:], fns, strict=True) if e - a > 1e-15]
    return Shape(f"modified({b:g})", tuple(pieces))
