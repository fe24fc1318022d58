"""The result of one optimisation: :class:`Solution`, immutable, numbers only, JSON-ready.

Like scipy's ``OptimizeResult``: ``success``, ``status`` and ``message`` say what happened;
everything else is the cycle's figures and the quality checks that judged them
(:mod:`foilopt.ocp.quality`), each with its threshold, reported whether it passed or not.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import pandas as pd

from foilopt.io.results import jsonable, provenance
from foilopt.io.schema import Problem
from foilopt.model.actuators import SUMMARY_UNITS, TRAJECTORY_UNITS
from foilopt.model.baseline import Baseline
from foilopt.model.limits import LIMIT_UNITS, Limits
from foilopt.model.measured import beyond_phrase
from foilopt.ocp.ipopt import NLPResult
from foilopt.ocp.quality import Check

Status = Literal["optimal", "unverified", "unconfirmed", "unconverged", "acceptable", "infeasible", "failed"]
#: Every status, best first.
STATUSES: tuple[str, ...] = (
    "optimal", "unverified", "unconfirmed", "unconverged", "acceptable", "infeasible", "failed"
)  # fmt: skip
#: The statuses of a converged local optimum of the NLP, verified (``optimal``) or not (``unverified``).
CONVERGED: tuple[str, ...] = ("optimal", "unverified")
#: Statuses whose cycle is reported with its numbers (not optimal, but a cycle that holds the limits).
WITH_NUMBERS: tuple[str, ...] = ("optimal", "unverified", "unconfirmed", "unconverged", "acceptable")
#: Statuses whose objective passed every check that ran but the panel method's: a converged local
#: optimum of the NLP (its mesh checked where the mesh check ran; not :attr:`Solution.verified`,
#: which asks for every check and the panel method's confirmation).
MESH_CHECKED: tuple[str, ...] = ("optimal", "unverified", "unconfirmed")


@dataclass(frozen=True)
class MeshSolve:
    """One mesh's solution, kept to warm-start the same mesh at a neighbouring point."""

    intervals: int
    result: NLPResult
    backoff: dict[str, float]


