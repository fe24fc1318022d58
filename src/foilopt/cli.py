"""The ``foilopt`` command line.

Bad input (a problem file that does not follow the schema, parameters the model cannot serve,
an output folder that cannot be written) prints one line and exits with status 2, before any
work starts and before anything is written. Exit 0 means every result is ``optimal``: verified,
every check run and passed; 1 means something was not (``unverified``: a check did not run or
could not decide, its message beginning "not verified: " says which; or worse: its status is in
the files); 130 an interrupt.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import NoReturn

from foilopt import interrupt
from foilopt.io.schema import UNSET, Problem, ProblemError, json_schema, key_table_markdown, parse_assignment
from foilopt.model.errors import ModelError
from foilopt.model.profiles import PROFILES, parameter_help, parameter_of
from foilopt.version import __version__

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
#: What ``foilopt --help`` says first and last.
DESCRIPTION = ("foilopt: thrust-optimal heave and pitch cycles of a flapping foil under actuator limits, "
               "each optimum checked on a finer mesh and re-scored by a 2-D panel method.")  # fmt: skip
EPILOG = """\
The studies take a problem file (TOML; `foilopt init NAME` writes a commented one, `foilopt keys`
lists every key with its unit) and write to OUT/<name>/, OUT being --out (default: ./results).

exit status:
  0    every result optimal: verified, every check run and passed
  1    a result is not optimal (unverified: a check did not run or could not decide; unconfirmed
       by the panel method, unconverged, infeasible, failed), or an export's --harmonics series
       breaks a limit: its status and message are in the files and on the last line
  2    bad input or an output folder in use or not writable: one line, before that study writes
       anything (regenerate goes on with the other problems)
  130  interrupted: nothing partial written (a front's or sweep's finished points stay cached)
"""
#: What ``pareto --limit`` sweeps (:data:`foilopt.studies.swept.SWEPT`, and the accelerations by
#: their ``[limits]`` names, :data:`~foilopt.studies.swept.SWEPT_ALIASES`; spelled out so that
#: ``--help`` needs no import of the numerical stack: a test keeps them the same).
SWEPT_NAMES = ("heave", "pitch", "heave_force", "pitch_torque", "heave_power", "pitch_power", "heave_jerk",
               "pitch_jerk", "heave_stroke", "pitch_amplitude")  # fmt: skip
SWEPT_ALIAS_NAMES = ("heave_accel", "pitch_accel")
#: The files each study writes in its results folder (one set: :class:`foilopt.io.results.ResultFiles`).
STUDY_FILES = {
    "profiles": ("profiles.csv", "beta_map.csv", "table1.csv", "validation.csv", "profiles.json", "fig10.png",
                 "fig9.png", "fig5.png"),
    "solve": ("summary.json", "trajectory.csv", "corrected.json", "corrected.csv", "cycle.png", "forces.png"),
    "pareto": ("pareto.csv", "pareto.png", "pareto.json"),
    "sweep": ("sweep.csv", "sweep.json", "sweep.png"),
    "evaluate": ("evaluate.csv", "evaluate.png", "evaluate.json"),
    "export": ("fourier.csv", "setpoints.json", "setpoints.csv", "setpoints.meta.json"),
    "crosscheck": ("crosscheck.csv", "crosscheck.json", "crosscheck.png"),
    "size": ("size.json",),
    "tracking": ("tracking.csv", "tracking.json", "tracking.png"),
}  # fmt: skip
#: Commands whose interrupted runs resume from a cache.
CACHED = ("pareto", "sweep")


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def status_counts(statuses) -> str:
    """``"40 points: 33 optimal, 7 unconverged"``, best status first."""
    from foilopt.ocp.solution import STATUSES

    values = list(statuses)
    counts = [(s, values.count(s)) for s in STATUSES if values.count(s)]
    return f"{len(values)} points: " + ", ".join(f"{n} {s}" for s, n in counts)


def backward_counts(table) -> str:
    """``"; 1 re-solved from a tighter point's cycle"`` and the points flagged beaten, if any."""
    restarted, beaten = int(table.restarted_from.notna().sum()), int(table.beaten_by.notna().sum())
    parts = [f"{restarted} re-solved from a tighter point's cycle (restarted_from)"] if restarted else []
    parts += [f"{beaten} beaten by a tighter point (beaten_by)"] if beaten else []
    return "".join(f"; {part}" for part in parts)


def baseline_name(sol) -> str:
    """A solution's baseline as :func:`foilopt.model.baseline.baseline_label` names it."""
    from foilopt.model.baseline import baseline_label

    return baseline_label(sol.baseline_profile, sol.baseline_beta, sol.baseline_scale)


def _gain(gain: float) -> str:
    """``gain +17.59%``, or ``no relative gain`` where it is NaN (over a baseline in drag)."""
    return f"gain {gain:+.2%}" if gain == gain else "no relative gain"


def _efficiency(eta: float) -> str:
    """``0.6492``, or ``none`` where it is NaN (a cycle in drag has no propulsive efficiency)."""
    return f"{eta:.4f}" if eta == eta else "none"


def cmd_profiles(problem: Problem, out: Path, quiet: bool = False) -> int:
    """Run the paper's profile study and write its tables and figures."""
    from foilopt import plots
    from foilopt.io.results import ResultFiles, provenance
    from foilopt.studies.paper import error_summaries, run_profile_study
    from foilopt.studies.units import units_of

    t0 = time.perf_counter()
    study = run_profile_study(problem, show_progress=not quiet)
    folder = out / problem.name
    files = ResultFiles(folder, STUDY_FILES["profiles"])
    files.csv("profiles.csv", study.profiles)
    files.csv("beta_map.csv", study.beta_map)
    files.csv("table1.csv", study.table1)
    files.csv("validation.csv", study.validation)
    files.json("profiles.json", provenance(problem, matches_experiment=study.matches_experiment, units={
        name: units_of(table) for name, table in (("profiles.csv", study.profiles), ("beta_map.csv", study.beta_map),
                                                  ("table1.csv", study.table1), ("validation.csv", study.validation))
    }))  # fmt: skip
    files.figure("fig10.png", plots.fig10(study))
    files.figure("fig9.png", plots.fig9(study))
    files.figure("fig5.png", plots.fig5(study))
    files.commit()
    if not quiet:
        betas = ", ".join(f"St={r.St:.3g}: {r.beta:.3f}" for r in study.table1.itertuples())
        _say(f"profiles: wrote {folder}/ in {time.perf_counter() - t0:.1f} s")
        _say(f"  Table 1 beta (CT within {problem.profiles.thrust_loss:.0%} of square): {betas}")
        if study.matches_experiment:
            errs = error_summaries(study.validation, problem)
            for q, name in (("CT", "CT"), ("eta", "efficiency")):
                each = ", ".join(f"{label} {e[q]:+.1%}" for label, e in errs.items())
                _say(f"  {name}, models vs experiments (mean of model/measured - 1 over the digitised points): {each}")
        else:
            _say("  model vs experiments: not compared (the experiments are at h0/c = 0.75, alpha_max = 15 deg, "
                 "phase 90 deg, pivot c/3; this problem is not)")  # fmt: skip
    return EXIT_OK


