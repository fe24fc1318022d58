"""Actuation limits of one solve, resolved to SI from the problem and overrides."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from foilopt.io.schema import LimitsSection, Problem, ProblemError, call_args
from foilopt.model.channels import CHANNELS, Channel
from foilopt.model.kinematics import Reference

INF = math.inf

#: Every limit of a solve with its SI unit.
LIMIT_UNITS = {
    **{ch.accel_limit: ch.units[2] for ch in CHANNELS.values()},
    **{ch.rate_limit: ch.units[1] for ch in CHANNELS.values()},
    **{ch.jerk_limit: ch.jerk_unit for ch in CHANNELS.values()},
    "heave_amplitude": "m",
    "pitch_amplitude": "rad",
    "alpha_eff": "rad",
    "heave_force": "N",
    "pitch_torque": "N m",
    "heave_power": "W",
    "pitch_power": "W",
}

#: What the limits named here otherwise than in a file bound (``[limits] heave_stroke``, or h0/c in
#: free mode; ``pitch_amplitude_deg``; ``alpha_eff_max_deg``).
BOUNDS = {"heave_amplitude": "max |h|", "pitch_amplitude": "max |theta|", "alpha_eff": "max |alpha_eff|"}


def limit_label(name: str, value: float) -> str:
    """``heave_accel = 3.032 m/s^2``, ``heave_amplitude (max |h|) = 0.01 m``, ``pitch_amplitude
    (max |theta|) = 0.611 rad (35 deg)``: a limit in SI as messages show it."""
    bound = f" ({BOUNDS[name]})" if name in BOUNDS else ""
    unit = LIMIT_UNITS[name]
    deg = f" ({math.degrees(value):.4g} deg)" if unit == "rad" else ""
    return f"{name}{bound} = {value:.6g} {unit}{deg}"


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
    heave_jerk : float
        max |dhddot/dt| (m/s^3).
    pitch_jerk : float
        max |dthetaddot/dt| (rad/s^3).
    heave_amplitude : float
        max |h| (m): ``[limits] heave_stroke``, and at most the nominal h0 in ``free`` mode.
    pitch_amplitude : float
        max |theta| (rad): ``[limits] pitch_amplitude_deg``.
    alpha_eff : float
        max |alpha_eff|, the effective angle at the three-quarter chord (rad).
    heave_force, pitch_torque : float
        max |F_h| (N) and max |Q| (N m) of the actuators (:mod:`foilopt.model.actuators`).
    heave_power, pitch_power : float
        max of the power each drive delivers, F_h hdot and Q thetadot (W).
    """

    heave_accel: float = INF
    pitch_accel: float = INF
    heave_rate: float = INF
    pitch_rate: float = INF
    heave_jerk: float = INF
    pitch_jerk: float = INF
    heave_amplitude: float = INF
    pitch_amplitude: float = INF
    alpha_eff: float = INF
    heave_force: float = INF
    pitch_torque: float = INF
    heave_power: float = INF
    pitch_power: float = INF

    def as_dict(self) -> dict[str, float]:
        """Every limit by name (SI; inf where unset)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def active(self) -> dict[str, float]:
        """The finite limits."""
        return {k: v for k, v in self.as_dict().items() if math.isfinite(v)}

    def accel(self, ch: Channel) -> float:
        """The acceleration limit of channel ``ch`` (SI)."""
        return getattr(self, ch.accel_limit)

    def rate(self, ch: Channel) -> float:
        """The rate limit of channel ``ch`` (SI)."""
        return getattr(self, ch.rate_limit)

    def jerk(self, ch: Channel) -> float:
        """The jerk limit of channel ``ch`` (SI)."""
        return getattr(self, ch.jerk_limit)

    def with_(self, **changes: float) -> Limits:
        """A copy with some limits changed (SI)."""
        return replace(self, **changes)


#: Limits the API takes in SI (rad) that a problem file gives in degrees: the file's key of each.
SI_ALIASES = {"alpha_eff": "alpha_eff_max_deg", "pitch_amplitude": "pitch_amplitude_deg"}

#: The :class:`Limits` field a limit's file key sets, where the two names differ (the others are
#: the same, or a file key of :data:`SI_ALIASES` in degrees).
FIELD_OF_KEY = {"heave_stroke": "heave_amplitude"}


def largest_limit(name: str) -> float:
    """The largest value a problem file takes for the limit :func:`with_limits` calls ``name``, in
    SI (the schema's range; just below an open end): where a front's loosest point or a sweep's
    ratio times the reference peak goes beyond it, the limit is capped or refused, not passed on
    to fail as a key the user never set."""
    key = SI_ALIASES.get(name, name)
    meta = {f.name: f.metadata for f in fields(LimitsSection)}[key]
    hi = math.radians(meta["hi"]) if key.endswith("_deg") else float(meta["hi"])
    return hi * (1 - 1e-9) if meta["hi_open"] else hi


def with_limits(problem: Problem, **overrides: Any) -> Problem:
    """A copy of the problem with some ``[limits]`` keys changed (validated).

    An SI value replaces a ratio of the same axis and vice versa; ``None`` removes a limit.
    """
    raw = {f.name: getattr(problem.limits, f.name) for f in fields(problem.limits)}
    given = call_args(overrides)  # as the caller gave them (an SI angle in rad, before its file key's deg)
    overrides = dict(overrides)
    for si_name, key in SI_ALIASES.items():
        if si_name in overrides:  # the SI name of a limit given in degrees in the file
            value = overrides.pop(si_name)
            overrides[key] = None if value is None else math.degrees(value)
    ratio_of = {ch.ratio_key: ch.accel_limit for ch in CHANNELS.values()}
    si_of = {v: k for k, v in ratio_of.items()}
    for ratio_key, si_key in ratio_of.items():  # one of the two may be None: that one is removed
        if overrides.get(ratio_key) is not None and overrides.get(si_key) is not None:
            raise ProblemError(
                f"{problem.source}: {ratio_key} = {overrides[ratio_key]!r}: expected no ratio when "
                f"{si_key} = {overrides[si_key]!r} is given (one of the two)"
            )
    for key, value in overrides.items():
        if key not in raw:
            raise ProblemError(f"{problem.source}: unknown limit {key!r}: expected one of {', '.join(raw)}")
        # A ratio replaces its SI value and vice versa; None removes the limit, in either form,
        # unless this call gives the other form a value.
        pair = ratio_of.get(key) or si_of.get(key)
        if pair is not None and (value is not None or overrides.get(pair) is None):
            raw[pair] = None
        raw[key] = value
    if not overrides:
        return problem
    try:
        return Problem.from_dict({**problem.to_dict(), "limits": raw}, source=problem.source)
    except ProblemError as exc:  # say where a bad value came from: these limits, not the file
        raise ProblemError(f"{exc} (given as {given})") from None


def resolve_limits(problem: Problem, ref: Reference) -> Limits:
    """The problem's ``[limits]`` in SI.

    Ratios are taken relative to the reference harmonic motion: ``heave_accel_ratio``
    times ``h0 omega^2``, ``pitch_accel_ratio`` times ``theta0 omega^2``.
    """
    checked = problem.limits
    values: dict[str, float] = {}
    for ch in CHANNELS.values():
        si, ratio = getattr(checked, ch.accel_limit), getattr(checked, ch.ratio_key)
        if ratio is not None:
            si = ratio * ch.reference_peak(ref)
        values[ch.accel_limit] = INF if si is None else float(si)
        rate = getattr(checked, ch.rate_limit)
        values[ch.rate_limit] = INF if rate is None else float(rate)
        jerk = getattr(checked, ch.jerk_limit)
        values[ch.jerk_limit] = INF if jerk is None else float(jerk)
    stroke = INF if checked.heave_stroke is None else float(checked.heave_stroke)
    values["heave_amplitude"] = min(ref.h0, stroke) if problem.motion.kinematics == "free" else stroke
    if checked.pitch_amplitude_deg is not None:
        values["pitch_amplitude"] = math.radians(checked.pitch_amplitude_deg)
    for name in ("heave_force", "pitch_torque", "heave_power", "pitch_power"):
        if getattr(checked, name) is not None:
            values[name] = float(getattr(checked, name))
    if checked.alpha_eff_max_deg is not None:
        values["alpha_eff"] = math.radians(checked.alpha_eff_max_deg)
    return Limits(**values)
