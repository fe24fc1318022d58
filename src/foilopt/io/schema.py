"""Problem files: the declared schema, validation, and :class:`Problem`.

Every key is declared once, as a dataclass field carrying its unit, default,
valid range and description (dymos/do-mpc style). Validation (at construction:
``FlowSection(speed=-1)`` raises as a file would), the README's reference table
(``foilopt keys``), the JSON Schema for editors (``foilopt schema``) and error
messages all read these declarations. A bad value raises :class:`ProblemError`
with one line naming the file, the key, the value and what was expected.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import re
import textwrap
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np


class ProblemError(ValueError):
    """A problem file or dict that does not follow the schema (one-line message)."""


def bad_value(where: str, value: Any, expected: str) -> str:
    """``[limits] heave_accel = -1.0: expected ...``: a key, its value (``unset`` for None: no
    file holds None) and what it should be, as every bad-input line says it."""
    return f"{where} = {'unset' if value is None else repr(value)}: expected {expected}"


def option(
    default: Any,
    *,
    unit: str,
    doc: str,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: tuple[str, ...] | None = None,
    multiple_of: int | None = None,
) -> Any:
    """Declare one problem-file key: its default, unit, range and meaning."""
    meta = {
        "unit": unit,
        "doc": doc,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "hi_open": hi_open,
        "choices": choices,
        "multiple_of": multiple_of,
    }
    return field(default=default, metadata=meta)


def expectation(f: dataclasses.Field) -> str:
    """Human-readable statement of what a key accepts, e.g. ``a number in (0, 100]``."""
    m, kind_name = f.metadata, _kind(f)
    if kind_name.startswith("tuple["):
        elem = _elem_kind(kind_name)
        what = {"float": "finite numbers", "str": "strings"}[elem]
        return (
            f"a non-empty list of {what}"
            + (_range_text(m) or "")
            + (" from " + ", ".join(f'"{c}"' for c in m["choices"]) if m["choices"] else "")
        )
    if m["choices"]:
        return "one of " + ", ".join(f'"{c}"' for c in m["choices"])
    if kind_name == "bool":
        return "true or false"
    return {"float": "a finite number", "int": "an integer", "str": "a string"}[kind_name] + _range_text(m)


def _range_text(m) -> str:
    kind = ""
    if m["lo"] is not None and m["hi"] is not None:
        left = "(" if m["lo_open"] else "["
        right = ")" if m["hi_open"] else "]"
        kind += f" in {left}{m['lo']:g}, {m['hi']:g}{right}"
    elif m["lo"] is not None:
        kind += f" {'>' if m['lo_open'] else '>='} {m['lo']:g}"
    if m["multiple_of"]:
        kind += f", a multiple of {m['multiple_of']}"
    return kind


def _elem_kind(kind: str) -> str:
    """``tuple[float, ...]`` -> ``float``."""
    return kind.removeprefix("tuple[").split(",")[0].strip()


def _kind(f: dataclasses.Field) -> str:
    name = f.type if isinstance(f.type, str) else f.type.__name__
    return name.removesuffix(" | None")


def _optional(f: dataclasses.Field) -> bool:
    """Optional keys (``float | None``) may be left out: None means "not set"."""
    return str(f.type).endswith("| None")


def _check_value(f: dataclasses.Field, value: Any) -> Any:
    """Return the value converted to the field's type, or raise ``ValueError`` (the expectation)."""
    m, kind = f.metadata, _kind(f)
    if value is None and _optional(f):
        return None
    if kind.startswith("tuple["):
        if not isinstance(value, list | tuple) or not 0 < len(value) <= 10_000:
            raise ValueError(expectation(f))
        return tuple(_check_scalar(_elem_kind(kind), m, v, f) for v in value)
    return _check_scalar(kind, m, value, f)


def _passes(f: dataclasses.Field, value: Any) -> bool:
    """Whether ``value`` is one the key takes."""
    try:
        _check_value(f, value)
    except ValueError:
        return False
    return True


def is_bool(value: Any) -> bool:
    """True and False, NumPy's too (``numpy.bool_`` is no ``bool``)."""
    return isinstance(value, bool | np.bool_)


def _check_scalar(kind: str, m, value: Any, f: dataclasses.Field) -> Any:
    if kind == "bool":
        if not is_bool(value):
            raise ValueError(expectation(f))
        return bool(value)
    if kind == "str":
        if not isinstance(value, str) or (m["choices"] and value not in m["choices"]):
            raise ValueError(expectation(f))
        return value
    # NumPy's scalars too (a notebook's loop over np.arange gives numpy.int64, not int)
    if is_bool(value) or not isinstance(value, numbers.Real):
        raise ValueError(expectation(f))
    if kind == "int":
        if not isinstance(value, numbers.Integral):
            raise ValueError(expectation(f))
    elif not math.isfinite(value):
        raise ValueError(expectation(f))
    lo, hi = m["lo"], m["hi"]
    if lo is not None and (value < lo or (m["lo_open"] and value == lo)):
        raise ValueError(expectation(f))
    if hi is not None and (value > hi or (m["hi_open"] and value == hi)):
        raise ValueError(expectation(f))
    if m["multiple_of"] and value % m["multiple_of"]:
        raise ValueError(expectation(f))
    return float(value) if kind == "float" else int(value)


class Section:
    """Base of every ``[section]``: each field is validated and converted when the section is
    built, so a section made in Python is as safe as one read from a file."""

    section: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            try:
                converted = _check_value(f, value)
            except ValueError as exc:
                unit = f.metadata["unit"]  # a number's unit, where it has one ("0.4 m/s" is not a number)
                unit = f" ({unit})" if unit not in ("-", "") and _kind(f) not in ("str", "bool") else ""
                hint = ""
                if _kind(f) == "int" and isinstance(value, float) and value.is_integer() and _passes(f, int(value)):
                    hint = f": write {int(value)}, not {value!r} (a number with a point or exponent is not an integer)"
                raise ProblemError(f"[{self.section}] {f.name} = {value!r}: expected {exc}{unit}{hint}") from None
            object.__setattr__(self, f.name, converted)
        self._cross_check()

    def _cross_check(self) -> None:
        """Rules between keys of this section (none by default)."""

    def _fail(self, key: str, value: Any, expected: str) -> None:
        raise ProblemError(bad_value(f"[{self.section}] {key}", value, expected))


