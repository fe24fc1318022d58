"""Pareto fronts of optimal CT against one limit (an acceleration, an actuator load, a jerk or an
amplitude: :data:`foilopt.studies.swept.SWEPT`), and the beta family beside them."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from foilopt import interrupt
from foilopt.io.arguments import (
    check_problem_argument,
    checked_count,
    checked_limits,
    checked_scheduler,
    checked_study,
    keyword_hints,
)
from foilopt.io.schema import Problem, ProblemError
from foilopt.model.actuators import LOADS
from foilopt.model.baseline import jerk_peak, load_peaks
from foilopt.model.channels import CHANNELS
from foilopt.model.channels import channel as channel_named
from foilopt.model.channels import default_channel as default_channel_of
from foilopt.model.evaluate import evaluate, motion_of
from foilopt.model.limits import largest_limit, with_limits
from foilopt.model.preconditions import check_front_limit, check_problem
from foilopt.model.profiles import PAPER_PROFILES
from foilopt.ocp.solve import INFEASIBLE_STATUSES, min_peak_cycle, objective_name
from foilopt.studies.chains import FRONT_COLUMNS, Chain, flag_beaten, run_chains, split
from foilopt.studies.swept import SWEPT, SWEPT_ALIASES, axis_label, swept
from foilopt.studies.units import units_of

LOOSEST_RATIO = 3.0
#: The tightest default point sits this fraction above the smallest feasible limit...
TIGHT_MARGIN = 1e-3
#: ...but not below this fraction of the harmonic peak (in free mode pure pitching needs no heave
#: acceleration at all, and a geometric grid down to zero would spend its points on nothing).
FLOOR_RATIO = 0.02


class NoFront(RuntimeError):
    """No front traced: the minimum-peak NLP that finds its smallest limit found no cycle (one-line
    message). ``status`` is ``"infeasible"`` where Ipopt found the other limits infeasible, else
    ``"failed"`` (the NLP failed, which says nothing about the limits)."""

    def __init__(self, message: str, status: str) -> None:
        super().__init__(message)
        self.status = status


def default_channel(problem: Problem) -> str:
    """The swept limit: ``[pareto] limit`` (its ``heave_accel``/``pitch_accel`` spelt ``heave``/``pitch``),
    where it is "auto" the pitch acceleration in heave-harmonic mode, else the heave acceleration."""
    if problem.pareto.limit != "auto":
        return SWEPT_ALIASES.get(problem.pareto.limit, problem.pareto.limit)
    return default_channel_of(problem.motion.kinematics).name


def front_limits(problem: Problem, channel: str, points: int) -> tuple[list[float], float]:
    """Geometrically spaced limits from 3x the harmonic peak (at most the largest value the
    problem file's key takes) down to just above the smallest feasible one (or 2% of the harmonic
    peak, if that is larger); and that smallest limit."""
    peak = check_front_limit(problem, channel, "channel")
    s = swept(channel)
    # Never beyond the largest value the file's key takes (a pitch amplitude of 3 theta0 can pass
    # 90 deg): there the loosest point is just inside it, and still loose. (A chain sets an
    # acceleration in its Limits directly, never through the key.)
    largest = largest_limit(s.key) if s.structural else math.inf
    if channel in CHANNELS:
        smallest, res, _ = min_peak_cycle(problem, channel_named(channel))
    else:  # the NLP needs the limit's rows (or its jerk control): built with the limit set, loose
        loose = with_limits(problem, **{s.key: min(LOOSEST_RATIO * peak, largest)})
        smallest, res, _ = min_peak_cycle(loose, s.field)
    if not math.isfinite(smallest):
        what = f"the minimum-peak NLP of {s.field} (Ipopt: {res.return_status})"
        if res.return_status in INFEASIBLE_STATUSES:
            raise NoFront(f"{problem.source}: no admissible cycle under the other limits, by {what}", "infeasible")
        raise NoFront(f"{problem.source}: {what} failed: the front's smallest limit is unknown, so no front is traced",
                      "failed")  # fmt: skip
    low = max(smallest * (1 + TIGHT_MARGIN), FLOOR_RATIO * peak)
    top = min(max(LOOSEST_RATIO * peak, 1.5 * low), largest)
    return [float(v) for v in np.geomspace(top, low, points)], smallest


@interrupt.clean
@keyword_hints
def pareto(
    problem: Problem,
    limits: Sequence[float] | None = None,
    jobs: int = 1,
    *,
    points: int | None = None,
    channel: str | None = None,
    scheduler: str | None = None,
    cache_dir: str | None = None,
    mesh_check: bool = True,
    show_progress: bool = False,
    panel_every: int | None = None,
    background_panel: bool | None = None,
    background_baselines: bool | None = None,
) -> pd.DataFrame:
    """The front of optimal CT against one limit, traced loose to tight and back (or tight to
    loose first: ``[solver] front_order``).

    Parameters
    ----------
    problem : Problem
        The case; its other limits stay as they are.
    limits : sequence of float, optional
        Limit values in the swept limit's SI unit (m/s^2, rad/s^2, N, N m, W, m/s^3, rad/s^3, m
        or rad: :func:`foilopt.studies.swept.axis_label`), finite and positive. Default: ``points`` values,
        geometrically spaced from 3x the harmonic motion's peak down to the smallest
        limit any admissible cycle can meet (found by an NLP minimising the peak), or to
        2% of the harmonic peak where that smallest limit is below it.
    jobs : int
        Split the front into this many contiguous sub-chains, solved in parallel worker
        processes (each sub-chain starts cold from its baseline).
    points : int, optional
        Number of default limit values, 2 to 10000 (default ``[pareto] points``, 40 unless the file
        says otherwise); not with ``limits``.
    channel : str, optional
        The swept limit, one of :data:`foilopt.studies.swept.SWEPT` (default ``[pareto] limit``;
        its "auto": pitch in heave-harmonic mode, else heave): an acceleration limit,
        "heave" or "pitch"; an actuator load
        limit, "heave_force" (N), "pitch_torque" (N m), "heave_power" or "pitch_power" (W); a jerk,
        "heave_jerk" (m/s^3) or "pitch_jerk" (rad/s^3); or an amplitude, "heave_stroke" (max |h|,
        m) or "pitch_amplitude" (rad).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``) to run the sub-chains on.
    cache_dir : str, optional
        Cache finished points here; a rerun skips them.
    mesh_check : bool
        The mesh check (against N/2, or 2N: ``[solver] mesh_estimate``) and the re-solve without
        the anti-chattering penalty at every point (``converged`` column; NaN without).
    show_progress : bool
        A progress line on stderr.
    panel_every : int, optional
        Re-score every k-th point (the first and the last always) by the panel method; default
        ``[panel] every`` (and none when ``[panel] rescore`` is false).
    background_panel : bool, optional
        With ``jobs = 1``: run the panel check in a background worker while the front solves on
        (:class:`foilopt.ocp.panel_check.BackgroundPanel`). Default: where a second CPU is free. The
        table is the same either way.
    background_baselines : bool, optional
        With ``jobs = 1``: search the points' baselines ahead in a background worker
        (:class:`foilopt.studies.ahead.BaselinesAhead`). Default: where a second CPU is free and
        the panel check is not in the background. The table is the same either way.

    Returns
    -------
    pandas.DataFrame
        One row per limit, loose to tight (``attrs``: ``limit``, the swept limit's name,
        ``limit_unit``, ``reference_peak``, the harmonic motion's peak of it, SI, and ``units``,
        each column's unit):
        ``limit, limit_ratio, ct, cp, efficiency,
        status, iterations, solve_time, baseline_beta, baseline_ct, gain``, the panel method's
        ``ct_panel, efficiency_panel, baseline_ct_panel, gain_panel, confirmed`` (empty where a
        point was not re-scored), ``slope`` (dCT/dlimit
        from the multiplier), ``converged``, ``mesh_change``, ``solver`` (which made the point),
        ``attempts``, ``restarted_from`` (the tighter limit a point was re-solved from going
        back over the front), ``beaten_by`` (the tighter limit whose point still beats it),
        ``message`` (for an ``unverified`` point, what was not verified: :attr:`Solution.caveat`) and
        ``smallest_limit`` (NaN when ``limits`` are given): every column of
        :data:`foilopt.studies.chains.FRONT_COLUMNS`. Traced loose to tight (``[solver]
        front_order = "tight_first"``: tight to loose), then back, tight to loose: a point that a
        tighter one beats is re-solved from that point's cycle
        (:func:`foilopt.studies.chains.run_chain`).

    Raises
    ------
    ProblemError
        One line, on bad input, before any work.
    NoFront
        Where the minimum-peak NLP that finds the front's smallest limit finds no cycle: its
        ``status`` says whether Ipopt found the other limits infeasible or the NLP failed.
    """
    jobs, mesh_check, show_progress, background_panel, background_baselines = checked_study(
        problem, "pareto", jobs, mesh_check, show_progress, background_panel, background_baselines
    )
    if panel_every is not None:
        panel_every = checked_count(problem, "pareto", "panel_every", panel_every)
    check_problem(problem, studies=("pareto",))
    if problem.objective.maximize != "thrust":
        raise ProblemError(
            f"{problem.source}: [objective] maximize = {problem.objective.maximize!r}: expected "
            '"thrust" for a front (it draws CT against the limit; solve efficiency problems one by one)'
        )
    if points is not None and limits is not None:  # points would be dropped without a word
        raise ProblemError(f"{problem.source}: pareto: points = {points!r} and limits: expected one of the two (the "
                           f"limits are the front's points)")  # fmt: skip
    points = problem.pareto.points if points is None else points
    where = "channel" if channel is not None else "[pareto] limit"  # the CLI checks --limit first
    channel = SWEPT_ALIASES.get(channel, channel) if isinstance(channel, str) else channel
    if channel is not None and channel not in SWEPT:
        raise ProblemError(f"{problem.source}: {where} = {channel!r}: expected one of {', '.join(SWEPT)} (or "
                           f"{', '.join(SWEPT_ALIASES)})")  # fmt: skip
    channel = channel or default_channel(problem)
    scale = check_front_limit(problem, channel, where)  # the table's limit_ratio column, given limits or not
    scheduler = checked_scheduler(problem, "pareto", scheduler)
    smallest = math.nan
    if limits is None:
        values, smallest = front_limits(problem, channel, checked_count(problem, "pareto", "points", points, 2, 10_000))
    else:
        values = sorted(checked_limits(problem, "pareto", limits, axis_label(channel)[1]), reverse=True)
    spec = problem.to_dict()
    flags = rescore_flags(problem, len(values), panel_every)
    chains, start = [], 0
    for chunk in split(values, jobs):
        chains.append(Chain(spec, channel, tuple(chunk), mesh_check=mesh_check,
                            rescore=tuple(flags[start : start + len(chunk)])))  # fmt: skip
        start += len(chunk)
    rows = run_chains(chains, jobs=jobs, scheduler=scheduler, cache_dir=cache_dir, show_progress=show_progress,
                      label=f"pareto {problem.name}", background_panel=background_panel,
                      background_baselines=background_baselines)  # fmt: skip
    if len(chains) > 1:  # each chain went back over its own points only
        rows = flag_beaten(rows, objective_name(problem), axis_label(channel)[1], problem.solver.mesh_tol,
                           problem.solver.mesh_atol)  # fmt: skip
    df = pd.DataFrame(rows, columns=list(FRONT_COLUMNS))
    df["smallest_limit"] = smallest
    # what the limit column is (pandas keeps attrs through copies; pareto.json names the limit and unit)
    unit = axis_label(channel)[1]
    df.attrs.update(limit=channel, limit_unit=unit, reference_peak=scale, units=units_of(df, unit))
    return df


def rescore_flags(problem: Problem, n: int, every: int | None = None) -> list[bool]:
    """Which of ``n`` points of a chain the panel method re-scores: every k-th, the first and
    the last always; none when ``[panel] rescore`` is false."""
    if not problem.panel.rescore:
        return [False] * n
    k = every or problem.panel.every
    return [i % k == 0 or i == n - 1 for i in range(n)]


@keyword_hints
def family_curve(problem: Problem, channel: str | None = None, betas: int = 60) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The beta family's CT against its exact peak acceleration, and the named profiles.

    In ``free`` mode the pitch-harmonic family is drawn (the paper's).

    Parameters
    ----------
    problem : Problem
        The case.
    channel : str, optional
        The swept limit (:data:`foilopt.studies.swept.SWEPT`, or an acceleration by its ``[limits]``
        name, ``heave_accel``): the peak of that quantity is drawn. Default: the problem's front's,
        as :func:`pareto` takes it (``[pareto] limit``; "auto": pitch in heave-harmonic mode, else
        heave); a front's own is ``front.attrs["limit"]``.
    betas : int
        Beta values, geometrically spaced in [0.02, 1].

    Returns
    -------
    curve : DataFrame
        ``beta, peak, ct`` for beta in (0, 1]: ``peak`` in the swept limit's SI unit (m/s^2,
        rad/s^2, N, N m, W, m/s^3, rad/s^3, m or rad: :func:`foilopt.studies.swept.axis_label`).
    named : DataFrame
        ``profile, peak, ct`` for the paper's harmonic, square, sawtooth and cosine (peak may be inf).
    """
    check_problem_argument(problem, "family_curve")
    channel = default_channel(problem) if channel is None else channel
    channel = SWEPT_ALIASES.get(channel, channel) if isinstance(channel, str) else channel  # heave_accel: heave
    if channel not in SWEPT:
        raise ProblemError(f"{problem.source}: family_curve: channel = {channel!r}: expected one of {', '.join(SWEPT)}"
                           f" (or {', '.join(SWEPT_ALIASES)})")  # fmt: skip
    betas = checked_count(problem, "family_curve", "betas", betas, 2, 10_000)
    p = problem.replace(kinematics="pitch-harmonic") if problem.motion.kinematics == "free" else problem

    def peak(m, profile: str, beta: float | None) -> float:
        if channel in CHANNELS:
            return getattr(m, "peak_heave_accel" if channel == "heave" else "peak_pitch_accel")
        if channel in LOADS:
            return load_peaks(p, profile, beta, 1.0)[channel]
        motion = motion_of(p, profile, beta)
        if channel.endswith("_jerk"):
            return jerk_peak(motion, CHANNELS[channel.split("_")[0]])
        return m.heave_amplitude * p.foil.chord if channel == "heave_stroke" else motion.peak("theta")

    rows = []
    for b in np.geomspace(0.02, 1.0, betas):
        m = evaluate(p, "modified", float(b))
        rows.append({"beta": float(b), "peak": peak(m, "modified", float(b)), "ct": m.ct})
    named = []
    for name in PAPER_PROFILES:
        m = evaluate(p, name)
        named.append({"profile": name, "peak": peak(m, name, None), "ct": m.ct})
    return pd.DataFrame(rows), pd.DataFrame(named)
