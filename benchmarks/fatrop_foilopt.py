"""Benchmark (issue 13, item 2): fatrop on foilopt's own NLP. :class:`~foilopt.ocp.stageform.StageForm`
rewrites a :class:`~foilopt.ocp.nlp.CycleNLP` in the stage form fatrop's structure detection
reads, with the same rows, bounds and objective; this script times fatrop alone on it against
foilopt's Ipopt solver on the original, point by point along one chain of limits, and then the
whole ``[solver] nlp_solver = "fatrop"`` path (fatrop, the multipliers mapped back, the Ipopt
polish: :mod:`foilopt.ocp.fatrop`). Prints a table; ``run_all.py`` adds the rows to
``results/benchmarks.csv``. Not a test: timings depend on the machine and its load.

    python benchmarks/fatrop_foilopt.py [--meshes 50 100 200 400 800]

fatrop ignores given multipliers, so its warm start is the primal point only. What the stage
form changes is in :mod:`foilopt.ocp.stageform`.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import casadi as ca
import numpy as np
from bench_table import MESHES, Rows, main_over_meshes

import foilopt
from foilopt.ocp.fatrop import FatropSolver
from foilopt.ocp.solve import Optimizer, Transcribed, _trajectory_start
from foilopt.ocp.stageform import StageForm

ROOT = Path(__file__).parents[1]


def fatrop_solve(sf: StageForm, S: ca.Function, limits, backoff: dict, w0: np.ndarray):
    """fatrop on the stage form at ``limits``: (w, success, iterations, wall s)."""
    *bounds, p = sf.nlp.solve_data(limits, backoff=backoff)
    lbx, ubx, lbg, ubg = sf.bounds(*bounds)
    t0 = time.perf_counter()
    r = S(x0=sf.to_stage(w0), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
    wall = time.perf_counter() - t0
    return sf.to_w(r["x"]), bool(S.stats()["success"]), int(S.stats()["iter_count"]), wall


def measure(meshes=MESHES) -> list[dict]:
    rows = Rows()
    add = rows.add

    base = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    cases = [(base.replace(intervals=n), "quasi-steady") for n in meshes]
    cases.append((base.replace(forces="unsteady"), "unsteady"))
    per = {}
    for problem, model in cases:
        N = problem.solver.intervals
        opt = Optimizer(problem, mesh_check=False)
        tr = Transcribed.build(problem)
        t0 = time.perf_counter()
        sf = StageForm(tr.nlp)
        S = sf.solver(problem.solver.tol)
        build = time.perf_counter() - t0
        start = opt.solve(rescore=False)
        prev = tr.ipopt.solve(opt.limits, _trajectory_start(tr.nlp, start.trajectory))
        w_f = prev.w
        path = FatropSolver(tr.nlp, tr.ipopt)  # the [solver] nlp_solver = "fatrop" path
        path.solve(opt.limits, prev.w, prev.lam_x, prev.lam_g)  # builds its solver before the clock
        prev_p = prev
        ipopt, fatrop, full, rel, rel_p = [], [], [], [], []
        for i in range(1, 11):  # a chain of limits 1% apart, each warm from the last (fatrop: primal only)
            lim = opt.limits.with_(heave_accel=opt.limits.heave_accel * (1 - 0.01 * i))
            r = tr.ipopt.solve(lim, prev.w, prev.lam_x, prev.lam_g)
            w, ok, its, wall = fatrop_solve(sf, S, lim, {}, w_f)
            rp = path.solve(lim, prev_p.w, prev_p.lam_x, prev_p.lam_g)
            ipopt.append((r.success, r.iterations, r.solve_time))
            fatrop.append((ok, its, wall))
            full.append((rp.success and rp.solver == "fatrop+ipopt", rp.iterations, rp.solve_time))
            if ok and r.success:
                rel.append(tr.nlp.ct_cp(w)[0] / tr.nlp.ct_cp(r.w)[0] - 1)
            if rp.success and r.success:
                rel_p.append(tr.nlp.ct_cp(rp.w)[0] / tr.nlp.ct_cp(r.w)[0] - 1)
            prev = r if r.success else prev
            prev_p = rp if rp.success else prev_p
            w_f = w if ok else w_f
        t_i, t_f = statistics.median(x[2] for x in ipopt), statistics.median(x[2] for x in fatrop)
        t_p = statistics.median(x[2] for x in full)
        per[(model, N)] = (t_i, t_f, t_p)
        rel, rel_p = np.array(rel or [np.nan]), np.array(rel_p or [np.nan])
        add(f"foilopt's NLP, {model}, N = {N}: Ipopt warm re-solve (median of 10)", t_i, "s", "",
            f"median {statistics.median(x[1] for x in ipopt):.0f} iterations; {sum(x[0] for x in ipopt)}/10 succeeded")  # fmt: skip
        add("  the same in stage form, fatrop (primal warm start)", t_f, "s", "",
            f"median {statistics.median(x[1] for x in fatrop):.0f} iterations; {sum(x[0] for x in fatrop)}/10 "
            f"succeeded; stage form and solver {build:.2f} s; CT fatrop / Ipopt - 1: median {np.median(rel):.1e}, "
            f"min {rel.min():.1e}, max {rel.max():.1e}")  # fmt: skip
        add('  nlp_solver = "fatrop": fatrop, multipliers mapped, Ipopt polish', t_p, "s", "",
            f"median {statistics.median(x[1] for x in full):.0f} iterations (both solvers); "
            f"{sum(x[0] for x in full)}/10 by fatrop+ipopt; CT against Ipopt - 1: median {np.median(rel_p):.1e}, "
            f"min {rel_p.min():.1e}, max {rel_p.max():.1e}")  # fmt: skip
    top = max(meshes)
    if 100 in meshes and top > 100:
        for i, name in enumerate(("Ipopt", "fatrop", 'nlp_solver = "fatrop"')):
            ratio = per[("quasi-steady", top)][i] / per[("quasi-steady", 100)][i]
            add(f"  foilopt's NLP, {name}: re-solve N = {top} / N = 100", ratio, "x", f"{top // 100}x linear")
    return rows


def main() -> None:
    main_over_meshes(__doc__, measure)


if __name__ == "__main__":
    main()