@dataclass(frozen=True)
class FlowSection(Section):
    """``[flow]``: the free stream."""

    section: ClassVar[str] = "flow"

    speed: float = option(0.4, unit="m/s", doc="free-stream speed U", lo=1e-3, hi=100)
    density: float = option(1000.0, unit="kg/m^3", doc="fluid density rho", lo=1e-3, hi=1e5)


@dataclass(frozen=True)
class FoilSection(Section):
    """``[foil]``: the foil's section, drag coefficients and the masses its actuators move."""

    section: ClassVar[str] = "foil"

    chord: float = option(0.1, unit="m", doc="chord c", lo=1e-4, hi=100)
    span: float = option(
        0.6,
        unit="m",
        doc="span s (forces are per unit span; s only scales dimensional totals)",
        lo=0,
        hi=1000,
        lo_open=True,
    )
    pivot: float = option(1 / 3, unit="-", doc="pivot x0, fraction of chord from the leading edge", lo=0, hi=1)
    thickness: float = option(
        0.12, unit="t/c", doc="thickness of the NACA 00tt section (the panel method's geometry; the quasi-steady "
        "and unsteady models are thin-airfoil theory)", lo=0.005, hi=0.3,
    )  # fmt: skip
    cd_friction: float = option(0.02, unit="-", doc="friction drag coefficient CDF (at alpha = 0)", lo=0, hi=10)
    cd_crossflow: float = option(0.0, unit="-", doc="cross-flow drag coefficient CDP (at alpha = 90 deg)", lo=0, hi=10)
    mass: float = option(
        0.0, unit="kg", doc="heaving mass m the heave actuator moves: foil plus carriage", lo=0, hi=1e6
    )
    inertia: float = option(0.0, unit="kg m^2", doc="pitching inertia I of the foil about the pivot", lo=0, hi=1e6)
    static_moment: float = option(
        0.0, unit="kg m", doc="static moment S = m_p x_cg of the pitching parts about the pivot: their mass times "
        "their centre of mass's distance aft of the pivot (negative: ahead); couples heave and pitch inertia",
        lo=-1e6, hi=1e6,
    )  # fmt: skip
    heave_weight: float = option(
        0.0, unit="N", doc="static load W the heave actuator holds, along -y: (m - rho V) g where the heave is "
        "vertical (+y up; negative if buoyant); 0 where it is horizontal or a counterweight carries it",
        lo=-1e7, hi=1e7,
    )  # fmt: skip
    weight_moment: float = option(
        0.0, unit="N m", doc="the pitching parts' weight moment G about the pivot at theta = 0, nose-up: "
        "(m_p x_cg - rho V_p x_b) g where the heave is vertical; the pitch actuator holds G cos(theta); 0 where "
        "it is horizontal", lo=-1e7, hi=1e7,
    )  # fmt: skip


@dataclass(frozen=True)
class MotionSection(Section):
    """``[motion]``: the kinematic mode and the reference harmonic motion."""

    section: ClassVar[str] = "motion"

    kinematics: str = option(
        "pitch-harmonic",
        unit="-",
        doc="which motion is prescribed harmonic (free: both decided, optimiser only)",
        choices=("pitch-harmonic", "heave-harmonic", "free"),
    )
    strouhal: float = option(0.4, unit="-", doc="Strouhal number St = 2 h0 f / U", lo=1e-3, hi=2)
    heave_amplitude: float = option(0.75, unit="h0/c", doc="nominal heave amplitude h0 over chord", lo=1e-3, hi=20)
    alpha_max_deg: float = option(
        15.0, unit="deg", doc="angle-of-attack amplitude alpha_max", lo=0, hi=90, lo_open=True, hi_open=True
    )
    phase_deg: float = option(90.0, unit="deg", doc="pitch lead psi of the reference motion", lo=-180, hi=180)


@dataclass(frozen=True)
class ModelSection(Section):
    """``[model]``: force-model options and the evaluation grid."""

    section: ClassVar[str] = "model"

    forces: str = option(
        "quasi-steady", unit="-",
        doc="force model of evaluate and the NLP: the paper's quasi-steady one, or unsteady thin-airfoil theory "
        "(Wagner lag, Garrick suction)",
        choices=("quasi-steady", "unsteady"),
    )  # fmt: skip
    theodorsen: str = option(
        "abs", unit="-", doc="quasi-steady model: circulatory lift factor F(k): abs(C(k)), Re C(k) or 1",
        choices=("abs", "real", "none"),
    )  # fmt: skip
    samples: int = option(
        4000,
        unit="cells",
        doc="uniform midpoint grid for cycle means and trajectories",
        lo=8,
        hi=2_000_000,
        multiple_of=4,
    )


@dataclass(frozen=True)
class ProfilesSection(Section):
    """``[profiles]``: the paper's profile study (``foilopt profiles``)."""

    section: ClassVar[str] = "profiles"

    strouhal_min: float = option(0.2, unit="-", doc="lowest Strouhal number of the study", lo=1e-3, hi=2)
    strouhal_max: float = option(0.7, unit="-", doc="highest Strouhal number of the study", lo=1e-3, hi=2)
    strouhal_points: int = option(26, unit="-", doc="Strouhal numbers, evenly spaced", lo=2, hi=1000)
    beta_points: int = option(40, unit="-", doc="beta values in (0, 1] for the Fig. 9 contours", lo=2, hi=1000)
    thrust_loss: float = option(
        0.10,
        unit="-",
        doc="Table 1: largest beta whose CT is within this fraction of square's",
        lo=0,
        hi=1,
        lo_open=True,
        hi_open=True,
    )

    def _cross_check(self) -> None:
        if self.strouhal_min >= self.strouhal_max:
            self._fail("strouhal_max", self.strouhal_max, f"a value above strouhal_min = {self.strouhal_min!r}")


