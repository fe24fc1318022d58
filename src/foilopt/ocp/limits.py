"""Actuation limits of one solve, resolved to SI from the problem and overrides."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from foilopt.io.schema import Problem, ProblemError
from foilopt.model.kinematics import Reference

INF = math.inf

#: Limit names in SI, their units, and the ratio key that may replace each.
LIMIT_UNITS = {"heave_accel": "m/s^2", "pitch_accel": "rad/s^2", "heave_rate": "m/s", "pitch_rate": "rad/s"}
RATIO_KEYS = {"heave_accel_ratio": "heave_accel", "pitch_accel_ratio": "pitch_accel"}


@dataclass(frozen=True)
class Limits:
    """Limits of one solve in SI; ``inf`` where there is none.

    Attributes
    ----------
    heave_accel : float
        max |hddot| (m/s^2).
    pitch_accel : float
        max |thetaddot| (rad/s^2).
    heave_rate : float
        max |hdot| (m/s).
    pitch_rate : float
        max |thetadot| (rad/s).
    heave_amplitude : float
        max |h| (m): the nominal h0 in ``free`` mode, else inf.
    """

    heave_accel: float = INF
    pitch_accel: float = INF
    heave_rate: float = INF
    pitch_rate: float = INF
    heave_amplitude: float = INF

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def active(self) -> dict[str, float]:
        """The finite limits."""
        return {k: v for k, v in self.as_dict().items() if math.isfinite(v)}

    def with_(self, **changes: float) -> Limits:
        return replace(self, **changes)


def with_limits(problem: Problem, **overrides: Any) -> Problem:
    """A copy of the problem with some ``[limits]`` keys changed (validated).

    An SI value replaces a ratio of the same axis and vice versa; ``None`` removes a limit.
    """
    raw = {f.name: getattr(problem.limits, f.name) for f in fields(problem.limits)}
    for key, value in overrides.items():
        if key not in raw:
            raise ProblemError(f"{problem.source}: unknown limit {key!r}: expected one of {', '.join(raw)}")
        if key in RATIO_KEYS:
            raw[RATIO_KEYS[key]] = None
        elif f"{key}_ratio" in raw:
            raw[f"{key}_ratio"] = None
        raw[key] = value
    return problem.replace(**raw) if overrides else problem


def resolve_limits(problem: Problem, ref: Reference) -> Limits:
    """The problem's ``[limits]`` in SI.

    Ratios are taken relative to the reference harmonic motion: ``heave_accel_ratio``
    times ``h0 omega^2``, ``pitch_accel_ratio`` times ``theta0 omega^2``.
    """
    checked = problem.limits
    scale = {"heave_accel": ref.heave_accel, "pitch_accel": ref.pitch_accel}
    values: dict[str, float] = {}
    for name in LIMIT_UNITS:
        si = getattr(checked, name)
        ratio = getattr(checked, f"{name}_ratio", None) if name in scale else None
        if ratio is not None:
            si = ratio * scale[name]
        values[name] = INF if si is None else float(si)
    if problem.motion.kinematics == "free":
        values["heave_amplitude"] = ref.h0
    return Limits(**values)
