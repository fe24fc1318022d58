"""How fast could the 40-point ``paper-st04`` front be with this NLP, on this machine? Estimated
floors for issue 13's front targets, against the targets and the front as foilopt solves it.

    python benchmarks/front_floor.py        # about 2 min on 2 cores

First the front itself, with the dense-grid check only and with the mesh check at every point
(the minimum of 3 runs each), its wall time split by ``bench_table.clocks`` into Ipopt, builds,
the baseline search and the dense-grid check, and its Ipopt iterations by mesh. Then floors. A
floor counts only Ipopt: every point solved once per mesh it needs, warm, in as many iterations
as the median of ten warm re-solves, each at a limit 1% of the problem's tighter than the one
before, from its optimum (the front's own steps are about 6%), at the time per iteration Ipopt
took on that mesh in the verified front (the machine's speed drifts: its own run is the
yardstick). Nothing else is counted: no baselines, no checks, no builds, no re-solve without the
penalty, no retries. It is an estimate, not a bound, and can be off either way: a point whose
limit is not active needs fewer iterations, a 6% step more (the front takes 23.6 iterations a
point at N = 100 against the re-solve's 16). Four floors:

- unverified: every point once at N = 100;
- verified, the shipped check's ladder: each point on every mesh ``[solver] mesh_estimate = "half"``
  solves for it, N = 50 (the half of N = 100) and N = 100 up to the mesh it reports (the
  committed ``results/paper-st04/pareto.csv``);
- verified, the shipped check's pair: the reported mesh and its half only (the pair that passed);
- verified, an oracle: each point once on the coarsest of N = 50 ... 800 whose CT is within
  ``mesh_tol`` (or ``mesh_atol`` in CT) of N = 1600 (``results/mesh_richardson.csv``), as if a
  check knew the error for free.

Prints a table and writes it to ``results/front_floor.csv``, and each point's meshes and floors to
``results/front_floor_points.csv``. Not a test.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).parent))

from bench_table import Rows, clocks, header  # noqa: E402
from fast_fronts import warm_resolve_runs  # noqa: E402

import foilopt  # noqa: E402
from foilopt.io.results import write_csv  # noqa: E402
from foilopt.ocp.quality import mesh_tolerance_abs  # noqa: E402
from foilopt.studies.pareto import front_limits, pareto  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MESHES = (50, 100, 200, 400, 800)
ORACLE_MESHES = (50, 100, 200, 400, 800)


def per_iteration(problem: foilopt.Problem, meshes: tuple[int, ...]) -> dict[int, tuple[float, float]]:
    """On each mesh: the median iterations and the median time per iteration (s) of
    ``fast_fronts.warm_resolve_runs``' ten warm re-solves, each 1% (of the limit) tighter."""
    out = {}
    for n, runs in warm_resolve_runs(problem, meshes).items():
        its = statistics.median(r.iterations for r in runs)
        out[n] = (its, statistics.median(r.solve_time / max(r.iterations, 1) for r in runs))
    return out


def oracle_mesh(row: pd.Series, tol: float, atol: float) -> int | None:
    """The coarsest mesh whose CT is within ``tol`` (relative) or ``atol`` (in CT) of N = 1600's."""
    ref = row["ct_N1600"]
    for n in ORACLE_MESHES:
        if abs(row[f"ct_N{n}"] - ref) <= mesh_tolerance_abs(ref, tol, atol):
            return n
    return None


