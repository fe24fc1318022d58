"""Every rule a valid problem file must also meet before any work starts: one owner.

The schema (:mod:`foilopt.io.schema`) checks each key and the rules between keys. The rules
here need the model: the reference motion (theta0), which channel a mode prescribes and what
its peak is, whether every design point of a sweep can be served. ``foilopt check``,
``optimize``, ``pareto``, ``sweep`` and ``profiles`` all call :func:`check_problem`, so
what one of them rejects, ``check`` rejects too.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from typing import NoReturn

import casadi as ca
import numpy as np

from foilopt.io.schema import Problem, ProblemError, bad_value
from foilopt.model.actuators import LOADS
from foilopt.model.channels import CHANNELS, free_channels, prescribed_channel
from foilopt.model.channels import channel as channel_named
from foilopt.model.errors import ModelError
from foilopt.model.evaluate import motion_of, reference_of
from foilopt.model.limits import FIELD_OF_KEY, LIMIT_UNITS, SI_ALIASES, largest_limit

#: The design axes of a sweep (one continuation chain per combination).
DESIGN_AXES = ("strouhal", "heave_amplitude", "alpha_max_deg")


def _fail(problem: Problem, where: str, value, expected: str) -> NoReturn:
    raise ProblemError(f"{problem.source}: {bad_value(where, value, expected)}")


def _servable(problem: Problem, what: str) -> None:
    """The mode's own precondition (pitch-harmonic: theta0 + alpha_max < 90 deg) at one point."""
    if problem.motion.kinematics == "free":
        return
    try:
        motion_of(problem, "harmonic")
    except ModelError as exc:
        raise ProblemError(f"{problem.source}: {what}{exc}") from None


def ratio_scale(problem: Problem, limit: str) -> float | None:
    """The reference harmonic motion's peak of ``limit`` (SI), the scale of its ratios
    (:func:`foilopt.model.baseline.reference_peak`); None where it is no usable scale: zero (in
    heave-harmonic or free mode the reference has no pitch where the heave alone keeps max |alpha|
    below alpha_max: theta0 = 0, and so is every pitch peak), or, for a load, under
    :data:`LOAD_TINY` of the flow's scale for it."""
    from foilopt.model.baseline import reference_peak

    peak = reference_peak(problem, limit)
    flow, _ = _load_scale(problem, LIMIT_UNITS[limit])
    return peak if math.isfinite(peak) and peak > LOAD_TINY * flow else None


def checked_ratio_scale(problem: Problem, limit: str, where: str, value, instead: str | None = None) -> float:
    """:func:`ratio_scale`, or where it is None one :class:`ProblemError` line naming ``where`` and
    ``value`` and what to give ``instead`` (default: ``limit`` in SI)."""
    from foilopt.model.baseline import reference_peak

    peak = ratio_scale(problem, limit)
    if peak is not None:
        return peak
    unit = LIMIT_UNITS[limit]
    flow, formula = _load_scale(problem, unit)
    note = reference_of(problem).note
    small = f", under {LOAD_TINY:g} of the flow's {formula} = {flow:.4g} {unit}: too small a scale" if flow else ""
    _fail(problem, where, value, f"{instead or f'{limit} in {unit}'} instead: the reference harmonic motion's peak "
          f"{limit}, the scale of its ratios, is {reference_peak(problem, limit):g} {unit} here{small}"
          + (f" ({note})" if note else ""))  # fmt: skip


#: A load's reference peak under this fraction of the flow's scale for it (:func:`_load_scale`) is
#: too small to take ratios of: the harmonic pitch drive of paper-st04 delivers a peak of 1.7e-7 W
#: at St = 0.4, where it passes through zero (4.6e-3 W at St = 0.35), against 1.92 W for
#: 1/2 rho U^3 c s; a front of ratios of it would span micro-watts.
LOAD_TINY = 1e-6


