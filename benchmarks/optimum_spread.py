"""Benchmark (issue 13): how far each way of solving a front falls below the best local optimum
any of them finds, point by point, on one fixed mesh.

    python benchmarks/optimum_spread.py [--fronts paper-st04 ...] [--no-write]

The NLP is not convex. A front's points are found by continuation (each point warm-started from
its neighbour's optimum, then a backward pass), and ``roundoff.py`` shows that round-off alone moves
some of them by 1e-4: the same mesh holds several local optima that close together. The issue's rule
for a faster solve path is that no shipped point may end on a worse local optimum. This script
measures the yardstick behind that rule: how far the shipped path itself is from the best local
optimum that several paths find.

Each shipped front (``results/<name>/pareto.json``: its limits, to the bit) is solved without the
mesh check, so that every point is on the problem's own mesh and the comparisons hold mesh error
out, and without the panel re-score, in these ways:

- ``shipped``: as ``foilopt pareto`` solves it (loose to tight, then the backward pass);
- ``U+`` and ``U-``: the same, with the flow speed multiplied by 1 +- 4e-16 (round-off only);
- ``push 1e-5`` and ``push 1e-3``: the same, with ``[solver] warm_start_push``;
- ``tight first``: the same with ``[solver] front_order = "tight_first"``: the chain runs from the
  tightest limit to the loosest, each point starting from a cycle that meets its limit;
- ``cold``: every point solved alone, from its baseline.

For each point the best CT among the ways that end with numbers (``optimal``, or e.g. a point a
tighter one beats, flagged ``unconverged``) is the reference; each way's
shortfall below it is counted (more than 1e-6, relative) and its largest and median given. A way
that is never short is as good as the union of all of them on that front.

Prints one row per front and way, and writes ``results/optimum_spread.csv`` (one row per point and
way). Not a test: it measures the solver's paths, not the model.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).parent))

from bench_table import Rows, header  # noqa: E402

import foilopt  # noqa: E402
from foilopt.io.results import write_csv  # noqa: E402
from foilopt.ocp.solution import WITH_NUMBERS  # noqa: E402
from foilopt.studies.chains import Chain, run_chains  # noqa: E402
from foilopt.studies.pareto import pareto  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: The shipped fronts in the prescribed modes, quasi-steady and unsteady (free mode: ``--fronts``).
FRONTS = (
    "paper-st04",
    "paper-st02",
    "paper-st06",
    "heave-st04",
    "paper-st04-rig",
    "paper-st02-unsteady",
    "heave-st04-unsteady",
)
#: Round-off: a few units in the last place of the flow speed (as ``roundoff.py``).
NUDGE = 4e-16
#: A shortfall below the best, relative, that counts.
COUNTS = 1e-6


def _front(problem: foilopt.Problem, channel: str, limits: list[float]) -> pd.DataFrame:
    """The front as ``foilopt pareto`` solves it, unverified: limit, status, ct, iterations."""
    df = pareto(problem, limits=limits, channel=channel, mesh_check=False)
    return df[["limit", "status", "ct", "iterations"]].reset_index(drop=True)


def _alone(problem: foilopt.Problem, channel: str, limits: list[float]) -> pd.DataFrame:
    """Every point solved alone from its baseline: a chain of one point each."""
    chains = [Chain(problem.to_dict(), channel, (float(v),), mesh_check=False) for v in limits]
    df = pd.DataFrame(run_chains(chains))
    return df[["limit", "status", "ct", "iterations"]]


def measure(fronts: tuple[str, ...]) -> tuple[list[dict], pd.DataFrame]:
    rows, points = Rows(), []
    for name in fronts:
        problem = foilopt.Problem.from_toml(ROOT / "problems" / f"{name}.toml").replace(rescore=False, correct=0)
        shipped = json.loads((ROOT / "results" / name / "pareto.json").read_text())
        channel, limits = shipped["channel"], [float(v) for v in shipped["limits"]]
        limits = sorted(limits, reverse=True)
        speed = problem.flow.speed
        ways = {  # each way: the problem it solves, and whether by chain (else every point alone)
            "shipped": (problem, True),
            "U+": (problem.replace(speed=speed * (1 + NUDGE)), True),
            "U-": (problem.replace(speed=speed * (1 - NUDGE)), True),
            "push 1e-5": (problem.replace(warm_start_push=1e-5), True),
            "push 1e-3": (problem.replace(warm_start_push=1e-3), True),
            "tight first": (problem.replace(front_order="tight_first"), True),
            "cold": (problem, False),
        }
        tables, seconds = {}, {}
        for way, (varied, chained) in ways.items():
            t0 = time.perf_counter()
            df = (_front(varied, channel, limits) if chained else _alone(varied, channel, limits)).reset_index(
                drop=True
            )
            seconds[way] = time.perf_counter() - t0
            if not np.array_equal(df.limit.to_numpy(), np.asarray(limits)):
                raise SystemExit(f"{name} ({way}): solved other limits than the shipped front's")
            tables[way] = df
        ct = pd.DataFrame({way: df.ct.where(df.status.isin(WITH_NUMBERS)) for way, df in tables.items()})
        best = ct.max(axis=1, skipna=True)
        for way, df in tables.items():
            short = ((best - ct[way]) / best.abs()).to_numpy()  # >= 0 where both are numbers
            for i in range(len(df)):
                points.append({"front": name, "way": way, "limit": limits[i], "status": df.status[i],
                               "ct": df.ct[i], "best_ct": best[i], "shortfall": short[i],
                               "iterations": df.iterations[i]})  # fmt: skip
            ok = np.isfinite(short)
            counted = short[ok] > COUNTS
            rel = ((ct[way] - ct["shipped"]) / ct["shipped"].abs()).to_numpy()
            rel = rel[np.isfinite(rel)]
            rows.add(
                f"{name}: {way}", float(np.max(short[ok])) if ok.any() else np.nan, "-", "",
                f"{int(counted.sum())} of {int(ok.sum())} points below the best by more than {COUNTS:g} "
                f"(median of those {np.median(short[ok][counted]) if counted.any() else 0:.1e}); "
                f"without numbers: {int((~ok).sum())}; against shipped: higher at {int((rel > COUNTS).sum())}, lower at "
                f"{int((rel < -COUNTS).sum())} (lowest {rel.min() if rel.size else 0:+.1e}); "
                f"{int(df.iterations.sum())} iterations; {seconds[way]:.1f} s",
            )  # fmt: skip
    return rows, pd.DataFrame(points)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fronts", nargs="+", default=list(FRONTS))
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()
    header()
    _, points = measure(tuple(args.fronts))
    if not args.no_write:
        path = ROOT / "results" / "optimum_spread.csv"
        write_csv(path, points)
        print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