def cmd_solve(problem: Problem, out: Path, quiet: bool = False) -> int:
    """Solve the problem's optimal-control problem and write summary, trajectory and cycle plot."""
    from foilopt import plots
    from foilopt.io.results import ResultFiles, provenance
    from foilopt.model.actuators import ACTUATOR_UNITS, LOADS, Drive, actuator_summary
    from foilopt.model.evaluate import evaluate
    from foilopt.model.measured import beyond_phrase
    from foilopt.ocp.solve import optimize
    from foilopt.studies.units import units_of

    started = time.perf_counter()

    def step(name: str) -> None:
        if not quiet:
            _say(f"solve: {name} ({time.perf_counter() - started:.1f} s)")

    sol = optimize(problem, on_step=step)
    interrupt.check()  # an interrupted solve is not a result
    folder = out / problem.name
    files = ResultFiles(folder, STUDY_FILES["solve"])
    if not sol.has_numbers:
        files.json("summary.json", sol.to_dict())
        files.commit()
        _say(f"{problem.source}: {sol.status}: {sol.message}; wrote {folder}/summary.json")
        return EXIT_FAILED
    mode = sol.baseline_mode or ("pitch-harmonic" if problem.motion.kinematics == "free" else problem.motion.kinematics)
    refs, base, summary = {}, None, sol.to_dict()
    if sol.baseline_profile:
        beta = parameter_of(sol.baseline_profile, sol.baseline_beta)
        base = evaluate(problem.replace(kinematics=mode), sol.baseline_profile, beta, sol.baseline_scale)
        by_panel = (
            f", panel method {sol.baseline_ct_panel:.4f}" if sol.baseline_ct_panel == sol.baseline_ct_panel else ""
        )
        refs[f"baseline {baseline_name(sol)} (CT = {sol.baseline_ct:.4f} by the {sol.forces} model{by_panel})"] = base
        summary["baseline_actuators"] = actuator_summary(Drive.of(problem), base.trajectory)
    peaks_panel = _panel_peaks(problem, sol, base)
    if peaks_panel:  # what sizes the drives by the better model (a tank user found only the NLP model's figures)
        summary.update(peaks_panel, load_peaks_panel_units=ACTUATOR_UNITS)
    files.json("summary.json", summary)
    for name in ("square", "cosine"):
        m = evaluate(problem.replace(kinematics=mode), name)
        refs[f"{name} (CT = {m.ct:.4f} by the {problem.model.forces} model)"] = m
    files.csv("trajectory.csv", sol.trajectory)
    corrected, skipped = None, ""
    if problem.panel.correct and not sol.baseline_profile:
        skipped = "  panel correction: not run (no admissible baseline to start from)"
    elif problem.panel.correct:
        from foilopt.ocp.correct import panel_corrected

        step("panel correction")
        corrected = panel_corrected(problem, iterations=problem.panel.correct, model_optimum=sol)
        files.json(
            "corrected.json",
            provenance(problem, **corrected.to_dict(), trajectory_units=units_of(corrected.trajectory)),
        )
        files.csv("corrected.csv", corrected.trajectory)
        refs[f"panel-corrected cycle (CT = {corrected.ct_panel:.4f} by the panel method)"] = corrected.trajectory
    files.figure("cycle.png", plots.cycle(sol, refs))
    files.figure("forces.png", plots.forces(sol, base, f"baseline {baseline_name(sol)}"))
    files.commit()
    if not quiet:
        conv = {True: "within the mesh tolerance", False: "NOT within the mesh tolerance", None: "not checked"}[
            sol.converged
        ]
        gain = _gain(sol.gain) if sol.baseline_profile else "no baseline"
        if sol.baseline_profile and sol.baseline_scale < 1.0:  # a gain over a smaller stroke: say so
            gain += (f" (over the baseline's stroke scaled to {sol.baseline_scale:.3g} to meet the limits: a gain over "
                     "a weaker baseline that grows as the limit tightens; across limits compare CT, not gains)")  # fmt: skip
        _say(
            f"solve: {sol.status}{': ' + sol.message if sol.message else ''}; CT = {sol.ct:.5f}, baseline "
            f"{baseline_name(sol)} CT = {sol.baseline_ct:.5f}, {gain}; efficiency {_efficiency(sol.efficiency)} "
            f"(baseline {_efficiency(sol.baseline_efficiency)}); achieved St "
            f"{sol.achieved_strouhal:.3g}, N = {sol.intervals}, mesh change {sol.mesh_change:.2e} ({conv}); "
            f"solve {sol.solve_time:.2f} s ({sol.solver or 'not run'}); wrote {folder}/"
        )
        a, b = sol.actuators, summary.get("baseline_actuators", {})

        def against(key: str, unit: str, figures: dict) -> str:
            return f" (baseline {figures[key]:.4g} {unit})" if key in figures else ""

        _say(f"  actuators (span {problem.foil.span:g} m), by the {sol.forces} model's fluid loads: mean thrust "
             f"{a['mean_thrust']:.4g} N{against('mean_thrust', 'N', b)}, peak heave force {a['peak_heave_force']:.4g} "
             f"N{against('peak_heave_force', 'N', b)}, peak pitch torque {a['peak_pitch_torque']:.4g} N m"
             f"{against('peak_pitch_torque', 'N m', b)}, mean power {a['mean_power']:.4g} W")  # fmt: skip
        if peaks_panel:
            pa, pb = peaks_panel["load_peaks_panel"], peaks_panel.get("baseline_load_peaks_panel", {})
            _say(f"  with the panel method's fluid loads: peak heave force {pa['heave_force']:.4g} N"
                 f"{against('heave_force', 'N', pb)}, peak pitch torque {pa['pitch_torque']:.4g} N m"
                 f"{against('pitch_torque', 'N m', pb)}")  # fmt: skip
        if at := _time_at_limits(sol, base):
            _say(at)
        loads = [
            c.name.removeprefix("panel ")
            for c in sol.checks
            if c.name.startswith("panel ") and c.name.removeprefix("panel ") in LOADS and not c.passed
        ]  # load limits the panel method's loads break
        if sol.ct_panel == sol.ct_panel and sol.baseline_ct_panel != sol.baseline_ct_panel:
            _say(f"  panel method: CT {sol.ct_panel:.5f}; no baseline score to confirm the gain against"
                 + (f"; its loads break {', '.join(loads)}" if loads else ""))  # fmt: skip
        elif sol.ct_panel == sol.ct_panel:
            gain_ok = sol.gain_panel >= 0 if sol.gain_panel == sol.gain_panel else sol.ct_panel >= sol.baseline_ct_panel
            verdict = ("confirmed" if sol.confirmed else f"NOT confirmed: the gain holds, the loads break {', '.join(loads)}"
                       if loads and gain_ok else "NOT confirmed")  # fmt: skip
            if sol.confirmed and (far := beyond_phrase(sol.max_alpha_eff_deg)):
                verdict += f"; {far}: the inviscid panel method is the only check"
            versus = (_gain(sol.gain_panel) if sol.gain_panel == sol.gain_panel else  # a baseline in drag: absolute
                      f"{sol.ct_panel - sol.baseline_ct_panel:+.5f} absolute, no relative gain")  # fmt: skip
            of_model = (
                f" ({sol.ct_panel / sol.ct - 1:+.0%} on the {sol.forces} model's {sol.ct:.5f})" if sol.ct > 0 else ""
            )  # the absolute thrust: the models can rank alike and disagree on it
            _say(f"  panel method: CT {sol.ct_panel:.5f}{of_model} against the baseline's {sol.baseline_ct_panel:.5f}: "
                 f"{versus} ({verdict}); efficiency {_efficiency(sol.efficiency_panel)} against the baseline's "
                 f"{_efficiency(sol.baseline_efficiency_panel)}")  # fmt: skip
        else:
            _say("  panel method: not run ([panel] rescore = false)")  # the first line's message says what that leaves
        if corrected is not None:
            angle = f"; {far}" if (far := beyond_phrase(corrected.max_alpha_eff_deg)) else ""
            _say(f"  panel-corrected cycle: CT panel {corrected.ct_panel:.5f}, {_gain(corrected.gain_panel)} over the baseline "
                 f"({_gain(corrected.gain_panel_fine)} with twice the panels; {corrected.iterations} candidates; "
                 f"{corrected.stop}){angle}")  # fmt: skip
        if skipped:
            _say(skipped)
    elif not sol.success:  # exit 1 always says why, on one line
        _say(f"{problem.source}: {sol.status}: {sol.message}; wrote {folder}/")
    return EXIT_OK if sol.success else EXIT_FAILED


def _time_at_limits(sol, base) -> str:
    """One line: the share of the cycle the optimum (and its baseline) spends near each finite limit
    of its drives, the headroom a controller does not have (a controls engineer measured 48% at the
    limit and found a cap 10% lower lost the cycle); '' where no such limit is set."""
    from foilopt.model.limit_check import NEAR_LIMIT, time_at_limits
    from foilopt.model.limits import LIMIT_UNITS

    own = time_at_limits(sol.trajectory, sol.limits)
    if not own:
        return ""
    theirs = time_at_limits(base.trajectory, sol.limits) if base is not None else {}
    near = " / ".join(f"{f:.0%}" for f in NEAR_LIMIT)

    def shares(values) -> str:
        return " / ".join(f"{v:.0%}" for v in values)

    parts = [f"{name} ({getattr(sol.limits, name):.4g} {LIMIT_UNITS[name]}) {shares(v)}"
             + (f" (baseline {shares(theirs[name])})" if name in theirs else "") for name, v in own.items()]  # fmt: skip
    return (f"  time on the limits (share of the cycle within {near} of each): {', '.join(parts)}; a drive weaker "
            "than its limit cannot follow the cycle there")  # fmt: skip


def _panel_peaks(problem: Problem, sol, base) -> dict:
    """The drives' peaks (N, N m, W) of the optimum and of its baseline's motion ``base`` (None: no
    baseline) with the panel method's fluid loads, where the solve re-scored them by it; {} elsewhere."""
    from foilopt.model.scoring import score_trajectory
    from foilopt.ocp.panel_check import panel_load_peaks

    if sol.ct_panel != sol.ct_panel:  # not re-scored: no panel loads to give
        return {}
    out = {
        "load_peaks_panel": panel_load_peaks(
            problem, sol.trajectory, score_trajectory(problem, sol.trajectory, "panel")
        )
    }
    if base is not None and sol.baseline_ct_panel == sol.baseline_ct_panel:
        out["baseline_load_peaks_panel"] = panel_load_peaks(
            problem, base.trajectory, score_trajectory(problem, base.trajectory, "panel")
        )
    return out


def cmd_pareto(
    problem: Problem,
    out: Path,
    quiet: bool = False,
    points: int | None = None,
    jobs: int = 1,
    scheduler: str | None = None,
    limit: str | None = None,
    mesh_check: bool = True,
    panel_every: int | None = None,
    panel_inline: bool = False,
    baselines_inline: bool = False,
) -> int:
    """Trace the front of optimal CT against one limit; write pareto.csv and pareto.png."""
    from foilopt import plots
    from foilopt.io.results import ResultFiles, provenance
    from foilopt.studies.pareto import NoFront, default_channel, family_curve, pareto
    from foilopt.studies.swept import axis_label, reference_peak
    from foilopt.studies.units import units_of

    points = points or problem.pareto.points
    channel = limit or default_channel(problem)
    folder = out / problem.name
    t0 = time.perf_counter()
    try:
        front = pareto(problem, jobs=jobs, points=points, channel=limit, scheduler=scheduler,
                       cache_dir=str(folder / ".cache" / "pareto"), mesh_check=mesh_check, show_progress=not quiet,
                       panel_every=panel_every, background_panel=False if panel_inline else None,
                       background_baselines=False if baselines_inline else None)  # fmt: skip
    except NoFront as exc:  # a status, not a traceback: in the files too, no earlier front beside it
        files = ResultFiles(folder, STUDY_FILES["pareto"])
        files.json("pareto.json", provenance(problem, channel=channel, status=exc.status, message=str(exc)))
        files.commit()
        _say(f"{exc}; wrote {folder}/pareto.json")
        return EXIT_FAILED
    curve, named = family_curve(problem, channel)
    fig = plots.pareto_front(front, curve, named, problem, channel, reference_peak(problem, channel))
    files = ResultFiles(folder, STUDY_FILES["pareto"])
    files.csv("pareto.csv", front, exact=("limit",))
    files.figure("pareto.png", fig)
    # The limits again, in JSON (exact in any reader): pareto(problem, limits=...) retraces the chain.
    unit = axis_label(channel)[1]
    files.json("pareto.json", provenance(problem, channel=channel, limit_unit=unit, points=points,
                                         mesh_check=mesh_check, limits=[float(v) for v in front.limit],
                                         units=units_of(front, unit)))  # fmt: skip
    files.commit()
    n_bad = int((front.status != "optimal").sum())
    if not quiet or n_bad:  # exit 1 always says why, on one line
        name, unit = axis_label(channel)
        _say(
            f"pareto: {status_counts(front.status)}{backward_counts(front)} in {time.perf_counter() - t0:.1f} s; "
            f"smallest feasible {name} {front.smallest_limit.iloc[0]:.4g} {unit}; {front_gains(front, unit)}"
            f"{mesh_unchecked(mesh_check)}; wrote {folder}/"
        )
    return EXIT_OK if n_bad == 0 else EXIT_FAILED


