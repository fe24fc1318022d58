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

import casadi as ca
import numpy as np

from foilopt.io.schema import Problem, ProblemError, bad_value
from foilopt.model.channels import CHANNELS, free_channels, prescribed_channel
from foilopt.model.evaluate import motion_of, reference_of
from foilopt.model.kinematics import ModelError
from foilopt.model.limits import FIELD_OF_KEY, LIMIT_UNITS, SI_ALIASES, largest_limit

#: The design axes of a sweep (one continuation chain per combination).
DESIGN_AXES = ("strouhal", "heave_amplitude", "alpha_max_deg")


def _fail(problem: Problem, where: str, value, expected: str) -> None:
    raise ProblemError(f"{problem.source}: {bad_value(where, value, expected)}")


def _servable(problem: Problem, what: str) -> None:
    """The mode's own precondition (pitch-harmonic: theta0 + alpha_max < 90 deg) at one point."""
    if problem.motion.kinematics == "free":
        return
    try:
        motion_of(problem, "harmonic")
    except ModelError as exc:
        raise ProblemError(f"{problem.source}: {what}{exc}") from None


def ratio_unit(problem: Problem, limit: str, where: str, value, instead: str | None = None) -> float:
    """The reference harmonic motion's peak of ``limit`` (SI), the unit of its ratios
    (:func:`foilopt.model.baseline.reference_peak`); where it is zero, so that no ratio of it is
    a limit, one :class:`ProblemError` line naming ``where`` and ``value`` and what to give
    ``instead`` (default: ``limit`` in SI).

    In heave-harmonic (and free) mode the reference has no pitch where the heave alone keeps
    max |alpha| below alpha_max: theta0 = 0, and so is every pitch peak."""
    from foilopt.model.baseline import reference_peak

    peak = reference_peak(problem, limit)
    unit = LIMIT_UNITS[limit]
    # A load's peak is zero to round-off where the reference never drives that way: the harmonic
    # pitch drive of pitch-harmonic mode only absorbs power (paper-st04: 1.7e-7 W, the heave's 4.9 W).
    flow, formula = _load_scale(problem, unit)
    if not (math.isfinite(peak) and peak > LOAD_NOISE * flow):
        note = reference_of(problem).note
        why = f", under {LOAD_NOISE:g} of the flow's {formula} = {flow:.4g} {unit}: none" if flow else ""
        _fail(problem, where, value, f"{instead or f'{limit} in {unit}'} instead: the reference harmonic motion's "
              f"peak {limit}, the unit of its ratios, is {peak:g} {unit} here{why}"
              + (f" ({note})" if note else ""))  # fmt: skip
    return peak


#: A reference load peak below this fraction of the flow's scale for it (:func:`_load_scale`) is none.
LOAD_NOISE = 1e-6


def _load_scale(problem: Problem, unit: str) -> tuple[float, str]:
    """The flow's scale of a load in ``unit`` and its formula: 1/2 rho U^2 c s (N), times c (N m)
    or U (W); 0 for another unit (a motion's peak: only exactly zero is none)."""
    U, c = problem.flow.speed, problem.foil.chord
    q = 0.5 * problem.flow.density * U**2 * c * problem.foil.span
    return {"N": (q, "1/2 rho U^2 c s"), "N m": (q * c, "1/2 rho U^2 c^2 s"),
            "W": (q * U, "1/2 rho U^3 c s")}.get(unit, (0.0, ""))  # fmt: skip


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
        axis = sw.limit.split("_")[0]
        drives_prescribed = sw.limit.endswith(("_jerk", "_stroke", "_amplitude"))
        if drives_prescribed and CHANNELS[axis] not in free_channels(mode):
            _fail(problem, "[sweep] limit", sw.limit, f"a limit the optimiser decides: the {axis} is prescribed in "
                  f"{mode} mode")  # fmt: skip
        axes = {key: tuple(getattr(sw, key) or (getattr(problem.motion, key),)) for key in DESIGN_AXES}
        axes["limit_ratio"] = tuple(sorted(sw.limit_ratio, reverse=True))
        return axes, "limit_ratio"
    if len(given) == 2:
        _fail(problem, "[sweep] pitch_accel_ratio", list(sw.pitch_accel_ratio), "one swept limit, not both")
    ch = given[0] if given else (CHANNELS["pitch"] if mode == "heave-harmonic" else CHANNELS["heave"])
    if ch not in free_channels(mode):
        _fail(problem, f"[sweep] {ch.ratio_key}", list(getattr(sw, ch.ratio_key)),
              f"a limit on a channel the optimiser decides: the {ch.name} is prescribed in {mode} mode")  # fmt: skip
    axes = {key: tuple(getattr(sw, key) or (getattr(problem.motion, key),)) for key in DESIGN_AXES}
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


