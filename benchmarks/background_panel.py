"""Benchmark: a front's panel check inline against the same check in a background worker
(``foilopt.pareto(..., background_panel=...)``), on paper-st04 as shipped (quasi-steady, N = 100,
the panel method at every point), with and without the mesh check. Runs interleaved, the minimum
of ``--repeats``; checks the two tables are the same (timings aside). Prints a table and writes
``results/background_panel.csv``. Not a test: timings are machine-dependent.

    python benchmarks/background_panel.py [--points 20] [--repeats 2]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

import foilopt
from foilopt.background import FORKS
from foilopt.io.results import write_csv

ROOT = Path(__file__).parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    worker = "a forked process" if FORKS else "a thread"
    rows = []
    for mesh_check in (False, True):
        times: dict[bool, list[float]] = {False: [], True: []}
        tables: dict[bool, pd.DataFrame] = {}
        for _ in range(args.repeats):
            for background in (False, True):
                t0 = time.perf_counter()
                table = foilopt.pareto(problem, points=args.points, mesh_check=mesh_check, background_panel=background)
                times[background].append(time.perf_counter() - t0)
                tables[background] = table.drop(columns="solve_time")
        same = tables[False].equals(tables[True])
        inline, behind = min(times[False]), min(times[True])
        rows.append({"front": f"{args.points} points, mesh check {'on' if mesh_check else 'off'}",
                     "inline_s": inline, "background_s": behind, "speedup": inline / behind, "same_table": same,
                     "worker": worker})  # fmt: skip
    df = pd.DataFrame(rows)
    print(f"paper-st04, quasi-steady, N = 100, the panel check at every point; background worker: {worker}; "
          f"minimum of {args.repeats} interleaved runs")  # fmt: skip
    print()
    print("| front | inline (s) | background (s) | speed-up | same table |")
    print("| --- | ---: | ---: | ---: | --- |")
    for r in rows:
        print(
            f"| {r['front']} | {r['inline_s']:.2f} | {r['background_s']:.2f} | {r['speedup']:.2f}x | {r['same_table']} |"
        )
    write_csv(ROOT / "results" / "background_panel.csv", df)


if __name__ == "__main__":
    main()
