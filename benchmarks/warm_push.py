"""Benchmark (issue 13): ``[solver] warm_start_push`` on every shipped front and sweep, against the
default, in one run on this machine.

    python benchmarks/warm_push.py [--push 1e-3] [--jobs 2] [--no-write]

Every shipped problem file whose ``studies`` hold ``pareto`` or ``sweep`` runs that study twice, as
``foilopt regenerate`` runs it (the same function; one temporary folder for each variant): once as
shipped, once with ``--set solver.warm_start_push=<push>``. The push also moves the minimum-peak
solve that places a front's limits (heave-st04-unsteady's by up to 8e-13, relative), so the pushed
fronts are solved at the shipped fronts' own limits (``results/<name>/pareto.json``, to the bit; a
sweep's limits are ratios of a reference peak and do not move). Each point's CT, status, reported mesh,
and Ipopt iterations and time on the reported mesh (the mesh check's other solves are not in the
tables) are compared; the two runs must have the same limits.

A warm start from a neighbouring point's optimum violates the new limit's constraints by the limit's
step. Pushed only 1e-8 inside its bounds (the default), its first steps are cut short by the
fraction-to-boundary rule; pushed further, they are not. The NLP is not convex, so a different path
can end at a different local optimum: the table counts the points where CT is higher, within 1e-6
(relative) and lower, with the lowest and highest change of each study.

Prints one summary row per study and a total, and writes ``results/warm_push.csv`` (one row per
point). Not a test: timings depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from foilopt.cli import run_study
from foilopt.io.results import write_csv
from foilopt.io.schema import Problem
from foilopt.studies.parallel import run_tasks
from foilopt.studies.pareto import pareto

ROOT = Path(__file__).resolve().parents[1]
TABLE = {"pareto": "pareto.csv", "sweep": "sweep.csv"}


def _run(source: str, study: str, out: str, overrides: dict | None) -> tuple[float, pd.DataFrame]:
    """One study: its wall time (s) and its table (limits to the bit). As shipped (no
    ``overrides``): ``foilopt regenerate``'s own run, into ``out``. With ``overrides`` (``--set``
    keys): a sweep the same way, a front at the shipped front's limits."""
    problem = Problem.from_toml(source, overrides)
    t0 = time.perf_counter()
    if overrides and study == "pareto":
        shipped = json.loads((ROOT / "results" / problem.name / "pareto.json").read_text())
        table = pareto(problem, limits=shipped["limits"], channel=shipped["channel"], mesh_check=shipped["mesh_check"])
        return time.perf_counter() - t0, table.reset_index(drop=True)
    code = run_study(source, study, Path(out), quiet=True, overrides=overrides)
    elapsed = time.perf_counter() - t0
    if code not in (0, 1):  # 1: a point not optimal, which the table shows
        raise SystemExit(f"{source}: {study} exited with {code}")
    return elapsed, pd.read_csv(Path(out) / problem.name / TABLE[study], comment="#", converters={"limit": float})


def _summary(label: str, rel: np.ndarray, extra: str = "") -> str:
    """One printed row: points, higher / within 1e-6 / lower, the lowest and highest change."""
    finite = rel[np.isfinite(rel)]
    low, high = (f"{finite.min():>9.1e}", f"{finite.max():>9.1e}") if finite.size else (f"{'-':>9}", f"{'-':>9}")
    return (f"{label:<42} {rel.size:>6} {int((finite > 1e-6).sum()):>6} {int((np.abs(finite) <= 1e-6).sum()):>6} "
            f"{int((finite < -1e-6).sum()):>6} {low} {high} {extra}")  # fmt: skip


