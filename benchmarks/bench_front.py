"""Benchmark: a 40-point Pareto front (build once, warm-started continuation) against the same
40 points each rebuilt from scratch with CasADi's Opti and cold-started. Both run here, now,
on this machine; the script prints a table. Not a test: timings are machine-dependent.

    python benchmarks/bench_front.py [--points 40] [--intervals 100]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from naive_opti import solve_naive  # noqa: E402

import foilopt  # noqa: E402
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not
from foilopt.studies.pareto import front_limits, pareto  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=40)
    ap.add_argument("--intervals", type=int, default=100)
    args = ap.parse_args()
    problem = foilopt.Problem.from_toml(Path(__file__).parents[1] / "problems" / "paper-st04.toml")
    problem = problem.replace(intervals=args.intervals, degree=3)

    t0 = time.perf_counter()
    limits, smallest = front_limits(problem, "heave", args.points)
    t_limits = time.perf_counter() - t0

    t0 = time.perf_counter()
    front = pareto(problem, limits=limits, mesh_check=False)
    t_front = time.perf_counter() - t0
    t0 = time.perf_counter()
    verified = pareto(problem, limits=limits, mesh_check=True)
    t_verified = time.perf_counter() - t0

    naive_ct, naive_status, naive_t = [], [], []
    for value in limits:
        ct, status, dt = solve_naive(problem, value)
        naive_ct.append(ct)
        naive_status.append(status)
        naive_t.append(dt)
    t_naive = float(np.sum(naive_t))

    ok = np.isfinite(naive_ct) & front.status.isin(CONVERGED).to_numpy()
    diff = np.max(np.abs(np.asarray(naive_ct)[ok] - front.ct.to_numpy()[ok])) if ok.any() else math.nan
    print(
        f"paper case St = {problem.motion.strouhal}, N = {args.intervals}, d = 3, {args.points} limits from "
        f"{limits[0]:.3g} to {limits[-1]:.4g} m/s^2 (smallest feasible {smallest:.4g}, found in {t_limits:.2f} s)"
    )
    print()
    print("| run | wall time (s) | per point (s) | points converged |")
    print("| --- | ---: | ---: | ---: |")
    print(
        f"| front: build once, warm-started, dense-grid checks | {t_front:.2f} | {t_front / len(limits):.3f} | "
        f"{int(front.status.isin(CONVERGED).sum())}/{len(limits)} |"
    )
    print(
        f"| front with 2N mesh and regularization re-solves | {t_verified:.2f} | {t_verified / len(limits):.3f} | "
        f"{int(verified.status.isin(CONVERGED).sum())}/{len(limits)} |"
    )
    print(
        f"| naive: Opti (MX) rebuilt per point, cold start | {t_naive:.2f} | {t_naive / len(limits):.3f} | "
        f"{sum(s == 'Solve_Succeeded' for s in naive_status)}/{len(limits)} |"
    )
    print()
    print(
        f"speed-up of the front over the naive loop: {t_naive / t_front:.1f}x "
        f"(target: front < 3 s, >= 20x); largest relative CT difference between the two: {diff:.2e}"
    )
    print(f"(front solve time inside Ipopt: {front.solve_time.sum():.2f} s)")


if __name__ == "__main__":
    main()