def front_gains(front, unit: str) -> str:
    """The largest gain in CT over the beta baseline among the optimal and unverified points (in CT: a
    relative gain is huge over a baseline near CT = 0), with that point's status, and how many the
    panel method confirmed or did not check."""
    from foilopt.ocp.solution import CONVERGED

    opt = front[front.status.isin(CONVERGED) & front.baseline_ct.notna()]
    if not len(opt):
        return "no optimal or unverified point with a baseline"
    best = opt.loc[(opt.ct - opt.baseline_ct).idxmax()]
    # the headline says whether a better model backs it: a point between re-scored ones is the model's alone
    backed = "confirmed by the panel method" if best.confirmed == True else "the model's alone: not re-scored"  # noqa: E712
    if best.confirmed == True and "ct_panel" in best and best.ct_panel == best.ct_panel:  # noqa: E712
        # the panel method's own figure beside the model's: it can be a fraction of it
        backed = (f"the panel method ranks it above its baseline: CT {best.baseline_ct_panel:.4f} to "
                  f"{best.ct_panel:.4f}, {best.ct_panel - best.baseline_ct_panel:+.4f}")  # fmt: skip
    return (f"largest gain over beta (optimal and unverified points) CT {best.ct - best.baseline_ct:+.4f}, "
            f"absolute ({best.baseline_ct:.4f} to {best.ct:.4f}), at {best.limit:.4g} {unit} ({best.status}: {backed}); "
            f"{confirmed_counts(front)}")  # fmt: skip


def mesh_unchecked(mesh_check: bool) -> str:
    """What a front's or sweep's summary adds where the mesh check was off (no point is optimal then)."""
    return "" if mesh_check else "; no mesh check (--no-mesh-check): no point's mesh error is estimated"


def confirmed_counts(table) -> str:
    """How many optimal and unverified points of a front or sweep the panel method confirmed, how
    many of those lie beyond the measured motions' effective angles (the panel method is the only
    check there: unverified), and how many it did not check."""
    from foilopt.model.measured import beyond_measured_rows, largest_measured_alpha_eff_deg
    from foilopt.ocp.solution import CONVERGED

    optimal = table[table.status.isin(CONVERGED)]
    if optimal.empty:  # (the others' panel scores are in the table: a map user read this line as "none scored")
        scored, unconfirmed = int(table.ct_panel.notna().sum()), int((table.status == "unconfirmed").sum())
        return (
            f"no optimal or unverified point for the panel method to confirm (it scored {scored} of "
            f"{len(table)} points" + (f"; {unconfirmed} unconfirmed by it" if unconfirmed else "") + ")"
        )
    yes = optimal.confirmed == True  # noqa: E712
    beyond = 0
    if "max_alpha_eff_deg" in optimal:  # (not in a table written before the column)
        beyond = int((yes.to_numpy() & beyond_measured_rows(optimal.max_alpha_eff_deg)).sum())
    top = largest_measured_alpha_eff_deg()
    beyond_text = f", {beyond} of them at effective angles beyond the measured motions' {top:.1f} deg" if beyond else ""
    return (
        f"the panel method confirmed {int(yes.sum())} of {len(optimal)} optimal and unverified points{beyond_text} "
        f"({int(optimal.confirmed.isna().sum())} not re-scored or without a baseline)"
    )


def cmd_sweep(
    problem: Problem,
    out: Path,
    quiet: bool = False,
    jobs: int = 1,
    scheduler: str | None = None,
    mesh_check: bool = True,
    panel_inline: bool = False,
    baselines_inline: bool = False,
) -> int:
    """Optimise the ``[sweep]`` grid; write sweep.csv and the gain map sweep.png."""
    from foilopt import plots
    from foilopt.io.results import ResultFiles, provenance
    from foilopt.model.preconditions import REPLACED
    from foilopt.studies.sweep import map_axes, sweep, swept_limit, varying_axes
    from foilopt.studies.swept import axis_label
    from foilopt.studies.units import units_of

    folder = out / problem.name
    t0 = time.perf_counter()
    with warnings.catch_warnings():  # its doubts were printed before it ran, each once
        warnings.filterwarnings("ignore", message=f".*{REPLACED}")
        table = sweep(problem, jobs=jobs, scheduler=scheduler, cache_dir=str(folder / ".cache" / "sweep"),
                      mesh_check=mesh_check, show_progress=not quiet,
                      background_panel=False if panel_inline else None,
                      background_baselines=False if baselines_inline else None)  # fmt: skip
    files = ResultFiles(folder, STUDY_FILES["sweep"])
    files.csv("sweep.csv", table, exact=("limit",))
    limit = swept_limit(problem)
    unit = axis_label(limit)[1]
    files.json("sweep.json", provenance(problem, limit=limit, limit_unit=unit, mesh_check=mesh_check,
                                        units=units_of(table, unit)))  # fmt: skip
    axes, varying = map_axes(problem, table), varying_axes(table)
    if axes:
        files.figure("sweep.png", plots.sweep_map(table, axes, problem))
    elif varying:  # one axis: a line, not a map
        files.figure("sweep.png", plots.sweep_line(table, varying[0], problem))
    elif not quiet:
        _say(f"sweep: one grid point: no sweep.png drawn (its numbers are in {folder}/sweep.csv)")
    files.commit()
    n_bad = int((table.status != "optimal").sum())
    if not quiet or n_bad:  # exit 1 always says why, on one line
        _say(f"sweep: {status_counts(table.status)}{backward_counts(table)} in {time.perf_counter() - t0:.1f} s; "
             f"{confirmed_counts(table)}{mesh_unchecked(mesh_check)}; wrote {folder}/")  # fmt: skip
    return EXIT_OK if n_bad == 0 else EXIT_FAILED


def read_motion(path: Path) -> tuple:
    """A motion file: CSV with columns ``t`` (s), ``h`` (m) and ``theta`` (rad), one period (or,
    for ``--phase-average``, whole cycles).

    Raises
    ------
    ProblemError
        One line: the file, what is wrong, what is expected.
    """
    import numpy as np
    import pandas as pd

    try:
        table = pd.read_csv(path, comment="#")
    except (OSError, ValueError) as exc:
        raise ProblemError(f"{path}: cannot read a CSV motion ({exc})") from None
    given = list(table.columns)
    table.columns = [str(c).strip().lower() for c in table.columns]  # "t, h, theta" and "T,H,Theta" too
    missing = [c for c in ("t", "h", "theta") if c not in table.columns]
    if missing or table.columns.duplicated().any():
        sep = next((f" (separated by {c!r}? expected commas)" for c in (";", "\t", " ") if len(given) == 1
                    and c in str(given[0])), "")  # fmt: skip
        raise ProblemError(f"{path}: columns {given}: expected t (s), h (m) and theta (rad), once each{sep}")
    try:
        columns = tuple(table[c].to_numpy(dtype=float) for c in ("t", "h", "theta"))
    except ValueError as exc:
        raise ProblemError(f"{path}: {exc}: expected numbers in t, h and theta") from None
    for name, values in zip(("t", "h", "theta"), columns, strict=True):
        if bad := np.flatnonzero(~np.isfinite(values)).tolist():  # a short row reads as empty fields
            what = (
                "empty or NaN (a short row, or a sensor's dropout?)"
                if np.isnan(values[bad[0]])
                else f"{values[bad[0]]}"
            )
            raise ProblemError(f"{path}: data row {bad[0] + 1} of {len(values)}: {name} is {what}: expected a finite "
                               f"number in every row of t, h and theta" + (f" ({len(bad)} rows of {name} are not)"
                                                                            if len(bad) > 1 else ""))  # fmt: skip
    return columns


