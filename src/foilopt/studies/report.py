"""The shipped results in Markdown tables (``foilopt report``; the README keeps a copy, and a
test keeps the copy in sync): per optimiser problem, the gain its force model claims and the
gain the panel method confirms; per sweep, how many of its grid points each status holds; and
the three force models against the towing-tank measurements."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from foilopt.model.measured import beyond_measured, largest_measured_alpha_eff_deg
from foilopt.model.profiles import family
from foilopt.studies.paper import error_summary


def _cell(value, spec: str) -> str:
    """``value`` formatted, or "-" where the file has none (null or NaN)."""
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, spec)


def _pct(value) -> str:
    return _cell(value, "+.1%")


def _limit(key: str, value: float, summary: dict) -> str:
    """``heave_accel_ratio 0.9 (3.03 m/s^2)``: a ratio with what it is in SI (what a rig must deliver)."""
    si, units = summary.get("limits_si", {}), summary.get("limit_units", {})
    base = key.removesuffix("_ratio")
    if key != base and base in si:
        return f"{key} {value:g} ({si[base]:.3g} {units.get(base, '')})"
    return f"{key} {value:g}"


def results_table(results: Path) -> str:
    """The Markdown table of every ``summary.json`` under ``results`` (sorted by name)."""
    lines = [
        "| problem | NLP model | limits | CT (model) | baseline | gain (model) | gain (panel) "
        "| efficiency (panel): optimum / baseline | status | panel-corrected (panels / twice them) "
        "| max alpha_eff (deg) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for path in sorted(Path(results).glob("*/summary.json")):
        d = json.loads(path.read_text())
        lim = d["problem"]["limits"]
        shown = ", ".join(_limit(k, v, d) for k, v in lim.items() if v is not None)
        base = "-"
        if d.get("baseline_profile"):
            base = family(d["baseline_profile"]).label(d["baseline_beta"], ".3f")
            if d.get("baseline_scale") not in (None, 1.0):
                base += f" x {d['baseline_scale']:.3f}"
        corrected = "-"
        corr = path.with_name("corrected.json")
        if corr.exists():
            c = json.loads(corr.read_text())
            corrected = _pct(c["gain_panel"])
            if c.get("gain_panel_fine") is not None:  # the loop judged at the default panelling: the finer one too
                corrected += f" / {_pct(c['gain_panel_fine'])}"
            if beyond_measured(c.get("max_alpha_eff_deg", math.nan)):
                corrected += " (beyond)"
        ct = "-" if d.get("ct") is None else f"{d['ct']:.4f}"
        angle = d.get("max_alpha_eff_deg")
        angle = "-" if angle is None else f"{angle:.1f}" + (" (beyond)" if beyond_measured(angle) else "")
        # a thrust gain can cost efficiency: a fish's or a vehicle's range is set by it
        eff = f"{_cell(d.get('efficiency_panel'), '.3f')} / {_cell(d.get('baseline_efficiency_panel'), '.3f')}"
        lines.append(f"| `{d['problem']['name']}` | {d['forces']} | {shown} | {ct} | {base} | {_pct(d.get('gain'))} | "
                     f"{_pct(d.get('gain_panel'))} | {eff} | {d['status']} | {corrected} | {angle} |")  # fmt: skip
    if any("(beyond)" in line for line in lines):
        lines += ["", f"(beyond): that cycle (the optimum in the angle column, the panel-corrected cycle in its own) "
                      f"reaches an effective angle at the three-quarter chord beyond the "
                      f"{largest_measured_alpha_eff_deg():.1f} deg of the shipped measurements' harmonic motions; there "
                      f"the inviscid panel method is the only check."]  # fmt: skip
    return "\n".join(lines)


#: The statuses a sweep's table counts in their own columns; any other is counted as "other".
_SWEEP_STATUSES = ("optimal", "unverified", "unconfirmed")


def sweeps_table(results: Path) -> str:
    """The Markdown table of every ``sweep.csv`` under ``results`` (sorted by name): its grid
    points by status, and the median gain of its converged points (optimal, unverified,
    unconfirmed) by its force model and by the panel method (a median, not a range: over a
    baseline near zero thrust a gain runs to thousands of percent); "" where there is none."""
    paths = sorted(Path(results).glob("*/sweep.csv"))
    if not paths:
        return ""
    lines = ["| sweep | NLP model | grid points | optimal | unverified | unconfirmed | other (not converged, "
             "infeasible, failed) | gain (model), median | gain (panel), median (points re-scored) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for path in paths:
        table = pd.read_csv(path)
        meta = path.with_name("sweep.json")
        forces = json.loads(meta.read_text())["problem"]["model"]["forces"] if meta.exists() else "-"
        counts = [int((table.status == s).sum()) for s in _SWEEP_STATUSES]
        converged = table[table.status.isin(_SWEEP_STATUSES)]  # an unconverged point's gain is no optimum's
        panel = converged.gain_panel.dropna()
        lines.append(f"| `{path.parent.name}` | {forces} | {len(table)} | {' | '.join(map(str, counts))} | "
                     f"{len(table) - sum(counts)} | {_pct(converged.gain.median())} | "
                     f"{_pct(panel.median())} ({len(panel)}) |")  # fmt: skip
    return "\n".join(lines)


def validation_table(results: Path, case: str = "paper-st04") -> str:
    """The Markdown table of the harmonic motion against the measurements, by every force model,
    from ``results/<case>/validation.csv`` (the profile study of that problem); "" where it is not
    there, or its problem is not at the experiments' conditions (``profiles.json``'s
    ``matches_experiment``); one line saying so where the file predates the models' columns."""
    from foilopt.ocp.panel_check import FINE_PANELS

    path = Path(results) / case / "validation.csv"
    meta = path.with_name("profiles.json")
    info = json.loads(meta.read_text()) if path.exists() and meta.exists() else {}
    if not info.get("matches_experiment"):
        return ""
    val = pd.read_csv(path)
    missing = [c for c in ("max_alpha_eff_deg", "unsteady", "panel", "panel_fine") if c not in val]
    if missing:  # written by a foilopt before the other models scored the measured motions
        return f"({path} has no {', '.join(missing)}: it predates them; `foilopt regenerate` rewrites it)"
    forces, panels = info["problem"]["model"]["forces"], info["problem"]["panel"]["panels"]

    def cell(r, column: str) -> str:
        return f"{r[column]:.3f} ({r[column] / r.measured - 1:+.1%})"

    lines = [f"Harmonic motion at the measurements' conditions (`{path.parent.name}`); in brackets the error",
             f"against the measurement. Panel method with {panels} and {FINE_PANELS * panels} panels. Digitised",
             "points are read off a figure (+-0.02); a (point) row is a single quoted operating point.", "",
             f"| quantity | St | max alpha_eff (deg) | measured | panel, {panels} | panel, {FINE_PANELS * panels} "
             f"| unsteady | {forces} (the problem's) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    # the digitised points first, then the single quoted operating point (a secondary quote, unchecked)
    for _, r in pd.concat([val[val.source == "digitised"], val[val.source != "digitised"]]).iterrows():
        name = ("CT" if r.quantity == "CT" else "efficiency") + ("" if r.source == "digitised" else f" ({r.source})")
        lines.append(f"| {name} | {r.St:.3f} | {r.max_alpha_eff_deg:.1f} | {r.measured:.3f} | {cell(r, 'panel')} | "
                     f"{cell(r, 'panel_fine')} | {cell(r, 'unsteady')} | {cell(r, 'model')} |")  # fmt: skip
    for q, name in (("CT", "CT"), ("eta", "efficiency")):  # what `foilopt profiles` and fig5.png quote
        errs = [f"{error_summary(val, column)[q]:+.1%}" for column in ("panel", "panel_fine", "unsteady", "model")]
        lines.append(f"| {name}: mean error over the digitised points | | | | {' | '.join(errs)} |")
    return "\n".join(lines)