def check_problem(problem: Problem, studies: Iterable[str] | None = None) -> list[str]:
    """Check what the schema cannot: raise :class:`ProblemError` (one line) on bad input, and
    return warnings (one line each) about values that are valid but probably not meant.

    Parameters
    ----------
    problem : Problem
        A schema-valid problem.
    studies : iterable of str, optional
        What will be run ("profiles", "solve", "pareto", "sweep"); default the file's own
        ``studies``. The ``[sweep]`` grid is checked whenever the file sets one.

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

    # A ratio needs a unit: a limit given as a ratio of a zero reference peak would be zero.
    for ch in CHANNELS.values():
        value = getattr(problem.limits, ch.ratio_key)
        if value is not None:
            ratio_unit(problem, ch.accel_limit, f"[limits] {ch.ratio_key}", value)

    if problem.panel.correct and not problem.panel.rescore:
        _fail(problem, "[panel] correct", problem.panel.correct, "0 where [panel] rescore = false: the correction "
              "starts from the panel method's scores of the optimum and its baseline")  # fmt: skip

    # fatrop takes the NLP in stage form, which has no row for a floor (a sum over the cycle).
    obj = problem.objective
    if problem.solver.nlp_solver == "fatrop" and not ca.has_nlpsol("fatrop"):
        _fail(problem, "[solver] nlp_solver", "fatrop", f'"ipopt": this CasADi ({ca.__version__}) has no fatrop plugin')
    if problem.solver.nlp_solver == "fatrop" and (obj.maximize != "thrust" or obj.min_efficiency is not None):
        _fail(problem, "[solver] nlp_solver", "fatrop", '"ipopt" (fatrop handles maximize = "thrust" without '
              "min_efficiency)")  # fmt: skip

    if "profiles" in studies:
        p = problem.profiles
        for st in np.linspace(p.strouhal_min, p.strouhal_max, p.strouhal_points):
            _servable(problem.replace(strouhal=float(st)), "[profiles] ")
    if "sweep" in studies or _has_sweep(problem):
        axes, ratio_key = sweep_grid(problem)
        key = problem.sweep.limit if ratio_key == "limit_ratio" else ratio_key.removesuffix("_ratio")
        field, largest = FIELD_OF_KEY.get(key, key), largest_limit(key)
        ratios = list(axes[ratio_key])
        for point in sweep_points(problem):
            _servable(point, "[sweep] ")
            m = point.motion
            at = f"the design point St = {m.strouhal:g}, h0/c = {m.heave_amplitude:g}, alpha_max = {m.alpha_max_deg:g} deg"
            peak = ratio_unit(point, field, f"[sweep] {ratio_key}", ratios, f"a grid without {at}")
            if max(ratios) * peak > largest:  # the limit the chain would set: beyond its key's range
                _fail(problem, f"[sweep] {ratio_key}", ratios, f"ratios up to {largest / peak:.6g} at {at} (its "
                      f"reference peak {field} {peak:.6g} {LIMIT_UNITS[field]}; [limits] {SI_ALIASES.get(key, key)} "
                      "takes no more)")  # fmt: skip

    warnings = []
    if problem.motion.alpha_max_deg < 1.0:
        warnings.append(f"{problem.source}: [motion] alpha_max_deg = {problem.motion.alpha_max_deg:g} deg is below "
                        "1 deg: radians typed as degrees?")  # fmt: skip
    if problem.foil.chord > 2.0:
        warnings.append(f"{problem.source}: [foil] chord = {problem.foil.chord:g} m is over 2 m: millimetres or "
                        "centimetres typed as metres?")  # fmt: skip
    if ref.note:
        warnings.append(f"{problem.source}: {ref.note} (max |alpha| of the harmonic motion "
                        f"{math.degrees(ref.alpha_max_achieved):.4g} deg)")  # fmt: skip
    return warnings