def cmd_evaluate(
    problem: Problem,
    out: Path,
    quiet: bool = False,
    motion: Path | None = None,
    profile: str | None = None,
    beta: float | None = None,
    models: tuple[str, ...] = ("quasi-steady", "unsteady", "panel"),
    optimum: bool = False,
    smooth: int | None = None,
    phase_average: bool = False,
) -> int:
    """Score a measured or hand-made motion (``--motion``, with ``smooth`` its first harmonics, with
    ``phase_average`` a log of several cycles averaged into one) or a profile by the force models;
    with ``optimum``, the problem's optimum and its baseline beside it (table rows and one plot,
    evaluate.png)."""
    import pandas as pd

    from foilopt import plots
    from foilopt.io.results import ResultFiles, provenance
    from foilopt.model.actuators import LOADS
    from foilopt.model.evaluate import evaluate
    from foilopt.model.motion import checked_motion, evaluate_motion, evaluate_trajectory
    from foilopt.model.scoring import score_trajectory
    from foilopt.ocp.panel_check import PANEL_LOAD_TOL, panel_load_peaks
    from foilopt.studies.units import units_of

    if motion is not None:
        t, h, theta = read_motion(motion)
        try:
            traj, notes, doubts = checked_motion(problem, t, h, theta, smooth, phase_average)
            # the motion put on the grid once; the loads by the problem's own model, as the optimiser holds its limits
            metrics = evaluate_trajectory(problem, traj, problem.model.forces, notes + doubts)
        except ValueError as exc:
            raise ProblemError(f"{motion}: {exc}") from None
        how = [
            *(["phase-averaged"] if phase_average else []),
            *([f"first {smooth} harmonics"] if smooth is not None else []),
        ]
        label = str(motion) + (f" ({', '.join(how)})" if how else "")
        for line in doubts:  # scored all the same: each can be a real motion
            _say(f"{motion}: warning: {line}")
    else:
        notes, doubts = [], []
        try:
            metrics = evaluate(problem, profile or "harmonic", beta)
        except ProblemError:  # names the problem file already
            raise
        except ValueError as exc:
            raise ProblemError(f"{problem.source}: {exc}") from None
        traj, label = metrics.trajectory, metrics.profile
    limit_rows = metrics.limit_check().to_dict("records")  # a profile's exact peaks, a motion's sampled
    for line in metrics.broken_limits():  # scored all the same: the limits are the optimiser's
        _say(f"{label}: warning: {line}")
    scored = [(label, traj, metrics, metrics.trajectory)]  # (name, scored motion, metrics, what is drawn)
    sol = None
    if optimum:
        from foilopt.ocp.solve import optimize

        sol = optimize(problem)
        interrupt.check()
        if not sol.has_numbers:
            _say(f"{problem.source}: the optimum: {sol.status}: {sol.message}; not compared")
        else:
            with warnings.catch_warnings():  # the optimum's own dense cycle: nothing to doubt, no second style
                warnings.simplefilter("ignore")
                opt_metrics = evaluate_motion(problem, sol.trajectory.t, sol.trajectory.h, sol.trajectory.theta,
                                              "quasi-steady")  # fmt: skip
            scored.append((f"optimum [{sol.status}]", sol.trajectory, opt_metrics, sol.trajectory))
            if sol.baseline is not None and sol.baseline.exists:  # what the optimum's gain is over, scored alike
                base = sol.baseline.metrics
                scored.append((f"baseline {sol.baseline.name}", base.trajectory, base, base.trajectory))
    rows, panel_loads = [], {}
    # the load limits and the motion's peaks by the problem's model: the limit check's rows already
    loads_checked = {r["limit"]: r for r in limit_rows if r["limit"] in LOADS}
    for i, (name, tr, m, _) in enumerate(scored):
        for model in models:
            s = score_trajectory(problem, tr, model)  # type: ignore[arg-type]
            if i == 0 and model == "panel" and loads_checked and s.loads is not None:
                # the loads the drives would see by the better model: the limit check above is by the problem's
                panel_loads = {k: panel_load_peaks(problem, tr, s)[k] for k in loads_checked}
                for key, peak in panel_loads.items():
                    r = loads_checked[key]
                    if peak > (1 + PANEL_LOAD_TOL) * r["value"]:
                        _say(f"{label}: warning: with the panel method's fluid loads it breaks {key} = "
                             f"{r['value']:.4g} {r['unit']}: its peak {peak:.4g} {r['unit']} "
                             f"({peak / r['value'] - 1:+.1%}; by the {problem.model.forces} model "
                             f"{r['peak']:.4g} {r['unit']})")  # fmt: skip
            rows.append({"motion": name, "model": model, "ct": s.ct, "cp": s.cp, "efficiency": s.efficiency,
                         "peak_heave_accel": m.peak_heave_accel, "peak_pitch_accel": m.peak_pitch_accel,
                         "heave_amplitude": m.heave_amplitude, "max_alpha_deg": m.max_alpha_deg,
                         "max_alpha_eff_deg": m.max_alpha_eff_deg, "run_time": s.run_time})  # fmt: skip
    table = pd.DataFrame(rows)
    folder = out / problem.name
    files = ResultFiles(folder, STUDY_FILES["evaluate"])
    files.csv("evaluate.csv", table)
    files.figure("evaluate.png", plots.motions(problem, {name: drawn for name, _, _, drawn in scored}))
    extra = {} if sol is None else {"optimum_status": sol.status, "optimum_message": sol.message}
    if panel_loads:  # (N, N m, W) what each load limit bounds, with the panel method's fluid loads
        extra["load_peaks_panel"] = panel_loads
    files.json("evaluate.json", provenance(problem, motion=label, notes=notes, warnings=doubts, rows=rows,
                                           units=units_of(table), limits=limit_rows, **extra))  # fmt: skip
    files.commit()
    if not quiet:
        print(table[["motion", "model", "ct", "cp", "efficiency"]].to_string(index=False,
                                                                           float_format=lambda v: f"{v:.4f}"))  # fmt: skip
        _say(f"evaluate: {label}: peak heave accel {metrics.peak_heave_accel:.4g} m/s^2, peak pitch accel "
             f"{metrics.peak_pitch_accel:.4g} rad/s^2, max |alpha| {metrics.max_alpha_deg:.3g} deg; wrote {folder}/")  # fmt: skip
    if sol is not None and sol.status != "optimal":  # exit 1 says why, on one line
        if sol.has_numbers:  # (without numbers the line above said it)
            _say(f"{problem.source}: the optimum is {sol.status}: {sol.message}")
        return EXIT_FAILED
    return EXIT_OK