def compare(overrides: dict, title: str, suffix: str, csv: str | None, jobs: int = 2) -> pd.DataFrame:
    """Every shipped front and sweep as shipped and with ``overrides``: one printed row per study and a
    total (headed ``title``), and the table (one row per point; the variant's columns end in
    ``_<suffix>``), written to ``results/<csv>`` unless ``csv`` is None."""
    studies = [(str(f), s) for f in sorted((ROOT / "problems").glob("*.toml"))
               for s in Problem.from_toml(f).studies if s in TABLE]  # fmt: skip
    with tempfile.TemporaryDirectory() as base, tempfile.TemporaryDirectory() as varied:
        tasks = [(src, s, out, o) for src, s in studies for out, o in ((base, None), (varied, overrides))]
        done = run_tasks(_run, tasks, jobs=jobs)
    rows = []
    print(title)
    print(f"{'study':<42} {'points':>6} {'higher':>6} {'same':>6} {'lower':>6} {'lowest':>9} {'highest':>9} "
          f"{'same-mesh lowest':>16} {'iterations':>16} {'Ipopt (s)':>13} {'wall (s)':>13}")  # fmt: skip
    v = f"_{suffix}"
    for k, (src, study) in enumerate(studies):
        (t_a, a), (t_b, b) = done[2 * k], done[2 * k + 1]
        label = f"{Path(src).stem} {study}"
        if len(a) != len(b) or not (a.limit.to_numpy() == b.limit.to_numpy()).all():
            raise SystemExit(f"{label}: the two runs solved different limits; their points cannot be paired")
        rel = ((b.ct - a.ct) / a.ct.abs()).to_numpy()
        for i in range(len(a)):
            rows.append({"study": label, "limit": a.limit[i], "status": a.status[i], "status" + v: b.status[i],
                         "intervals": a.intervals[i], "intervals" + v: b.intervals[i], "ct": a.ct[i],
                         "ct" + v: b.ct[i], "relative_change": rel[i], "iterations": a.iterations[i],
                         "iterations" + v: b.iterations[i], "solve_time": a.solve_time[i],
                         "solve_time" + v: b.solve_time[i]})  # fmt: skip
        print(_summary(label, rel, f"{_same_mesh_lowest(rel, a.intervals == b.intervals)} "
                       f"{int(a.iterations.sum()):>7} -> {int(b.iterations.sum()):>6} "
                       f"{a.solve_time.sum():>5.1f} -> {b.solve_time.sum():>5.1f} {t_a:>5.1f} -> {t_b:>5.1f}"))  # fmt: skip
    table = pd.DataFrame(rows)
    print(_summary("all", table.relative_change.to_numpy(),
                   f"{_same_mesh_lowest(table.relative_change, table.intervals == table['intervals' + v])} "
                   f"{int(table.iterations.sum()):>7} -> {int(table['iterations' + v].sum()):>6} "
                   f"{table.solve_time.sum():>5.1f} -> {table['solve_time' + v].sum():>5.1f}"))  # fmt: skip
    changed = table[table.status != table["status" + v]]
    for _, r in changed.iterrows():
        print(f"  status changed: {r.study} at {r.limit:.6g}: {r.status} -> {r['status' + v]}")
    if csv is not None:
        write_csv(ROOT / "results" / csv, table, exact="limit")
        print(f"wrote results/{csv}")
    return table


def _same_mesh_lowest(rel, same) -> str:
    """The lowest relative change among the points reported on the same mesh both times (width 16)."""
    rel = np.asarray(rel, dtype=float)[np.asarray(same, dtype=bool)]
    rel = rel[np.isfinite(rel)]
    return f"{rel.min():>16.1e}" if rel.size else f"{'-':>16}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--push", type=float, default=1e-3, help="the warm_start_push compared with the default (-)")
    ap.add_argument("--jobs", type=int, default=2, help="studies run at once (worker processes)")
    ap.add_argument("--no-write", action="store_true", help="print only; do not write results/warm_push.csv")
    args = ap.parse_args()
    compare({"solver.warm_start_push": args.push},
            f"warm_start_push = {args.push:g} against the default, CT relative to the default's; Ipopt on the "
            "reported meshes", "push", None if args.no_write else "warm_push.csv", args.jobs)  # fmt: skip


if __name__ == "__main__":
    main()