@dataclass(frozen=True)
class PanelSection(Section):
    """``[panel]``: the 2-D unsteady panel method that re-scores every optimiser result."""

    section: ClassVar[str] = "panel"

    rescore: bool = option(
        True, unit="-", doc="re-score every optimum and its baseline by the panel method (gain_panel beside gain)"
    )
    every: int = option(1, unit="-", doc="fronts and sweeps: re-score every k-th point (the first and last always)",
                        lo=1, hi=10000)  # fmt: skip
    panels: int = option(120, unit="-", doc="body panels (cosine spacing)", lo=20, hi=2000, multiple_of=2)
    steps: int = option(100, unit="-", doc="time steps per cycle (gains move by 0.1% from 100 to 400)", lo=20, hi=10000)
    cycles: int = option(4, unit="-", doc="cycles simulated from rest; the last one is scored", lo=2, hi=50)
    free_wake: bool = option(False, unit="-", doc="convect the wake with the local flow (slower) instead of at U")
    correct: int = option(
        0, unit="-", doc="foilopt solve: steps of the trust-region correction loop, each scoring at most one "
        "candidate by the panel method (0: off)", lo=0, hi=200,
    )  # fmt: skip


@dataclass(frozen=True)
class LimitsSection(Section):
    """``[limits]``: actuation limits of the optimiser, all optional.

    Each acceleration limit is given in SI or relative to the reference harmonic
    motion (not both); ``free`` mode needs a heave and a pitch acceleration limit.
    """

    section: ClassVar[str] = "limits"

    heave_accel: float | None = option(None, unit="m/s^2", doc="max |hddot|", lo=0, hi=1e6, lo_open=True)
    heave_accel_ratio: float | None = option(
        None, unit="-", doc="max |hddot| over h0 omega^2 (the harmonic heave's peak)", lo=0, hi=1e4, lo_open=True
    )
    pitch_accel: float | None = option(None, unit="rad/s^2", doc="max |thetaddot|", lo=0, hi=1e7, lo_open=True)
    pitch_accel_ratio: float | None = option(
        None,
        unit="-",
        doc="max |thetaddot| over theta0 omega^2 (the harmonic pitch's peak; refused where theta0 = 0: give pitch_accel)",
        lo=0,
        hi=1e4,
        lo_open=True,
    )
    heave_rate: float | None = option(None, unit="m/s", doc="max |hdot|", lo=0, hi=1e4, lo_open=True)
    pitch_rate: float | None = option(None, unit="rad/s", doc="max |thetadot|", lo=0, hi=1e5, lo_open=True)
    heave_jerk: float | None = option(
        None, unit="m/s^3", doc="max |dhddot/dt|: the heave acceleration becomes continuous (piecewise linear)",
        lo=0, hi=1e9, lo_open=True,
    )  # fmt: skip
    pitch_jerk: float | None = option(
        None, unit="rad/s^3", doc="max |dthetaddot/dt|: the pitch acceleration becomes continuous (piecewise linear)",
        lo=0, hi=1e10, lo_open=True,
    )  # fmt: skip
    heave_stroke: float | None = option(
        None, unit="m", doc="max |h|, half the carriage's travel (pitch-harmonic and free modes; free mode also "
        "keeps |h| <= h0)", lo=0, hi=1e4, lo_open=True,
    )  # fmt: skip
    pitch_amplitude_deg: float | None = option(
        None, unit="deg", doc="max |theta| (heave-harmonic and free modes)", lo=0, hi=90, lo_open=True, hi_open=True
    )
    heave_force: float | None = option(
        None, unit="N", doc="max |F_h|, the heave actuator's force on the foil (m hddot - span x lateral force, with [foil] static_moment and heave_weight: README, Loads)",
        lo=0, hi=1e9, lo_open=True,
    )  # fmt: skip
    pitch_torque: float | None = option(
        None, unit="N m", doc="max |Q|, the pitch actuator's torque (I thetaddot - span x moment, with [foil] static_moment and "
        "weight_moment: README, Loads)", lo=0, hi=1e9,
        lo_open=True,
    )  # fmt: skip
    heave_power: float | None = option(
        None, unit="W", doc="max F_h hdot, the power the heave drive delivers (what the foil gives back is not "
        "limited)", lo=0, hi=1e9, lo_open=True,
    )  # fmt: skip
    pitch_power: float | None = option(
        None, unit="W", doc="max Q thetadot, the power the pitch drive delivers (what it absorbs is not limited)",
        lo=0, hi=1e9, lo_open=True,
    )  # fmt: skip
    alpha_eff_max_deg: float | None = option(
        None, unit="deg", doc="max |alpha_eff|, the effective angle at the three-quarter chord (pitch-rate downwash "
        "included); 30.7 keeps a cycle inside the shipped measurements' motions (no model here sees separation)", lo=0,
        hi=90, lo_open=True, hi_open=True,
    )  # fmt: skip

    def _cross_check(self) -> None:
        for axis in ("heave", "pitch"):
            si, ratio = getattr(self, f"{axis}_accel"), getattr(self, f"{axis}_accel_ratio")
            if si is not None and ratio is not None:
                self._fail(
                    f"{axis}_accel_ratio",
                    ratio,
                    f"no ratio when {axis}_accel = {si!r} is given (keep one of the two: --unset "
                    f"limits.{axis}_accel_ratio or --unset limits.{axis}_accel; {axis}_accel_ratio=None or "
                    f"{axis}_accel=None in replace())",
                )