def cmd_export(
    problem: Problem,
    out: Path,
    quiet: bool = False,
    rate: float = 1000.0,
    cycles: int = 1,
    fmt: str = "csv",
    harmonics: int | None = None,
) -> int:
    """Solve, then write the optimum's setpoints for a motion controller (and its Fourier series)."""
    import numpy as np

    from foilopt.io.results import ResultFiles, provenance
    from foilopt.model.actuators import ACTUATOR_UNITS, DRIVE_KEYS, SUMMARY_UNITS
    from foilopt.model.channels import CHANNELS
    from foilopt.model.limits import LIMIT_UNITS
    from foilopt.model.measured import largest_measured_alpha_eff_deg
    from foilopt.ocp.setpoints import acceleration_steps, samples_per_cycle
    from foilopt.ocp.solve import optimize

    try:  # before the solve: a table too long to write is bad input, not a late traceback
        samples_per_cycle(problem, rate, cycles)
    except ValueError as exc:
        raise ProblemError(f"{problem.source}: export: {exc}") from None
    sol = optimize(problem)
    interrupt.check()
    if not sol.has_numbers:
        _say(f"{problem.source}: {sol.status}: {sol.message}; nothing exported")
        return EXIT_FAILED
    with warnings.catch_warnings():  # a raised rate is said below, in the command's own terms
        warnings.simplefilter("ignore")
        sp = sol.setpoints(rate, cycles)
    # what a rig engineer should know of this cycle besides its numbers: the limits it meets (SI), what its gain
    # is over and by which model, the panel verdict (at twice the panels too), the conventions and the notes
    fine = next((c.value for c in sol.checks if c.name == "panel resolution"), None)
    # the drives' peaks by the NLP's model, and with the panel method's fluid loads where it re-scored the cycle
    # (a cold controls engineer: 12.0 N of heave force by the unsteady model, 19.4 N with the panel method's)
    load_peaks_panel = _panel_peaks(problem, sol, None).get("load_peaks_panel")
    f = problem.foil
    conventions = {
        "h": "heave of the pivot, +y up (across the stream)", "theta": "pitch about the pivot, nose-up positive",
        "pivot": f"{f.pivot:.6g} chord behind the leading edge", "t": "from the cycle's start (h has zero mean)",
        "heave_force": f"what the heave drive applies, +y: m hddot - S (thetaddot cos theta - thetadot^2 sin theta) - "
                       f"span x lateral + W, [foil] mass m = {f.mass:g} kg, static_moment S = {f.static_moment:g} kg m, "
                       f"heave_weight W = {f.heave_weight:g} N",
        "pitch_torque": f"what the pitch drive applies, nose-up: I thetaddot - S hddot cos theta - span x moment - "
                        f"G cos theta, [foil] inertia I = {f.inertia:g} kg m^2, weight_moment G = {f.weight_moment:g} N m",
    }  # fmt: skip
    steps = acceleration_steps(sol)
    start = sp.table.iloc[0]
    meta = provenance(problem, status=sol.status, verified=sol.verified, message=sol.message, ct=sol.ct, intervals=sol.intervals,
                      limits_si=sol.limits.active(), limit_units=LIMIT_UNITS, baseline=baseline_name(sol),
                      baseline_ct=sol.baseline_ct, gain=sol.gain, efficiency=sol.efficiency,
                      baseline_efficiency=sol.baseline_efficiency, efficiency_panel=sol.efficiency_panel,
                      baseline_efficiency_panel=sol.baseline_efficiency_panel, forces=sol.forces, ct_panel=sol.ct_panel,
                      baseline_ct_panel=sol.baseline_ct_panel, gain_panel=sol.gain_panel, gain_panel_fine=fine,
                      confirmed=sol.confirmed, max_alpha_eff_deg=sol.max_alpha_eff_deg,
                      actuators=sol.actuators, actuator_units=SUMMARY_UNITS,
                      actuators_by=f"the {sol.forces} model's fluid loads (what the NLP held the limits by)",
                      load_peaks_panel=load_peaks_panel, load_peaks_panel_units=ACTUATOR_UNITS,
                      load_peaks_panel_by="the drives' peaks with the panel method's fluid loads (null: not re-scored)",
                      largest_measured_alpha_eff_deg=largest_measured_alpha_eff_deg(), notes=list(sol.notes),
                      conventions=conventions, cycle="the NLP optimum (not a panel-corrected cycle: that is "
                      "`foilopt solve`'s corrected.csv, with [panel] correct)",
                      period=sp.period, rate=sp.rate, requested_rate=sp.requested_rate,
                      samples_per_cycle=sp.samples_per_cycle, cycles=sp.cycles, units=sp.units,
                      columns=list(sp.table.columns), acceleration_steps=steps,
                      start="the first sample is the cycle's t = 0, in motion (not at rest): bring the rig to it "
                      "within its limits, and back to rest after the last, yourself")  # fmt: skip
    folder = out / problem.name
    files = ResultFiles(folder, STUDY_FILES["export"])

    def tidy(value: float, column: str) -> float:  # round-off of a zero is a zero ("thetadot = 2.703e-16 rad/s")
        return 0.0 if abs(value) <= 1e-12 * float(np.max(np.abs(sp.table[column]))) else float(value)

    lines = [
        f"  the samples start in motion (h = {tidy(start.h, 'h'):.4g} m, hdot = {tidy(start.hdot, 'hdot'):.4g} m/s, "
        f"theta = {tidy(start.theta, 'theta'):.4g} rad, thetadot = {tidy(start.thetadot, 'thetadot'):.4g} rad/s): "
        "ramp the rig in and out yourself"
    ]
    if load_peaks_panel is not None:  # (with no moving parts too: the fluid's loads differ by model, 12.3 N or 16.8 N)
        a = sol.actuators
        lines.append(f"  peak heave force {a['peak_heave_force']:.4g} N and pitch torque {a['peak_pitch_torque']:.4g} "
                     f"N m by the {sol.forces} model; with the panel method's fluid loads "
                     f"{load_peaks_panel['heave_force']:.4g} N and {load_peaks_panel['pitch_torque']:.4g} N m")  # fmt: skip
    raised = sp.requested_rate * sp.period < sp.samples_per_cycle - 0.5  # to the fewest samples, not rounded
    if abs(sp.rate / sp.requested_rate - 1) > 1e-8 and not raised:  # played at the rate asked for: long or short
        played = sp.samples_per_cycle / sp.requested_rate  # (a tank user's own phase average refused that log)
        lines.append(f"  played at exactly {sp.requested_rate:g} Hz these {sp.samples_per_cycle} samples a cycle take "
                     f"{played:.6g} s, not T = {sp.period:.6g} s ({played / sp.period - 1:+.1e}): the St of that cycle "
                     f"is {problem.motion.strouhal * sp.period / played:.10g}; solve at [motion] strouhal = that "
                     f"(the same flow), or [flow] speed = {problem.flow.speed * sp.period / played:.10g} m/s (the same "
                     "St), for a cycle the rate plays exactly")  # fmt: skip
    raised_rate = f"the rate is raised to {sp.rate:.6g} Hz from {sp.requested_rate:g}" if raised else ""
    if raised:
        lines.append(f"  {raised_rate}: {sp.samples_per_cycle} samples a cycle, the fewest an export writes; the "
                     "peaks between them are not sampled (exit 1: not the rate asked for)")  # fmt: skip
    if not any(getattr(f, key) for key in DRIVE_KEYS):  # the default: a drive's load is then the fluid's alone
        lines.append(f"  heave_force and pitch_torque are the fluid's loads alone: [foil] {', '.join(DRIVE_KEYS)} are 0 "
                     "(set the moving parts to size the drives)")  # fmt: skip
    shape = "piecewise constant" if problem.solver.control == "constant" else "piecewise linear, free to jump"
    for ch in CHANNELS.values():
        step = steps.get(ch.accel)
        if step and getattr(sol.limits, ch.jerk_limit) == float("inf") and step["largest_step"] > 0.05 * step["peak"]:
            unit = ch.units[2]
            lines.append(f"  {ch.accel} steps by up to {step['largest_step']:.4g} {unit} (peak "
                         f"{step['peak']:.4g}) at any rate: the controls are {shape}, and no [limits] "
                         f"{ch.jerk_limit} smooths them")  # fmt: skip
    series_breaks = ""  # a series asked for that breaks a limit is not a motion to run: exit 1, and say so
    if harmonics:
        tr = sol.fourier(harmonics)
        meta["fourier"] = tr.summary()
        files.csv("fourier.csv", tr.coefficients())
        worst = max(tr.excess.items(), key=lambda kv: kv[1])
        broken = sorted(((k, v) for k, v in tr.excess.items() if v > 1e-6), key=lambda kv: -kv[1])
        breaks = "breaks " + ", ".join(f"{k} by {v:+.2%}" for k, v in broken)
        series_breaks = f"the {harmonics}-harmonic series {breaks}" if broken else ""
        lines.append(f"  {harmonics} harmonics: CT {tr.ct:.5f} ({tr.ct_change:+.2%} against the optimum); "
                     + (f"it {breaks}" if broken else f"within every limit (the closest: {worst[0]} {worst[1]:+.2%})"))  # fmt: skip
    if fmt == "json":
        files.json("setpoints.json", {**meta, "data": {c: sp.table[c].tolist() for c in sp.table.columns}})
        written = "setpoints.json"
    else:
        files.csv("setpoints.csv", sp.table)
        files.json("setpoints.meta.json", meta)
        written = "setpoints.csv, setpoints.meta.json"
    removed = files.commit()
    if removed:  # one export, one set: an earlier export in the other format is not left beside this one
        lines.append(f"  removed an earlier export's {', '.join(removed)}")
    if not quiet:
        _say(f"export: {sol.status}{': ' + sol.message if sol.message else ''}; {len(sp.table)} samples at "
             f"{sp.rate:.6g} Hz ({sp.samples_per_cycle} per cycle of {sp.period:.6g} s, {sp.cycles} cycle{'s' if sp.cycles != 1 else ''}; asked "
             f"{sp.requested_rate:g} Hz); wrote {folder}/{{{written}{', fourier.csv' if harmonics else ''}}}")  # fmt: skip
        if problem.panel.correct:  # the problem asks for a correction loop: say which cycle this is
            lines.append("  exported the NLP optimum; the panel-corrected cycle of `foilopt solve` (corrected.csv) "
                         "is not exported")  # fmt: skip
        for line in lines:
            _say(line)
    elif not sol.success or series_breaks or raised:  # exit 1 always says why, on one line
        why = "; ".join(x for x in (f"{sol.status}: {sol.message}" if not sol.success else "", series_breaks,
                                    raised_rate) if x)  # fmt: skip
        _say(f"{problem.source}: {why}; exported to {folder}/")
    # a rate raised is not the controller's: written (the fewest samples that hold the cycle), but not a pass
    return EXIT_OK if sol.success and not series_breaks and not raised else EXIT_FAILED


def cmd_size(problem: Problem, out: Path, quiet: bool = False, ct: float = 0.0, limit: str = "heave_accel") -> int:
    """The smallest value of one limit that still admits CT >= ct; write size.json."""
    import math
    from dataclasses import asdict

    from foilopt.io.results import ResultFiles, provenance
    from foilopt.ocp.size import smallest_limit_for

    sz = smallest_limit_for(problem, ct, limit, show_progress=not quiet)
    interrupt.check()
    folder = out / problem.name
    files = ResultFiles(folder, STUDY_FILES["size"])
    files.json("size.json", provenance(problem, **asdict(sz)))
    files.commit()
    if sz.status == "unreachable":
        _say(f"size: CT >= {ct:g} is out of reach: the largest CT under the other limits is {sz.best_ct:.5f}; "
             f"wrote {folder}/size.json")  # fmt: skip
    elif sz.status == "failed":
        _say(f"size: failed: {sz.message}")
    elif not quiet or not sz.success:
        _say(f"size: {sz.status}{': ' + sz.message if sz.message else ''}; smallest {limit} for CT >= {ct:g} "
             f"(CT and loads by the {problem.model.forces} model): "
             f"{sz.value:.6g} {sz.unit}" + (f" ({sz.ratio:.4g} x the harmonic motion's peak)" if math.isfinite(sz.ratio)
             else " (no ratio: the harmonic motion has no peak of it to scale by)") + "; forward solve there: "
             f"{sz.forward_status}{' (' + sz.forward_message + ')' if sz.forward_message else ''}, CT = "
             f"{sz.forward_ct:.6f}; wrote {folder}/size.json")  # fmt: skip
    return EXIT_OK if sz.success else EXIT_FAILED


def cmd_crosscheck(problem: Problem, out: Path, quiet: bool = False) -> int:
    """The optimum, its baseline and the paper's profiles scored by the three force models."""
    from foilopt import plots
    from foilopt.io.results import ResultFiles, provenance
    from foilopt.ocp.solve import optimize
    from foilopt.studies.crosscheck import crosscheck, has_limits
    from foilopt.studies.units import units_of

    solution = optimize(problem) if has_limits(problem) else None
    interrupt.check()
    table = crosscheck(problem, solution, show_progress=not quiet)
    folder = out / problem.name
    files = ResultFiles(folder, STUDY_FILES["crosscheck"])
    files.csv("crosscheck.csv", table)
    optimum = {} if solution is None else {"optimum_status": solution.status, "optimum_message": solution.message}
    files.json("crosscheck.json", provenance(problem, units=units_of(table), **optimum))
    files.figure("crosscheck.png", plots.crosscheck(table, problem))
    files.commit()
    if not quiet:
        wide = table.pivot(index="motion", columns="model", values="ct")[["quasi-steady", "unsteady", "panel"]]
        wide.columns.name = "CT by model"  # the header's corner: what the numbers are
        wide["within limits"] = table.groupby(
            "motion"
        ).within_limits.all()  # square can outrank the optimum, out of bounds
        print(wide.loc[table.motion.unique()].to_string(float_format=lambda v: f"{v:.4f}"))
        opt = table[table.kind == "optimum"]
        if len(opt):
            gains = ", ".join(f"{r.model} {r.gain:+.1%}" for r in opt.itertuples())
            _say(f"crosscheck: gain of the optimum over its baseline by each model: {gains}; wrote {folder}/")
    if solution is not None and solution.status != "optimal":  # the comparison stands; the optimum is not verified
        _say(f"crosscheck: the optimum is {solution.status}: {solution.message}")
        return EXIT_FAILED
    return EXIT_OK


