"""Design-space sweeps: St x h0/c x alpha_max x acceleration-limit ratio, one continuation
chain per design point, run in parallel (worker processes or Dask)."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from foilopt import interrupt
from foilopt.io.arguments import checked_scheduler, checked_study, keyword_hints
from foilopt.io.schema import SWEEP_AXES, Problem, ProblemError
from foilopt.model.channels import CHANNELS
from foilopt.model.preconditions import DESIGN_AXES, REPLACED, check_problem, sweep_grid, sweep_points
from foilopt.studies.chains import FRONT_COLUMNS, Chain, run_chains
from foilopt.studies.pareto import rescore_flags
from foilopt.studies.swept import axis_label, reference_peak
from foilopt.studies.units import units_of


def swept_limit(problem: Problem) -> str:
    """The limit a sweep's chains run over (``[sweep] limit``, else the channel of its ratio axis)."""
    _, ratio_key = sweep_grid(problem)
    return problem.sweep.limit or next(c.name for c in CHANNELS.values() if c.ratio_key == ratio_key)


def sweep_chains(problem: Problem, mesh_check: bool = True) -> list[Chain]:
    """One chain per (St, h0/c, alpha_max) of the ``[sweep]`` grid, over the limit ratios loose
    to tight (the grid as :func:`foilopt.model.preconditions.sweep_grid` validates it)."""
    axes, ratio_key = sweep_grid(problem)
    name = swept_limit(problem)
    chains = []
    for point in sweep_points(problem):
        peak = reference_peak(point, name)
        limits = tuple(r * peak for r in axes[ratio_key])
        tags = tuple((k, getattr(point.motion, k)) for k in DESIGN_AXES)
        flags = tuple(rescore_flags(problem, len(limits)))
        chains.append(Chain(point.to_dict(), name, limits, tags=tags, mesh_check=mesh_check, rescore=flags))
    return chains


@interrupt.clean
@keyword_hints
def sweep(
    problem: Problem,
    jobs: int = 1,
    scheduler: str | None = None,
    cache_dir: str | None = None,
    mesh_check: bool = True,
    show_progress: bool = False,
    background_panel: bool | None = None,
    background_baselines: bool | None = None,
) -> pd.DataFrame:
    """Optimise every point of the problem's ``[sweep]`` grid.

    Parameters
    ----------
    problem : Problem
        The case and its ``[sweep]`` axes.
    jobs : int
        Worker processes (each rebuilds its NLPs from the problem spec).
    scheduler : str, optional
        Dask scheduler address ``tcp://host:port``; the chains run on that cluster.
    cache_dir : str, optional
        Finished points are cached here; a rerun skips them.
    mesh_check : bool
        The mesh check (against N/2, or 2N: ``[solver] mesh_estimate``) and the re-solve without
        the anti-chattering penalty at every point.
    show_progress : bool
        Progress line on stderr.
    background_panel : bool, optional
        With ``jobs = 1``: the panel check in a background worker (:func:`foilopt.pareto`'s).
    background_baselines : bool, optional
        With ``jobs = 1``: the baselines searched ahead in a background worker (:func:`foilopt.pareto`'s).

    Returns
    -------
    pandas.DataFrame
        Tidy: ``strouhal, heave_amplitude, alpha_max_deg`` and the ratio key, then the
        front columns (``limit, limit_ratio, ct, ..., gain, slope, converged``); ``attrs``:
        ``limit``, ``limit_unit`` and ``units``, each column's unit.
    """
    jobs, mesh_check, show_progress, background_panel, background_baselines = checked_study(
        problem, "sweep", jobs, mesh_check, show_progress, background_panel, background_baselines
    )
    for doubt in check_problem(problem, studies=("sweep",)):
        if REPLACED in doubt:  # (the CLI prints every doubt before it calls this: it silences this one)
            warnings.warn(doubt, stacklevel=2)
    if problem.objective.maximize != "thrust":
        raise ProblemError(
            f"{problem.source}: [objective] maximize = {problem.objective.maximize!r}: expected "
            '"thrust" for a sweep (the maps show CT and its gain; solve efficiency problems one by one)'
        )
    scheduler = checked_scheduler(problem, "sweep", scheduler)
    chains = sweep_chains(problem, mesh_check=mesh_check)
    axes, ratio_key = sweep_grid(problem)
    rows = run_chains(chains, jobs=jobs, scheduler=scheduler, cache_dir=cache_dir, show_progress=show_progress,
                      label=f"sweep {problem.name}", background_panel=background_panel,
                      background_baselines=background_baselines)  # fmt: skip
    df = pd.DataFrame(rows)
    # each point's ratio as the grid gives it: limit / peak is r * peak / peak, one ulp off r at some
    # points (a map user's 0.9000000000000001 fell out of the plot's slice and of `== 0.9`)
    ratios, grid = df["limit_ratio"].to_numpy(dtype=float), np.asarray(axes[ratio_key], dtype=float)
    nearest = grid[np.abs(ratios[:, None] - grid).argmin(axis=1)]
    df["limit_ratio"] = np.where(np.isclose(ratios, nearest, rtol=1e-12, atol=0.0), nearest, ratios)
    if ratio_key == "limit_ratio":  # [sweep] limit: the front's own limit_ratio column is the axis
        df.insert(3, "swept_limit", problem.sweep.limit)
        df = df[[*DESIGN_AXES, "swept_limit", *FRONT_COLUMNS]]
    else:
        df.insert(3, ratio_key, df["limit_ratio"])
        df = df[[*DESIGN_AXES, ratio_key, *FRONT_COLUMNS]]
    name = swept_limit(problem)  # what the limit column is, as a front's table says it
    unit = axis_label(name)[1]
    df.attrs.update(limit=name, limit_unit=unit, units=units_of(df, unit))  # (a map user found no column units)
    return df


def varying_axes(table: pd.DataFrame) -> list[str]:
    """The sweep axes that take more than one value in ``table``, in the grid's order."""
    return [k for k in SWEEP_AXES if k in table and table[k].nunique() > 1]


def map_axes(problem: Problem, table: pd.DataFrame) -> tuple[str, str] | None:
    """The two axes of the gain map: ``[sweep] map_axes``, else the first two that vary."""
    if problem.sweep.map_axes:
        return problem.sweep.map_axes[0], problem.sweep.map_axes[1]
    varying = varying_axes(table)
    return (varying[0], varying[1]) if len(varying) >= 2 else None
