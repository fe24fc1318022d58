"""What a front sweeps: an acceleration limit ("heave", "pitch") or an actuator load limit
(``heave_force``, ``pitch_torque``, ``heave_power``, ``pitch_power``), with its reference size
(the harmonic motion's peak) and its axis label."""

from __future__ import annotations

from foilopt.io.schema import Problem
from foilopt.model.baseline import reference_peak as limit_reference_peak
from foilopt.model.channels import CHANNELS, channel
from foilopt.model.limits import LIMIT_UNITS
from foilopt.ocp.nlp import LOAD_LIMITS

#: Every limit a front can sweep.
SWEPT = ("heave", "pitch", *LOAD_LIMITS)
_LABELS = {"heave_force": "heave actuator force", "pitch_torque": "pitch actuator torque",
           "heave_power": "heave drive power", "pitch_power": "pitch drive power"}  # fmt: skip


def limit_name(swept: str) -> str:
    """The :class:`~foilopt.model.limits.Limits` field a swept name sets (``heave`` -> ``heave_accel``)."""
    if swept in CHANNELS:
        return channel(swept).accel_limit
    if swept in LOAD_LIMITS:
        return swept
    raise ValueError(f"limit {swept!r}: expected one of {', '.join(SWEPT)}")


def reference_peak(problem: Problem, swept: str) -> float:
    """The reference harmonic motion's peak of the swept quantity (SI): h0 omega^2, theta0 omega^2,
    or its actuator load (:func:`foilopt.model.baseline.reference_peak`)."""
    return limit_reference_peak(problem, limit_name(swept))


def axis_label(swept: str) -> tuple[str, str]:
    """``(what, unit)`` of the swept limit, e.g. ``("heave acceleration", "m/s^2")``."""
    name = limit_name(swept)
    what = f"{swept} acceleration" if swept in CHANNELS else _LABELS[swept]
    return what, LIMIT_UNITS[name]
