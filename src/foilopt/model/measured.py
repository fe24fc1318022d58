"""How far the shipped towing-tank measurements reach: the largest effective angle of their motions.

The measurements (``data/experiments.csv``) are of harmonic motions only, at one h0/c, alpha_max,
phase and pivot. The panel method that confirms a gain is inviscid: it has no separation at any
angle, and it over-predicts their thrust by 10-24% already (the README's validation table).
Staying inside their effective angles is therefore a necessary condition for a confirmation to
mean something in a towing tank, not a validation of it. Where an optimum's effective angle at
the three-quarter chord goes beyond the largest the measured motions reach, nothing here has
seen the flow at all: the solution's notes say so (:func:`foilopt.ocp.panel_check.confirm`), and so
do its ``caveat`` and ``message``: its status is ``unverified`` (:attr:`foilopt.Solution.caveat`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

from foilopt.io.experiments import EXPERIMENT_CONDITIONS, EXPERIMENT_FOIL, load_experiments
from foilopt.io.schema import Problem
from foilopt.model.evaluate import evaluate


@lru_cache(maxsize=1)
def largest_measured_alpha_eff_deg() -> float:
    """The largest effective angle (deg) of the motions the shipped measurements are of.

    Returns
    -------
    float
        max |alpha_eff| (the effective angle at the three-quarter chord, pitch-rate downwash
        included) of the harmonic motion at the experiments' conditions (h0/c = 0.75, alpha_max =
        15 deg, phase 90 deg, pivot c/3) and their largest Strouhal number (0.4024): 30.7 deg.
        The effective angle is kinematic, so no force model enters it. The digitised St are read
        off a figure: +-0.005 in St moves it by +-0.45 deg.
    """
    st = float(load_experiments().St.max())
    problem = Problem.from_dict({}).replace(strouhal=st, **EXPERIMENT_CONDITIONS, **EXPERIMENT_FOIL)
    return evaluate(problem, "harmonic").max_alpha_eff_deg


def beyond_measured(alpha_eff_deg: float) -> bool:
    """Whether an effective angle (deg) is beyond :func:`largest_measured_alpha_eff_deg` (no
    margin: the number shown is the cut). False for NaN or None (no cycle)."""
    return alpha_eff_deg is not None and bool(alpha_eff_deg > largest_measured_alpha_eff_deg())


def beyond_phrase(alpha_eff_deg: float) -> str:
    """``effective angle 33.3 deg, beyond the measured motions' 30.7 deg`` where
    :func:`beyond_measured`, else "" (for the command line's lines)."""
    if not beyond_measured(alpha_eff_deg):
        return ""
    return f"effective angle {alpha_eff_deg:.1f} deg, beyond the measured motions' {largest_measured_alpha_eff_deg():.1f} deg"


def beyond_measured_rows(angles) -> np.ndarray:
    """:func:`beyond_measured` of each entry of a table's ``max_alpha_eff_deg`` column (deg; None
    and NaN: False)."""
    return np.asarray(pd.Series(angles, dtype=object).astype(float) > largest_measured_alpha_eff_deg())


__all__ = ["beyond_measured", "beyond_measured_rows", "beyond_phrase", "largest_measured_alpha_eff_deg"]