@dataclass(frozen=True, eq=False)
class Solution:
    """One optimisation of a foil cycle: a verified local optimum, or what went wrong.

    All accelerations in m/s^2 (heave) and rad/s^2 (pitch); coefficients dimensionless.

    Attributes
    ----------
    status : {"optimal", "unverified", "unconfirmed", "unconverged", "acceptable", "infeasible", "failed"}
        ``optimal``: :attr:`verified`, no caveat: Ipopt's ``Solve_Succeeded``, every dense-grid
        check passed, the mesh checked and the objective changed by less than ``[solver]
        mesh_tol`` (relative) or ``mesh_atol`` (absolute, on two successive pairs: N/4 to N/2 too)
        from N/2 to N intervals (refined up to ``[solver] max_intervals``), and the panel method
        re-scored it (``[panel] rescore``) and confirms the gain over a baseline (the optimum is
        at least as good as the baseline there too), at effective angles the shipped
        measurements reach. A verified *local* optimum: the NLP is not convex. ``unverified``:
        every check that ran passed, but one did not run or could not decide (no mesh check, no
        panel re-score, no baseline, a confirmation beyond the measured effective angles or over a
        baseline in drag): ``message`` (:attr:`caveat`) says which. ``unconfirmed``: the checks
        passed, but the panel method finds the optimum worse
        than its baseline: the force model's optimum, not better physics (the numbers are
        reported, with both gains). ``unconverged``: the mesh change stayed above the
        tolerance, or the anti-chattering penalty moves the objective by more (or its effect
        could not be measured: ``regularization_change`` NaN), or the objective ends below its
        own admissible baseline's by more than the mesh tolerance, also after a re-solve from the
        baseline (the ``baseline`` check), or, in a front or sweep, a mesh-checked tighter point
        (``MESH_CHECKED``) beats it (the table's ``beaten_by``). ``acceptable``: Ipopt
        stopped at its acceptable level only. ``infeasible``: no admissible cycle meets the
        limits (where the baseline or a minimum-peak cycle meets them all, the NLP's failure to
        find one is ``failed``, "not infeasible: ..."). ``failed``: anything else (see ``message``).
    message : str
        Why the status is not "optimal" (for an ``unverified`` one, :attr:`caveat`: what its checks
        left unverified). Empty only for a :attr:`verified` optimum, but for one that makes drag by
        both models ("drag: ...": a fact about the cycle, not a caveat of its checks).
    ipopt_status : str
        Ipopt's own return status of the reported solve.
    objective : {"ct", "efficiency"}
        What was maximised: the verification, ``mesh_change`` and ``sensitivity`` are its.
    ct, cp, efficiency : float
        Mean thrust and power coefficients, and CT/CP where both are positive (else NaN), of
        the NLP (-); NaN for infeasible and failed solves.
    intervals : int
        Mesh intervals N of the reported solution (after any refinement).
    achieved_strouhal : float
        2 max|h| f / U of the cycle (-): the Strouhal number it really flaps at.
    baseline_profile : str
        The baseline: "modified" (the best admissible modified(beta)), "harmonic" (where no
        modified(beta) is admissible but the harmonic motion is), or "" (none is).
    baseline_beta, baseline_scale, baseline_ct, baseline_efficiency : float
        Its beta (NaN for harmonic), the amplitude scale of its free channel (1 = the profile
        itself, below 1 at tight limits: see :mod:`foilopt.model.baseline`), CT and efficiency
        (NaN when no admissible baseline exists).
    gain : float
        The objective over the baseline's, minus 1 (NaN without a baseline).
    peak_heave_accel, peak_pitch_accel : float
        Peak accelerations (SI): exact for the free channels (piecewise constant or linear
        accelerations peak at the nodes), the reference motion's for the prescribed one.
    max_alpha_deg, max_alpha_eff_deg : float
        Largest |alpha| and |alpha_eff| (the effective angle at the three-quarter chord) (deg).
    heave_amplitude : float
        max |h| / c (-).
    actuators : dict
        Peaks and cycle means of the drives' force (N), torque (N m) and power (W), and the mean
        thrust (N), whole span (:func:`foilopt.model.actuators.actuator_summary`).
    forces : {"quasi-steady", "unsteady"}
        The force model the NLP optimised.
    ct_panel, efficiency_panel : float
        The cycle re-scored by the 2-D panel method with the same friction term (NaN when not
        re-scored).
    baseline_ct_panel, baseline_efficiency_panel : float
        The baseline re-scored the same way.
    gain_panel : float
        The objective's gain over the baseline by the panel method (relative; NaN where the
        baseline's panel objective is not positive, as with drag).
    confirmed : bool or None
        Whether the panel method confirms the optimum: the cycle's objective by the panel method
        is at least its baseline's (at any sign), and, with a load limit, the drives' loads with
        the panel method's fluid loads meet it (the ``panel <limit>`` checks; False where they
        break it, with or without a baseline); None when it was not re-scored, or there is no
        baseline and no load limit it breaks.
    checks : tuple of Check
        Every quality check with its value, threshold and verdict.
    max_violation : dict
        Largest excess of each limit on the dense grid (SI; 0 where it holds).
    objective_dense : float
        The objective recomputed by the NumPy evaluation path on the dense grid (-).
    mesh_change : float
        Relative change of the objective from half of ``intervals`` to ``intervals``
        (``[solver] mesh_estimate = "half"``, the default: an estimate of the reported objective's
        error, which bounded it, against a solve on 4N (2N above N = 400), at 250 of the 260
        verified points of the shipped fronts in the prescribed modes and was within 1.52x of it at
        the others, at 16 of 19 in free mode and within 2.42x at the others; no error exceeded the check's tolerance:
        ``benchmarks/mesh_bound.py``); with ``"double"``, from ``intervals`` to twice as many (which
        understated it, against N = 800, at 40 of paper-st04's 40 points); where
        ``max_intervals`` stopped the refinement, from half as many to ``intervals`` (the finest
        mesh solved). NaN if the mesh check did not run. It is the ratio of the two objectives,
        minus one: where CT is negative its sign is the opposite of the change in CT.
    converged : bool or None
        ``|mesh_change| < mesh_tol``, or the objective's absolute change below ``mesh_atol``
        from N/2 to N and from N/4 to N/2 (with ``"double"``: from N/2 to N and N to 2N; the mesh
        check's ``threshold`` in :attr:`checks` is the relative change that allows);
        None when the mesh check did not run (unknown).
    regularization_change : float
        Relative change of the objective when the anti-chattering penalty is switched off; NaN
        where the mesh check did not run, or where no re-solve without the penalty converged or
        one found another local optimum (the point is then ``unconverged``). Measured by a re-solve
        without multipliers (the warm ones failed: see :attr:`notes`), a change above the tolerance
        may be another local optimum's, and the message says so.
    sensitivity : dict
        d(objective)/d(limit) for each active limit, from the Lagrange multipliers (per SI unit
        of the limit); written to JSON as ``d_ct`` or ``d_efficiency``. Exactly (to 1e-3 in the
        tests) the derivative of the NLP's optimum on the reported mesh with its back-off held,
        the anti-chattering penalty included. Re-solves at a nearby limit can differ by a few per
        cent: each backs its limits off anew (a pitch amplitude limit in heave-harmonic mode:
        4.5%, ``tests/test_position_limits.py``).
    smallest_limit : dict
        The smallest value of a limit (SI, by its name here) any admissible cycle can meet under
        the others, where it was needed: the acceleration limits where no nominal baseline
        exists, and every finite limit an infeasible solve was checked against.
    iterations, solve_time : int, float
        Solver iterations and wall time inside the solvers (s), every solve of the reported mesh
        included.
    solver : str
        Which solver produced the reported mesh's solution: ``ipopt``, ``fatrop+ipopt`` (fatrop,
        then an Ipopt polish) or ``ipopt (fatrop: <why>)`` (Ipopt after fatrop failed):
        ``[solver] nlp_solver``, :mod:`foilopt.ocp.fatrop`.
    warm_start : str
        What the solver started from.
    notes : tuple of str
        Retries, refinements and anything else worth knowing.
    trajectory : DataFrame
        The dense-grid cycle, columns as :func:`foilopt.evaluate`'s.
    baseline : Baseline or None
        The baseline itself (its cycle: ``baseline.metrics.trajectory``); None without one.
    """

    status: Status
    message: str
    problem: Problem
    limits: Limits
    ipopt_status: str = "not run"
    objective: str = "ct"
    ct: float = math.nan
    cp: float = math.nan
    efficiency: float = math.nan
    intervals: int = 0
    achieved_strouhal: float = math.nan
    baseline_profile: str = ""
    baseline_beta: float = math.nan
    baseline_scale: float = math.nan
    baseline_ct: float = math.nan
    baseline_efficiency: float = math.nan
    baseline_mode: str = ""
    gain: float = math.nan
    peak_heave_accel: float = math.nan
    peak_pitch_accel: float = math.nan
    max_alpha_deg: float = math.nan
    max_alpha_eff_deg: float = math.nan
    heave_amplitude: float = math.nan
    actuators: dict[str, float] = field(default_factory=dict)
    forces: str = "quasi-steady"
    ct_panel: float = math.nan
    efficiency_panel: float = math.nan
    baseline_ct_panel: float = math.nan
    baseline_efficiency_panel: float = math.nan
    gain_panel: float = math.nan
    confirmed: bool | None = None
    checks: tuple[Check, ...] = ()
    max_violation: dict[str, float] = field(default_factory=dict)
    limits_hold: bool = False
    objective_dense: float = math.nan
    mesh_change: float = math.nan
    converged: bool | None = None
    regularization_change: float = math.nan
    sensitivity: dict[str, float] = field(default_factory=dict)
    smallest_limit: dict[str, float] = field(default_factory=dict)
    iterations: int = 0
    solve_time: float = 0.0
    solver: str = ""
    total_time: float = 0.0
    warm_start: str = ""
    notes: tuple[str, ...] = ()
    trajectory: pd.DataFrame | None = field(default=None, repr=False)
    baseline: Baseline | None = field(default=None, repr=False)
    meshes: dict[int, MeshSolve] = field(default_factory=dict, repr=False)

    def __repr__(self) -> str:
        # the dataclass's own repr echoes the whole problem and every check (5 kB): in a notebook
        # one wants what scipy's OptimizeResult shows, the verdict and the headline figures
        lines = [f"Solution of {self.problem.name!r} ({self.forces} model): {self.status}",
                 f"  message: {self.message}"]  # fmt: skip
        if self.has_numbers:
            panel = f", by the panel method {self.ct_panel:.6g}" if math.isfinite(self.ct_panel) else ""
            lines += [
                f"  CT {self.ct:.6g}{panel}; efficiency {self.efficiency:.4g} (-)",
                (f"  gain over {self._baseline_text()}: {self.gain:+.2%}" if math.isfinite(self.gain) else
                 f"  no gain over {self._baseline_text()} (its objective is not positive)" if self.baseline_profile
                 else "  no admissible baseline to gain over")
                + (f" (panel method: {self.gain_panel:+.2%})" if math.isfinite(self.gain_panel) else ""),
                f"  peaks: heave {self.peak_heave_accel:.4g} m/s^2, pitch {self.peak_pitch_accel:.4g} rad/s^2, "
                f"alpha {self.max_alpha_deg:.4g} deg",
                f"  N = {self.intervals} intervals, "
                + (f"mesh change {self.mesh_change:.2g} (relative)" if math.isfinite(self.mesh_change)
                   else "mesh not checked")
                + f", {self.iterations} iterations by {self.solver or 'no solver'}",
            ]  # fmt: skip
        return "\n".join(lines)

    def _baseline_text(self) -> str:
        from foilopt.model.baseline import baseline_label

        if not self.baseline_profile:
            return "no baseline"
        return baseline_label(self.baseline_profile, self.baseline_beta, self.baseline_scale)

    @property
    def success(self) -> bool:
        """True when the status is "optimal", a :attr:`verified` optimum (scipy's ``OptimizeResult.success``)."""
        return self.status == "optimal"

    @property
    def verified(self) -> bool:
        """True for an optimum that every check confirmed: ``optimal``, its mesh checked and within
        the tolerance, and its gain confirmed by the panel method inside the effective angles the
        shipped measurements reach (:mod:`foilopt.model.measured`: beyond them the inviscid panel
        method is the only judge, and separation could take the gain away). Of a :meth:`settled`
        solution (what :func:`foilopt.optimize` returns, a front's or sweep's row) exactly the
        ``optimal`` ones; an ``unverified`` one says why in :attr:`caveat` and ``message``."""
        return self.status == "optimal" and self.converged is True and self.confirmed is True and not self.caveat

    @property
    def caveat(self) -> str:
        """What the checks of an ``unverified`` solution (or of one that :meth:`settled` would make
        so) left unverified, or '' (also for the other statuses, whose ``message`` says why they are
        not optimal)."""
        if self.status not in CONVERGED:
            return ""
        missing = []
        if self.converged is None:
            missing.append(f"its mesh was not checked: the objective carries the N = {self.intervals} mesh's "
                           "error, not estimated")  # fmt: skip
        if not math.isfinite(self.ct_panel):
            missing.append(f"not re-scored by the panel method: the gain is the {self.forces} model's alone, "
                           "not confirmed by a higher-fidelity model")  # fmt: skip
            if not self.baseline_profile:  # said too: a re-score would have no gain to confirm either
                missing.append("and no admissible baseline to compare with: there is no gain to confirm")
        elif self.confirmed is None and not self.baseline_profile:
            missing.append(f"no admissible baseline to compare with: the panel method (CT {self.ct_panel:.4g}) has "
                           "no gain to confirm")  # fmt: skip
        elif self.confirmed is None:
            missing.append(f"the panel method scored the cycle (CT {self.ct_panel:.4g}) but not its baseline: no "
                           "gain confirmed")  # fmt: skip
        elif self.confirmed and (far := beyond_phrase(self.max_alpha_eff_deg)):
            missing.append(f"confirmed by the inviscid panel method alone: {far}")
        if self.confirmed and math.isfinite(self.gain) and not math.isfinite(self.gain_panel):
            # better at any sign, but a relative gain over a baseline in drag is no figure to quote
            what, own, base = (("CT", self.ct_panel, self.baseline_ct_panel) if self.objective == "ct" else
                               ("efficiency", self.efficiency_panel, self.baseline_efficiency_panel))  # fmt: skip
            missing.append(f"the panel method ranks it above its baseline ({what} {own:.4g} against {base:.4g}) but "
                           f"gives no relative gain to set against the model's {self.gain:+.1%}")  # fmt: skip
        return "not verified: " + "; ".join(missing) if missing else ""

    def settled(self) -> Solution:
        """This solution with the status its checks earned: an ``optimal`` one with a :attr:`caveat`
        is ``unverified``, its message the caveat (what :func:`foilopt.optimize` returns and a
        front's or sweep's table holds: ``optimal`` then means verified)."""
        if self.status == "optimal" and (caveat := self.caveat):
            return dataclasses.replace(self, status="unverified", message=caveat)
        return self

    @property
    def has_numbers(self) -> bool:
        """True when the cycle's figures are reported (optimal, unverified, unconfirmed, unconverged,
        acceptable)."""
        return self.status in WITH_NUMBERS

    @property
    def nlp_result(self) -> NLPResult | None:
        """The NLP solution of the reported mesh."""
        mesh = self.meshes.get(self.intervals)
        return mesh.result if mesh else None

    def setpoints(self, rate: float = 1000.0, cycles: int = 1):
        """The motion sampled for a controller from t = 0 at ``rate`` (Hz) over ``cycles`` cycles:
        :func:`foilopt.ocp.setpoints.setpoints`."""
        from foilopt.ocp.setpoints import setpoints

        return setpoints(self, rate, cycles)

    def fourier(self, harmonics: int):
        """The first ``harmonics`` harmonics of h(t) and theta(t), the truncated motion
        re-evaluated: :func:`foilopt.ocp.setpoints.fourier`."""
        from foilopt.ocp.setpoints import fourier

        return fourier(self, harmonics)

    def to_dict(self) -> dict[str, Any]:
        """Everything but the trajectory and the raw NLP vectors, JSON-ready."""
        out: dict[str, Any] = provenance(
            self.problem,
            limits_si=self.limits.active(),
            limit_units=LIMIT_UNITS,
            actuator_units=SUMMARY_UNITS,
            trajectory_units=TRAJECTORY_UNITS,
        )
        skip = {"problem", "limits", "trajectory", "baseline", "meshes", "sensitivity", "checks"}
        for key, value in self.__dict__.items():
            if key not in skip:
                out[key] = list(value) if isinstance(value, tuple) else value
        out[f"d_{self.objective}"] = self.sensitivity
        out["verified"] = self.verified
        out["checks"] = [c.as_dict() for c in self.checks]
        return out

    def to_json(self) -> str:
        """The solution as JSON (problem echoed, versions, status, metrics, checks)."""
        return json.dumps(jsonable(self.to_dict()), indent=2)
