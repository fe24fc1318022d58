"""Benchmark (issue 13): the 10,000-point design map St x h0/c x alpha_max x limit ratio, and the
same work on a Dask ``LocalCluster`` with 1 and 2 workers. Prints a table; ``run_all.py`` adds the
rows to ``results/benchmarks.csv``. Not a test: timings depend on the machine and its load.

    python benchmarks/sweep_map.py [--every 10] [--dask-chains 10] [--jobs 2] [--unsteady-stride 5]

The full map (the paper's quasi-steady case, N = 100, d = 3) is 10 x 10 x 10 x 10 points: 1,000
continuation chains (one per St, h0/c, alpha_max) of 10 limit ratios each. Running it all takes
too long for a benchmark, so one chain in ``--every`` is run (drawn at random, seed 0) (a subset spread over the whole
map, 1,000 points at the default) as ``foilopt sweep --jobs 2`` runs them (its chains, through
:func:`foilopt.studies.chains.run_chains`), verified (the mesh check at every point) and not, with
each ``[solver] control`` (constant, the default, and linear), and the full map's time is extrapolated linearly in the number of
chains (chains are independent and of equal length). No panel re-score: both peers of the
front benchmarks use the quasi-steady model alone, and a re-score at every point of a map is a
separate cost (``[panel] every``), measured here on a few chains.

The Dask rows run ``--dask-chains`` chains of the same subset, evenly spaced in it, as ``foilopt
sweep --scheduler`` does, on a ``LocalCluster`` of 1 and then 2 single-threaded worker processes
(started, and foilopt imported on each, before the clock), and the same chains in this process
(jobs 1) and in 2 local worker processes (jobs 2) for comparison.

The verified subset is swept again with ``[solver] warm_start_push = 1e-3`` for each control (a warm
start pushed further inside its bounds: fewer blocked first steps), and again with ``[solver]
front_order = "tight_first"`` (each chain from its tightest limit: every warm start meets its
limit), and its CTs compared with the default's point by point.

Two more sets of rows: where a map's time goes (every tenth chain of the subset, in this process,
verified and not: building, baseline search, Ipopt), and the map with ``[model] forces =
"unsteady"`` on every ``--unsteady-stride``-th chain of the subset, verified and not, extrapolated
the same way (the issue's target is for the quasi-steady model: these rows report the same figures).
"""

from __future__ import annotations

import argparse
import importlib
import time
from pathlib import Path

import numpy as np
from bench_table import Rows, clocks, header

import foilopt
from foilopt.io.schema import Problem
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not

ROOT = Path(__file__).parents[1]

#: The full map's axes: 10 values each.
AXES = {
    "strouhal": [round(float(v), 4) for v in np.linspace(0.2, 0.6, 10)],
    "heave_amplitude": [round(float(v), 4) for v in np.linspace(0.5, 1.0, 10)],
    "alpha_max_deg": [round(float(v), 4) for v in np.linspace(10.0, 20.0, 10)],
    "heave_accel_ratio": [round(float(v), 4) for v in np.linspace(2.0, 0.8, 10)],
}


def map_problem(strouhal=None, heave_amplitude=None, alpha_max_deg=None, rescore: bool = False) -> Problem:
    """The sweep problem over the given design values (default: the full map's axes)."""
    spec = foilopt.Problem.from_toml(ROOT / "problems" / "sweep-st-limit.toml").to_dict()
    spec["name"] = "sweep-map-benchmark"
    spec["panel"]["rescore"] = rescore
    spec["sweep"].update(
        strouhal=strouhal or AXES["strouhal"],
        heave_amplitude=heave_amplitude or AXES["heave_amplitude"],
        alpha_max_deg=alpha_max_deg or AXES["alpha_max_deg"],
        heave_accel_ratio=AXES["heave_accel_ratio"],
        map_axes=None,
    )
    return Problem.from_dict(spec, source="sweep_map.py")