@dataclass(frozen=True)
class ObjectiveSection(Section):
    """``[objective]``: what the optimiser maximises."""

    section: ClassVar[str] = "objective"

    maximize: str = option(
        "thrust", unit="-", doc="mean thrust CT, or efficiency CT/CP", choices=("thrust", "efficiency")
    )
    min_ct: float | None = option(
        None, unit="-", doc="CT floor (required with maximize = efficiency, > 0)", lo=-10, hi=100
    )
    min_efficiency: float | None = option(
        None, unit="-", doc="efficiency floor (with maximize = thrust)", lo=0, hi=1, hi_open=True
    )

    def _cross_check(self) -> None:
        if self.maximize == "efficiency":
            if self.min_ct is None:
                self._fail("min_ct", None, 'a CT floor when maximize = "efficiency"')
            if self.min_ct <= 0:
                self._fail("min_ct", self.min_ct, "a positive CT floor: efficiency is defined only where CT > 0")
            if self.min_efficiency is not None:
                self._fail("min_efficiency", self.min_efficiency, 'no efficiency floor when maximize = "efficiency"')
        elif self.min_ct is not None:
            self._fail("min_ct", self.min_ct, 'no CT floor when maximize = "thrust" (use min_efficiency)')


@dataclass(frozen=True)
class SolverSection(Section):
    """``[solver]``: the collocation mesh and Ipopt."""

    section: ClassVar[str] = "solver"

    scheme: str = option("legendre", unit="-", doc="collocation points", choices=("legendre", "radau"))
    degree: int = option(3, unit="-", doc="collocation polynomial degree d (at least 2 with radau)", lo=1, hi=9)
    intervals: int = option(100, unit="-", doc="mesh intervals N over one cycle", lo=8, hi=4000)
    control: str = option(
        "constant", unit="-", doc="the free accelerations on each mesh interval: constant (one control per interval), "
        "or linear (two, its end values; they may jump between intervals): a fifth of the mesh error at N = 100 on "
        "paper-st04, less thrust near a front's tightest limits, and in free mode other local optima from mesh to "
        "mesh (benchmarks/fast_fronts.py, linear_controls.py); with a jerk limit they are continuous and piecewise "
        "linear either way",
        choices=("constant", "linear"),
    )  # fmt: skip
    regularization: float = option(
        1e-6, unit="-", doc="weight of the penalty on control jumps between intervals (against chattering)", lo=0, hi=1
    )
    verify_factor: int = option(
        20, unit="-", doc="dense verification grid: this many uniform cells per mesh interval", lo=20, hi=400
    )
    mesh_tol: float = option(
        1e-3, unit="-", doc="converged when the objective's relative change between the two meshes of the mesh check "
        "is less than this (or, on two successive pairs of meshes, its absolute change less than mesh_atol)",
        lo=1e-9, hi=0.5,
    )  # fmt: skip
    mesh_atol: float = option(
        1e-4, unit="-", doc="converged also when the objective changes by less than this in absolute terms (in CT, "
        "or in efficiency) on two successive doublings: near a zero objective a relative change is ill-conditioned "
        "(a front's point at CT = -0.004 needed N = 800 to pass mesh_tol alone); 0 judges by mesh_tol alone",
        lo=0, hi=0.5,
    )  # fmt: skip
    mesh_estimate: str = option(
        "half", unit="-", doc="how the mesh check judges a mesh: against a solve on half its intervals, reporting the finer "
        "mesh of the pair that passes (against a solve on 4N, or 2N above N = 400, its change bounded the reported "
        "CT's error at 250 of 260 verified points of the shipped fronts in the prescribed modes, and was within 1.52x "
        "of it at the others; 16 of 19 in free mode, within 2.42x; no error exceeded the check's tolerance: "
        "benchmarks/mesh_bound.py), "
        "or against a re-solve on twice its intervals, reporting the coarser (against N = 800 the change understated "
        "that error at 40 of paper-st04's 40 points)",
        choices=("half", "double"),
    )  # fmt: skip
    max_intervals: int | None = option(
        None, unit="-", doc="refine the mesh (doubling N) up to this many intervals (unset: 8 x intervals)",
        lo=8, hi=64000,
    )  # fmt: skip
    nlp_solver: str = option(
        "ipopt", unit="-", doc="the NLP solver: Ipopt, or fatrop (a Riccati interior-point method on the NLP in stage "
        "form, then an Ipopt polish, Ipopt alone where it fails; thrust goals without an efficiency floor, constant "
        "controls): its "
        "solves were faster at N = 400 and as fast at N = 800 in the last run, slower below, and its solver takes "
        "longer to build (benchmarks/fatrop_foilopt.py)",
        choices=("ipopt", "fatrop"),
    )  # fmt: skip
    max_iter: int = option(3000, unit="-", doc="Ipopt iteration limit", lo=1, hi=100000)
    warm_max_iter: int | None = option(
        None, unit="-", doc="Ipopt iteration limit of a warm start (from a solution's primal and dual values; at most "
        "max_iter), after which the solve is restarted without multipliers. Unset: 300 in the "
        "prescribed modes, where no warm start of the shipped fronts and sweeps took more than 128 iterations but three "
        "that stalled against a bound (2,628, 3,000 and 3,000); max_iter in free mode, where long warm starts found better "
        "optima than the restart does (benchmarks/warm_stalls.py)",
        lo=1, hi=100000,
    )  # fmt: skip
    warm_start_push: float = option(
        1e-8, unit="-", doc="how far Ipopt pushes a warm start inside its bounds (warm_start_bound_push, and the slack "
        "and multiplier pushes, in the NLP's scaled units): every start from a solution's primal and dual values "
        "(a neighbouring point's on each mesh, a back-off round's, the fatrop polish's) but the first try from the "
        "optimum of the same NLP without its penalty, which keeps 1e-8. A neighbour's optimum violates the new limit "
        "by the limit's step, and pushed only 1e-8 inside, its first steps are cut short. With 1e-3 (Ipopt's own "
        "default) the shipped fronts and sweeps take 42% fewer Ipopt iterations on their reported meshes in "
        "pitch-harmonic mode, 21% more in heave-harmonic mode and 64% fewer in free mode, but 44 of their 340 points "
        "change CT by more than 1e-6 (relative): 22 up, 22 down, by up to 4.2e-4 in the prescribed modes, and two "
        "free-mode points fall to worse optima, 31% and 25% lower (benchmarks/warm_push.py)",
        lo=1e-12, hi=0.1,
    )  # fmt: skip
    front_order: str = option(
        "loose_first", unit="-", doc="the order a front's or a sweep chain's limits are solved in, each point "
        "warm-started from the one before: loose_first (the tighter point starts from a cycle that violates its limit "
        "by the step), or tight_first (the looser point starts from a cycle that meets it). On the shipped fronts and "
        "sweeps in the prescribed modes tight_first takes 26% fewer Ipopt iterations on the reported meshes, and of "
        "their 320 points 77 come out higher (by up to 1.4e-3, relative), 40 lower (by up to 3.9e-5 on the same mesh, "
        "4.8e-4 on another) and 203 within 1e-6; in free mode CT moves by up to +30% (on another mesh) and -24% (a "
        "point turned unconverged, as two more did); on the 1,000-point map of benchmarks/sweep_map.py 15% faster with "
        "constant controls and 7% with linear ones in the last run (an earlier one found no gain), and CT as often "
        "lower as higher (benchmarks/front_order.py, optimum_spread.py)",
        choices=("loose_first", "tight_first"),
    )  # fmt: skip
    tol: float = option(1e-9, unit="-", doc="Ipopt convergence tolerance", lo=1e-14, hi=1e-2)

    def _cross_check(self) -> None:
        if self.scheme == "radau" and self.degree < 2:
            # Its one point is the interval's end: the right-endpoint rule, first order. On the paper
            # case its CT is 6.3%, 1.9% and 0.94% off the dense grid's at N = 36, 100 and 200 (2/N),
            # so the dense-grid check (1e-4) fails where the mesh check (1e-3) would stop refining.
            self._fail("degree", self.degree, 'at least 2 with scheme = "radau" (one Radau point is the right-endpoint '
                       "rule, first order: the paper case's CT is 1.9% off the dense grid's at N = 100 and 0.9% at "
                       "N = 200, where the dense-grid check asks for 1e-4)")  # fmt: skip
        if self.control == "linear" and self.degree < 2:
            self._fail("control", self.control, "degree >= 2 (a linear acceleration makes the rate a parabola)")
        if self.max_intervals is not None and self.max_intervals < self.intervals:
            self._fail("max_intervals", self.max_intervals, f"at least intervals = {self.intervals}")

    @property
    def finest(self) -> int:
        """The most intervals mesh refinement may use."""
        return self.max_intervals if self.max_intervals is not None else 8 * self.intervals


