"""The mesh check two ways on the shipped paper-st04 front: against a re-solve on 2N (the default)
and against a solve on N/2 (``[solver] mesh_estimate = "half"``), in one run on this machine.

    python benchmarks/mesh_estimate.py

For every point: the reported N and CT of each, its estimate (the relative change against the
other mesh), and the "true" error of the reported CT against a solve at N = 800 (itself a
reference, not the exact value). Prints a summary table and writes results/mesh_estimate.csv.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

import foilopt
from foilopt.io.results import write_csv
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not

ROOT = Path(__file__).resolve().parents[1]
REFERENCE_N = 800


def main() -> None:
    base = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    fronts, times = {}, {}
    for mode in ("double", "half"):
        t0 = time.perf_counter()
        fronts[mode] = foilopt.pareto(base.replace(mesh_estimate=mode), points=40)
        times[mode] = time.perf_counter() - t0
    limits = fronts["double"].limit.to_numpy()
    ref = foilopt.pareto(base.replace(intervals=REFERENCE_N), limits=limits, mesh_check=False)
    rows = pd.DataFrame({"limit": limits, "ct_reference": ref.ct, "reference_status": ref.status})
    for mode, fr in fronts.items():
        rows[f"{mode}_status"] = fr.status.to_numpy()
        rows[f"{mode}_N"] = fr.intervals.to_numpy()
        rows[f"{mode}_ct"] = fr.ct.to_numpy()
        rows[f"{mode}_estimate"] = fr.mesh_change.to_numpy()
        rows[f"{mode}_error"] = fr.ct.to_numpy() / ref.ct.to_numpy() - 1
    write_csv(ROOT / "results" / "mesh_estimate.csv", rows)
    print(f"{'mesh check':<10} {'time (s)':>8} {'converged':>9} {'N used':<26} {'|error| median':>14} {'max':>9} "
          f"{'|estimate| median':>17} {'bounds error':>12}")  # fmt: skip
    for mode in fronts:
        err, est = rows[f"{mode}_error"].abs(), rows[f"{mode}_estimate"].abs()
        ns = ", ".join(f"{k}: {v}" for k, v in rows[f"{mode}_N"].value_counts().sort_index().items())
        print(f"{mode:<10} {times[mode]:8.2f} {int(rows[f'{mode}_status'].isin(CONVERGED).sum()):9d} {ns:<26} "
              f"{err.median():14.2e} {err.max():9.2e} {est.median():17.2e} {int((est >= err).sum()):>9d}/40")  # fmt: skip
    same = rows.double_N == rows.half_N
    print(
        f"\nwhere both report the same N ({int(same.sum())} points) the CTs differ by at most "
        f"{np.max(np.abs(rows.double_ct - rows.half_ct).to_numpy()[same.to_numpy()], initial=0.0):.1e}"
    )
    print(
        f"half / double wall time: {times['half'] / times['double']:.2f}; wrote {ROOT / 'results' / 'mesh_estimate.csv'}"
    )


if __name__ == "__main__":
    main()
