"""Angle-of-attack profile shapes ``S(tau)`` (docs/model.md section 3).

``alpha(t) = -alpha_max * S(tau)`` with ``tau = t/T`` in [0, 1). A profile is a
list of smooth :class:`Piece` objects on closed sub-intervals of [0, 1]; each
piece evaluates ``S`` and its exact tau-derivatives, so one-sided limits at a
breakpoint are the neighbouring pieces evaluated at their own ends.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass
from math import pi
from typing import Literal

import numpy as np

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


def _square(_: float | None) -> list[Piece]:
    return [Piece(0.0, 0.25, _const(1.0)), Piece(0.25, 0.75, _const(-1.0)), Piece(0.75, 1.0, _const(1.0))]


def _sawtooth(_: float | None) -> list[Piece]:
    return [Piece(0.0, 0.5, _linear(1.0, -4.0)), Piece(0.5, 1.0, _linear(-3.0, 4.0))]


def _cosine_shape(_: float | None) -> list[Piece]:
    return [Piece(0.0, 1.0, _cosine(1.0, 2 * pi, 0.0))]


def _modified(beta: float | None) -> list[Piece]:
    """The paper's smoothed square wave: flat at +-1, joined by half-cosines over beta/2 of the period."""
    b = float(beta)  # type: ignore[arg-type]
    zone1 = _cosine(1.0, 2 * pi / b, pi * (1 - b) / (2 * b))
    zone2 = _cosine(-1.0, 2 * pi / b, pi * (3 - b) / (2 * b))
    edges = [0.0, (1 - b) / 4, (1 + b) / 4, (3 - b) / 4, (3 + b) / 4, 1.0]
    fns = [_const(1.0), zone1, _const(-1.0), zone2, _const(1.0)]
    # At beta = 1 the flat pieces have zero length: drop them.
    return [Piece(a, e, f) for a, e, f in zip(edges[:-1], edges[1:], fns, strict=True) if e - a > 1e-15]


@dataclass(frozen=True)
class Family:
    """A named profile family: how its pieces are built, and its one parameter if it has one.

    Every name the package accepts for a profile (the ``profile`` of :func:`foilopt.evaluate`,
    ``foilopt evaluate --profile``, a baseline's name) is a key of :data:`FAMILIES`; adding a
    family is adding one entry there and its name to :data:`ProfileName` (docs/extending.md).

    Attributes
    ----------
    name : str
        The profile's name.
    pieces : callable or None
        ``parameter value (or None) -> list of Piece`` covering [0, 1]; None for ``harmonic``,
        which is the reference motion itself, not a shape ``S(tau)``.
    parameter : str or None
        What the family's one parameter is (``"slope factor"``); None for a family without one.
        It is passed as ``beta`` wherever a profile is named (the API's historic name).
    bounds : (float, float)
        The parameter's range ``(low, high]``: low excluded, high included.
    """

    name: str
    pieces: Callable[[float | None], list[Piece]] | None
    parameter: str | None = None
    bounds: tuple[float, float] = (0.0, 1.0)

    def admits(self, beta: object) -> bool:
        """Whether ``beta`` is a valid parameter value (None where the family has no parameter)."""
        if self.parameter is None:
            return beta is None
        if isinstance(beta, bool) or not isinstance(beta, numbers.Real) or not np.isfinite(beta):
            return False
        return self.bounds[0] < beta <= self.bounds[1]

    def expectation(self) -> str:
        """What ``beta`` must be, as an error line ends: "the modified profile's slope factor, in (0, 1]"."""
        if self.parameter is None:
            takers = [n for n, f in FAMILIES.items() if f.parameter is not None]  # read now: a family added later
            takes = "takes" if len(takers) == 1 else "take"
            return f"unset for the {self.name} profile (only {' and '.join(takers)} {takes} a beta)"
        return f"the {self.name} profile's {self.parameter}, in {self.interval}"

    @property
    def interval(self) -> str:
        """The parameter's range as written: ``(0, 1]``."""
        return f"({self.bounds[0]:g}, {self.bounds[1]:g}]"

    def check(self, beta: object) -> None:
        """Raise ValueError where ``beta`` does not fit the family."""
        if not self.admits(beta):
            raise ValueError(
                f"{self.name}: beta = {'unset' if beta is None else repr(beta)}: expected {self.expectation()}"
            )

    def label(self, beta: float | None = None, fmt: str = "g") -> str:
        """The profile's name with its parameter: ``modified(0.637)``, ``square``."""
        return self.name if self.parameter is None else f"{self.name}({beta:{fmt}})"


#: Every profile family, in the order the package lists them.
FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family("harmonic", None),
        Family("square", _square),
        Family("sawtooth", _sawtooth),
        Family("cosine", _cosine_shape),
        Family("modified", _modified, parameter="slope factor", bounds=(0.0, 1.0)),
    )
}

#: The profile names, as the type hints of :func:`shape` and :func:`foilopt.evaluate` spell them
#: (a test keeps them the same as ``PROFILES``).
ProfileName = Literal["harmonic", "square", "sawtooth", "cosine", "modified"]
PROFILES: tuple[str, ...] = tuple(FAMILIES)
SHAPED_PROFILES: tuple[str, ...] = tuple(n for n, f in FAMILIES.items() if f.pieces is not None)
#: The families with a parameter (modified, with its slope factor beta).
PARAMETRIC: tuple[str, ...] = tuple(n for n, f in FAMILIES.items() if f.parameter is not None)
#: The paper's four profiles without a parameter, in its order (its study, the crosscheck's ranking).
PAPER_PROFILES: tuple[str, ...] = ("harmonic", "square", "sawtooth", "cosine")


def family(name: str) -> Family:
    """The family called ``name``, or ValueError naming the ones there are."""
    try:
        return FAMILIES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown profile {name!r}: expected one of {', '.join(FAMILIES)}") from None


def parameter_help() -> str:
    """What ``beta`` is for each family that takes one, as ``--beta``'s help says it."""
    return "; ".join(f"{n}: its {f.parameter}, in {f.interval}" for n, f in FAMILIES.items() if f.parameter)


def parameter_of(profile: str, beta: float | None) -> float | None:
    """``beta`` where ``profile`` takes one, else None: a table's row carries NaN in its beta
    column for a profile without one, which the profile's own checks refuse."""
    return beta if family(profile).parameter is not None else None


def shape(name: ProfileName, beta: float | None = None) -> Shape:
    """The shape ``S(tau)`` of a named profile.

    Parameters
    ----------
    name : {"square", "sawtooth", "cosine", "modified"}
        Profile name, a key of :data:`FAMILIES`. ``harmonic`` has no shape (it is a motion, not
        a profile).
    beta : float, optional
        The parameter of a family that has one, in its ``bounds`` (``modified``: its slope
        factor, in (0, 1]); required for it, refused for the others.

    Raises
    ------
    ValueError
        An unknown name, ``harmonic``, or a ``beta`` the family does not take.
    """
    fam = family(name)
    if fam.pieces is None:
        raise ValueError(f"the {name} profile has no shape S(tau): it is the reference motion")
    fam.check(beta)
    return Shape(fam.label(beta), tuple(fam.pieces(beta)))