def subset_problems(every: int, rescore: bool = False) -> list[Problem]:
    """One problem per design point of one in ``every`` chains of the full map, drawn at random
    (seed 0) so the subset spreads over all three axes (a stride would fix alpha_max)."""
    points = [(s, h, a) for s in AXES["strouhal"] for h in AXES["heave_amplitude"] for a in AXES["alpha_max_deg"]]
    pick = np.sort(np.random.default_rng(0).choice(len(points), size=len(points) // every, replace=False))
    return [map_problem([points[i][0]], [points[i][1]], [points[i][2]], rescore) for i in pick]


def run_subset(problems: list[Problem], mesh_check: bool, jobs: int = 1, scheduler: str | None = None):
    """Sweep the chains of ``problems`` as one sweep (so they share the workers): the wall time and
    the table. The chains are gathered into one :func:`foilopt.studies.chains.run_chains` call."""
    from foilopt.studies.chains import run_chains
    from foilopt.studies.sweep import sweep_chains

    chains = [c for p in problems for c in sweep_chains(p, mesh_check=mesh_check)]
    t0 = time.perf_counter()
    rows = run_chains(chains, jobs=jobs, scheduler=scheduler)
    return time.perf_counter() - t0, rows


def _sweep_and_add_rows(
    add, problems: list[Problem], mesh_check: bool, jobs: int, what: str, target: str = ""
) -> list[dict]:
    """Sweep the chains of ``problems`` (a subset of the map), add two rows (its wall time, and the
    full map's extrapolated from it, against ``target``) and return the sweep's table."""
    full_chains = len(AXES["strouhal"]) * len(AXES["heave_amplitude"]) * len(AXES["alpha_max_deg"])
    n_points = len(problems) * len(AXES["heave_accel_ratio"])
    wall, table = run_subset(problems, mesh_check, jobs=jobs)
    status = {s: sum(r["status"] == s for r in table) for s in sorted({r["status"] for r in table})}
    meshes = {n: sum(r["intervals"] == n for r in table) for n in sorted({r["intervals"] for r in table})}
    scale = full_chains / len(problems)
    label = f"{'verified' if mesh_check else 'unverified'}, {what}"
    add(f"sweep map, {n_points}-point subset, {label}, jobs {jobs}", wall, "s", "",
        ", ".join(f"{k}: {v}" for k, v in status.items()) + "; N "
        + ", ".join(f"{k}: {v}" for k, v in meshes.items()))  # fmt: skip
    add(f"  10,000-point map, {label}, extrapolated ({scale:.0f}x the subset)", wall * scale / 60, "min", target,
        f"{1e3 * wall * jobs / n_points:.0f} ms per point per core")  # fmt: skip
    return table


def _relative_ct(base: list[dict], other: list[dict]) -> np.ndarray:
    """The relative change of CT from ``base``'s rows to ``other``'s (the same chains, point by
    point), at the points optimal in both."""
    pairs = [
        (a["ct"], b["ct"])
        for a, b in zip(base, other, strict=True)
        if a["status"] in CONVERGED and b["status"] in CONVERGED
    ]
    return np.array([(b - a) / abs(a) for a, b in pairs])


def time_split(problems: list[Problem]) -> list[dict]:
    """Where a map's time goes: the chains of ``problems``, verified and not, swept in this process
    (so that :func:`bench_table.clocks` sees every call), split into building the NLPs and their
    solvers (new for every chain: the design values are constants of its NLP, and even its
    structure depends on them, e.g. the band's tangent rows), the baseline search, Ipopt, the
    dense-grid check and the rest."""
    rows = Rows()
    n_points = len(problems) * len(AXES["heave_accel_ratio"])
    for mesh_check in (False, True):
        with clocks() as spent:
            wall, _ = run_subset(problems, mesh_check, jobs=1)
        what = "verified" if mesh_check else "unverified"
        rows.add(f"map's time split, {n_points} points {what}, control = constant, jobs 1", wall, "s", "",
                 f"building NLPs and solvers {spent['build'] / wall:.0%}, baseline search {spent['baseline'] / wall:.0%}, "
                 f"Ipopt {spent['ipopt'] / wall:.0%}, dense-grid check {spent['verify'] / wall:.0%}, other "
                 f"{1 - sum(spent[k] for k in ('build', 'baseline', 'ipopt', 'verify')) / wall:.0%}")  # fmt: skip
    return rows


def measure_unsteady(problems: list[Problem], jobs: int = 2) -> list[dict]:
    """The map with ``[model] forces = "unsteady"`` (two lag states per stage) on the chains of
    ``problems`` (a slice of the quasi-steady subset), verified and not, extrapolated the same way.
    The issue's target is for the quasi-steady model; these rows report the same figures."""
    rows = Rows()
    unsteady = [p.replace(forces="unsteady") for p in problems]
    for mesh_check in (False, True):
        _sweep_and_add_rows(rows.add, unsteady, mesh_check, jobs, "forces = unsteady, control = constant")
    return rows


def measure(
    every: int = 10, dask_chains: int = 10, jobs: int = 2, panel_chains: int = 2, unsteady_stride: int = 5
) -> list[dict]:
    rows = Rows()
    add = rows.add

    per_chain = len(AXES["heave_accel_ratio"])
    problems = subset_problems(every)
    verified = {}
    for control in ("constant", "linear"):
        subset = [p.replace(control=control) for p in problems]
        for mesh_check in (False, True):
            table = _sweep_and_add_rows(add, subset, mesh_check, jobs, f"control = {control}",
                                        "<= 10" if mesh_check else "")  # fmt: skip
            if mesh_check:
                verified[control] = table
    rel = _relative_ct(verified["constant"], verified["linear"])
    add("  CT, verified, linear against constant, relative: median", float(np.median(rel)), "-", "",
        f"min {rel.min():.1e}, max {rel.max():.1e}; lower by more than 1e-3 (mesh_tol) at {int((rel < -1e-3).sum())} "
        f"of {rel.size} points both optimal")  # fmt: skip
    variants = (  # each against the default, point by point, verified
        ({"warm_start_push": 1e-3}, "warm_start_push = 1e-3", "the default"),  # fewer blocked first steps
        ({"front_order": "tight_first"}, 'front_order = "tight_first"', "loose first"),  # every warm start feasible
    )
    for change, what, against in variants:
        for control in ("constant", "linear"):
            subset = [p.replace(control=control, **change) for p in problems]
            table = _sweep_and_add_rows(add, subset, True, jobs, f"control = {control}, {what}", "<= 10")
            rel = _relative_ct(verified[control], table)
            add(f"  CT, verified, {what} against {against}, control = {control}: median",
                float(np.median(rel)), "-", "",
                f"min {rel.min():.1e}, max {rel.max():.1e}; higher by more than 1e-6 at {int((rel > 1e-6).sum())}, "
                f"lower at {int((rel < -1e-6).sum())} of {rel.size} points both optimal")  # fmt: skip
    rows += time_split(problems[::10])

    # A panel re-score at every point, on a few chains (its cost per point, not the map's target).
    few = subset_problems(every * max(1, len(problems) // panel_chains), rescore=True)[:panel_chains]
    wall_p, _ = run_subset(few, True, jobs=jobs)
    wall_q, _ = run_subset([p.replace(rescore=False) for p in few], True, jobs=jobs)
    add(f"  panel re-score at every point: added per point ({len(few) * per_chain} points)",
        (wall_p - wall_q) * jobs / (len(few) * per_chain), "s", "", "per core")  # fmt: skip

    from distributed import Client, LocalCluster

    some = problems[:: max(1, len(problems) // dask_chains)][:dask_chains]  # spread over the subset
    n_some = len(some) * per_chain
    local = {}
    for workers in (1, 2):
        local[workers], _ = run_subset(some, True, jobs=workers)
        where = "in this process" if workers == 1 else f"{workers} local worker processes"
        add(f"  {n_some} points verified, {where}", local[workers], "s")
    add("  speed-up, local processes 2 / 1", local[1] / local[2], "x", "")
    dask = {}
    for workers in (1, 2):
        with (
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
            Client(cluster) as client,
        ):
            client.run(importlib.import_module, "foilopt.studies.chains")  # imports are not the speed-up's
            dask[workers], table = run_subset(some, True, scheduler=cluster.scheduler_address)
        ok = sum(r["status"] in CONVERGED for r in table)
        add(f"  {n_some} points verified, Dask LocalCluster: {workers} worker(s)", dask[workers], "s", "",
            f"{ok}/{n_some} optimal or unverified")  # fmt: skip
    add("  speed-up, Dask 2 workers / 1", dask[1] / dask[2], "x", "")
    rows += measure_unsteady(problems[::unsteady_stride], jobs)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--every", type=int, default=10, help="run one chain in k of the 1,000, at random (default 10)")
    ap.add_argument("--dask-chains", type=int, default=10, help="chains for the Dask rows (default 10)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--unsteady-stride", type=int, default=5, help="the unsteady map: every k-th chain of the subset")
    args = ap.parse_args()
    header()
    measure(args.every, args.dask_chains, args.jobs, unsteady_stride=args.unsteady_stride)


if __name__ == "__main__":
    main()
