"""Benchmark (issue 13): warm starts that stall, and ``[solver] warm_max_iter``.

    python benchmarks/warm_stalls.py [--free] [--stall 300]

Every shipped front and sweep in the prescribed modes (with ``--free`` the free-mode ones instead)
is traced twice, without the point cache or the panel re-score: with every warm start allowed
``max_iter`` iterations, and with the default cap (in free mode, uncapped by default, the
prescribed modes' 300). Every Ipopt solve is logged. Prints a table and writes
``results/warm_stalls.csv`` (``warm_stalls_free.csv``). Not a test: timings depend on the machine
and its load.

For each problem: its warm starts (from a solution's primal and dual values: how many converged,
the 99th percentile and the largest iteration count of those that did not stall, the stalls: more
than ``--stall`` iterations), the time inside Ipopt both ways (every solve: the restarts after a
capped warm start too), and each point with the cap against without it: the same status, mesh
and CT (to 1e-9), or what changed. The cap is worth having where it saves the stalls' time and
changes no point.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from bench_table import Rows, header

import foilopt
from foilopt.io.results import write_csv
from foilopt.ocp import ipopt
from foilopt.studies.pareto import pareto
from foilopt.studies.sweep import sweep

ROOT = Path(__file__).parents[1]


def traced(problem: foilopt.Problem) -> tuple[pd.DataFrame, list[dict]]:
    """The problem's front (or sweep) as ``foilopt regenerate`` traces it, and every Ipopt solve
    (``warm``: from a solution's primal and dual values)."""
    log: list[dict] = []
    solve = ipopt.IpoptSolver.solve

    def logged(self, limits, w0, lam_x0=None, lam_g0=None, **kw):
        res = solve(self, limits, w0, lam_x0, lam_g0, **kw)
        warm = lam_x0 is not None and lam_g0 is not None and not kw.get("robust", False)
        log.append({"N": self.nlp.N, "warm": warm, "iterations": res.iterations, "status": res.return_status,
                    "time": res.solve_time})  # fmt: skip
        return res

    ipopt.IpoptSolver.solve = logged
    try:
        if "sweep" in problem.studies:
            table = sweep(problem)
        else:
            table = pareto(problem, points=problem.pareto.points)
    finally:
        ipopt.IpoptSolver.solve = solve
    return table, log


def measure(free: bool, stall: int) -> Rows:
    rows = Rows()
    for path in sorted((ROOT / "problems").glob("*.toml")):
        problem = foilopt.Problem.from_toml(path)
        if not {"pareto", "sweep"} & set(problem.studies):
            continue
        if (problem.motion.kinematics == "free") != free:
            continue
        problem = problem.replace(rescore=False, correct=0)  # the panel loop needs the re-score
        t0 = time.perf_counter()
        open_table, open_log = traced(problem.replace(warm_max_iter=problem.solver.max_iter))
        wall_open = time.perf_counter() - t0
        t0 = time.perf_counter()
        # the default cap; in free mode (uncapped by default) the prescribed modes' cap, to show why not
        capped = problem.replace(warm_max_iter=ipopt.PRESCRIBED_WARM_MAX_ITER) if free else problem
        capped_table, capped_log = traced(capped)
        wall_capped = time.perf_counter() - t0
        every = pd.DataFrame(open_log)
        log = every[every.warm]
        converged = log[log.status.str.startswith("Solve")]
        stalls = log[log.iterations > stall]
        smooth = converged[converged.iterations <= stall].iterations
        ct_open, ct_capped = open_table.ct.to_numpy(float), capped_table.ct.to_numpy(float)
        rel = (ct_capped - ct_open) / np.abs(ct_open)
        same_ct = (np.abs(rel) <= 1e-9) | (np.isnan(ct_open) & np.isnan(ct_capped))
        kept = (open_table.status.to_numpy() == capped_table.status.to_numpy()) & (
            open_table.intervals.to_numpy() == capped_table.intervals.to_numpy()
        )
        same = int(np.sum(same_ct & kept))
        changed = [f"{i}: {a} N = {n} -> {b} N = {m}" for i, (a, b, n, m, k) in enumerate(zip(
            open_table.status, capped_table.status, open_table.intervals, capped_table.intervals, kept, strict=True
        )) if not k]  # fmt: skip
        t_open, t_capped = every.time.sum(), pd.DataFrame(capped_log).time.sum()
        cap = ipopt.warm_iteration_limit(capped)
        rows.add(f"{path.stem}: warm starts, uncapped", len(log), "solves", "",
                 f"{len(converged)} converged; 99% within {smooth.quantile(0.99):.0f} iterations, the slowest that "
                 f"did not stall {smooth.max():.0f}; stalls (> {stall}): {stalls.iterations.tolist()}, "
                 f"{stalls.time.sum():.2f} s of {t_open:.2f} s in Ipopt")  # fmt: skip
        rows.add(f"  the same, warm_max_iter = {cap}: time in Ipopt", t_capped, "s", "",
                 f"against {t_open:.2f} s; wall {wall_capped:.1f} s against {wall_open:.1f} s")  # fmt: skip
        rows.add("  capped against uncapped: the same status, N and CT (1e-9)", same, "points", "",
                 f"of {len(rel)}; CT higher at {int(np.sum(rel > 1e-9))}, lower at {int(np.sum(rel < -1e-9))}"
                 + (f" (min {np.nanmin(rel):+.1e}, max {np.nanmax(rel):+.1e})" if not same_ct.all() else "")
                 + (f"; status or N changed: {'; '.join(changed)}" if changed else ""))  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--free", action="store_true", help="the free-mode problems instead of the prescribed ones")
    ap.add_argument("--stall", type=int, default=300, help="a warm start longer than this stalled (default 300)")
    args = ap.parse_args()
    header()
    rows = measure(args.free, args.stall)
    out = ROOT / "results" / ("warm_stalls_free.csv" if args.free else "warm_stalls.csv")
    write_csv(out, pd.DataFrame(rows))
    print(f"wrote {out.relative_to(ROOT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