def cmd_tracking(
    problem: Problem,
    out: Path,
    quiet: bool = False,
    pitch_lag: float = 0.0,
    heave_error: float = 0.0,
    pitch_error: float = 0.0,
    model: str = "panel",
    heave_accel_cap: float | None = None,
    pitch_accel_cap: float | None = None,
    drive_bandwidth: float | None = None,
) -> int:
    """Solve, then score the optimum and its baseline under the same tracking errors of a rig.
    Exit 0 only where the optimum is optimal and beats its baseline at every error."""
    from foilopt import plots
    from foilopt.io.results import ResultFiles, provenance
    from foilopt.ocp.solve import optimize
    from foilopt.studies.drive import UNITS as DRIVE_UNITS
    from foilopt.studies.tracking import tracking
    from foilopt.studies.units import units_of

    sol = optimize(problem)
    interrupt.check()
    if not sol.has_numbers or sol.baseline is None or not sol.baseline.exists:
        why = f"{sol.status}: {sol.message}" if not sol.has_numbers else "it has no baseline to compare with"
        _say(f"{problem.source}: the optimum: {why}; no tracking errors scored")
        return EXIT_FAILED
    drive = {"heave_accel_cap": heave_accel_cap, "pitch_accel_cap": pitch_accel_cap, "drive_bandwidth": drive_bandwidth}
    result = tracking(sol, pitch_lag=pitch_lag, heave_error=heave_error, pitch_error=pitch_error, model=model,
                      show_progress=not quiet, **drive)  # type: ignore[arg-type]  # fmt: skip
    table = result.table
    peaks = {f"{key}_{whose}": float(traj[col].abs().max()) for whose, traj in
             (("optimum", sol.trajectory), ("baseline", sol.baseline.metrics.trajectory))
             for key, col in (("heave_accel", "hddot"), ("pitch_accel", "thetaddot"))}  # fmt: skip
    folder = out / problem.name
    files = ResultFiles(folder, STUDY_FILES["tracking"])
    files.csv("tracking.csv", table)
    files.json("tracking.json", provenance(problem, model=model, tolerances={"pitch_lag": pitch_lag, "heave_error":
               heave_error, "pitch_error": pitch_error}, tolerance_units={"pitch_lag": "s", "heave_error": "- (relative)",
               "pitch_error": "- (relative)"}, drive=result.loop.as_dict() if result.loop else None,
               drive_units=DRIVE_UNITS, drive_described=result.drive,
               setpoint_peaks=peaks, setpoint_peak_units={key: "m/s^2" if key.startswith("heave") else "rad/s^2"
               for key in peaks}, success=result.success, message=result.message,
               optimum_status=sol.status, optimum_message=sol.message, units=units_of(table)))  # fmt: skip
    files.figure("tracking.png", plots.tracking(result, problem))
    files.commit()
    if not quiet:
        columns = ["case", "ct_optimum", "ct_baseline", "gain"]
        pct = {"gain": lambda v: f"{v:+.2%}"}
        if result.drive:  # what the drive did to each cycle, beside its thrust
            columns += [
                "max_alpha_deg_optimum",
                "at_cap_optimum",
                "drive_error_optimum",
                "drive_rate_error_optimum",
                "lost",
            ]
            pct.update({c: (lambda v: "-" if v != v else f"{v:.1%}") for c in columns[5:8]})
            pct["max_alpha_deg_optimum"] = lambda v: f"{v:.1f}"
        print(table[columns].to_string(index=False, formatters=pct, na_rep="-", float_format=lambda v: f"{v:.4f}"))  # fmt: skip
    _say(f"tracking: {result.message}" + ("" if quiet else f"; wrote {folder}/"))  # the verdict, under --quiet too
    if sol.status != "optimal":
        _say(f"{problem.source}: the optimum is {sol.status}: {sol.message}")
        return EXIT_FAILED
    return EXIT_OK if result.success else EXIT_FAILED


STUDY_COMMANDS: dict[str, Callable[..., int]] = {
    "profiles": cmd_profiles,
    "solve": cmd_solve,
    "pareto": cmd_pareto,
    "sweep": cmd_sweep,
    "evaluate": cmd_evaluate,
    "crosscheck": cmd_crosscheck,
    "export": cmd_export,
    "size": cmd_size,
    "tracking": cmd_tracking,
}


@contextmanager
def _as_bad_input(problem: Problem) -> Iterator[None]:
    """A valid file the model cannot serve (e.g. theta0 + alpha_max >= 90 deg) is bad input too."""
    try:
        yield
    except ModelError as exc:
        raise ProblemError(f"{problem.source}: {exc}") from None


def _prepare(problem: Problem, study: str, out: Path, quiet: bool, flags: dict | None = None) -> Path:
    """Every check before any work: the model's preconditions (warnings printed), the flags the
    study checks only once it runs (:func:`_check_flags`), and a results folder that can be
    written. Returns the folder."""
    from foilopt.io.results import writable_folder
    from foilopt.model.preconditions import check_problem

    with _as_bad_input(problem):
        doubts = check_problem(problem, studies=(study,))
        _check_flags(problem, study, flags or {})
    if not quiet:
        for w in doubts:
            _say(f"warning: {w}")
    folder = out / problem.name
    why = writable_folder(folder)
    if why:
        raise ProblemError(f"--out {out}: cannot write results to {folder}: {why}")
    return folder


def _check_flags(problem: Problem, study: str, extra: dict) -> None:
    """The flags a study checks only once it runs (``--scheduler``, ``--limit``), and flags that
    exclude each other (``evaluate --motion`` and ``--profile``), checked before any file or folder
    is made."""
    from foilopt.io.arguments import checked_scheduler
    from foilopt.model.preconditions import check_front_limit

    checked_scheduler(problem, study, extra.get("scheduler"))
    limit = extra.get("limit") if study == "pareto" else None
    if limit is not None:  # argparse took only the swept limits' names
        check_front_limit(problem, limit, "channel (--limit on the command line)")
    if study == "size":  # --ct nan, or a limit the mode prescribes: refused before the folder's lock
        from foilopt.ocp.size import check_size_arguments

        check_size_arguments(problem, extra.get("ct"), extra.get("limit", "heave_accel"))
    if study == "tracking":  # a tolerance or a drive out of range: refused before the solve
        from foilopt.studies.drive import DriveLoop
        from foilopt.studies.tracking import check_tolerances

        given = {key: extra.get(key, 0.0) for key in ("pitch_lag", "heave_error", "pitch_error")}
        try:
            check_tolerances(problem, **given)
            DriveLoop.checked(**{key: extra[key] for key in ("heave_accel_cap", "pitch_accel_cap", "drive_bandwidth")
                           if key in extra})  # fmt: skip
        except ValueError as exc:
            key = str(exc).split(" = ")[0]
            rest = str(exc)[len(key) :]
            for name in ("heave_accel_cap", "pitch_accel_cap"):  # the flags' names, on the command line
                rest = rest.replace(name, f"--{name.replace('_', '-')}")
            raise ProblemError(f"--{key.replace('_', '-')}{rest}") from None
    motion = extra.get("motion") if study == "evaluate" else None
    if motion is not None and (extra.get("profile") is not None or extra.get("beta") is not None):
        given = "--profile" if extra.get("profile") is not None else "--beta"
        raise ProblemError(f"--motion {motion} and {given}: expected one of a motion file and a profile, not both")


def run_study(source: str, study: str, out: Path, quiet: bool, overrides: dict | None = None, **extra) -> int:
    """Check, lock the results folder and run one study of one problem file (a worker's task);
    ``overrides`` are ``--set`` keys over the file's."""
    from foilopt.io.results import folder_lock

    problem = Problem.from_toml(source, overrides, cli=True)
    folder = _prepare(problem, study, out, quiet, extra)
    with folder_lock(folder, study), _as_bad_input(problem):
        if overrides and "name" not in overrides and any((folder / f).exists() for f in STUDY_FILES[study]):
            # said under --quiet too: the files replaced are likely the unchanged file's own results
            _say(f"warning: --set/--unset change the problem but not its name: this {study} replaces the one in "
                 f"{folder}/ (add --set name=NEW to keep it)")  # fmt: skip
        return STUDY_COMMANDS[study](problem, out, quiet, **extra)


def _regenerate_task(source: str, study: str, out: Path, quiet: bool) -> int:
    from foilopt.io.results import ResultsNotWritten

    try:
        return run_study(source, study, out, quiet)
    except (ProblemError, ResultsNotWritten) as exc:
        _say(f"foilopt regenerate: error: {exc}")
        return EXIT_BAD_INPUT


def cmd_regenerate(problems_dir: Path, out: Path, quiet: bool, jobs: int = 1) -> int:
    """Run every shipped problem file's declared ``studies`` into ``out`` (the committed results)."""
    from foilopt.model.preconditions import check_problem
    from foilopt.studies.parallel import run_tasks

    files = sorted(problems_dir.glob("*.toml"))
    if not files:
        raise ProblemError(f"{problems_dir}: no *.toml problem files")
    problems = [Problem.from_toml(f) for f in files]  # validate all before writing anything
    for p in problems:
        with _as_bad_input(p):
            check_problem(p)
    tasks = [(p.source, study, out, quiet or jobs > 1) for p in problems for study in p.studies]

    def done(i: int, code: int) -> None:
        if not quiet:
            _say(f"regenerate: {tasks[i][0]} -> {tasks[i][1]}: exit {code}")

    codes = run_tasks(_regenerate_task, tasks, jobs=jobs, on_done=done)
    notebooks = problems_dir.resolve().parent / "notebooks"
    if notebooks.is_dir() and out.resolve() == (problems_dir.resolve().parent / "results"):
        codes.append(execute_notebooks(notebooks, quiet))
    return max(codes, default=EXIT_OK)


