"""The benchmark suite: NLP build, warm re-solve, cold solve, cost against mesh size, where a
front's time goes, and the naive way (Opti rebuilt per point, MX, no warm start), all measured
in one run on this machine. Prints a table and writes results/benchmarks.csv.

    python benchmarks/run_all.py

Targets (issue 6): build < 1 s at N = 100; warm re-solve < 50 ms median; cold solve < 300 ms;
N = 800 within 10x of N = 100; Python-side share of a sweep below a third. Then the rows of
``fast_fronts.py`` (issue 13): the 40-point front against the careful user's Opti script and the
naive loop, the band formulation against sampled |alpha|, degeneracy, warm re-solves against N.

Then ``fatrop_stagewise.py`` (fatrop against Ipopt on a stage-wise NLP), ``fatrop_foilopt.py``
(fatrop on foilopt's own NLP in stage form, against foilopt's Ipopt) and ``sweep_map.py``
(the 10,000-point map, extrapolated from a 1,000-point subset, where its time goes, Dask with 1 and 2
workers, and the unsteady map from a 200-point slice of that subset). Last ``front_floor.py``:
the floors of the 40-point front's time (its own tables, ``results/front_floor.csv``).

Where the time goes is measured by wrapping foilopt's own functions for the duration of one
front (``bench_table.clocks``, used by the benchmarks only): every Ipopt call, graph and solver creation, the baseline search,
the dense-grid verification and the panel re-score each add to their own clock; the rest of the wall time is
bookkeeping (warm-start packing, tables, I/O).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).parent))

import fast_fronts  # noqa: E402
import fatrop_foilopt  # noqa: E402
import fatrop_stagewise  # noqa: E402
import front_floor  # noqa: E402
import sweep_map  # noqa: E402
from bench_table import MESHES, Rows, clocks, header  # noqa: E402
from naive_opti import solve_naive_timed  # noqa: E402

import foilopt  # noqa: E402
from foilopt.io.results import write_csv  # noqa: E402
from foilopt.model.baseline import best_beta  # noqa: E402
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not
from foilopt.ocp.solve import Optimizer, Transcribed, _trajectory_start  # noqa: E402

ROOT = Path(__file__).parents[1]
REPEATS = 3  # cold solves per mesh size (median)


def measure(problem: foilopt.Problem) -> list[dict]:
    rows = Rows()
    add = rows.add

    opt = Optimizer(problem, mesh_check=False)
    limits = opt.limits
    base = best_beta(problem, limits)
    w_base = base.metrics.trajectory

    # Build: the SX graph and the first Ipopt solver (what a new problem costs).
    builds = []
    for _ in range(3):
        t0 = time.perf_counter()
        tr = Transcribed.build(problem)
        tr.ipopt.function(False)
        builds.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    tr.ipopt.function(True)
    t_second = time.perf_counter() - t0
    add("NLP build, N = 100, d = 3 (graph + Ipopt)", statistics.median(builds), "s", "< 1",
        f"a second solver of the same NLP: {1e3 * t_second:.1f} ms")  # fmt: skip

    w0 = _trajectory_start(tr.nlp, w_base)
    colds = [tr.ipopt.solve(limits, w0) for _ in range(5)]
    t_cold = statistics.median(r.solve_time for r in colds)
    add("cold solve from the beta baseline (median of 5)", t_cold, "s", "< 0.3", f"{colds[0].iterations} iterations")

    prev = colds[0]
    warm_times, warm_its = [], []
    for i in range(1, 21):
        lim = limits.with_(heave_accel=limits.heave_accel * (1 - 0.01 * i))
        r = tr.ipopt.solve(lim, prev.w, prev.lam_x, prev.lam_g)
        warm_times.append(r.solve_time)
        warm_its.append(r.iterations)
        prev = r
    t_warm = statistics.median(warm_times)
    add("warm re-solve at a limit 1% tighter (median of 20)", t_warm, "s", "< 0.05",
        f"median {statistics.median(warm_its):.0f} iterations")  # fmt: skip

    per_n = {}
    for n in MESHES:
        tr_n = Transcribed.build(problem, intervals=n)
        t0 = time.perf_counter()
        tr_n.ipopt.function(False)
        build = time.perf_counter() - t0 + tr_n.nlp.build_time
        w_n = _trajectory_start(tr_n.nlp, w_base)
        runs = [tr_n.ipopt.solve(limits, w_n) for _ in range(REPEATS)]
        per_n[n] = statistics.median(r.solve_time for r in runs)
        its = runs[0].iterations
        add(f"cold solve, N = {n} (median of {REPEATS})", per_n[n], "s", "",
            f"{its} iterations, {1e3 * per_n[n] / its:.2f} ms each; build {build:.2f} s")  # fmt: skip
    ratio = per_n[800] / per_n[100]
    add("time ratio N = 800 / N = 100", ratio, "x", "<= 10", "linear growth would be 8x")

    front_problem = problem.replace(intervals=100)
    with clocks() as spent:  # the panel check inline, so that its share is measured here
        t0 = time.perf_counter()
        front = foilopt.pareto(front_problem, points=20, mesh_check=False, background_panel=False)
        wall = time.perf_counter() - t0
    add("20-point front, wall time (verification on the dense grid)", wall, "s", "",
        f"{int(front.status.isin(CONVERGED).sum())}/20 converged")  # fmt: skip
    t0 = time.perf_counter()
    behind = foilopt.pareto(front_problem, points=20, mesh_check=False, background_panel=True)
    t_behind = time.perf_counter() - t0
    same = behind.drop(columns="solve_time").equals(front.drop(columns="solve_time"))
    add("  the same, the panel check in a background worker", t_behind, "s", "",
        f"{wall / t_behind:.2f}x faster; the same table: {same}")  # fmt: skip
    add("  inside Ipopt (every NLP solve, minimum-peak NLP included)", spent["ipopt"] / wall, "share")
    add("  building (graphs and Ipopt solvers)", spent["build"] / wall, "share")
    add("  baseline (beta search)", spent["baseline"] / wall, "share")
    add("  verification (dense grid)", spent["verify"] / wall, "share")
    add("  panel re-score (optimum and baseline, [panel] every)", spent["panel"] / wall, "share")
    other = wall - sum(spent[k] for k in ("ipopt", "build", "baseline", "verify", "panel"))
    add("  other (warm-start packing, bookkeeping, tables)", other / wall, "share")
    add("  Python side: everything outside Ipopt", 1 - spent["ipopt"] / wall, "share", "< 0.33")

    # The naive way on the same points: Opti (MX) rebuilt per point, cold-started.
    naive = [solve_naive_timed(front_problem, float(v)) for v in front.limit[::4]]
    naive_wall = statistics.median(r[2] for r in naive)
    naive_ipopt = statistics.median(r[3] for r in naive)
    add("naive: per point, Opti (MX) rebuilt and cold-started (median of 5)", naive_wall, "s", "",
        f"median {statistics.median(r[4] for r in naive):.0f} iterations")  # fmt: skip
    add("naive: build per point (Opti graph + Ipopt solver)", naive_wall - naive_ipopt, "s")
    add("naive: solve per point (Ipopt)", naive_ipopt, "s")
    add("naive: Python side share", 1 - naive_ipopt / naive_wall, "share")
    t_fast = wall / len(front)
    add("foilopt front, per point (wall)", t_fast, "s")
    add("ratio naive / foilopt: build", (naive_wall - naive_ipopt) / statistics.median(builds), "x")
    add("ratio naive / foilopt: cold solve", naive_ipopt / t_cold, "x")
    add("ratio naive / foilopt: a neighbouring point (rebuild + cold vs warm)", naive_wall / t_warm, "x")
    add("ratio naive / foilopt: front, per point", naive_wall / t_fast, "x")
    return rows


def main() -> None:
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    header()
    rows = measure(problem)
    print("\nfronts against their peers, the band formulation (issue 13):")
    rows += fast_fronts.measure()
    print("\na structure-exploiting solve: fatrop on the stage-wise NLP (issue 13):")
    rows += fatrop_stagewise.measure()
    print("\nfatrop on foilopt's own NLP in stage form (issue 13):")
    rows += fatrop_foilopt.measure()
    print("\nthe 10,000-point map, extrapolated from a 1,000-point subset, and Dask (issue 13):")
    rows += sweep_map.measure()
    write_csv(ROOT / "results" / "benchmarks.csv", pd.DataFrame(rows))
    print(f"\nwrote {ROOT / 'results' / 'benchmarks.csv'}")
    print("\nfloors of the 40-point front's time, against its targets (issue 13):")
    front_floor.write(*front_floor.measure())
    print(f"wrote {ROOT / 'results' / 'front_floor.csv'} and front_floor_points.csv")


if __name__ == "__main__":
    main()
