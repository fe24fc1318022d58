"""The benchmark suite: NLP build, warm re-solve, cold solve, cost against mesh size, where a
sweep's time goes, and the naive way (Opti rebuilt per point, MX, no warm start), all measured
in one run on this machine. Prints a table and writes results/benchmarks.csv.

    python benchmarks/run_all.py

Targets (issue 6): build < 1 s at N = 100; warm re-solve < 50 ms median; cold solve < 300 ms;
N = 800 within 10x of N = 100; Python-side share of a sweep below a third.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).parent))

from naive_opti import solve_naive  # noqa: E402

import foilopt  # noqa: E402
from foilopt.io.results import write_csv  # noqa: E402
from foilopt.ocp.build import CycleNLP  # noqa: E402
from foilopt.ocp.solve import Optimizer, _trajectory_start  # noqa: E402
from foilopt.studies.baseline import best_beta  # noqa: E402

ROOT = Path(__file__).parents[1]


def measure(problem: foilopt.Problem) -> list[dict]:
    rows = []

    def add(name, value, unit, target="", note=""):
        rows.append({"benchmark": name, "value": value, "unit": unit, "target": target, "note": note})
        print(f"{name:<55} {value:>10.4g} {unit:<6} {target:<10} {note}", flush=True)

    opt = Optimizer(problem, verify_solution=False)
    limits = opt.limits
    base = best_beta(problem, limits)

    # Build: the SX graph and the cold Ipopt solver (what a new problem costs).
    builds = []
    for _ in range(3):
        t0 = time.perf_counter()
        nlp = CycleNLP(problem)
        nlp.solver(False)
        builds.append(time.perf_counter() - t0)
    add("NLP build, N = 100, d = 3 (graph + Ipopt)", statistics.median(builds), "s", "< 1")

    w0 = _trajectory_start(nlp, base.metrics.trajectory)
    colds = [nlp.solve(limits, w0) for _ in range(5)]
    add("cold solve from the beta baseline (median of 5)", statistics.median(r.solve_time for r in colds), "s",
        "< 0.3", f"{colds[0].iterations} iterations")  # fmt: skip

    prev = colds[0]
    warm_times, warm_its = [], []
    nlp.solver(True)
    for i in range(1, 21):
        lim = limits.with_(heave_accel=limits.heave_accel * (1 - 0.01 * i))
        r = nlp.solve(lim, prev.w, prev.lam_x, prev.lam_g)
        warm_times.append(r.solve_time)
        warm_its.append(r.iterations)
        prev = r
    add("warm re-solve at a limit 1% tighter (median of 20)", statistics.median(warm_times), "s", "< 0.05",
        f"median {statistics.median(warm_its):.0f} iterations")  # fmt: skip

    per_n = {}
    for n in (50, 100, 200, 400, 800):
        nlp_n = CycleNLP(problem, intervals=n)
        t0 = time.perf_counter()
        nlp_n.solver(False)
        build = time.perf_counter() - t0 + nlp_n.build_time
        r = nlp_n.solve(limits, _trajectory_start(nlp_n, base.metrics.trajectory))
        per_n[n] = r.solve_time
        add(f"cold solve, N = {n}", r.solve_time, "s", "", f"{r.iterations} iterations, build {build:.2f} s")
    add("time ratio N = 800 / N = 100", per_n[800] / per_n[100], "x", "< 10", "linear growth would be 8x")

    front_problem = problem.replace(intervals=100)
    t0 = time.perf_counter()
    front = foilopt.pareto(front_problem, points=20, verify=False)
    wall = time.perf_counter() - t0
    ipopt = float(front.solve_time.sum())
    add("20-point front, wall time", wall, "s")
    add("  of which inside Ipopt", ipopt / wall, "share")
    add("  Python side (build, baseline, verification, I/O)", 1 - ipopt / wall, "share", "< 0.33")

    naive = [solve_naive(front_problem, float(v)) for v in front.limit[:5]]
    t_naive = statistics.median(t for _, _, t in naive)
    t_fast = wall / len(front)
    add("naive: Opti (MX) rebuilt per point, cold (median of 5)", t_naive, "s")
    add("foilopt front, per point", t_fast, "s")
    add("ratio naive / foilopt per point", t_naive / t_fast, "x")
    return rows


def main() -> None:
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    print(f"{'benchmark':<55} {'value':>10} {'unit':<6} {'target':<10} note")
    rows = measure(problem)
    write_csv(ROOT / "results" / "benchmarks.csv", pd.DataFrame(rows))
    print(f"\nwrote {ROOT / 'results' / 'benchmarks.csv'}")


if __name__ == "__main__":
    main()