def _load_scale(problem: Problem, unit: str) -> tuple[float, str]:
    """The flow's scale of a load in ``unit`` and its formula: 1/2 rho U^2 c s (N), times c (N m)
    or U (W); 0 for another unit (a motion's peak: only exactly zero is no scale)."""
    U, c = problem.flow.speed, problem.foil.chord
    q = 0.5 * problem.flow.density * U**2 * c * problem.foil.span
    return {"N": (q, "1/2 rho U^2 c s"), "N m": (q * c, "1/2 rho U^2 c^2 s"),
            "W": (q * U, "1/2 rho U^3 c s")}.get(unit, (0.0, ""))  # fmt: skip


def _check_limit_ratios(problem: Problem, at: str = "") -> None:
    """Every ``[limits] *_ratio`` the problem sets needs a scale (:func:`checked_ratio_scale`)."""
    for ch in CHANNELS.values():
        value = getattr(problem.limits, ch.ratio_key)
        if value is not None:
            checked_ratio_scale(problem, ch.accel_limit, f"[limits] {ch.ratio_key}", value,
                                f"{ch.accel_limit} in {LIMIT_UNITS[ch.accel_limit]}{at}")  # fmt: skip


#: A limit in SI this many times the reference harmonic motion's peak of it is warned of: it holds
#: back no cycle near the case (a controls engineer cold: heave_accel = 3000 meant mm/s^2, a
#: heave_force of 12000 a typo, both solved silently as if unlimited).
LOOSE_LIMIT = 100.0


def _loose_limits(problem: Problem) -> list[str]:
    """Warnings for ``[limits]`` values in SI that are over :data:`LOOSE_LIMIT` times the reference
    harmonic motion's peak of the same quantity (a value in mm, mm/s^2 or N mm?)."""
    out = []
    for key in ("heave_accel", "pitch_accel", "heave_jerk", "pitch_jerk", "heave_stroke", *LOADS):
        value = getattr(problem.limits, key)
        if value is None:
            continue
        name = FIELD_OF_KEY.get(key, key)
        try:
            peak = ratio_scale(problem, name)
        except (ValueError, ModelError):
            continue
        if peak and value > LOOSE_LIMIT * peak:
            unit = LIMIT_UNITS.get(name, "m")
            out.append(f"{problem.source}: [limits] {key} = {value:g} {unit} is {value / peak:.3g} times the harmonic "
                       f"motion's peak {peak:.4g} {unit}: it holds no cycle near this case back (a value in mm, "
                       "mm/s^2 or N mm typed as SI?)")  # fmt: skip
    return out


#: What check_problem's doubt says of a [limits] value a sweep axis replaces (sweep() warns of it in Python).
REPLACED = "holds at no point of the sweep"


def _distinct(problem: Problem, axes: dict) -> None:
    """Refuse a ``[sweep]`` axis that repeats a value: the same design point solved twice, its rows
    counted as two (a map user's [0.3, 0.3])."""
    for key, values in axes.items():
        if values is not None and len(set(values)) < len(values):
            _fail(problem, f"[sweep] {key}", list(values), "distinct values (one is repeated)")