@dataclass(frozen=True)
class ParetoSection(Section):
    """``[pareto]``: the default front of ``foilopt pareto`` and ``foilopt.pareto`` (the command
    line's flags and the call's arguments override it)."""

    section: ClassVar[str] = "pareto"

    points: int = option(40, unit="-", doc="limits on the front, loose to tight", lo=2, hi=10000)
    limit: str = option(
        "auto", unit="-", doc="swept limit: an acceleration, heave or pitch (also spelt heave_accel, pitch_accel; "
        "auto: pitch in heave-harmonic mode, else heave) or an actuator load, jerk or amplitude limit",
        choices=("auto", "heave", "pitch", "heave_accel", "pitch_accel", "heave_force", "pitch_torque", "heave_power",
                 "pitch_power", "heave_jerk", "pitch_jerk", "heave_stroke", "pitch_amplitude"),
    )  # fmt: skip


SWEEP_AXES = ("strouhal", "heave_amplitude", "alpha_max_deg", "heave_accel_ratio", "pitch_accel_ratio", "limit_ratio")
#: What ``[sweep] limit`` (and ``[pareto] limit``) may name besides the accelerations.
OTHER_LIMITS = ("heave_force", "pitch_torque", "heave_power", "pitch_power", "heave_jerk", "pitch_jerk",
                "heave_stroke", "pitch_amplitude")  # fmt: skip


@dataclass(frozen=True)
class SweepSection(Section):
    """``[sweep]``: the design-space grid of ``foilopt sweep`` (each axis optional: default the
    problem's own value). Points with the same St, h0/c and alpha_max form one continuation
    chain over the acceleration ratio, loose to tight."""

    section: ClassVar[str] = "sweep"

    strouhal: tuple[float, ...] | None = option(None, unit="-", doc="Strouhal numbers", lo=1e-3, hi=2)
    heave_amplitude: tuple[float, ...] | None = option(
        None, unit="h0/c", doc="heave amplitudes over chord", lo=1e-3, hi=20
    )
    alpha_max_deg: tuple[float, ...] | None = option(
        None, unit="deg", doc="angle-of-attack amplitudes", lo=0, hi=90, lo_open=True, hi_open=True
    )
    heave_accel_ratio: tuple[float, ...] | None = option(
        None, unit="-", doc="heave acceleration limits over h0 omega^2", lo=0, hi=1e4, lo_open=True
    )
    pitch_accel_ratio: tuple[float, ...] | None = option(
        None,
        unit="-",
        doc="pitch acceleration limits over theta0 omega^2 (every design point needs theta0 > 0)",
        lo=0,
        hi=1e4,
        lo_open=True,
    )
    limit: str | None = option(
        None, unit="-", doc="chain over another limit than an acceleration: its values are limit_ratio times the "
        "harmonic motion's peak of it", choices=OTHER_LIMITS,
    )  # fmt: skip
    limit_ratio: tuple[float, ...] | None = option(
        None, unit="-", doc="values of [sweep] limit over the harmonic motion's peak of it", lo=0, hi=1e4, lo_open=True
    )
    map_axes: tuple[str, ...] | None = option(
        None,
        unit="-",
        doc="the two axes of the gain map, each given two or more values (default: the first two that vary)",
        choices=SWEEP_AXES,
    )

    def _cross_check(self) -> None:
        axes = self.map_axes
        if axes is not None and (len(axes) != 2 or axes[0] == axes[1]):
            self._fail("map_axes", list(axes), "two different axis names")
        if axes is not None:  # a map over an axis that takes one value is a line drawn as an empty map
            varying = [k for k in SWEEP_AXES if len(set(getattr(self, k) or ())) > 1]
            for axis in axes:
                if axis not in varying:
                    self._fail("map_axes", list(axes), f"axes that [sweep] gives two or more values ({axis} "
                               f"takes one; those that vary: {', '.join(varying) or 'none'})")  # fmt: skip
        if (self.limit is None) != (self.limit_ratio is None):  # the missing one of the pair is named
            self._fail("limit_ratio" if self.limit is not None else "limit", None,
                       "limit and limit_ratio together (which limit, and its ratios)")  # fmt: skip