def measure() -> tuple[Rows, pd.DataFrame]:
    rows = Rows()
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    tol, atol = problem.solver.mesh_tol, problem.solver.mesh_atol
    limits, _ = front_limits(problem, "heave", 40)
    shipped = pd.read_csv(ROOT / "results" / "paper-st04" / "pareto.csv")
    richardson = pd.read_csv(ROOT / "results" / "mesh_richardson.csv")
    for table, what in ((shipped, "pareto.csv"), (richardson, "mesh_richardson.csv")):
        if len(table) != len(limits) or not np.allclose(table["limit"], limits, rtol=1e-12):
            raise SystemExit(f"results/{what}: not the 40 limits of paper-st04's front (regenerate it)")

    fronts = {}
    for check in (False, True):
        best = min((_front(problem, limits, check) for _ in range(3)), key=lambda m: m["wall"])
        fronts[check] = best
        what = "verified" if check else "unverified"
        split = ", ".join(f"{k} {best[k]:.2f} s" for k in ("ipopt", "build", "baseline", "verify"))
        rest = best["wall"] - sum(best[k] for k in ("ipopt", "build", "baseline", "verify"))
        its = ", ".join(f"N = {n}: {v}" for n, v in sorted(best["iterations"].items()))
        rows.add(f"front, 40 points, {what} (minimum of 3)", best["wall"], "s", "<= 2.0" if check else "<= 1.0",
                 f"{split}, the rest {rest:.2f} s; Ipopt iterations {its}")  # fmt: skip
    unverified, verified = fronts[False]["wall"], fronts[True]["wall"]

    resolve = per_iteration(problem, MESHES)
    front_per = fronts[True]["per_iteration"]
    cost = {}  # mesh -> (iterations, s per iteration) of a floor's solve
    for n, (its, per) in resolve.items():
        cost[n] = (its, front_per.get(n, per))
        rows.add(f"warm re-solve, limit 1% tighter, N = {n} (median of 10)", its, "its", "",
                 f"{per * 1e3:.2f} ms an iteration; in the verified front "
                 + (f"{front_per[n] * 1e3:.2f} ms" if n in front_per else "not solved"))  # fmt: skip

    def floor(meshes: list[int]) -> float:
        return sum(cost[n][0] * cost[n][1] for n in meshes)

    reported = [int(n) for n in shipped["intervals"]]
    oracle = [oracle_mesh(r, tol, atol) for _, r in richardson.iterrows()]
    if any(n is None for n in oracle):
        raise SystemExit("a point is not within mesh_tol (or mesh_atol) of N = 1600 on any mesh up to 800")
    ladder = lambda n: [50, *(m for m in (100, 200, 400, 800) if m <= n)]  # noqa: E731
    table = pd.DataFrame({
        "limit": limits,
        "reported_intervals": reported,
        "oracle_intervals": oracle,
        "floor_unverified_s": [floor([100])] * len(limits),
        "floor_ladder_s": [floor(ladder(n)) for n in reported],
        "floor_half_s": [floor([n, n // 2]) for n in reported],
        "floor_oracle_s": [floor([n]) for n in oracle],  # type: ignore[list-item]
    })  # fmt: skip
    total = {c: float(table[f"floor_{c}_s"].sum()) for c in ("unverified", "ladder", "half", "oracle")}
    counts = lambda ns: ", ".join(f"N = {n}: {ns.count(n)}" for n in sorted(set(ns)))  # noqa: E731
    rows.add("front floor, unverified (every point once at N = 100)", total["unverified"], "s", "<= 1.0",
             f"measured {unverified:.2f} s")  # fmt: skip
    rows.add("front floor, verified, the shipped check's ladder", total["ladder"], "s", "<= 2.0",
             f"N = 50 and 100 up to the reported mesh ({counts(reported)}); measured {verified:.2f} s")  # fmt: skip
    rows.add("front floor, verified, the shipped check's passing pair", total["half"], "s", "<= 2.0",
             "the reported mesh and its half only")  # fmt: skip
    rows.add("front floor, verified, an oracle mesh check", total["oracle"], "s", "<= 2.0",
             f"coarsest accurate mesh {counts(oracle)}")  # type: ignore[arg-type]  # fmt: skip
    return rows, table


def _front(problem: foilopt.Problem, limits: list[float], mesh_check: bool) -> dict:
    """One front's wall time (s), its phases (``bench_table.clocks``) and its Ipopt iterations and
    time per iteration by mesh."""
    with clocks() as spent:
        t0 = time.perf_counter()
        pareto(problem, limits=limits, mesh_check=mesh_check)
        wall = time.perf_counter() - t0
    iterations = {int(k.split("=")[1]): int(v) for k, v in spent.items() if k.startswith("iterations N=") and v}
    return {
        "wall": wall,
        "iterations": iterations,
        "per_iteration": {n: spent[f"ipopt N={n}"] / its for n, its in iterations.items()},
        **{k: spent.get(k, 0.0) for k in ("ipopt", "build", "baseline", "verify")},
    }


def write(rows: Rows, points: pd.DataFrame) -> None:
    """``results/front_floor.csv`` (the table) and ``results/front_floor_points.csv`` (each point)."""
    write_csv(ROOT / "results" / "front_floor.csv", pd.DataFrame(rows))
    write_csv(ROOT / "results" / "front_floor_points.csv", points, exact="limit")


def main() -> None:
    header()
    write(*measure())


if __name__ == "__main__":
    main()
