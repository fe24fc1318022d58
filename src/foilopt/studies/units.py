"""The units of every column foilopt writes to a table, for the JSON file beside it: a CSV header
holds names only, and a reader of ``pareto.csv`` should not need the README to know that
``peak_heave_force`` is in N. Trajectory columns are :data:`~foilopt.model.actuators.TRAJECTORY_UNITS`.

``-`` is dimensionless; ``LIMIT`` stands for the swept limit's own unit (a front's or a sweep's
``limit_unit``), which :func:`units_of` puts in.
"""

from __future__ import annotations

import pandas as pd

from foilopt.model.actuators import SUMMARY_UNITS, TRAJECTORY_UNITS

#: Placeholder for the swept limit's unit (m/s^2, N, ...), set by :func:`units_of`.
LIMIT = "<limit unit>"

#: Units of the columns of the study tables (fronts, sweeps, profile studies, evaluate, crosscheck).
COLUMN_UNITS: dict[str, str] = {
    # a front's and a sweep's points
    "limit": LIMIT, "limit_ratio": "- (to the harmonic motion's peak)", "status": "-", "ct": "-", "cp": "-",
    "efficiency": "-", "intervals": "-", "achieved_strouhal": "-", "max_alpha_eff_deg": "deg",
    "peak_heave_force": SUMMARY_UNITS["peak_heave_force"], "peak_pitch_torque": SUMMARY_UNITS["peak_pitch_torque"],
    "baseline_profile": "-", "baseline_beta": "-", "baseline_scale": "- (of the nominal amplitude)",
    "baseline_ct": "-", "baseline_efficiency": "-", "gain": "- (relative, over the baseline)", "ct_panel": "-",
    "efficiency_panel": "-", "baseline_ct_panel": "-", "gain_panel": "- (relative, over the baseline)",
    "confirmed": "-", "slope": f"1/({LIMIT})", "converged": "-", "mesh_change": "- (relative)", "iterations": "-",
    "solve_time": "s", "solver": "-", "attempts": "-", "restarted_from": LIMIT, "beaten_by": LIMIT, "message": "-", "notes": "- (the solve's notes, ' | ' between them)",
    "smallest_limit": LIMIT,
    # a sweep's design axes
    "strouhal": "-", "heave_amplitude": "h0/c", "alpha_max_deg": "deg", "heave_accel_ratio": "-",
    "pitch_accel_ratio": "-", "swept_limit": "-",
    # profile studies, evaluate and crosscheck
    "St": "-", "profile": "-", "beta": "-", "peak_heave_accel": "m/s^2", "peak_pitch_accel": "rad/s^2",
    "max_alpha_deg": "deg", "theta0_deg": "deg", "ct_ratio": "-", "ct_modified": "-", "ct_square": "-",
    "quantity": "-", "measured": "-", "model": "-", "rel_error": "- (relative)", "source": "-", "unsteady": "-",
    "panel": "-", "panel_fine": "-", "motion": "-", "kind": "-", "periodic_change": "- (relative, cycle to cycle)", "within_limits": "-",
    "run_time": "s",
    # tracking
    "case": "-", "pitch_lag": "s (the pitch behind the heave)", "heave_gain": "- (commanded stroke over the setpoints')",
    "pitch_gain": "- (commanded stroke over the setpoints')", "ct_optimum": "-", "ct_baseline": "-",
    "efficiency_optimum": "-", "efficiency_baseline": "-", "max_alpha_eff_deg_optimum": "deg",
    "max_alpha_eff_deg_baseline": "deg", "max_alpha_deg_optimum": "deg", "max_alpha_deg_baseline": "deg",
    "at_cap_optimum": "- (share of the cycle a capped drive is at its cap)", "at_cap_baseline": "- (share of the cycle "
    "a capped drive is at its cap)", "drive_error_optimum": "- (largest distance from the commanded cycle over its "
    "stroke)", "drive_error_baseline": "- (largest distance from the commanded cycle over its stroke)",
    "through_drive": "- (the cycles went through the capped drive)",
    "drive_rate_error_optimum": "- (largest rate error over the commanded peak rate)",
    "drive_rate_error_baseline": "- (largest rate error over the commanded peak rate)",
    "lost": "- (the drive lost a cycle: its thrust is another motion's)",
    "periodic_change_optimum": "- (how far the drive's cycle is from repeating: position over the stroke, rate "
    "over its peak)",
    "periodic_change_baseline": "- (how far the drive's cycle is from repeating: position over the stroke, rate "
    "over its peak)",
}  # fmt: skip


def units_of(frame: pd.DataFrame, limit_unit: str = "") -> dict[str, str]:
    """The unit of each of ``frame``'s columns (a study table or a trajectory), the swept limit's
    written in. A column without a unit is an error here, not a silent gap in a file."""
    known = {**TRAJECTORY_UNITS, **COLUMN_UNITS}
    missing = [c for c in frame.columns if c not in known]
    if missing:
        raise KeyError(f"no unit declared for the columns {missing}: add them to foilopt.studies.units.COLUMN_UNITS")
    return {c: known[c].replace(LIMIT, limit_unit or "the limit's unit") for c in frame.columns}