SECTIONS: dict[str, type[Section]] = {
    cls.section: cls
    for cls in (
        FlowSection, FoilSection, MotionSection, ModelSection, PanelSection, ProfilesSection, LimitsSection,
        ObjectiveSection, SolverSection, ParetoSection, SweepSection,
    )
}  # fmt: skip
#: What ``foilopt regenerate`` runs for a file that lists them in its top-level ``studies`` key.
STUDIES: tuple[str, ...] = ("profiles", "solve", "pareto", "sweep", "crosscheck")
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,79}$")


def _key_index() -> dict[str, str]:
    """Map each key name to its section. Names are unique outside ``[sweep]``, whose axes
    repeat the keys they sweep; those are reached as ``"sweep.<key>"``."""
    index: dict[str, str] = {}
    for sec, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            index[f"{sec}.{f.name}"] = sec
            if sec != "sweep":
                index[f.name] = sec
    return index


KEY_SECTION = _key_index()


@dataclass(frozen=True)
class Problem:
    """A validated foil problem: one named case, with every key at its value or default.

    Build it with :meth:`from_toml` or :meth:`from_dict`; derive a changed copy with
    :meth:`replace`. Sections are attributes (``problem.motion.strouhal``).
    """

    name: str = "paper-st04"
    flow: FlowSection = field(default_factory=FlowSection)
    foil: FoilSection = field(default_factory=FoilSection)
    motion: MotionSection = field(default_factory=MotionSection)
    model: ModelSection = field(default_factory=ModelSection)
    panel: PanelSection = field(default_factory=PanelSection)
    profiles: ProfilesSection = field(default_factory=ProfilesSection)
    limits: LimitsSection = field(default_factory=LimitsSection)
    objective: ObjectiveSection = field(default_factory=ObjectiveSection)
    solver: SolverSection = field(default_factory=SolverSection)
    pareto: ParetoSection = field(default_factory=ParetoSection)
    sweep: SweepSection = field(default_factory=SweepSection)
    studies: tuple[str, ...] = ()
    source: str = field(default="<dict>", compare=False)

    def __post_init__(self) -> None:
        def fail(where: str, value: Any, expected: str) -> None:
            raise ProblemError(f"{self.source}: {bad_value(where, value, expected)}")

        if not isinstance(self.name, str) or not _NAME_RE.match(self.name):
            fail("name", self.name, "1-80 characters of letters, digits, '.', '_' or '-'")
        studies = self.studies
        if not isinstance(studies, list | tuple) or any(s not in STUDIES for s in studies):
            fail("studies", studies, "a list of " + ", ".join(f'"{s}"' for s in STUDIES))
        object.__setattr__(self, "studies", tuple(studies))
        for sec, sec_cls in SECTIONS.items():
            if not isinstance(getattr(self, sec), sec_cls):
                fail(sec, getattr(self, sec), f"a {sec_cls.__name__} (the section [{sec}])")
        lim = self.limits
        if self.motion.kinematics == "free":
            for axis in ("heave", "pitch"):
                if getattr(lim, f"{axis}_accel") is None and getattr(lim, f"{axis}_accel_ratio") is None:
                    fail(
                        f"[limits] {axis}_accel",
                        None,
                        f'a {axis} acceleration limit ({axis}_accel or {axis}_accel_ratio): kinematics = "free" needs both',
                    )

    @classmethod
    def from_toml(cls, path: str | Path, overrides: dict[str, Any] | None = None, *, cli: bool = False) -> Problem:
        """Read and validate a TOML problem file (UTF-8, with or without a byte-order mark). Without a
        ``name`` the problem takes the file's (its stem): its results go to a folder of that name.

        Parameters
        ----------
        path : str or Path
            The file.
        overrides : dict, optional
            ``{"section.key": value}`` (or ``{"name": value}``) set over the file's keys before
            validation, as the command line's ``--set section.key=value`` does; a value of
            :data:`UNSET` drops the file's key (``--unset section.key``), so its default applies.
        cli : bool
            Messages name an override as the command line gave it (``--set section.key``), not as
            ``overrides['section.key']``.

        Raises
        ------
        ProblemError
            One line: file, key, value and expectation.
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8-sig")
        except OSError as exc:
            raise ProblemError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
        except UnicodeDecodeError as exc:
            raise ProblemError(f"{path}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ProblemError(f"{path}: not valid TOML ({exc})") from None

        def given(dotted: str, value: Any) -> str:  # an override, in the caller's terms
            if cli:
                return f"{'--unset' if value is UNSET else '--set'} {dotted}"
            return f"overrides[{dotted!r}]" + (" = UNSET" if value is UNSET else "")

        for dotted, value in (overrides or {}).items():
            _set_key(data, dotted, value, f"{path}: {given(dotted, value)}")
        if "name" not in data:  # the results go to a folder of the file's own name, not the paper case's
            if not _NAME_RE.match(path.stem):
                raise ProblemError(f"{path}: name = unset: expected a name for the results folder (the file's own, "
                                   f"{path.stem!r}, is not one: 1-80 letters, digits, '.', '_' or '-', starting with a letter or digit)")  # fmt: skip
            data["name"] = path.stem
        try:
            return cls.from_dict(data, source=str(path))
        except ProblemError as exc:  # say where a bad value came from: not the file, the command line
            for dotted, value in (overrides or {}).items():
                sec, _, key = dotted.rpartition(".")
                if value is not UNSET and (f"[{sec}] {key} = " if sec else f"{key} = ") in str(exc):
                    raise ProblemError(f"{exc} (given by {given(dotted, value)})") from None
            raise

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>") -> Problem:
        """Validate a nested dict with the TOML layout (``{"flow": {"speed": 0.4}, ...}``). Without a
        ``name`` it is the paper case's, ``paper-st04`` (a dict has no file name to take, as
        :meth:`from_toml` does)."""
        if not isinstance(data, dict):
            raise ProblemError(f"{source}: expected a table of sections, got {type(data).__name__}")
        known_top = {"name", "studies", *SECTIONS}
        for key in data:
            if key not in known_top:
                where = f"section [{key}]" if isinstance(data[key], dict) else f"key {key!r}"
                raise ProblemError(
                    f"{source}: unknown {where}: expected name, studies or one of the sections "
                    + ", ".join(f"[{s}]" for s in SECTIONS)
                )
        sections = {}
        for sec, sec_cls in SECTIONS.items():
            raw = data.get(sec, {})
            if not isinstance(raw, dict):
                raise ProblemError(f"{source}: {sec} = {raw!r}: expected a section [{sec}]")
            names = [f.name for f in dataclasses.fields(sec_cls)]
            for key in raw:
                if key not in names:
                    raise ProblemError(f"{source}: [{sec}] unknown key {key!r}: expected one of {', '.join(names)}")
            try:
                sections[sec] = sec_cls(**raw)
            except ProblemError as exc:
                raise ProblemError(f"{source}: {exc}") from None
        return cls(name=data.get("name", cls.name), studies=data.get("studies", ()), source=source, **sections)

    def to_dict(self) -> dict[str, Any]:
        """The validated problem as a nested dict with the TOML layout (every key present)."""
        out: dict[str, Any] = {"name": self.name, "studies": list(self.studies)}
        for sec in SECTIONS:
            out[sec] = dataclasses.asdict(getattr(self, sec))
        return out

    def replace(self, **changes: Any) -> Problem:
        """A validated copy with some keys changed, by key name: ``p.replace(strouhal=0.3)``.

        ``name`` and ``studies`` may be changed too. Key names are unique outside ``[sweep]``,
        whose axes are reached as ``p.replace(**{"sweep.strouhal": [0.2, 0.4]})``.
        """
        data = self.to_dict()
        for key, value in changes.items():
            if key in ("name", "studies"):
                data[key] = value
                continue
            if key not in KEY_SECTION:
                close = difflib.get_close_matches(key, list(KEY_SECTION), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                names = ", ".join(k for k in KEY_SECTION if "." not in k)
                raise ProblemError(f"{self.source}: unknown key {key!r} in replace(){hint}: expected one of {names}, "
                                   'or "sweep.<axis>" for a [sweep] axis')  # fmt: skip
            data[KEY_SECTION[key]][key.split(".")[-1]] = value
        try:
            return Problem.from_dict(data, source=self.source)
        except ProblemError as exc:  # say where a bad value came from: this call, not the file
            raise ProblemError(f"{exc} (given by replace({call_args(changes)}))") from None


def call_args(changes: dict[str, Any]) -> str:
    """``heave_accel=3.0, strouhal=0.3``: keyword arguments as the call gave them."""
    return ", ".join(f"{k}={v!r}" for k, v in changes.items())


class _Unset:
    """The value of a key given to ``--unset``: the file's value is dropped and the default applies
    (TOML has no null). One instance, :data:`UNSET`, which pickles to itself."""

    def __repr__(self) -> str:
        return "UNSET"

    def __reduce__(self) -> str:
        return "UNSET"


UNSET = _Unset()


def _set_key(data: dict[str, Any], dotted: str, value: Any, where: str) -> None:
    """Set ``section.key`` (or a top-level ``name``/``studies``) in a raw problem dict; with
    :data:`UNSET`, drop it (its default applies)."""
    if dotted in ("name", "studies"):
        if value is UNSET:
            data.pop(dotted, None)
        else:
            data[dotted] = value
        return
    sec, _, key = dotted.partition(".")
    if sec not in SECTIONS or not key:
        raise ProblemError(f"{where}: expected section.key with a section of " + ", ".join(SECTIONS))
    names = [f.name for f in dataclasses.fields(SECTIONS[sec])]
    if key not in names:
        raise ProblemError(f"{where}: unknown key {key!r} in [{sec}]: expected one of {', '.join(names)}")
    section = data.setdefault(sec, {})
    if not isinstance(section, dict):
        raise ProblemError(f"{where}: the file's {sec} is not a section")
    if value is UNSET:
        section.pop(key, None)
    else:
        section[key] = value


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"motion.strouhal=0.3"`` -> ``("motion.strouhal", 0.3)``: the value as a TOML value
    (numbers, booleans, quoted strings, arrays), or as a bare string where it is not one
    (``motion.kinematics=free``)."""
    key, sep, raw = text.partition("=")
    key, raw = key.strip(), raw.strip()
    if sep and key and not raw:
        raise ProblemError(f"--set {text}: no value after '=': expected section.key=value (--unset {key} drops "
                           "the file's key, so its default applies)")  # fmt: skip
    if not sep or not key or not raw:
        raise ProblemError(f"--set {text}: expected section.key=value, e.g. --set motion.strouhal=0.3")
    if key == "name":
        return key, _toml_or_bare(raw, numbers=False)
    if raw.startswith("[") and raw.endswith("]") and raw[1:-1].strip():  # [.3, .4]: each as one value
        try:
            return key, tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            items = raw[1:-1].split(",")
            if len(items) > 1 and not items[-1].strip():  # [.3, .4,]: TOML's trailing comma
                items.pop()
            return key, [_toml_or_bare(item.strip()) for item in items]
    return key, _toml_or_bare(raw)