def sweep_grid(problem: Problem) -> tuple[dict[str, tuple[float, ...]], str]:
    """The ``[sweep]`` grid: values per design axis (the problem's own where unset) and the swept
    limit's ratio key, ratios loose to tight.

    Raises
    ------
    ProblemError
        One line, when the grid cannot be swept.
    """
    sw = problem.sweep
    mode = problem.motion.kinematics
    given = [ch for ch in CHANNELS.values() if getattr(sw, ch.ratio_key) is not None]
    if sw.limit is not None:  # another limit than an acceleration: [sweep] limit and limit_ratio
        if given:
            _fail(problem, f"[sweep] {given[0].ratio_key}", list(getattr(sw, given[0].ratio_key)),
                  f"one swept limit, not both it and [sweep] limit = {sw.limit!r}")  # fmt: skip
        check_decided(problem, sw.limit, "[sweep] limit")  # (its scale is checked per design point)
        axes = {key: tuple(getattr(sw, key) or (getattr(problem.motion, key),)) for key in DESIGN_AXES}
        _distinct(problem, {**{key: getattr(sw, key) for key in DESIGN_AXES}, "limit_ratio": sw.limit_ratio})
        axes["limit_ratio"] = tuple(sorted(sw.limit_ratio, reverse=True))
        return axes, "limit_ratio"
    if len(given) == 2:
        _fail(problem, "[sweep] pitch_accel_ratio", list(sw.pitch_accel_ratio), "one swept limit, not both")
    ch = given[0] if given else (CHANNELS["pitch"] if mode == "heave-harmonic" else CHANNELS["heave"])
    if ch not in free_channels(mode):
        _fail(problem, f"[sweep] {ch.ratio_key}", list(getattr(sw, ch.ratio_key)),
              f"a limit on a channel the optimiser decides: the {ch.name} is prescribed in {mode} mode")  # fmt: skip
    axes = {key: tuple(getattr(sw, key) or (getattr(problem.motion, key),)) for key in DESIGN_AXES}
    _distinct(problem, {**{key: getattr(sw, key) for key in DESIGN_AXES}, ch.ratio_key: getattr(sw, ch.ratio_key)})
    ratios = getattr(sw, ch.ratio_key) or (
        (getattr(problem.limits, ch.ratio_key),) if getattr(problem.limits, ch.ratio_key) is not None else None
    )
    if ratios is None:
        _fail(
            problem,
            f"[sweep] {ch.ratio_key}",
            None,
            f"the {ch.name} limit ratios to sweep (or [limits] {ch.ratio_key})",
        )
    axes[ch.ratio_key] = tuple(sorted(ratios, reverse=True))  # loose to tight along each chain
    return axes, ch.ratio_key


def sweep_points(problem: Problem) -> Iterable[Problem]:
    """Every design point (St, h0/c, alpha_max) of the problem's ``[sweep]`` grid."""
    axes, _ = sweep_grid(problem)
    for st, h0c, amax in itertools.product(*(axes[k] for k in DESIGN_AXES)):
        yield problem.replace(strouhal=st, heave_amplitude=h0c, alpha_max_deg=amax)


def _has_sweep(problem: Problem) -> bool:
    return any(v is not None for v in problem.sweep.__dict__.values())


#: A front's limits that exist in every mode (an actuator drives the prescribed motion too).
_LOAD_AXES = ("heave_force", "heave_power", "pitch_torque", "pitch_power")


def check_decided(problem: Problem, channel: str, where: str) -> None:
    """A swept limit ``channel`` (given by ``where``: ``[pareto] limit``, ``[sweep] limit`` or an
    argument) is one the optimiser decides: not a limit on the channel the mode prescribes."""
    axis = channel.split("_")[0]  # heave or pitch
    mode = problem.motion.kinematics
    if axis in CHANNELS and channel not in _LOAD_AXES and channel_named(axis) not in free_channels(mode):
        _fail(problem, where, channel, f"a limit the optimiser decides: the {axis} is prescribed in {mode} mode")


def check_front_limit(problem: Problem, channel: str, where: str) -> float:
    """A front's swept limit ``channel`` is one the optimiser decides (:func:`check_decided`), and
    the reference harmonic motion has a peak of it to scale the front by: that peak (SI)."""
    check_decided(problem, channel, where)
    field = f"{channel}_accel" if channel in CHANNELS else FIELD_OF_KEY.get(channel, channel)
    return checked_ratio_scale(problem, field, where, channel, "another limit")


