"""Benchmark (issue 13): where the solves of the verified 40-point ``paper-st04`` front go, by
mesh and by what asked for them, and what starting each fine mesh of the mesh check from the
point's own coarser solution (instead of the neighbouring point's solution on that mesh) would
change. Prints a table; not a test (timings depend on the machine and its load).

    python benchmarks/front_solves.py [--repeats 2]

Rows:
- every Ipopt call of one verified front (N = 100, d = 3, quasi-steady, no panel re-score),
  grouped by mesh and caller (the main solve, the mesh check's other meshes, the penalty check):
  calls, iterations, and the time inside Ipopt (its solve time; building a solver on first use
  is not in it);
- the same front with every other mesh solved from the point's own coarser (or finer) solution,
  interpolated, without multipliers (``Optimizer.solve_from_coarse``): its time and iterations
  against the shipped start (the minimum of ``--repeats`` runs each, interleaved), and its CT
  point by point against the shipped front's.
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from bench_table import Rows, header  # noqa: E402

import foilopt  # noqa: E402
from foilopt.ocp import ipopt as ipopt_module  # noqa: E402
from foilopt.ocp import solve as solve_module  # noqa: E402
from foilopt.studies.pareto import front_limits, pareto  # noqa: E402

ROOT = Path(__file__).parents[1]
#: What asked for a solve, innermost first: the caller named in the note of its row.
CALLERS = ("_regularization_change", "_same_optimum", "solve_from_coarse", "_solve_on", "_solve_main")


def _solve_split(problem: foilopt.Problem, limits: list[float]) -> tuple[Rows, float]:
    """One verified front with every Ipopt call logged by (mesh, caller)."""
    log = []
    original = ipopt_module.IpoptSolver.solve

    def logged(self, *args, **kwargs):
        res = original(self, *args, **kwargs)
        stack = [frame.name for frame in traceback.extract_stack()]
        caller = next((name for name in CALLERS if name in stack), "other")
        log.append((self.nlp.N, caller, res.iterations, res.solve_time))
        return res

    ipopt_module.IpoptSolver.solve = logged
    try:
        t0 = time.perf_counter()
        pareto(problem, limits=limits, mesh_check=True)
        wall = time.perf_counter() - t0
    finally:
        ipopt_module.IpoptSolver.solve = original
    groups: dict[tuple[int, str], list[float]] = defaultdict(lambda: [0, 0, 0.0])
    for n, caller, its, seconds in log:
        g = groups[(n, caller)]
        g[0], g[1], g[2] = g[0] + 1, g[1] + its, g[2] + seconds
    rows = Rows()
    inside = sum(g[2] for g in groups.values())
    rows.add("verified front: wall", wall, "s", "", f"{len(log)} Ipopt calls, {inside:.2f} s inside Ipopt")
    for (n, caller), (calls, its, seconds) in sorted(groups.items()):
        rows.add(f"  N = {n}, {caller}", seconds, "s", "",
                 f"{calls} calls, {its} iterations ({its / calls:.1f} each), {1e3 * seconds / max(its, 1):.2f} ms each")  # fmt: skip
    return rows, wall


def _own_start(self, intervals, limits, coarse, warm):
    """``Optimizer._solve_on`` from the point's own other mesh only (the experiment)."""
    return self.solve_from_coarse(intervals, limits, coarse)


def _starts(problem: foilopt.Problem, limits: list[float], repeats: int) -> Rows:
    shipped = solve_module.Optimizer._solve_on
    best: dict[str, float] = {}
    fronts = {}
    try:
        for _ in range(repeats):
            for name, start in (("neighbour", shipped), ("own", _own_start)):
                solve_module.Optimizer._solve_on = start
                t0 = time.perf_counter()
                fronts[name] = pareto(problem, limits=limits, mesh_check=True)
                best[name] = min(best.get(name, np.inf), time.perf_counter() - t0)
    finally:
        solve_module.Optimizer._solve_on = shipped
    a, b = fronts["neighbour"], fronts["own"]
    rel = (b.ct.to_numpy() - a.ct.to_numpy()) / np.abs(a.ct.to_numpy())
    other_mesh = int((a.intervals.to_numpy() != b.intervals.to_numpy()).sum())
    rows = Rows()
    rows.add("verified front, other meshes from the neighbour's (shipped)", best["neighbour"], "s", "",
             f"{int(a.iterations.sum())} iterations; {a.status.value_counts().to_dict()}")  # fmt: skip
    rows.add("verified front, other meshes from the point's own (experiment)", best["own"], "s", "",
             f"{int(b.iterations.sum())} iterations; {b.status.value_counts().to_dict()}")  # fmt: skip
    rows.add("  its CT against the shipped start's, lowest (relative)", float(np.min(rel)), "-", ">= -1e-6",
             f"higher at {int((rel > 1e-6).sum())}, lower at {int((rel < -1e-6).sum())} of 40 "
             f"({other_mesh} on another mesh)")  # fmt: skip
    return rows


def measure(repeats: int = 2) -> list[dict]:
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    limits, _ = front_limits(problem, "heave", 40)
    pareto(problem, limits=limits, mesh_check=False)  # imports and caches warm, as in a session
    split, _ = _solve_split(problem, limits)
    return split + _starts(problem, limits, repeats)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    header()
    measure(args.repeats)


if __name__ == "__main__":
    main()
