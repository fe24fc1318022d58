"""The paper's profile study: the four profiles and modified(beta) over a Strouhal range.

Reproduces, from our model, the paper's Fig. 10 (CT/St^2 per profile), Fig. 9
(CT(modified)/CT(square) over beta and St), Table 1 (largest beta within a
thrust loss of square) and Fig. 5 (model against the experiments).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from foilopt.io.arguments import check_problem_argument, keyword_hints
from foilopt.io.experiments import EXPERIMENT_CONDITIONS, EXPERIMENT_FOIL, load_experiments
from foilopt.io.schema import Problem
from foilopt.model.evaluate import evaluate, motion_of
from foilopt.model.profiles import PAPER_PROFILES
from foilopt.model.scoring import score_trajectory
from foilopt.ocp.panel_check import fine_problem
from foilopt.progress import bar

_ROW_KEYS = (
    "ct", "cp", "efficiency", "peak_heave_accel", "peak_pitch_accel", "heave_amplitude", "max_alpha_deg", "theta0_deg",
)  # fmt: skip


@dataclass
class ProfileStudy:
    """Tables of the profile study (all dimensionless except the peaks, SI).

    Attributes
    ----------
    profiles : DataFrame
        One row per (St, profile): ``St, profile, beta`` and the metrics of
        :class:`foilopt.Metrics`; ``modified`` at the Table 1 beta.
    beta_map : DataFrame
        ``St, beta, ct_ratio``: CT(modified(beta)) / CT(square) (Fig. 9).
    table1 : DataFrame
        ``St, beta, ct_ratio, ct_modified, ct_square``: the largest beta keeping
        thrust within ``thrust_loss`` of square's.
    validation : DataFrame
        ``quantity, St, measured, model, rel_error, source``: harmonic motion of the
        problem against the experiments (Fig. 5).
    matches_experiment : bool
        Whether the problem's h0/c, alpha_max, phase and pivot are the experiments'.
    """

    problem: Problem
    profiles: pd.DataFrame
    beta_map: pd.DataFrame
    table1: pd.DataFrame
    validation: pd.DataFrame
    matches_experiment: bool


def ct_ratio(problem: Problem, beta: float, ct_square: float) -> float:
    """CT(modified(beta)) / CT(square) for one problem."""
    return evaluate(problem, "modified", beta).ct / ct_square


def largest_beta(
    problem: Problem, thrust_loss: float, betas: np.ndarray, ratios: np.ndarray, ct_square: float
) -> float:
    """Largest beta in (0, 1] with CT(modified)/CT(square) >= 1 - thrust_loss.

    ``ratios`` on the ascending grid ``betas`` locates the last crossing; Brent's
    method then finds it to 1e-10 in beta (not a grid value).
    """
    target = 1.0 - thrust_loss
    ok = ratios >= target
    if ok[-1]:
        return float(betas[-1])
    above = np.nonzero(ok)[0]
    lo = float(betas[above[-1]]) if above.size else 1e-9
    hi = float(betas[above[-1] + 1]) if above.size else float(betas[0])
    return float(brentq(lambda b: ct_ratio(problem, b, ct_square) - target, lo, hi, xtol=1e-10))


def _row(st: float, profile: str, beta: float | None, m) -> dict:
    return {
        "St": st,
        "profile": profile,
        "beta": np.nan if beta is None else beta,
        **{k: getattr(m, k) for k in _ROW_KEYS},
    }


@keyword_hints(name="profile_study")
def run_profile_study(problem: Problem, show_progress: bool = False) -> ProfileStudy:
    """Run the paper's profile comparison over the problem's Strouhal range.

    Parameters
    ----------
    problem : Problem
        The case; ``[profiles]`` sets the St range, the beta grid and the thrust loss.
    show_progress : bool
        Print a progress line to stderr.

    Returns
    -------
    ProfileStudy
        The tables behind the paper's Figs. 5, 9, 10 and Table 1 (CT, CP, efficiency per
        profile and St; peaks in m/s^2 and rad/s^2).
    """
    check_problem_argument(problem, "profile_study")
    cfg = problem.profiles
    st_grid = np.linspace(cfg.strouhal_min, cfg.strouhal_max, cfg.strouhal_points)
    betas = np.linspace(1.0 / cfg.beta_points, 1.0, cfg.beta_points)
    for st in st_grid:  # fail on bad parameters before any work or output
        motion_of(problem.replace(strouhal=float(st)), "square")
    rows, map_rows, t1_rows = [], [], []
    for st in bar(st_grid, desc="profiles: St", enabled=show_progress):
        p = problem.replace(strouhal=float(st))
        metrics = {name: evaluate(p, name) for name in PAPER_PROFILES}
        rows += [_row(st, name, None, m) for name, m in metrics.items()]
        ct_sq = metrics["square"].ct
        ratios = np.array([ct_ratio(p, b, ct_sq) for b in betas])
        map_rows += [{"St": st, "beta": b, "ct_ratio": r} for b, r in zip(betas, ratios, strict=True)]
        beta_star = largest_beta(p, cfg.thrust_loss, betas, ratios, ct_sq)
        mod = evaluate(p, "modified", beta_star)
        rows.append(_row(st, "modified", beta_star, mod))
        t1_rows.append(
            {"St": st, "beta": beta_star, "ct_ratio": mod.ct / ct_sq, "ct_modified": mod.ct, "ct_square": ct_sq}
        )
    return ProfileStudy(
        problem=problem,
        profiles=pd.DataFrame(rows),
        beta_map=pd.DataFrame(map_rows),
        table1=pd.DataFrame(t1_rows),
        validation=validate_against_experiments(problem),
        matches_experiment=at_experiment_conditions(problem),
    )


def at_experiment_conditions(problem: Problem) -> bool:
    """Whether the problem's h0/c, alpha_max, phase and pivot are the experiments' (a comparison
    with the measurements means something only there)."""
    return all(
        abs(getattr(problem.motion, key) - value) < 1e-9 for key, value in EXPERIMENT_CONDITIONS.items()
    ) and all(abs(getattr(problem.foil, key) - value) < 1e-9 for key, value in EXPERIMENT_FOIL.items())


#: The force models every measured point is scored by too, beside the problem's own (``model``):
#: the column, and the problem it is scored with (the panel method with its panels, and twice them).
SCORED_BY = {
    "unsteady": ("unsteady", lambda p: p),
    "panel": ("panel", lambda p: p),
    "panel_fine": ("panel", fine_problem),
}


def validate_against_experiments(problem: Problem) -> pd.DataFrame:
    """The harmonic motion of the problem at each measured St, against the measured CT and efficiency.

    Returns
    -------
    pandas.DataFrame
        One row per measurement: ``quantity`` ("CT" or "eta"), ``St``, ``measured`` (-),
        ``model`` (the problem's force model, ``[model] forces``), ``rel_error = model / measured -
        1`` (empty where the problem is not at the experiments' conditions,
        :func:`at_experiment_conditions`: its motion is not the measured one), ``source``; ``max_alpha_eff_deg`` (deg), the motion's largest effective angle at the
        three-quarter chord; and the same motion scored by the unsteady model (``unsteady``), the
        panel method (``panel``) and the panel method with twice ``[panel] panels``
        (``panel_fine``), each with the problem's friction term. No coefficient is adjusted.
    """
    exp = load_experiments()
    comparable = at_experiment_conditions(problem)
    scored: dict[float, tuple] = {}  # per St: a CT and an efficiency measured at one St share the motion's scores
    rows = []
    for _, r in exp.iterrows():
        if r.St not in scored:
            at = problem.replace(strouhal=float(r.St))
            m = evaluate(at, "harmonic")
            scored[r.St] = m, {column: score_trajectory(scored_with(at), m.trajectory, forces)
                               for column, (forces, scored_with) in SCORED_BY.items()}  # fmt: skip
        m, scores = scored[r.St]
        pick = (lambda s: s.ct) if r.quantity == "CT" else (lambda s: s.efficiency)
        model = pick(m)
        row = {"quantity": r.quantity, "St": r.St, "measured": r.value, "model": model,
               "rel_error": model / r.value - 1.0 if comparable else math.nan, "source": r.source, "max_alpha_eff_deg": m.max_alpha_eff_deg}  # fmt: skip
        rows.append(row | {column: pick(score) for column, score in scores.items()})
    return pd.DataFrame(rows)


def error_summaries(validation: pd.DataFrame, problem: Problem) -> dict[str, dict[str, float]]:
    """:func:`error_summary` of every model in ``validation``, by a label that names it: the
    problem's own model, the unsteady model and the panel method at both panellings (one list, so
    that the console, ``fig5.png`` and ``foilopt report`` quote the same figures)."""
    labels = {"model": f"{problem.model.forces} (the problem's)", "panel": f"panel ({problem.panel.panels} panels)",
              "panel_fine": f"panel ({fine_problem(problem).panel.panels} panels)"}  # fmt: skip
    if problem.model.forces != "unsteady":  # (else its column is the problem's own)
        labels["unsteady"] = "unsteady"
    return {label: error_summary(validation, column) for column, label in labels.items() if column in validation}


def error_summary(validation: pd.DataFrame, column: str = "model") -> dict[str, float]:
    """Mean relative error (``value / measured - 1``) of CT and efficiency over the digitised
    points, of the problem's force model (``column = "model"``) or of another column of
    :func:`validate_against_experiments` (``"unsteady"``, ``"panel"``, ``"panel_fine"``)."""
    dig = validation[validation.source == "digitised"]
    return {
        q: float((dig[dig.quantity == q][column] / dig[dig.quantity == q].measured - 1).mean()) for q in ("CT", "eta")
    }
