"""What a front sweeps: an acceleration limit ("heave", "pitch"), an actuator load limit
(``heave_force``, ``pitch_torque``, ``heave_power``, ``pitch_power``), a jerk limit
(``heave_jerk``, ``pitch_jerk``) or a position limit (``heave_stroke``, ``pitch_amplitude``), with
its reference size (the harmonic motion's peak) and its axis label."""

from __future__ import annotations

from dataclasses import dataclass

from foilopt.io.schema import Problem
from foilopt.model.baseline import reference_peak as limit_reference_peak
from foilopt.model.channels import CHANNELS
from foilopt.model.limits import FIELD_OF_KEY, LIMIT_UNITS


@dataclass(frozen=True)
class Swept:
    """One limit a front can sweep.

    Attributes
    ----------
    field : str
        Its :class:`~foilopt.model.limits.Limits` field (SI).
    key : str
        The name :func:`~foilopt.model.limits.with_limits` takes for it in SI.
    label : str
        What it bounds, in words.
    structural : bool
        Whether an NLP has rows for it only when built with it set (all but the accelerations).
    """

    field: str
    key: str
    label: str
    structural: bool = True


SWEPT: dict[str, Swept] = {
    "heave": Swept("heave_accel", "heave_accel", "heave acceleration", structural=False),
    "pitch": Swept("pitch_accel", "pitch_accel", "pitch acceleration", structural=False),
    "heave_force": Swept("heave_force", "heave_force", "heave actuator force"),
    "pitch_torque": Swept("pitch_torque", "pitch_torque", "pitch actuator torque"),
    "heave_power": Swept("heave_power", "heave_power", "heave drive power"),
    "pitch_power": Swept("pitch_power", "pitch_power", "pitch drive power"),
    "heave_jerk": Swept("heave_jerk", "heave_jerk", "heave jerk"),
    "pitch_jerk": Swept("pitch_jerk", "pitch_jerk", "pitch jerk"),
    "heave_stroke": Swept(FIELD_OF_KEY["heave_stroke"], "heave_stroke", "heave stroke max |h|"),
    "pitch_amplitude": Swept("pitch_amplitude", "pitch_amplitude", "pitch amplitude max |theta|"),
}
#: The accelerations by their ``[limits]`` names too (as ``foilopt size`` and ``smallest_limit_for`` name them).
SWEPT_ALIASES = {ch.accel_limit: ch.name for ch in CHANNELS.values()}


def swept(name: str) -> Swept:
    """The swept limit called ``name`` (a key of :data:`SWEPT`)."""
    try:
        return SWEPT[name]
    except KeyError:
        raise ValueError(f"limit {name!r}: expected one of {', '.join(SWEPT)}") from None


def limit_name(name: str) -> str:
    """The :class:`~foilopt.model.limits.Limits` field a swept name sets (``heave`` -> ``heave_accel``)."""
    return swept(name).field


def reference_peak(problem: Problem, name: str) -> float:
    """The reference harmonic motion's peak of the swept quantity (SI)
    (:func:`foilopt.model.baseline.reference_peak`)."""
    return limit_reference_peak(problem, limit_name(name))


def axis_label(name: str) -> tuple[str, str]:
    """``(what, unit)`` of the swept limit, e.g. ``("heave acceleration", "m/s^2")``."""
    s = swept(name)
    return s.label, LIMIT_UNITS[s.field]