def execute_notebooks(folder: Path, quiet: bool = False) -> int:
    """Run every notebook in ``folder`` top to bottom and store it with its outputs (the
    committed notebooks are what this gives; a test re-runs them and compares)."""
    try:
        import nbclient
        import nbformat
    except ImportError:
        _say("regenerate: notebooks not executed (pip install 'foilopt[test]' for nbclient and ipykernel)")
        return EXIT_OK
    from foilopt.io.results import atomic_write

    for path in sorted(folder.glob("*.ipynb")):
        book = nbformat.read(path, as_version=4)
        nbclient.NotebookClient(book, timeout=900, kernel_name="python3",
                                resources={"metadata": {"path": str(folder)}}).execute()  # fmt: skip
        atomic_write(path, lambda tmp, b=book: nbformat.write(b, tmp))
        if not quiet:
            _say(f"regenerate: {path.name}: executed")
    return EXIT_OK


def cmd_check(problem: Problem) -> int:
    """Validate a problem file and the model's preconditions; print one line (and any warnings)."""
    import dataclasses
    import math

    from foilopt.model.actuators import DRIVE_KEYS
    from foilopt.model.evaluate import reference_of
    from foilopt.model.limits import limit_label, resolve_limits
    from foilopt.model.preconditions import check_problem, sweep_grid

    doubts = check_problem(problem)
    ref = reference_of(problem)
    limits = {k: v for k, v in resolve_limits(problem, ref).as_dict().items() if math.isfinite(v)}
    shown = ", ".join(limit_label(k, v) for k, v in limits.items()) or "none"
    note = f" ({ref.note})" if ref.note else ""
    f = problem.foil
    units = {field.name: field.metadata["unit"] for field in dataclasses.fields(f)}  # the schema's own
    drives_shown = ", ".join(f"{k} {getattr(f, k):g} {units[k]}" for k in DRIVE_KEYS if getattr(f, k)) or "none"
    grid = ""
    if "sweep" in problem.studies:  # what a sweep of it solves (a map user read only the nominal point here)
        axes, ratio_key = sweep_grid(problem)
        sizes = [len(v) for v in axes.values()]
        grid = (f"; sweep: {' x '.join(f'{n} {k}' for k, n in zip(axes, sizes, strict=True))} = {math.prod(sizes)} "
                f"points, {problem.sweep.limit or ratio_key.removesuffix('_ratio')} swept")  # fmt: skip
    print(f"{problem.source}: valid: name {problem.name}, {problem.motion.kinematics}, St = {problem.motion.strouhal:g}, "
          f"theta0 = {math.degrees(ref.theta0):.4f} deg{note}; limits (SI): {shown}; moving parts: {drives_shown}{grid}")  # fmt: skip
    for w in doubts:
        if not (ref.note and w.endswith(")") and ref.note in w):  # the note is already on the line
            _say(f"warning: {w}")
    return EXIT_OK


def cmd_cache(out: Path, clear: bool) -> int:
    """Report (or delete) the point caches of every results folder under ``out``."""
    from foilopt.io.cache import cache_size, clear_cache

    if not Path(out).is_dir():  # a mistyped root is not a root without caches
        why = "not a folder" if Path(out).exists() else "no such folder"
        raise ProblemError(f"{out}: {why}: expected the results root to look for point caches in (--out, "
                           "default results/)")  # fmt: skip
    folders = sorted(p for p in Path(out).glob("*/.cache") if p.is_dir())
    if not folders:
        print(f"{out}: no caches")
        return EXIT_OK
    total_n = total_b = 0
    for folder in folders:
        n, size = cache_size(folder)
        total_n, total_b = total_n + n, total_b + size
        if clear:
            clear_cache(folder)
        print(f"{folder}: {n} points, {size / 1e6:.2f} MB" + (" (deleted)" if clear else ""))
    print(f"{out}: {total_n} cached points, {total_b / 1e6:.2f} MB in all" + (", deleted" if clear else ""))
    return EXIT_OK


def cmd_report(out: Path) -> int:
    """Print the results table of every optimiser problem under ``out``, every sweep's points by
    status, and the force models against the measurements where a profile study at their
    conditions is there (Markdown)."""
    from foilopt.studies.report import results_table, sweeps_table, validation_table

    if not out.is_dir():
        why = "not a folder" if out.exists() else "no such folder"
        raise ProblemError(f"--out {out}: {why}: expected the results folder to read (`results/` of the repository: "
                           "run from its root, or give --out; `foilopt regenerate` writes one)")  # fmt: skip
    if not any(out.glob("*/summary.json")):
        _say(f"report: no solve results under {out} (a problem's `foilopt solve` writes summary.json): "
             "the table is empty")  # fmt: skip
    print(results_table(out))
    sweeps = sweeps_table(out)
    if sweeps:
        print()
        print(sweeps)
    validation = validation_table(out)
    if validation:
        print()
        print(validation)
    return EXIT_OK


def cmd_init(name: str, folder: Path) -> int:
    """Write ``folder/name.toml``: a commented template of every key (never over an existing file)."""
    from foilopt.io.results import atomic_write
    from foilopt.io.schema import template

    name = name[:-5] if name.lower().endswith(".toml") else name  # `init my-rig.toml` means the file my-rig.toml
    text = template(name)
    path = folder / f"{name}.toml"
    if path.exists():
        raise ProblemError(f"{path}: the file exists: expected a new name (init never overwrites)")
    if not folder.is_dir():
        raise ProblemError(f"--dir {folder}: expected an existing folder")
    try:
        atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    except OSError as exc:
        raise ProblemError(f"{path}: cannot write it ({exc.strerror or exc})") from None
    print(f"{path}: written; edit it, then `foilopt check {path}` and `foilopt solve {path}`")
    return EXIT_OK


def cmd_keys() -> int:
    """Print the problem-file reference as a Markdown table."""
    print(key_table_markdown())
    return EXIT_OK


def cmd_schema() -> int:
    """Print the JSON Schema of problem files (for editors)."""
    import json

    print(json.dumps(json_schema(), indent=2))
    return EXIT_OK