def check_problem(problem: Problem, studies: Iterable[str] | None = None) -> list[str]:
    """Check what the schema cannot: raise :class:`ProblemError` (one line) on bad input, and
    return warnings (one line each) about values that are valid but probably not meant.

    Parameters
    ----------
    problem : Problem
        A schema-valid problem.
    studies : iterable of str, optional
        What will be run ("profiles", "solve", "pareto", "sweep"); default the file's own
        ``studies``. The ``[sweep]`` grid is checked whenever the file sets one, and a
        ``[pareto] limit`` other than "auto" always (a file is one set of choices: a ``solve``
        refuses one whose front could not be traced).

    Returns
    -------
    list of str
        Warnings (empty when there are none).
    """
    studies = set(problem.studies if studies is None else studies)
    mode = problem.motion.kinematics
    _servable(problem, "")
    ref = reference_of(problem)

    # A limit on the channel the mode prescribes cannot apply: its motion is fixed.
    pres = prescribed_channel(mode)
    if pres is not None:
        peak, unit = pres.reference_peak(ref), pres.accel_unit
        amplitude = (f"amplitude {ref.h0:.6g} m" if pres.name == "heave" else
                     f"amplitude {math.degrees(ref.theta0):.6g} deg")  # fmt: skip
        for key in (pres.accel_limit, pres.ratio_key, pres.rate_limit, pres.position_key, pres.jerk_limit):
            value = getattr(problem.limits, key)
            if value is not None:
                own = {pres.rate_limit: f"peak rate {pres.reference_peak(ref) / ref.omega:.6g} {pres.units[1]}",
                       pres.position_key: amplitude,
                       pres.jerk_limit: f"peak jerk {peak * ref.omega:.6g} {pres.jerk_unit}"}.get(
                    key, f"peak acceleration {peak:.6g} {unit}")  # fmt: skip
                _fail(problem, f"[limits] {key}", value,
                      f"no {pres.name} limit: the {pres.name} is prescribed in {mode} mode (its harmonic motion's "
                      f"{own})")  # fmt: skip

    # A ratio needs a scale: a limit given as a ratio of a zero reference peak would be zero.
    _check_limit_ratios(problem)

    if "solve" in studies and problem.panel.correct and not problem.panel.rescore:  # only a solve corrects
        _fail(problem, "[panel] correct", problem.panel.correct, "0 where [panel] rescore = false: the correction "
              "starts from the panel method's scores of the optimum and its baseline")  # fmt: skip

    # fatrop takes the NLP in stage form, which has no row for a floor (a sum over the cycle).
    obj = problem.objective
    if problem.solver.nlp_solver == "fatrop" and not ca.has_nlpsol("fatrop"):
        _fail(problem, "[solver] nlp_solver", "fatrop", f'"ipopt": this CasADi ({ca.__version__}) has no fatrop plugin')
    if problem.solver.nlp_solver == "fatrop" and (obj.maximize != "thrust" or obj.min_efficiency is not None):
        _fail(problem, "[solver] nlp_solver", "fatrop", '"ipopt" (fatrop handles maximize = "thrust" without '
              "min_efficiency)")  # fmt: skip

    if problem.pareto.limit != "auto":
        check_front_limit(problem, problem.pareto.limit, "[pareto] limit")

    if "profiles" in studies:
        p = problem.profiles
        for st in np.linspace(p.strouhal_min, p.strouhal_max, p.strouhal_points):
            _servable(problem.replace(strouhal=float(st)), "[profiles] ")
    if "sweep" in studies or _has_sweep(problem):
        _, ratio_key = sweep_grid(problem)
        key = problem.sweep.limit if ratio_key == "limit_ratio" else ratio_key.removesuffix("_ratio")
        field = FIELD_OF_KEY.get(key, key)
        # A chain sets an acceleration in its Limits directly, another limit through the file's key
        # (its NLP needs the rows): that one must stay in the key's range.
        largest = largest_limit(key) if ratio_key == "limit_ratio" else math.inf
        ratios = list(getattr(problem.sweep, ratio_key) or (getattr(problem.limits, ratio_key),))  # as given
        for point in sweep_points(problem):
            _servable(point, "[sweep] ")
            m = point.motion
            at = f"the design point St = {m.strouhal:g}, h0/c = {m.heave_amplitude:g}, alpha_max = {m.alpha_max_deg:g} deg"
            _check_limit_ratios(point, f" (at {at})")
            peak = checked_ratio_scale(point, field, f"[sweep] {ratio_key}", ratios, f"a grid without {at}")
            if max(ratios) * peak > largest:
                _fail(problem, f"[sweep] {ratio_key}", ratios, f"ratios up to {largest / peak:.6g} at {at} (its "
                      f"reference peak {field} {peak:.6g} {LIMIT_UNITS[field]}; [limits] {SI_ALIASES.get(key, key)} "
                      "takes no more)")  # fmt: skip

    warnings = []
    if "sweep" in studies and not _has_sweep(problem):
        warnings.append(f"{problem.source}: no [sweep] axis: the sweep is the file's one design point at its one "
                        "limit (set [sweep] axes, e.g. strouhal = [0.3, 0.4])")  # fmt: skip
    if "sweep" in studies and _has_sweep(problem):
        # a map user set [limits] heave_accel = 2.0 beside [sweep] heave_accel_ratio: it held at no point, unsaid
        _, ratio_key = sweep_grid(problem)
        if getattr(problem.sweep, ratio_key) is not None:
            swept = problem.sweep.limit if ratio_key == "limit_ratio" else ratio_key.removesuffix("_ratio")
            for key in dict.fromkeys((swept, f"{swept}_ratio", SI_ALIASES.get(swept, swept))):
                if (value := getattr(problem.limits, key, None)) is not None:
                    warnings.append(f"{problem.source}: [limits] {key} = {value:g} {REPLACED}: "
                                    f"[sweep] {ratio_key} replaces it at every point (it holds in the file's other "
                                    "studies)")  # fmt: skip
    # an angle in degrees whose value looks like radians (pi/2 and less, not 0)
    angles = {"[motion] alpha_max_deg": problem.motion.alpha_max_deg,
              "[limits] pitch_amplitude_deg": problem.limits.pitch_amplitude_deg,
              "[limits] alpha_eff_max_deg": problem.limits.alpha_eff_max_deg}  # fmt: skip
    angles |= {f"[sweep] alpha_max_deg value {i + 1}": deg for i, deg in enumerate(problem.sweep.alpha_max_deg or ())}
    for key, deg in angles.items():
        if deg is not None and 0 < deg < 1.0:
            warnings.append(f"{problem.source}: {key} = {deg:g} deg is below 1 deg: radians typed as degrees?")
    if (psi := problem.motion.phase_deg) != 0 and abs(psi) <= math.pi / 2 + 1e-3:  # a quarter period is 90, not 1.57
        warnings.append(f"{problem.source}: [motion] phase_deg = {psi:g} deg: radians typed as degrees? (the "
                        "paper's pitch lead is 90 deg)")  # fmt: skip
    warnings += _loose_limits(problem)
    if problem.foil.chord > 2.0:
        warnings.append(f"{problem.source}: [foil] chord = {problem.foil.chord:g} m is over 2 m: millimetres or "
                        "centimetres typed as metres?")  # fmt: skip
    f = problem.foil
    if f.static_moment**2 > f.mass * f.inertia * (1 + 1e-9):  # m >= m_p and I >= m_p x_cg^2, so S^2 <= m I
        warnings.append(f"{problem.source}: [foil] static_moment = {f.static_moment:g} kg m: its square is more "
                        f"than mass x inertia = {f.mass:g} kg x {f.inertia:g} kg m^2, which no rigid body has (the "
                        "heaving mass includes the pitching parts', and their inertia about the pivot is at least "
                        "m_p x_cg^2)")  # fmt: skip
    if f.heave_weight and f.static_moment and not f.weight_moment:  # a vertical axis, a centre of mass off the pivot
        warnings.append(f"{problem.source}: [foil] heave_weight = {f.heave_weight:g} N (a vertical heave) and "
                        f"static_moment = {f.static_moment:g} kg m, but no weight_moment: the pitching parts' weight "
                        "torque G cos(theta), G = (m_p x_cg - rho V_p x_b) g, is left out")  # fmt: skip
    if ref.note:
        warnings.append(f"{problem.source}: {ref.note} (max |alpha| of the harmonic motion "
                        f"{math.degrees(ref.alpha_max_achieved):.4g} deg)")  # fmt: skip
    return warnings
