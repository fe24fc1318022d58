"""Benchmark (issue 13, item 2): active-set SQP warm starts on the band formulation, against
foilopt's warm-started Ipopt. CasADi's ``sqpmethod`` with exact Hessians and each QP solver
given, started from the last point's primal and dual solution at a limit 1% tighter, on the
paper-st04 NLP at N = 100. Prints a table and writes ``results/sqp_warm.csv``. Not a test:
timings depend on the machine and its load.

    python benchmarks/sqp_warm.py [--points 3] [--max-iter 30]

Both solvers get the same warm start (the previous point's Ipopt optimum, so that a failed SQP
solve does not spoil the next) and the same tolerance (1e-9 on primal and dual infeasibility).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pandas as pd
from bench_table import Rows, header

import foilopt
from foilopt.io.results import write_csv
from foilopt.ocp.solve import Optimizer, _trajectory_start

ROOT = Path(__file__).parents[1]
QP_OPTIONS = {
    "qpoases": {"printLevel": "none", "sparse": True, "error_on_fail": False},
    "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 20000},
             "warm_start_primal": True, "warm_start_dual": True, "error_on_fail": False},
}  # fmt: skip


def measure(points: int = 3, max_iter: int = 30) -> list[dict]:
    rows = Rows()
    add = rows.add

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    opt = Optimizer(problem, mesh_check=False)
    tr, nlp = opt.main, opt.main.nlp
    first = tr.ipopt.solve(opt.limits, _trajectory_start(nlp, opt.solve().trajectory))
    chain, prev = [], first
    for i in range(1, points + 1):  # Ipopt's chain: the starts, and the reference optima
        lim = opt.limits.with_(heave_accel=opt.limits.heave_accel * (1 - 0.01 * i))
        r = tr.ipopt.solve(lim, prev.w, prev.lam_x, prev.lam_g)
        chain.append((lim, prev, r))
        prev = r
    add(f"Ipopt warm re-solve, N = {nlp.N} (median of {points})", statistics.median(r.solve_time for *_, r in chain),
        "s", "", f"median {statistics.median(r.iterations for *_, r in chain):.0f} iterations; "
        f"{sum(r.success for *_, r in chain)}/{points} succeeded")  # fmt: skip
    for qp, qp_opts in QP_OPTIONS.items():
        opts = {"expand": True, "print_time": False, "print_header": False, "print_iteration": False,
                "print_status": False, "qpsol": qp, "qpsol_options": qp_opts, "max_iter": max_iter,
                "tol_du": 1e-9, "tol_pr": 1e-9, "hessian_approximation": "exact", "convexify_strategy": "regularize",
                "convexify_margin": 1e-7, "error_on_fail": False}  # fmt: skip
        S = ca.nlpsol("sqp", "sqpmethod", nlp.nlp_dict(), opts)
        out = []
        for lim, start, ref in chain:
            lbx, ubx = nlp.bounds(lim)
            lbg, ubg, eta = nlp.constraint_bounds(lim, None)
            t0 = time.perf_counter()
            sol = S(x0=start.w, lam_x0=start.lam_x, lam_g0=start.lam_g, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                    p=[eta, nlp.regularization])  # fmt: skip
            wall = time.perf_counter() - t0
            ct = nlp.ct_cp(np.array(sol["x"]).ravel())[0]
            out.append((bool(S.stats()["success"]), int(S.stats()["iter_count"]), wall, ct / nlp.ct_cp(ref.w)[0] - 1))
        its = statistics.median(o[1] for o in out)
        t = statistics.median(o[2] for o in out)
        add(f"  sqpmethod + {qp}, same warm start (median of {points})", t, "s", "",
            f"{sum(o[0] for o in out)}/{points} converged within {max_iter} iterations; median {its:.0f} "
            f"iterations, {1e3 * t / max(its, 1):.0f} ms each; CT against Ipopt's optimum: "
            f"{', '.join(f'{o[3]:+.1e}' for o in out)}")  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=3)
    ap.add_argument("--max-iter", type=int, default=30)
    args = ap.parse_args()
    header()
    rows = measure(args.points, args.max_iter)
    write_csv(ROOT / "results" / "sqp_warm.csv", pd.DataFrame(rows))
    print(f"\nwrote {ROOT / 'results' / 'sqp_warm.csv'}")


if __name__ == "__main__":
    main()