def _toml_or_bare(raw: str, numbers: bool = True) -> Any:
    """One ``--set`` value: a TOML value, else a number TOML does not write (``.3``, ``3.``), else
    the bare string (``free``), which the key's own check then judges."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if numbers and re.fullmatch(r"[+-]?(\d+\.|\.\d+)([eE][+-]?\d+)?", raw):
            return float(raw)
        return raw


def template(name: str) -> str:
    """A commented problem file: every key with its unit, range and meaning, at its default
    (commented out, so the file states only what the user changes). ``foilopt init`` writes it."""
    if not _NAME_RE.match(name):
        raise ProblemError(f"name = {name!r}: expected 1-80 characters of letters, digits, '.', '_' or '-'")
    start = {"limits": {"heave_accel_ratio": "0.9"}}  # a case that solves as it stands
    lines = [
        f"# foilopt problem file {name!r}: uncomment a key to change it from its default. One key is set, a limit",
        "# ([limits] heave_accel_ratio = 0.9), so that the file solves as it stands.",
        "# Units are SI unless stated. `foilopt check FILE` validates it; `foilopt schema > foilopt.schema.json`",
        "# and a first line `#:schema foilopt.schema.json` let an editor complete and check keys as you type.",
        "",
        f'name = "{name}"',
        '# studies = ["solve", "pareto"]   # what `foilopt regenerate` runs for this file',
    ]
    for sec, cls in SECTIONS.items():
        summary = " ".join((cls.__doc__ or "").strip().split("\n\n")[0].split()).split(": ", 1)[-1]
        summary = summary.replace("``", "`")  # the docstring's reST, as Markdown in a comment
        lines += ["", f"[{sec}]", *textwrap.wrap(summary, 100, initial_indent="# ", subsequent_indent="# ")]
        for f in dataclasses.fields(cls):
            unit = "" if f.metadata["unit"] in ("-", "") else f" [{f.metadata['unit']}]"
            lines.append(f"# {f.name}{unit}: {f.metadata['doc']}; {expectation(f)}")
            if key_value := start.get(sec, {}).get(f.name):
                lines.append(f"{f.name} = {key_value}")
            else:
                lines.append(f"# {f.name} = {_toml_value(f.default)}")
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if value is None:
        return "<unset>"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def key_table() -> list[dict[str, str]]:
    """Every problem-file key with its section, unit, default, range and meaning."""
    rows = []
    for sec, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            default = f.default
            if default is None:
                shown = "unset"
            elif isinstance(default, str):
                shown = f'"{default}"'
            elif isinstance(default, bool):
                shown = str(default).lower()
            else:
                shown = f"{default:g}"
            rows.append(
                {
                    "key": f"[{sec}] {f.name}",
                    "unit": f.metadata["unit"],
                    "default": shown,
                    "accepts": expectation(f),
                    "meaning": f.metadata["doc"],
                }
            )
    return rows


def _field_schema(f: dataclasses.Field) -> dict[str, Any]:
    """JSON Schema of one key, from its declaration."""
    m, kind = f.metadata, _kind(f)
    elem = _elem_kind(kind) if kind.startswith("tuple[") else kind
    one: dict[str, Any] = {"type": {"float": "number", "int": "integer", "str": "string", "bool": "boolean"}[elem]}
    if m["choices"]:
        one["enum"] = list(m["choices"])
    if m["lo"] is not None:
        one["exclusiveMinimum" if m["lo_open"] else "minimum"] = m["lo"]
    if m["hi"] is not None:
        one["exclusiveMaximum" if m["hi_open"] else "maximum"] = m["hi"]
    if m["multiple_of"]:
        one["multipleOf"] = m["multiple_of"]
    out = {"type": "array", "items": one, "minItems": 1, "maxItems": 10_000} if kind.startswith("tuple[") else one
    unit = "" if m["unit"] in ("-", "") else f" ({m['unit']})"
    out["description"] = f"{m['doc']}{unit}; expected {expectation(f)}"
    if f.default is not None:
        out["default"] = f.default
    return out


def json_schema() -> dict[str, Any]:
    """A JSON Schema (draft 2020-12) of problem files: every key with its type, range, unit,
    default and meaning, so an editor completes and checks keys as the user types (e.g. the
    "Even Better TOML" extension of VS Code, with ``#:schema foilopt.schema.json`` on a file's
    first line). ``foilopt schema`` prints it."""
    props: dict[str, Any] = {
        "name": {"type": "string", "pattern": _NAME_RE.pattern, "description": "names the results folder (default: the file's name without .toml)"},
        "studies": {
            "type": "array", "items": {"enum": list(STUDIES)}, "uniqueItems": True,
            "description": "what `foilopt regenerate` runs for this file",
        },
    }  # fmt: skip
    for sec, cls in SECTIONS.items():
        props[sec] = {
            "type": "object",
            "description": (cls.__doc__ or "").strip().splitlines()[0],
            "properties": {f.name: _field_schema(f) for f in dataclasses.fields(cls)},
            "additionalProperties": False,
        }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "foilopt problem file",
        "type": "object",
        "properties": props,
        "additionalProperties": False,
    }


def key_table_markdown() -> str:
    """The problem-file reference as a Markdown table (printed by ``foilopt keys``, kept in the README)."""
    lines = ["| key | unit | default | accepts | meaning |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| `{r['key']}` | {r['unit']} | {r['default']} | {r['accepts']} | {r['meaning']} |" for r in key_table()]
    return "\n".join(lines)