class _Parser(argparse.ArgumentParser):
    """argparse, but bad input is one line (what was wrong, and where the usage is) and exit 2,
    as for every other bad input; the usage block stays behind ``-h``."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} -h)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="foilopt", description=DESCRIPTION, epilog=EPILOG,
                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--version", action="version", version=f"foilopt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def add_set(p: argparse.ArgumentParser) -> None:
        p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", dest="assignments",
                       help="override a key of the file (validated like the file), e.g. --set motion.strouhal=0.3; "
                       "repeatable")  # fmt: skip
        p.add_argument("--unset", action="append", default=[], metavar="SECTION.KEY", dest="unsets",
                       help="drop a key of the file, so its default applies (e.g. --unset limits.heave_accel_ratio "
                       "--set limits.heave_accel=2.5); repeatable")  # fmt: skip

    def study(name: str, help: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help)
        p.add_argument("file", type=Path, help="TOML problem file")
        add_set(p)
        p.add_argument("--out", type=Path, default=Path("results"), help="results root; files go to OUT/<name>/")
        p.add_argument("--quiet", action="store_true", help="no progress output")
        return p

    study("profiles", "the paper's profile comparison over a Strouhal range")
    ev = study("evaluate", "score a motion (--motion CSV: t, h, theta) or a profile by the three force models")
    ev.add_argument(
        "--motion",
        type=Path,
        default=None,
        help="CSV of one period (with --phase-average, whole cycles): t (s), h (m), theta (rad)",
    )
    ev.add_argument("--profile", choices=PROFILES, default=None,
                    help="a profile instead of a motion (default harmonic)")  # fmt: skip
    ev.add_argument(
        "--beta", type=float, default=None, help=f"the parameter of a --profile that takes one ({parameter_help()})"
    )
    ev.add_argument("--model", choices=("quasi-steady", "unsteady", "panel", "all"), default="all",
                    help="force model (default: all three)")  # fmt: skip
    ev.add_argument("--smooth", type=int, default=None, metavar="M",
                    help="score the least-squares fit of the first M harmonics to the --motion samples, not their "
                    "splines (a measured log's noise, which the splines' accelerations amplify, left out)")  # fmt: skip
    ev.add_argument("--phase-average", action="store_true",
                    help="the --motion file logs two or more whole cycles: average them phase by phase into one "
                    "(a last part cycle left out; the cycles' scatter is said)")  # fmt: skip
    ev.add_argument("--optimum", action="store_true",
                    help="solve the problem too and compare its optimum and the optimum's baseline with the motion "
                    "(rows and evaluate.png)")  # fmt: skip
    study("crosscheck", "the optimum, its baseline and the paper's profiles scored by all three force models")
    study("solve", "maximise thrust under the limits: one periodic cycle as an NLP, verified")
    sz = study("size", "the smallest limit (an acceleration or an actuator load) that still gives a CT target")
    sz.add_argument("--ct", type=float, required=True, help="the thrust coefficient to reach")
    sz.add_argument("--limit", default="heave_accel", choices=("heave_accel", "pitch_accel", "heave_force",
                    "pitch_torque", "heave_power", "pitch_power", "heave", "pitch"),
                    help="what to size (default heave_accel; heave and pitch are the accelerations too)")  # fmt: skip
    tr = study("tracking", "would the gain survive the rig? the optimum and its baseline under the same tracking "
               "errors")  # fmt: skip
    tr.add_argument("--pitch-lag", type=float, default=0.0, metavar="S",
                    help="the largest lag of the pitch behind the heave in s, scored both ways (default 0)")  # fmt: skip
    tr.add_argument("--heave-error", type=float, default=0.0, metavar="F",
                    help="the largest relative error of the heave's stroke, both ways (0.02 for 2%%; default 0)")  # fmt: skip
    tr.add_argument("--pitch-error", type=float, default=0.0, metavar="F",
                    help="the largest relative error of the pitch's stroke, both ways (default 0)")  # fmt: skip
    tr.add_argument("--model", choices=("panel", "unsteady", "quasi-steady"), default="panel",
                    help="the force model that scores them (default the panel method, about 1 s a cycle)")  # fmt: skip
    tr.add_argument("--heave-accel-cap", type=float, default=None, metavar="A",
                    help="the largest heave acceleration the drive delivers, m/s^2: each case's heave is then what a "
                    "saturating loop with feed-forward delivers (default: the heave follows its setpoints)")  # fmt: skip
    tr.add_argument("--pitch-accel-cap", type=float, default=None, metavar="A",
                    help="the same for the pitch drive, rad/s^2")  # fmt: skip
    tr.add_argument("--drive-bandwidth", type=float, default=None, metavar="HZ",
                    help="the capped drives' loop natural frequency in Hz, critically damped (default 10; with a cap "
                    "only). A stiffer loop catches up harder after saturating: the result depends on it")  # fmt: skip
    ex = study("export", "solve, then write the optimum's setpoints for a motion controller")
    ex.add_argument("--rate", type=float, default=1000.0, help="sampling rate in Hz (default 1000; rounded so "
                    "that a cycle holds a whole number of samples; raised to 8 samples a cycle where lower, and "
                    "then the export exits 1)")  # fmt: skip
    ex.add_argument("--cycles", type=int, default=1, help="cycles to write (default 1)")
    ex.add_argument("--format", choices=("csv", "json"), default="csv", help="csv (with a JSON sidecar) or json")
    ex.add_argument("--harmonics", type=int, default=None,
                    help="also fit M harmonics of h(t) and theta(t) and re-evaluate the truncated motion; exit 1 "
                    "if that series breaks a limit (an optimum's acceleration steps make any series overshoot: "
                    "Gibbs)")  # fmt: skip
    for name, help in (("pareto", "the front of optimal CT against one limit (an acceleration or an actuator load)"),
                       ("sweep", "optimise over the [sweep] grid of St, h0/c, alpha_max and limit ratio")):  # fmt: skip
        p = study(name, help)
        p.add_argument("--jobs", type=int, default=1, help="parallel worker processes (default 1)")
        p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://host:port")
        p.add_argument(
            "--no-mesh-check", action="store_true", help="skip the mesh check (the N/2 or 2N solve) at each point"
        )
        p.add_argument("--panel-inline", action="store_true",
                       help="with --jobs 1: run the panel check in this process after each solve (default: in a "
                       "background process while the next points solve, where a second CPU is free; the same "
                       "table)")  # fmt: skip
        p.add_argument("--baselines-inline", action="store_true",
                       help="with --jobs 1: search each point's baseline in this process when it is reached "
                       "(default: all of them ahead, in a background process, where a second CPU is free and the "
                       "panel check is not in one; the same table)")  # fmt: skip
    pa = sub.choices["pareto"]
    pa.add_argument("--points", type=int, default=None, help="limits on the front (default [pareto] points, 40)")
    pa.add_argument("--limit", choices=(*SWEPT_NAMES, *SWEPT_ALIAS_NAMES), default=None,
                    help="which limit to sweep: an acceleration (heave, pitch; or heave_accel, pitch_accel), an "
                    "actuator load, a jerk or an amplitude")  # fmt: skip
    pa.add_argument("--panel-every", type=int, default=None,
                    help="re-score every k-th point by the panel method (default [panel] every)")  # fmt: skip

    r = sub.add_parser("regenerate", help="rerun every shipped problem's studies (the committed results)")
    r.add_argument("--problems", type=Path, default=Path("problems"), help="folder of *.toml problem files")
    r.add_argument("--out", type=Path, default=Path("results"), help="results root")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument("--jobs", type=int, default=1, help="run that many (file, study) tasks in parallel")

    c = sub.add_parser("cache", help="size of the point caches under a results root; --clear deletes them")
    c.add_argument("--out", type=Path, default=Path("results"), help="results root")
    c.add_argument("--clear", action="store_true", help="delete every cache")

    rp = sub.add_parser("report", help="print the gain each model claims and the panel method confirms, per problem")
    rp.add_argument("--out", type=Path, default=Path("results"), help="results root")
    sub.add_parser("keys", help="print every problem-file key with unit, default and range")
    sub.add_parser("schema", help="print the JSON Schema of problem files (for editors that check TOML)")
    ck = sub.add_parser("check", help="validate a problem file (exit 0, or one line and exit 2)")
    ck.add_argument("file", type=Path, help="TOML problem file")
    add_set(ck)
    it = sub.add_parser("init", help="write NAME.toml: a commented template of every key")
    it.add_argument("name", help="the problem's name (names its results folder too)")
    it.add_argument("--dir", type=Path, default=Path("."), help="folder to write it in (default: here)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        with interrupt.handled(owner=True):  # SIGTERM takes the same clean path as Ctrl-C
            return _dispatch(args)
    except KeyboardInterrupt:
        resume = "; a rerun resumes from the cache" if args.command in (*CACHED, "regenerate") else ""
        with contextlib.suppress(KeyboardInterrupt):  # a second Ctrl-C, the handlers back: no traceback
            _say(f"foilopt {args.command}: interrupted; no partial files were written{resume}")
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (``foilopt report | head``): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
        return EXIT_OK


def _dispatch(args: argparse.Namespace) -> int:
    from foilopt.io.results import FolderInUse, ResultsNotWritten

    try:
        if args.command == "keys":
            return cmd_keys()
        if args.command == "schema":
            return cmd_schema()
        if args.command == "cache":
            return cmd_cache(args.out, args.clear)
        if args.command == "report":
            return cmd_report(args.out)
        if args.command == "regenerate":
            if args.jobs < 1:
                raise ProblemError(f"--jobs = {args.jobs}: expected an integer >= 1")
            return cmd_regenerate(args.problems, args.out, args.quiet, args.jobs)
        if args.command == "init":
            return cmd_init(args.name, args.dir)
        overrides = {key.strip(): UNSET for key in args.unsets}
        overrides.update(parse_assignment(a) for a in args.assignments)
        if args.command == "check":
            problem = Problem.from_toml(args.file, overrides, cli=True)
            with _as_bad_input(problem):
                return cmd_check(problem)
        extra = {}
        if args.command in ("pareto", "sweep"):
            if args.jobs < 1:
                raise ProblemError(f"--jobs = {args.jobs}: expected an integer >= 1")
            extra = {"jobs": args.jobs, "scheduler": args.scheduler, "mesh_check": not args.no_mesh_check,
                     "panel_inline": args.panel_inline, "baselines_inline": args.baselines_inline}  # fmt: skip
        if args.command == "pareto":
            if args.points is not None and args.points < 2:
                raise ProblemError(f"--points = {args.points}: expected an integer >= 2")
            if args.panel_every is not None and args.panel_every < 1:
                raise ProblemError(f"--panel-every = {args.panel_every}: expected an integer >= 1")
            from foilopt.studies.swept import SWEPT_ALIASES

            limit = SWEPT_ALIASES.get(args.limit, args.limit)  # a front names the accelerations heave, pitch
            extra.update(points=args.points, limit=limit, panel_every=args.panel_every)
        if args.command == "export":
            if not (args.rate > 0 and args.rate < 1e7):
                raise ProblemError(f"--rate = {args.rate}: expected a rate in Hz, > 0 and < 1e7")
            if args.cycles < 1 or args.cycles > 10000:
                raise ProblemError(f"--cycles = {args.cycles}: expected an integer from 1 to 10000")
            if args.harmonics is not None and not 1 <= args.harmonics <= 1000:
                raise ProblemError(f"--harmonics = {args.harmonics}: expected an integer from 1 to 1000")
            extra = {"rate": args.rate, "cycles": args.cycles, "fmt": args.format, "harmonics": args.harmonics}
        if args.command == "size":
            extra = {"ct": args.ct, "limit": args.limit}
        if args.command == "tracking":
            extra = {"pitch_lag": args.pitch_lag, "heave_error": args.heave_error, "pitch_error": args.pitch_error,
                     "model": args.model, "heave_accel_cap": args.heave_accel_cap,
                     "pitch_accel_cap": args.pitch_accel_cap, "drive_bandwidth": args.drive_bandwidth}  # fmt: skip
        if args.command == "evaluate":
            models = ("quasi-steady", "unsteady", "panel") if args.model == "all" else (args.model,)
            if args.smooth is not None and args.smooth < 1:
                raise ProblemError(f"--smooth = {args.smooth}: expected a number of harmonics >= 1")
            if args.smooth is not None and args.motion is None:
                raise ProblemError(f"--smooth = {args.smooth}: expected with --motion (it smooths a motion's samples)")
            if args.phase_average and args.motion is None:
                raise ProblemError("--phase-average: expected with --motion (it averages a log's cycles)")
            extra = {"motion": args.motion, "profile": args.profile, "beta": args.beta, "models": models,
                     "optimum": args.optimum, "smooth": args.smooth, "phase_average": args.phase_average}  # fmt: skip
        return run_study(str(args.file), args.command, args.out, args.quiet, overrides, **extra)
    except (ProblemError, FolderInUse, ResultsNotWritten) as exc:
        _say(f"foilopt {args.command}: error: {exc}")  # argparse's own errors' style: one style for both
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
